"""Singularity avoidance (seed 002, eqs. 33-34) on a path where it matters.

The 3R arm's folded singularity (links 1 and 2 aligned, link 3 folded back)
puts the tip at r = 0.5 m from the base. A 2 s circle of that radius about
the base cannot be followed by the Cartesian PD of eq. 18 (trial 1 is 0.25 m
RMS off), and norm-optimal ILC, pushing the feedforward up, drives the arm
into the fold: H(q) falls to 0.003 m² in trial 3 and the joint speeds reach
31 rad/s in trial 5. With the avoidance term the fold is kept away. The
seed's numerator 0.025 is too weak to matter (docs/ilc.md); 50 N m is used.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.learning.cartesian import SingularityAvoidance
from repetita.learning.paths import circle_path, rest_configuration
from repetita.learning.redundant import RedundantArmPlant, run_ilc
from repetita.models import deluca3r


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
