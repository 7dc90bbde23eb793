"""Suggested springs: the rest posture is an equilibrium, and disturbances of it die out."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.models import Arm
from repetita.models.chain import Body, ChainJoint, ChainParams
from repetita.models.springs import SpringOptions, suggest_springs


def _arm_in_gravity() -> ChainParams:
    """Three links up from a vertical base axis, unsprung and lightly damped at the wrist."""
    joints = (
        ChainJoint("yaw", axis=(0, 0, 1), damping=2.0),
        ChainJoint("shoulder", axis=(0, 1, 0), translation=(0, 0, 0.3), damping=2.0),
        ChainJoint("elbow", axis=(0, 1, 0), translation=(0.5, 0, 0), damping=0.02),
    )
    bodies = (
        Body(4.0, (0, 0, 0.15), np.diag([0.05, 0.05, 0.02])),
        Body(3.0, (0.25, 0, 0), np.diag([0.01, 0.07, 0.07])),
        Body(0.5, (0.2, 0, 0.02), np.diag([0.001, 0.008, 0.008])),
    )
    return ChainParams(joints, bodies, gravity=(0, 0, -9.81), tip_translation=(0.4, 0, 0))


def test_the_rest_posture_holds_and_a_knock_dies_out():
    from repetita.simulate import simulate

    params = _arm_in_gravity()
    posture = np.array([0.3, -0.6, 0.9])
    s = suggest_springs(params, posture)
    arm = Arm(s.params)
    x_rest = np.concatenate([posture, np.zeros(3)])
    # Equilibrium with zero input: k (rest - q) balances gravity, to round-off.
    assert np.max(np.abs(arm.f(x_rest))) < 1e-12
    assert s.success and s.decay_rate > 0
    # Independent of the eigenvalues: the nonlinear arm, knocked by 0.05 rad, comes back.
    t = np.linspace(0.0, 6.0 / s.decay_rate, 5)
    x0 = arm.state(posture + 0.05, np.zeros(3))
    sim = simulate(arm, x0, lambda tt: np.zeros((np.size(tt), 3)), t)
    dev = np.linalg.norm(sim.q - posture, axis=1)
    # After six slowest time constants the knock is below e^-6 ≈ 0.25 % of itself (and a
    # second-order margin).
    assert dev[-1] < 0.01 * dev[0]
    # The unsprung joint with little damping kept it; none had to be added.
    assert s.added_damping == ()


def test_gravity_alone_topples_the_same_posture():
    """Without the springs the posture is not an equilibrium: the rule is not vacuous."""
    params = _arm_in_gravity()
    posture = np.array([0.3, -0.6, 0.9])
    x_rest = np.concatenate([posture, np.zeros(3)])
    assert np.max(np.abs(Arm(params).f(x_rest))) > 1.0


def test_the_margin_and_the_floor_set_the_stiffness():
    params = _arm_in_gravity()
    posture = np.array([0.0, -1.2, 0.2])  # links near upright: gravity destabilises them
    soft = suggest_springs(params, posture, SpringOptions(margin=1.5))
    stiff = suggest_springs(params, posture, SpringOptions(margin=3.0))
    # The elbow's spring is set by gravity (Gershgorin), so it scales with the margin.
    assert stiff.stiffness[2] / soft.stiffness[2] == pytest.approx(2.0, rel=1e-12)
    # The vertical yaw axis has no gravity load: its spring is the 1 Hz floor, (2π)² M_11.
    M = Arm(params).mass_matrix(posture)
    assert soft.stiffness[0] == pytest.approx((2 * np.pi) ** 2 * M[0, 0], rel=1e-12)
    # Whatever bound set it, K + H is positive definite: the Hessian of the potential
    # with the springs, by central differences of the arm's own f at rest.
    arm = Arm(soft.params)
    h, n = 1e-5, 3
    KH = np.empty((n, n))
    for j in range(n):
        e = np.zeros(2 * n)
        e[j] = h
        x = np.concatenate([posture, np.zeros(n)])
        KH[:, j] = -(arm.f(x + e)[n:] - arm.f(x - e)[n:]) / (2 * h)
    assert np.min(np.linalg.eigvalsh(0.5 * (KH + KH.T))) > 0
    with pytest.raises(ValueError, match="above 1"):
        SpringOptions(margin=1.0)


def test_a_joint_without_damping_gets_some():
    params = _arm_in_gravity()
    params = params.with_joint(2, damping=0.0)
    s = suggest_springs(params, np.array([0.0, -0.6, 0.9]))
    assert s.added_damping == ("elbow",)
    M = Arm(params).mass_matrix(np.array([0.0, -0.6, 0.9]))
    assert s.damping[2] == pytest.approx(2 * 0.1 * np.sqrt(s.stiffness[2] * M[2, 2]), rel=1e-12)
    assert s.success
