"""Singularity avoidance (seed 002, eqs. 33-34) on paths where it matters.

The 3R arm's folded singularity (links 1 and 2 aligned, link 3 folded back)
puts the tip at r = 0.5 m from the base. A 2 s circle of that radius about
the base cannot be followed by the Cartesian PD of eq. 18 (trial 1 is 0.25 m
RMS off), and norm-optimal ILC, pushing the feedforward up, drives the arm
into the fold: H(q) falls to 0.003 m² in trial 3 and the joint speeds reach
31 rad/s in trial 5. With the avoidance term the fold is kept away. The
seed's numerator 0.025 is too weak to matter (docs/ilc.md); 50 N m is used.

In space, the same arm on a turntable (tests/data/turntable3r.xml: a yaw
joint, then the three links pitching in the plane the turntable turns)
follows a circle of the fold radius 0.5 m about its shoulder, in a plane
tilted 30° from horizontal, so the turntable spins once in 4 s. The spin's
centrifugal load drives the free self-motion of the links towards the
posture of largest inertia about the yaw axis, and with the tip held 0.5 m
from the shoulder that posture is the fold. The seed's law (eq. 19, data 30)
learns the path with or without avoidance; without it H falls below 1/50 of
its start, with K_S = 20/H it stays above 0.3 of it. Norm-optimal ILC, from
the same fold, blows the joint speeds up without avoidance and learns with it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from repetita.ilc.run import run_ilc
from repetita.models import deluca3r
from repetita.paths import circle3d_path, circle_path, rest_configuration
from repetita.plants.cartesian import SingularityAvoidance, default_gains, manipulability
from repetita.plants.model_ilc import RedundantArmPlant

TURNTABLE = Path(__file__).resolve().parent.parent / "data" / "turntable3r.xml"


@pytest.fixture(scope="module")
def fold_runs():
    arm = deluca3r()
    path = circle_path(center=(0.0, 0.0), radius=0.5, duration=2.0, start_angle=0.0)
    q0 = rest_configuration(arm, path.position(np.array([0.0]))[0])
    runs = {}
    for key, avoid in (("off", None), ("on", SingularityAvoidance(50.0))):
        res = run_ilc(RedundantArmPlant(arm, path, q0=q0, avoidance=avoid), "norm-optimal", 5)
        H = np.concatenate([tr.extras["manipulability"] for tr in res.history.trials])
        qd = np.concatenate([tr.extras["qd"] for tr in res.history.trials])
        runs[key] = (H.min(), np.abs(qd).max())
    return runs


def test_without_avoidance_the_arm_folds(fold_runs):
    # Measured 0.0033 m² (H at q0 is 0.354) and 31.5 rad/s over five trials.
    h, w = fold_runs["off"]
    assert h < 0.01
    assert w > 25.0


def test_with_avoidance_manipulability_and_speed_stay_bounded(fold_runs):
    # Measured 0.238 m² and 8.4 rad/s with K_S = 50/H: H stays above 0.15 (more than 10x
    # the run without) and the joint speeds below 15 rad/s (half the run without).
    h, w = fold_runs["on"]
    assert h > 0.15 and h > 10 * fold_runs["off"][0]
    assert w < 15.0 and w < 0.5 * fold_runs["off"][1]


#: The turntable arm's start: yaw 0, link 1 down, link 2 out, link 3 up (relative
#: pitch angles), the 3R arm's most manipulable posture at its fold radius (the
#: start of the planar case above), tip at (0.5, 0, 0) m.
TURNTABLE_Q0 = (0.0, -np.pi / 2, np.pi / 2, np.pi / 2)
#: One turn in 4 s by the sinusoidal-speed law of eq. 32: peak angular speed of
#: the tip about the circle's centre, π²/T rad/s (2.47 rad/s).
FOLD_CIRCLE_T = 4.0


def fold_circle():
    """The 0.5 m circle about the turntable arm's shoulder, tilted 30° (docs/ilc.md)."""
    tilt = np.radians(30.0)
    return circle3d_path(
        center=(0.0, 0.0, 0.0),
        radius=0.5,
        normal=(0.0, np.sin(tilt), np.cos(tilt)),
        duration=FOLD_CIRCLE_T,
        start_angle=0.0,
    )


@pytest.fixture(scope="module", params=[True, False], ids=["rotated", "world-axes"])
def turntable_runs(request):
    """20 trials of eq. 19 without and with avoidance (K_S = 20/H), in the path frame or
    in world axes (the CLI's ``--no-rotation``, which a CSV path reproduces)."""
    pytest.importorskip("pinocchio")
    from repetita.models.loader import load_arm

    arm = load_arm(TURNTABLE)
    q0 = np.array(TURNTABLE_Q0)
    path = fold_circle()
    assert np.linalg.norm(arm.end_effector(q0) - path.position(np.array([0.0]))[0]) < 1e-12
    gains = default_gains(arm, rotate=request.param)
    runs = {}
    for key, avoid in (("off", None), ("on", SingularityAvoidance(20.0))):
        plant = RedundantArmPlant(arm, path, gains, q0=q0, avoidance=avoid)
        runs[key] = run_ilc(plant, "deluca", 20)
    return arm, q0, runs


def test_without_avoidance_the_turntable_arm_folds(turntable_runs):
    from repetita.models.ik import inverse_kinematics

    arm, q0, runs = turntable_runs
    res = runs["off"]
    h0 = manipulability(arm, q0)  # 0.217 m³
    # Near zero: H = σ₁σ₂σ₃ of the 3×4 tip Jacobian, and the other two singular values
    # stay of the order of the 0.5 m links, so H < h0/50 means the weakest direction
    # has lost about 50 times its start value (1/σ₃: joint speed per tip speed).
    # Measured 0.0017 (rotated, trial 5) and 0.0037 (world axes): 1/130 and 1/60 of h0.
    assert res.min_manipulability.min() < h0 / 50
    # It is the fold, the singularity the redundancy can avoid: at the least
    # manipulable sample the pitch links are parallel (relative angles within 0.1 rad
    # of 0 or π: H's planar factor vanishes only there), the tip is on the fold
    # sphere |p| = 0.5 m (within 2 cm: the tracking error), and it is far from the
    # yaw axis, where every posture is singular (ρ > 0.3 m; the path keeps ρ ≥ 0.43 m).
    k = int(res.min_manipulability.argmin())
    tr = res.history.trials[k]
    q = tr.extras["q"][int(tr.extras["manipulability"].argmin())]
    assert np.abs(np.sin(q[2])) < 0.1 and np.abs(np.sin(q[3])) < 0.1
    p = arm.end_effector(q)
    assert abs(np.linalg.norm(p) - 0.5) < 0.02 and np.hypot(p[0], p[1]) > 0.3
    # The same tip point has well-conditioned postures: the start posture's shape,
    # turned by yaw and link 1 onto the point (then corrected onto it exactly),
    # has H ≥ h0/2 (by symmetry H = 2ρ h0 on the sphere; 0.19 measured).
    rho = np.hypot(p[0], p[1])
    turned = np.array([np.arctan2(p[1], p[0]), q0[1] + np.arctan2(p[2], rho), q0[2], q0[3]])
    q_ok = inverse_kinematics(arm, p, turned)
    assert np.linalg.norm(arm.end_effector(q_ok) - p) < 1e-9
    assert manipulability(arm, q_ok) > h0 / 2
    # Not a divergence: the law learns the path while the arm folds (RMS 180 mm to
    # 15 mm in 20 trials, measured), and the speeds stay those of the path. It is not
    # judged a success: over trials 11-20 the error reaches 0.19 of trial 1's, above the
    # 0.1 target reduction (the fold slows the learning); neither growing nor bursting.
    assert res.stopped_at is None and not res.success
    assert not res.verdict.growing and not res.verdict.bursting
    assert res.rms_error[-1] < 0.2 * res.rms_error[0]


def test_with_avoidance_the_turntable_arm_stays_off_the_fold(turntable_runs):
    arm, q0, runs = turntable_runs
    off, on = runs["off"], runs["on"]
    h0 = manipulability(arm, q0)
    # Measured 0.094 (rotated) and 0.096 (world axes) over 20 trials, 0.43-0.44 h0: H
    # levels off by trial 20 (0.0935 at worst over 40 trials, docs/ilc.md). Bounded:
    # above 0.3 h0, and more than 10 times the run without.
    h = on.min_manipulability.min()
    assert h > 0.3 * h0 and h > 10 * off.min_manipulability.min()
    # Joint speeds bounded by the path's own: following the circle turns the yaw
    # joint at up to π²/T (2.47 rad/s); measured 2.7 rad/s, asked below twice that.
    assert on.peak_joint_speed.max() < 2 * np.pi**2 / FOLD_CIRCLE_T
    # Avoidance costs no tracking here: the law still learns, to the run without's
    # last-trial error or less (measured 7.4 mm rotated and 9.7 mm in world axes,
    # against 15.6 mm and 15.0 mm).
    assert on.success and on.rms_error[-1] <= off.rms_error[-1]


@pytest.fixture(scope="module")
def turntable_norm_optimal():
    """5 trials of norm-optimal ILC without and with avoidance (K_S = 20/H), path frame."""
    pytest.importorskip("pinocchio")
    from repetita.models.loader import load_arm

    arm = load_arm(TURNTABLE)
    q0 = np.array(TURNTABLE_Q0)
    runs = {}
    for key, avoid in (("off", None), ("on", SingularityAvoidance(20.0))):
        plant = RedundantArmPlant(arm, fold_circle(), default_gains(arm), q0=q0, avoidance=avoid)
        runs[key] = run_ilc(plant, "norm-optimal", 5)
    return manipulability(arm, q0), runs


def test_norm_optimal_ilc_blows_up_the_joint_speeds_without_avoidance(turntable_norm_optimal):
    # Norm-optimal ILC pushes harder than eq. 19: after trial 1's fold (H 0.006) the
    # learned feedforward flings the arm about, as on the planar circle. Blow-up: a
    # joint faster than ten times the π²/T (2.47 rad/s) the path needs; measured
    # 59.6 rad/s in trial 5 (3.2 in trial 1), while the RMS error grows 180 -> 614 mm.
    # With avoidance the speeds stay below twice π²/T (measured 3.1 rad/s), H above
    # h0/5 (measured 0.064, 0.30 h0) and the law learns (336 -> 48 mm).
    h0, runs = turntable_norm_optimal
    off, on = runs["off"], runs["on"]
    speed = np.pi**2 / FOLD_CIRCLE_T
    assert off.peak_joint_speed.max() > 10 * speed
    assert off.rms_error[-1] > off.rms_error[0]
    assert on.peak_joint_speed.max() < 2 * speed
    assert on.min_manipulability.min() > h0 / 5
    assert on.rms_error[-1] < 0.2 * on.rms_error[0]
