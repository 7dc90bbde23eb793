"""Inverse kinematics within the joint limits, and Cartesian pick and place points."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.models import Arm, deluca3r, load_params
from repetita.models.ik import cartesian_waypoints, inverse_kinematics
from repetita.models.robot_data import bundled_robot, example_robot_dir

needs_panda = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)
HOME = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785])


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    return Arm(load_params(bundled_robot("panda.toml")))


@needs_panda
def test_reachable_points_are_reached_within_the_limits(panda):
    points = [[0.45, -0.25, 0.25], [0.45, 0.25, 0.35], [0.3, 0.0, 0.6]]
    W = cartesian_waypoints(panda, points, q_ref=HOME)
    # IPOPT's constraint tolerance is 1e-12; 1e-9 m is checked after the solve.
    assert np.max(np.abs(panda.end_effector(W) - np.array(points))) < 1e-9
    lower = np.array([j.lower for j in panda.params.joints])
    upper = np.array([j.upper for j in panda.params.joints])
    assert np.all(W >= lower - 1e-9) and np.all(W <= upper + 1e-9)


@needs_panda
def test_the_nearest_posture_to_the_reference_is_taken(panda):
    """IK of the reference's own tip returns the reference (it is the unique minimiser)."""
    q = inverse_kinematics(panda, panda.end_effector(HOME), HOME)
    assert np.max(np.abs(q - HOME)) < 1e-6


@needs_panda
def test_joint_limits_are_enforced(panda):
    """A reference with joint 4 beyond its upper limit (-0.0698 rad).

    Without limits the nearest posture keeps joint 4 above that limit; with
    them it stays below it, and the tip is still reached.
    """
    ref = HOME.copy()
    ref[3] = 0.3
    point = panda.end_effector(HOME)
    params = panda.params
    free = Arm(params.with_joint(3, lower=-np.inf, upper=np.inf))
    upper = params.joints[3].upper
    assert inverse_kinematics(free, point, ref)[3] > upper + 0.05
    q = inverse_kinematics(panda, point, ref)
    assert q[3] <= upper + 1e-9
    assert np.linalg.norm(panda.end_effector(q) - point) < 1e-9


@needs_panda
def test_unreachable_point_is_bad_input(panda):
    with pytest.raises(InputError, match=r"pick point \(2.0, 0.0, 0.0\) is out of reach"):
        inverse_kinematics(panda, [2.0, 0.0, 0.0], HOME, where="pick point")


def test_planar_arm_without_limits():
    arm = deluca3r()
    q = inverse_kinematics(arm, [0.8, 0.6], np.array([0.3, 0.8, 1.2]))
    assert np.linalg.norm(arm.end_effector(q) - [0.8, 0.6]) < 1e-9
    with pytest.raises(InputError, match="out of reach"):
        inverse_kinematics(arm, [1.6, 0.0])
    with pytest.raises(InputError, match="need 2 finite coordinates"):
        inverse_kinematics(arm, [0.5, 0.5, 0.0])


def test_a_planar_chain_in_space_reaches_points_on_its_plane():
    """Two joints, three coordinates: the equalities are dependent, the closest point is not."""
    from repetita.models.chain import Body, ChainJoint, ChainParams

    joints = (
        ChainJoint("a", axis=(0, 1, 0), lower=-2.0, upper=2.0),
        ChainJoint("b", axis=(0, 1, 0), translation=(0.4, 0, 0), lower=-2.0, upper=2.0),
    )
    bodies = (Body(1.0, (0.2, 0, 0), np.eye(3) * 0.01), Body(1.0, (0.2, 0, 0), np.eye(3) * 0.01))
    arm = Arm(ChainParams(joints, bodies, tip_translation=(0.4, 0, 0)))
    q = np.array([0.3, 0.7])
    point = arm.end_effector(q)
    # Reached to round-off (Gauss-Newton polish), the same posture as the one it came from.
    np.testing.assert_allclose(inverse_kinematics(arm, point, np.zeros(2)), q, atol=1e-9)
    off_plane = point + np.array([0.0, 0.01, 0.0])
    with pytest.raises(InputError, match="closest 10.0 mm away"):
        inverse_kinematics(arm, off_plane, np.zeros(2))
