"""The MJCF exporter: MuJoCo's dynamics of the exported arm are repetita's Arm.

MuJoCo computes M(q) by the composite rigid-body algorithm, the bias forces by
recursive Newton–Euler and the springs/dampers/tendons in its own passive-force
code, all in hinge angles θ; repetita derives them from one Hamiltonian in its
own coordinates q = T θ by automatic differentiation. Two independent
algorithms, compared after the coordinate map of the module docstring.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from repetita.models import Arm, ArmParams, Link, Motor
from repetita.models.mjcf_export import Payload, coordinate_matrix, coordinate_names, to_mjcf
from repetita.models.presets import deluca3r_params, scara_params

# Both sides evaluate closed-form expressions in double precision (no
# integration): the differences are round-off, amplified by the condition of
# M (about 1e2 here) when accelerations are solved for. 1e-10 relative leaves
# a margin of over 1e3 over the ≤ 3e-14 observed (M, bias, q̈).
RTOL = 1e-10


def _springy_relative_arm() -> ArmParams:
    """A relative-angle arm with gravity, springs off their rest angle and motors."""
    mot = Motor(kt=0.05, gear=30.0, resistance=1.2)
    return ArmParams(
        links=(
            Link(1.2, 0.4, 0.15, 0.02, stiffness=2.0, rest_angle=0.3, damping=0.1, motor=mot),
            Link(0.8, 0.35, 0.2, 0.01, stiffness=0.5, rest_angle=-0.2, damping=0.05, motor=mot),
            Link(0.5, 0.3, 0.1, 0.005, damping=0.02, motor=mot),
        ),
        angles="relative",
        gravity=9.81,
        name="springy",
    )


def _absolute_with_tendon_springs() -> ArmParams:
    """The SCARA with springs on both absolute angles (the tendon's spring) and gravity."""
    p = scara_params().with_link(1, stiffness=0.7, rest_angle=0.4, damping=0.2)
    return dataclasses.replace(p, gravity=9.81)


ARMS = {
    "scara": scara_params,
    "deluca3r": deluca3r_params,
    "relative": _springy_relative_arm,
    "absolute-springs": _absolute_with_tendon_springs,
}


def _mj(params, **kw):
    model = mujoco.MjModel.from_xml_string(to_mjcf(params, **kw))
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("name", ARMS)
def test_mass_bias_and_forward_dynamics_agree(name):
    params = ARMS[name]()
    arm = Arm(params)
    model, data = _mj(params)
    n = arm.n
    T = coordinate_matrix(params)
    Ti = np.linalg.inv(T)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, qd, u = rng.uniform(-2, 2, n), rng.uniform(-3, 3, n), rng.uniform(-10, 10, n)
        data.qpos[:], data.qvel[:], data.ctrl[:] = Ti @ q, Ti @ qd, u
        mujoco.mj_forward(model, data)
        M_theta = np.zeros((n, n))
        mujoco.mj_fullM(model, data, M_theta)
        M_q = arm.mass_matrix(q)
        np.testing.assert_allclose(Ti.T @ M_theta @ Ti, M_q, rtol=0, atol=RTOL * np.abs(M_q).max())
        # Everything but inertia, as a force on q: Coriolis, gravity, springs,
        # damping (repetita's inverse dynamics at zero acceleration, times G).
        bias_q = arm.G @ arm.inverse_dynamics(q, qd, np.zeros(n))
        bias_mj = Ti.T @ (data.qfrc_bias - data.qfrc_passive)
        scale = max(np.abs(bias_q).max(), 1.0)
        np.testing.assert_allclose(bias_mj, bias_q, rtol=0, atol=RTOL * scale)
        qdd = arm.acceleration(arm.state(q, qd), u)
        np.testing.assert_allclose(T @ data.qacc, qdd, rtol=0, atol=RTOL * np.abs(qdd).max())
        np.testing.assert_allclose(
            data.sensordata[:2], arm.end_effector(q), rtol=0, atol=1e-14 * 10
        )


def test_absolute_drive_is_a_tendon_on_the_absolute_angle():
    params = scara_params()
    assert coordinate_names(params) == [("joint", "theta1"), ("tendon", "q2")]
    model, data = _mj(params)
    data.qpos[:] = [0.3, -0.5]
    mujoco.mj_forward(model, data)
    # The tendon's length is the absolute angle q2 = θ1 + θ2.
    assert data.ten_length[0] == pytest.approx(-0.2, abs=1e-15)
    # Motor 2 on q2 pushes both hinges equally: Jᵀ f = (f, f).
    data.ctrl[:] = [0.0, 1.0]
    mujoco.mj_forward(model, data)
    gain = params.links[1].motor.voltage_gain
    np.testing.assert_allclose(data.qfrc_actuator, [gain, gain], rtol=1e-14)


def test_payload_adds_its_mass_at_the_tip():
    params = deluca3r_params()
    load = Payload(mass=2.0, inertia=0.01, com=(0.05, 0.0))
    model, data = _mj(params, payload=load)
    tip = params.links[-1]
    # The same arm with the payload merged into link 3 (parallel-axis theorem).
    m = tip.mass + load.mass
    c = (tip.mass * tip.com + load.mass * (tip.length + 0.05)) / m
    inertia = (
        tip.inertia
        + tip.mass * (tip.com - c) ** 2
        + load.inertia
        + load.mass * (tip.length + 0.05 - c) ** 2
    )
    merged = Arm(params.with_link(2, mass=m, com=c, inertia=inertia))
    q = np.array([0.2, 0.9, -0.4])
    data.qpos[:] = np.linalg.inv(coordinate_matrix(params)) @ q
    mujoco.mj_forward(model, data)
    M_theta = np.zeros((3, 3))
    mujoco.mj_fullM(model, data, M_theta)
    Ti = np.linalg.inv(coordinate_matrix(params))
    np.testing.assert_allclose(Ti.T @ M_theta @ Ti, merged.mass_matrix(q), rtol=1e-12)


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError, match="integrator"):
        to_mjcf(scara_params(), integrator="leapfrog")
    with pytest.raises(ValueError, match="frictionloss"):
        to_mjcf(scara_params(), frictionloss=[-1.0, 0.0])
    with pytest.raises(ValueError, match="payload mass"):
        Payload(mass=-1.0)
