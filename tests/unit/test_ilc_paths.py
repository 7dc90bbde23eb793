"""Unit tests of the desired paths of seed 002 (eqs. 31, 32, §5) and the CSV reader."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from repetita.errors import InputError
from repetita.models import deluca3r
from repetita.paths import (
    circle_path,
    csv_path,
    parabola_path,
    rest_configuration,
    singular_path,
    straight_path,
)
from repetita.plants.cartesian import manipulability

T = np.linspace(0, 1, 2001)


def _check_derivatives(path):
    # Central differences on a 0.5 ms grid. The velocity is continuous, so the
    # difference quotient is within h·max|p̈|/2 of it even at a bang-coast switch.
    # The acceleration is compared only where it is smooth.
    p, v, a, _ = path.sample(T)
    h = T[1] - T[0]
    vf = (p[2:] - p[:-2]) / (2 * h)
    af = (v[2:] - v[:-2]) / (2 * h)
    assert np.allclose(v[1:-1], vf, atol=0.5 * h * np.abs(a).max() + 1e-12)
    smooth = np.all(np.abs(np.diff(a, axis=0)) < 0.1 * np.abs(a).max() + 1e-12, axis=1)
    ok = smooth[:-1] & smooth[1:]
    assert np.allclose(a[1:-1][ok], af[ok], atol=1e-3 * np.abs(a).max())


@pytest.mark.parametrize("make", [straight_path, parabola_path, singular_path, circle_path])
def test_derivatives_are_consistent(make):
    _check_derivatives(make())


def test_straight_line_is_eq31():
    path = straight_path()
    p, v, a, phi = path.sample(np.array([0.0, 0.1, 0.5, 1.0]))
    assert np.allclose(p[0], (0.5, 0.0)) and np.allclose(p[-1], (0.1, 0.4), atol=1e-12)
    # s̈ = 2.5√2 in [0, 0.2] along (−1, 1)/√2, zero while coasting; rest at both ends.
    assert np.allclose(a[1], 2.5 * np.sqrt(2) * np.array([-1, 1]) / np.sqrt(2))
    assert np.allclose(a[2], 0) and np.allclose(v[[0, -1]], 0)
    assert np.allclose(phi, 3 * np.pi / 4)


def test_parabola_is_eq32():
    path = parabola_path()
    p, v, _, _ = path.sample(np.array([0.0, 0.5, 1.0]))
    assert np.allclose(p[[0, -1]], [(0, 0.5), (0.5, 1.0)], atol=1e-12)
    # ṡ(0.5) = 0.5π, s(0.5) = 0.5: ṗ = (0.5 ṡ, 2 s³ ṡ).
    sd = 0.5 * np.pi
    assert np.allclose(v[1], (0.5 * sd, 2 * 0.5**3 * sd))


def test_seed_start_configurations_are_on_their_paths():
    arm = deluca3r()
    for make in (straight_path, parabola_path, singular_path):
        path = make()
        assert np.allclose(
            arm.end_effector(np.array(path.q0)), path.position(np.array([0.0]))[0], atol=1e-12
        )


def test_circle_is_closed_and_round():
    path = circle_path(center=(0.6, 0.4), radius=0.2)
    p = path.position(T)
    assert np.allclose(np.linalg.norm(p - (0.6, 0.4), axis=1), 0.2)
    assert np.allclose(p[0], p[-1], atol=1e-12)


def test_csv_path_interpolates(tmp_path):
    ref = circle_path()
    t = np.linspace(0, 1, 101)
    p = ref.position(t)
    f = tmp_path / "c.csv"
    f.write_text("t,x,y\n" + "\n".join(f"{a},{b},{c}" for a, (b, c) in zip(t, p)))
    path = csv_path(f)
    tt = np.linspace(0, 1, 333)
    # Cubic spline on a 10 ms grid of a smooth circle: error O(h⁴ p⁗) ≈ 1e-5 m.
    assert np.allclose(path.position(tt), ref.position(tt), atol=5e-5)
    assert path.duration == 1.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("t,x\n0,1\n", "column 'y'"),
        ("t,x,y\n0,0,0\n1,1,1\n", "at least 4"),
        ("t,x,y\n0,0,0\n0.2,0,0\n0.1,0,0\n0.3,0,0\n", "increase"),
        ("t,x,y\n0,0,0\n0.1,a,0\n0.2,0,0\n0.3,0,0\n", "line 3"),
        ("t,x,y\n0,0,0\n0.1,nan,0\n0.2,0,0\n0.3,0,0\n", "line 3, column 'x': NaN"),
    ],
)
def test_csv_path_bad_input(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(InputError, match=match):
        csv_path(f)


def test_rest_configuration_is_most_manipulable_nearby():
    arm = deluca3r()
    point = np.array([0.6, 0.2])
    q = rest_configuration(arm, point)
    assert np.allclose(arm.end_effector(q), point, atol=1e-9)
    # Moving along the self-motion (null space of J) keeps the point to first order
    # and must not increase H at a maximum.
    J = arm.task_jacobian(q)
    n = np.linalg.svd(J)[2][-1]
    H0 = manipulability(arm, q)
    for s in (-1e-2, 1e-2):
        qs = q + s * n
        # Re-project onto the point with a few Gauss-Newton steps.
        for _ in range(5):
            qs = qs + np.linalg.pinv(arm.task_jacobian(qs)) @ (point - arm.end_effector(qs))
        assert manipulability(arm, qs) <= H0 + 1e-12
    with pytest.raises(InputError, match="reach"):
        rest_configuration(arm, np.array([3.0, 0.0]))


@given(st.lists(st.booleans(), min_size=1, max_size=60).filter(any))
def test_nearest_good_sample_matches_the_table_of_all_distances(mask):
    # The sorted search against the N × N table it replaced (lower index on a tie,
    # as argmin gives): both are exact integer computations, so they must agree.
    from repetita.paths import _nearest

    ok = np.array(mask)
    good = np.flatnonzero(ok)
    table = good[np.abs(np.arange(ok.size)[:, None] - good[None, :]).argmin(axis=1)]
    assert np.array_equal(_nearest(ok), table)


def test_csv_path_frame_memory_is_linear(tmp_path):
    # A 1 h path x = s³ that starts at rest: below 1 % of the peak speed (the
    # first 6 min) the tangent of each of its 4 001 samples is borrowed from the
    # nearest moving one. The table of all distances it replaced took
    # 4 001 × 3 600 × 8 B = 115 MB here; the sorted search takes a few arrays of N.
    import tracemalloc

    t = np.linspace(0, 3600, 361)
    x = (t / 3600) ** 3  # a cubic: the not-a-knot spline is exact, and moves along +x
    f = tmp_path / "long.csv"
    np.savetxt(
        f,
        np.column_stack([t, 0.5 + 0.1 * x, 0.2 + 0 * t]),
        delimiter=",",
        header="t,x,y",
        comments="",
    )
    path = csv_path(f)
    tt = np.linspace(0, 3600, 4001)
    tracemalloc.start()
    try:
        phi = path.sample(tt)[3]
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert np.allclose(phi, 0.0)  # the path moves along +x: the tangent angle is 0
    # 30 arrays of N doubles (1 MB) bound the spline's and the search's work.
    assert peak < 30 * tt.size * 8
