"""The pick-and-place cycle with a payload: Floquet across the switches against
a finite-difference monodromy of MuJoCo's one-period map."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from repetita.floquet import floquet
from repetita.hybrid import (
    finite_difference_monodromy,
    hybrid_feedforward,
    hybrid_floquet,
    payload_arm,
)
from repetita.models import Arm
from repetita.models.mjcf_export import Payload, coordinate_matrix, to_mjcf
from repetita.plants.mujoco_rc import MujocoScaraPlant
from repetita.plants.rc_params import ScaraPlantParams

LOAD = Payload(mass=0.2, inertia=1e-4, com=(0.02, 0.0))


def test_payload_arm_is_mujocos_arm_with_the_payload_body(seed_cycle):
    """The merged link (parallel-axis theorem) against MuJoCo's composite inertia."""
    params = seed_cycle.arm.params
    merged = Arm(payload_arm(params, LOAD))
    model = mujoco.MjModel.from_xml_string(to_mjcf(params, payload=LOAD))
    data = mujoco.MjData(model)
    Ti = np.linalg.inv(coordinate_matrix(params))
    for q in ([0.3, -0.4], [1.2, 2.0]):
        data.qpos[:] = Ti @ np.array(q)
        mujoco.mj_forward(model, data)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(model, data, M)
        # Closed forms on both sides: round-off only.
        np.testing.assert_allclose(Ti.T @ M @ Ti, merged.mass_matrix(np.array(q)), rtol=1e-12)
    with pytest.raises(ValueError, match="axis"):
        payload_arm(params, Payload(mass=0.1, com=(0.0, 0.05)))


def test_hybrid_multipliers_match_mujoco_finite_differences(seed_cycle):
    """Target: 6 significant digits on ρ (measured: 2e-9 relative).

    Both sides run the same sampled hybrid system (input held over 2 ms, RK4
    with 1 ms steps, payload mass switched at the pick and place samples,
    velocity continuous), MuJoCo in hinge angles and velocities, the model in
    absolute angles and momenta with exact variational equations; their maps
    agree to ~1e-12 (tests/invariants/test_mujoco_plant.py). Central
    differences with ε = 1e-6 add ε² ≈ 1e-12 truncation and 1e-10 round-off,
    so 5e-7 relative (6 digits) is a bound with three orders of margin.
    """
    res = hybrid_floquet(seed_cycle, LOAD)
    assert res.success
    ff = hybrid_feedforward(seed_cycle, LOAD, 0.002)
    plant = MujocoScaraPlant(
        seed_cycle, ScaraPlantParams.nominal(engine="mujoco", integrator="RK4", payload=LOAD)
    )

    def period_map(x):
        plant.reset(x)
        return plant.simulate(ff)[-1]

    q0, qd0, _ = seed_cycle.joint_at(np.array([0.0]))
    x, J = finite_difference_monodromy(period_map, np.concatenate([q0[0], qd0[0]]))
    rho_fd = np.abs(np.linalg.eigvals(J)).max()
    assert res.spectral_radius == pytest.approx(rho_fd, rel=5e-7)
    # The orbits agree too (the model's start in velocity coordinates).
    arm = seed_cycle.arm
    start = np.concatenate([res.x0[:2], arm.velocity(res.x0[:2], res.x0[2:])])
    np.testing.assert_allclose(start, x, atol=1e-10)
    # And the payload matters: the cycle without it has ρ = 0.6217.
    assert abs(res.spectral_radius - floquet(seed_cycle).spectral_radius) > 1e-3


def test_switches_at_rest_do_not_jump_the_orbit(seed_cycle):
    """At rest p = 0: the jump keeps q and maps p by M⁺ M⁻⁻¹, which is the
    identity on (q, q̇) (velocity continuous)."""
    res = hybrid_floquet(seed_cycle, LOAD)
    for J in res.jumps:
        np.testing.assert_array_equal(J[:2], np.hstack([np.eye(2), np.zeros((2, 2))]))
        # ∂p⁺/∂q is proportional to p, which is the ZOH orbit's ~1e-6 at the dwell.
        assert np.abs(J[2:, :2]).max() < 1e-4


def test_switches_during_motion_match_mujoco_finite_differences(seed_cycle):
    """Pick at 0.8 s and place at 2.4 s, both in the middle of a move.

    The momentum jumps there (p⁺ = M⁺ M⁻⁻¹ p with p ≠ 0), and the jump's
    ∂p⁺/∂q block enters the monodromy: the time-triggered saltation matrix.
    MuJoCo switches the payload body's mass at the same samples with the
    velocity continuous; its finite-difference monodromy is independent of
    the jump algebra. Same 5e-7 bound as at rest (measured 2.6e-10).
    """
    switches = (400, 1200)  # samples of 2 ms: 0.8 s and 2.4 s
    res = hybrid_floquet(seed_cycle, LOAD, switches=switches)
    assert res.success
    # Moving at the switch: the jump's lower-left block is not small (measured 0.015).
    assert np.abs(res.jumps[0][2:, :2]).max() > 1e-3
    ff = hybrid_feedforward(seed_cycle, LOAD, 0.002, switches=switches)
    plant = MujocoScaraPlant(
        seed_cycle, ScaraPlantParams.nominal(engine="mujoco", integrator="RK4", payload=LOAD)
    )
    plant.pick_index, plant.place_index = switches

    def period_map(x):
        plant.reset(x)
        return plant.simulate(ff)[-1]

    q0, qd0, _ = seed_cycle.joint_at(np.array([0.0]))
    _, J = finite_difference_monodromy(period_map, np.concatenate([q0[0], qd0[0]]))
    rho_fd = np.abs(np.linalg.eigvals(J)).max()
    assert res.spectral_radius == pytest.approx(rho_fd, rel=5e-7)
    # Where the payload is held matters: at rest the same payload gives 0.6130.
    assert abs(res.spectral_radius - hybrid_floquet(seed_cycle, LOAD).spectral_radius) > 1e-2
    with pytest.raises(ValueError, match="switch samples"):
        hybrid_floquet(seed_cycle, LOAD, switches=(400, 1600))
