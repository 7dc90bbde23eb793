"""The Cartesian law of eq. 18 on spatial chains: K_D on the joint angles, the 3-row law."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from repetita.models import Arm, deluca3r
from repetita.models.chain import chain_from_planar
from repetita.plants.cartesian import (
    CartesianGains,
    arm_joint_damping,
    default_gains,
    feedback_function,
)


def test_joint_damping_follows_the_arm_coordinates():
    # Eq. 24 for the 3R arm in absolute angles; the same matrix for the arm as a chain
    # (its coordinate map is T⁻¹); diag(D) for the arm in relative angles.
    planar = deluca3r()
    D = (30.0, 30.0, 20.0)
    eq24 = np.array([[60.0, -30.0, 0.0], [-30.0, 50.0, -20.0], [0.0, -20.0, 20.0]])
    assert np.allclose(arm_joint_damping(planar, D), eq24)
    assert np.allclose(arm_joint_damping(Arm(chain_from_planar(planar.params)), D), eq24)
    relative = Arm(dataclasses.replace(planar.params, angles="relative"))
    assert np.allclose(arm_joint_damping(relative, D), np.diag(D))


def test_spatial_law_is_eq18_with_three_rows():
    # The CasADi law against eq. 18 written with numpy from the arm's own J, tip, M and a
    # random rotation R (rows t, n, b), at a random state: u = Jᵀ Rᵀ (K_P R e + K_V R ė + v)
    # − K_D q̇. Same model functions, independent assembly; 1e-10 relative: rounding.
    arm = Arm(chain_from_planar(deluca3r().params))
    g = CartesianGains(kp=(200.0, 150.0, 100.0), kv=(40.0, 30.0, 20.0), damping=(30, 30, 20))
    law = feedback_function(arm, g)
    rng = np.random.default_rng(3)
    q, qd = rng.normal(size=3), rng.normal(size=3)
    x = np.concatenate([q, arm.momentum(q, qd)])
    pd, vd, v = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R *= np.sign(np.linalg.det(R))
    u, up, e, edot, _ = (np.asarray(o).ravel() for o in law(x, pd, vd, R.ravel(), v))
    J = arm.task_jacobian(q)
    e_ref = R @ (pd - arm.end_effector(q))
    ed_ref = R @ (vd - J @ qd)
    up_ref = np.diag(g.kp) @ e_ref + np.diag(g.kv) @ ed_ref
    u_ref = J.T @ R.T @ (up_ref + v) - arm_joint_damping(arm, g.damping) @ qd
    for got, ref in ((e, e_ref), (edot, ed_ref), (up, up_ref), (u, u_ref)):
        assert np.allclose(got, ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


def test_gains_need_one_entry_per_task_coordinate():
    arm = Arm(chain_from_planar(deluca3r().params))
    with pytest.raises(ValueError, match="3 coordinates"):
        feedback_function(arm, CartesianGains())
    assert len(default_gains(arm).kp) == 3 and len(default_gains(arm).damping) == 3
    assert default_gains(deluca3r()) == CartesianGains()
    with pytest.raises(ValueError, match="two entries"):
        CartesianGains(kp=(1.0,) * 4, kv=(1.0,) * 4)
