"""The start posture of a spatial ILC trial: at rest with its tip held, nothing in the self-motion.

At the posture nearest the middle of the joint limits the Panda's joint 7 stands 0.785 rad
from its spring's rest: 15.7 N m on 0.0065 kg m² that the Cartesian law cannot oppose (the
joint does not move the tip), so trial 1 spun the wrist to 3.51 rad/s at t = 0.025 s,
above its 2.61 rad/s limit (docs/ilc.md, "The start posture").
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.ilc.run import make_learner
from repetita.models import Arm, deluca3r, load_params
from repetita.models.ik import held_rest
from repetita.models.robot_data import bundled_robot, example_robot_dir
from repetita.paths import example_path, rest_configuration
from repetita.plants.cartesian import default_gains
from repetita.plants.joint_limits import JointLimits
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.trials import run_learning

needs_panda = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    return Arm(load_params(bundled_robot("panda.toml")))


def _self_motion_push(arm, q):
    """The part of the static generalised force at rest at ``q`` (no input) outside range(Jᵀ)."""
    n = arm.n
    force = arm.mass_matrix(q) @ arm.acceleration(np.concatenate([q, np.zeros(n)]), np.zeros(n))
    JT = arm.task_jacobian(q).T
    return force - JT @ np.linalg.lstsq(JT, force, rcond=None)[0]


@needs_panda
def test_the_panda_starts_circle3d_with_nothing_pushing_its_self_motion(panda):
    point = example_path("circle3d").position(np.array([0.0]))[0]
    q0 = rest_configuration(panda, point)
    assert np.linalg.norm(panda.end_effector(q0) - point) < 1e-9
    # IPOPT solves the KKT conditions to 1e-12; 1e-6 N m is far below the 15.7 N m
    # that the posture nearest the middle of the limits leaves on joint 7 (and 3.6 on
    # joint 6, 2.6 and 2.5 on joints 2 and 4, measured).
    assert np.max(np.abs(_self_motion_push(panda, q0))) < 1e-6


@needs_panda
def test_trial_one_of_the_panda_circle_keeps_within_the_joint_speed_limits(panda):
    path = example_path("circle3d")
    plant = RedundantArmPlant(panda, path, default_gains(panda))
    hist = run_learning(plant, make_learner("p", plant), 1, joint_limits="hard")
    assert hist.success and hist.crossing is None, hist.message
    # Measured: joint 7 peaks at 0.0038 rad/s in trial 1 (3.51 rad/s from the old start),
    # a thousandth of its limit; a tenth leaves room for other gains.
    speed7 = JointLimits.of(panda).speed[6]
    assert np.abs(hist.trials[0].extras["qd"][:, 6]).max() < 0.1 * speed7


def test_an_arm_without_springs_or_gravity_keeps_its_start():
    # The seed's 3R arm in its horizontal plane has no potential: every posture is at rest.
    arm = deluca3r()
    q = np.array([0.3, 1.2, 2.0])
    assert np.array_equal(held_rest(arm, arm.end_effector(q), q), q)


@needs_panda
def test_a_plant_unlike_its_model_starts_from_the_models_rest(panda):
    # tests/data/panda_ilc_plant.toml changes the springs (±6 N m/rad) and the masses: the
    # plant arm's own held rest is another posture, but the operator can only compute the
    # model's, and the model-based laws linearise from there.
    from pathlib import Path

    from repetita.config import load_toml
    from repetita.plants.factory import make_ilc_plant
    from repetita.plants.ilc_params import ilc_plant_params_from_mapping

    file = Path(__file__).resolve().parents[1] / "data" / "panda_ilc_plant.toml"
    params = ilc_plant_params_from_mapping(load_toml(file), str(file))
    path = example_path("circle3d")
    plant = make_ilc_plant(panda, path, default_gains(panda), params=params)
    point = path.position(np.array([0.0]))[0]
    own = rest_configuration(plant.arm, point)
    assert np.max(np.abs(own - plant.model_plant.q0)) > 1e-3  # the two rests differ
    assert np.array_equal(plant.q0, plant.model_plant.q0)
    assert np.array_equal(plant.q0, rest_configuration(panda, point))
