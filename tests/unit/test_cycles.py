"""Cycles: construction, interpolation, rest detection, shooting, CSV files."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.cycles import PeriodicInput, find_periodic_orbit, joint_trajectory, rest_to_rest
from repetita.errors import ConvergenceError, InputError
from repetita.floquet import PeriodicSystem, floquet
from repetita.formats import read_cycle_csv, write_cycle_csv


def test_seed_cycle_task(seed_cycle):
    """Seed 000 §3.2: pick (0.4, 0.1), place (−0.2, −1.2), 0.2 s dwell, 1.4 s moves."""
    assert seed_cycle.period == pytest.approx(3.2, abs=1e-12)
    np.testing.assert_allclose(seed_cycle.rest, [(0.0, 0.2), (1.6, 1.8)], atol=1e-12)
    q, qd, qdd = seed_cycle.joint_at([0.1, 1.7])
    np.testing.assert_allclose(q, [[0.4, 0.1], [-0.2, -1.2]], atol=1e-15)
    np.testing.assert_allclose(qd, 0.0, atol=1e-15)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-15)


def test_interpolation_reproduces_the_quintic_move(seed_cycle):
    """Between samples the cycle is the minimum-jerk quintic itself."""
    t = np.array([0.2003, 0.7777, 1.2345, 1.5999])
    tau = (t - 0.2) / 1.4
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / 1.4
    sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / 1.4**2
    d = np.array([-0.6, -1.3])
    q, qd, qdd = seed_cycle.joint_at(t)
    # The Hermite quintic through exact (q, q̇, q̈) samples of a quintic is that
    # quintic: only round-off remains. Round-off of q (|q| ≤ 1.2, eps 1.1e-16)
    # enters q̈ amplified by about 60/h² with h = 1 ms: ≈ 1e-8.
    np.testing.assert_allclose(q, np.array([0.4, 0.1]) + np.outer(s, d), atol=1e-12)
    np.testing.assert_allclose(qd, np.outer(sd, d), atol=1e-10)
    np.testing.assert_allclose(qdd, np.outer(sdd, d), atol=3e-8)


def test_joint_trajectory_from_positions_only(scara_arm):
    """Missing q̇, q̈ come from a periodic quintic spline: check on a sine."""
    T = 2.0
    t = np.linspace(0, T, 200, endpoint=False)
    w = 2 * np.pi / T
    q = np.column_stack([0.3 * np.sin(w * t), 0.2 * np.cos(w * t)])
    cyc = joint_trajectory(scara_arm, t, q, period=T)
    # Quintic spline on 200 points of a sine: error O(h⁶ ω⁶) ≈ 1e-10 on q̇.
    np.testing.assert_allclose(cyc.qd[:, 0], 0.3 * w * np.cos(w * t), atol=1e-8)
    np.testing.assert_allclose(cyc.qdd[:, 1], -0.2 * w**2 * np.cos(w * t), atol=1e-6)
    assert cyc.rest == ()


def test_rest_to_rest_three_waypoints(scara_arm):
    points = np.array([(0, 0), (0.5, -0.5), (-0.3, 0.2)])
    dwell, move = [0.1, 0.2, 0.3], 0.5
    cyc = rest_to_rest(scara_arm, points, dwell=dwell, move=move)
    assert cyc.period == pytest.approx(2.1)
    np.testing.assert_allclose(cyc.rest, [(0.0, 0.1), (0.6, 0.8), (1.3, 1.6)], atol=1e-12)
    # At each dwell's middle the arm stands at its waypoint; half-way through each
    # move it is half-way, at the minimum-jerk peak speed s'(1/2) = 15/8 per move time.
    q, qd, _ = cyc.joint_at([0.05, 0.7, 1.45])
    np.testing.assert_allclose(q, points, atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    q, qd, _ = cyc.joint_at([0.35, 1.05, 1.85])
    ends = np.roll(points, -1, axis=0)
    np.testing.assert_allclose(q, 0.5 * (points + ends), atol=1e-12)
    np.testing.assert_allclose(qd, 1.875 * (ends - points) / move, atol=1e-9)
    # Liouville: det Φ(T) = exp ∫ tr A dt, a check of the monodromy that does not
    # use it (tr A from the Jacobian on a fine trapezoid grid, O(h²) ≈ 1e-7).
    result = floquet(cyc)
    t = np.linspace(0, cyc.period, 20001)
    trace = np.trace(PeriodicSystem.from_cycle(cyc).A(t), axis1=1, axis2=2)
    expected = np.exp(np.sum(0.5 * (trace[1:] + trace[:-1]) * np.diff(t)))
    assert np.linalg.det(result.monodromy) == pytest.approx(expected, rel=1e-5)


def test_periodic_input_linear_and_zoh():
    inp = PeriodicInput([0.0, 1.0], [[0.0], [2.0]], 2.0)
    np.testing.assert_allclose(inp([0.5, 1.5, 2.5, -0.5])[:, 0], [1.0, 1.0, 1.0, 1.0])
    zoh = PeriodicInput([0.0, 1.0], [[0.0], [2.0]], 2.0, hold="zoh")
    np.testing.assert_allclose(zoh([0.5, 1.5, 2.0])[:, 0], [0.0, 2.0, 0.0])


def test_shooting_recovers_the_trajectory_orbit(seed_cycle):
    """The cycle's input, read back as a periodic input, has the cycle as its orbit."""
    inp = PeriodicInput(seed_cycle.t, seed_cycle.u, seed_cycle.period)
    orbit = find_periodic_orbit(seed_cycle.arm, inp)
    assert orbit.kind == "input"
    # Linear interpolation of u between 1 ms samples shifts the orbit by
    # O(h² ü) ≈ 1e-6 rad (measured 2e-6).
    np.testing.assert_allclose(orbit.q, seed_cycle.q, atol=1e-5)
    # A constant B makes stability independent of the input (seed 000 eq. 4):
    # the two cycles differ only by that O(1e-6) state error.
    assert floquet(orbit).spectral_radius == pytest.approx(
        floquet(seed_cycle).spectral_radius, abs=1e-5
    )


def test_shooting_fails_clearly_without_a_stable_orbit():
    """A free mass driven by a constant torque has no periodic orbit."""
    from repetita.models.arm import Arm, ArmParams, Link

    arm = Arm(ArmParams(links=(Link(mass=1.0, length=1.0, com=0.5, inertia=0.1, damping=0.1),)))
    inp = PeriodicInput([0.0, 0.5], [[1.0], [1.0]], 1.0)
    with pytest.raises(ConvergenceError, match="singular|did not find"):
        find_periodic_orbit(arm, inp, max_iter=5)


def test_csv_round_trip_full_and_input_only(tmp_path, seed_cycle):
    full = tmp_path / "cycle.csv"
    write_cycle_csv(full, seed_cycle)
    back = read_cycle_csv(full, seed_cycle.arm)
    # repr() of floats round-trips exactly.
    np.testing.assert_array_equal(back.q, seed_cycle.q)
    np.testing.assert_array_equal(back.u, seed_cycle.u)
    np.testing.assert_allclose(back.rest, seed_cycle.rest, atol=1e-12)
    only_u = tmp_path / "input.csv"
    write_cycle_csv(only_u, seed_cycle, input_only=True)
    orbit = read_cycle_csv(only_u, seed_cycle.arm)
    assert orbit.kind == "input"
    np.testing.assert_allclose(orbit.q, seed_cycle.q, atol=1e-5)


def _write(tmp_path, text, name="c.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,q1\n0,0\n1,1\n", "column 'q2' is missing"),
        ("# period = 1\nt,u1\n0,0\n", "column 'u2' is missing"),
        ("q1,q2\n0,0\n", "column 't' is missing"),
        ("# period = 1\nt,q1,q2\n0,0,0\n0.2,0,0\n0.1,0,0\n0.5,0,0\n", "time does not increase"),
        ("# period = 1\nt,q1,q2\n0,0,0\n0.2,nan,0\n0.4,0,0\n0.6,0,0\n", "NaN"),
        ("# period = 1\nt,q1,q2,z\n0,0,0,1\n", "unknown column 'z'"),
        ("t,q1,q2\n0,0,0\n0.2,0,0\n0.4,0,0\n0.6,0,0\n", "no period"),
        (
            "# period = 1\nt,q1,q2\n" + "".join(f"{k / 8},{k / 100},0\n" for k in range(8)),
            "not periodic",
        ),
        (
            "# period = 1\nt,q1,q2,qd1,qd2\n"
            + "".join(f"{k / 8},{k / 100},0,0.08,0\n" for k in range(8)),
            "not periodic",
        ),
        ("# period = 1\nt,q1,q2\n0,0,0\n0.25,abc,0\n", "not a number"),
        ("# period = 1\nt,q1,q2\n0,0\n", "line 3 has 2 fields"),
    ],
)
def test_bad_cycle_files(tmp_path, scara_arm, text, message):
    with pytest.raises(InputError, match=message):
        read_cycle_csv(_write(tmp_path, text), scara_arm)


def test_samples_per_period_counts_whole_samples_only():
    from repetita.cycles import samples_per_period
    from repetita.errors import InputError

    # 3.2 / 0.002 is 1599.9999999999998 in binary: the decimal count is meant.
    assert samples_per_period(3.2, 0.002) == 1600
    assert samples_per_period(2.4, 0.025) == 96
    with pytest.raises(ValueError, match="3.2 s is not a whole number of 0.003 s samples"):
        samples_per_period(3.2, 0.003)
    with pytest.raises(InputError):
        samples_per_period(0.001, 0.002, InputError)
