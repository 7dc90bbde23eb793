"""Spatial paths for Cartesian ILC: the tangent/normal/binormal frame and t,x,y,z CSVs."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.paths import circle3d_path, csv_path, frenet_frame


def test_frenet_frame_of_a_helix_is_the_analytic_one():
    # Helix p = (a cos s, a sin s, b s): T = (−a sin s, a cos s, b)/c, N = (−cos s, −sin s, 0),
    # B = (b sin s, −b cos s, a)/c with c = sqrt(a² + b²). 1e-12: rounding only.
    a, b = 0.3, 0.1
    s = np.linspace(0.0, 4.0, 50)
    v = np.stack([-a * np.sin(s), a * np.cos(s), np.full_like(s, b)], -1)
    acc = np.stack([-a * np.cos(s), -a * np.sin(s), np.zeros_like(s)], -1)
    R = frenet_frame(v, acc)
    c = np.hypot(a, b)
    T = v / c
    N = np.stack([-np.cos(s), -np.sin(s), np.zeros_like(s)], -1)
    B = np.stack([b * np.sin(s), -b * np.cos(s), np.full_like(s, a)], -1) / c
    assert np.allclose(R[:, 0], T, atol=1e-12)
    assert np.allclose(R[:, 1], N, atol=1e-12)
    assert np.allclose(R[:, 2], B, atol=1e-12)


def test_frame_of_a_straight_line_is_orthonormal_and_held_at_rest():
    # No bending anywhere: the normal is the world axis least aligned with t, made normal.
    t = np.linspace(0, 1, 11)
    u = np.array([1.0, 2.0, 2.0]) / 3.0
    v = np.outer(np.sin(np.pi * t), u)  # at rest at both ends
    R = frenet_frame(v, np.outer(np.cos(np.pi * t), u))
    assert np.allclose(R[:, 0], u, atol=1e-12)  # also at the resting end samples
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)


def test_tilted_circle_frame_is_the_frenet_frame_of_its_motion():
    # The analytic frame of circle3d_path (normal to the centre, binormal the plane
    # normal) against frenet_frame of its own velocity and acceleration, inside the trial
    # (at the resting ends the Frenet normal is borrowed from a neighbour).
    path = circle3d_path()
    t = np.linspace(0.05, 1.95, 39)
    p, v, a, phi = path.sample(t)
    R = path.frame_rotation(t)
    assert np.allclose(phi.reshape(-1, 3, 3), R)
    assert np.allclose(R, frenet_frame(v, a), atol=1e-9)
    N = np.array([0.5, 0.0, np.sqrt(3) / 2])
    assert np.allclose(R[:, 2], N, atol=1e-12)
    assert np.allclose(np.linalg.norm(p - np.array([0.45, 0.0, 0.45]), axis=1), 0.1)
    assert np.allclose((p - np.array([0.45, 0.0, 0.45])) @ N, 0.0, atol=1e-12)


def test_csv_with_z_is_a_spatial_path(tmp_path):
    # A t,x,y,z CSV sampled from the tilted circle: the spline reproduces positions
    # between samples to 1e-4 m (cubic spline of 161 samples on a 0.1 m circle) and the
    # frame to 1e-2 (the spline's second derivative is less exact than its first).
    ref = circle3d_path()
    t = np.linspace(0.0, 2.0, 161)
    f = tmp_path / "c3.csv"
    rows = "\n".join(",".join(f"{x:.12g}" for x in (tt, *pp)) for tt, pp in zip(t, ref.position(t)))
    f.write_text("t,x,y,z\n" + rows + "\n")
    path = csv_path(f)
    assert path.dim == 3 and path.frame is not None and path.tangent_angle is None
    tm = np.linspace(0.2, 1.8, 37) + 0.003
    assert np.max(np.abs(path.position(tm) - ref.position(tm))) < 1e-4
    assert np.max(np.abs(path.frame_rotation(tm) - ref.frame_rotation(tm))) < 1e-2
    f.write_text("t,x,y,z\n0,1,2,3\n1,1,2\n2,1,2,3\n3,1,2,3\n")
    with pytest.raises(InputError, match="line 3 has 3 fields, the header has 4"):
        csv_path(f)


def test_csv_frame_at_the_resting_ends_is_the_analytic_frame():
    """The fold circle of tests/data as CSV: its frame matches circle3d_path's everywhere.

    Near the resting ends the spline's speed (1.3e-5 of the peak at the end samples)
    and normal acceleration are mostly interpolation error; the frame there must
    come from the path, not from that error (it used to flip, off by 2). Checked at
    the stage times of the trial (8 substeps of 25 ms), where the law reads it.
    """
    from pathlib import Path

    tilt = np.radians(30.0)
    exact = circle3d_path(
        center=(0, 0, 0), radius=0.5, normal=(0, np.sin(tilt), np.cos(tilt)), duration=4.0,
        start_angle=0.0,
    )  # fmt: skip
    path = csv_path(Path(__file__).resolve().parent.parent / "data" / "turntable3r_fold.csv")
    t = np.arange(160) * 0.025
    stage = (t[:, None] + 0.025 / 16 * np.arange(17)[None, :]).ravel()
    err = np.abs(path.frame_rotation(stage) - exact.frame_rotation(stage)).max(axis=(1, 2))
    # The spline's derivatives (measured 2.9e-4 at worst, near the ends, where the
    # frame is borrowed from a sample a few ms later): well below a flip's 2.
    assert err.max() < 1e-2
