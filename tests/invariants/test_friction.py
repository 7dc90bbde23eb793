"""Coulomb friction in the linearisation and in the recovery prediction."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.floquet import PeriodicSystem
from repetita.plants.rc_params import ScaraPlantParams
from repetita.rc.friction import friction_system
from repetita.rc.run import run_repetitive


def test_friction_is_a_damping_at_rest_and_nothing_in_motion(seed_cycle):
    """Analytic: ∂/∂p of −F tanh(q̇/v) at q̇ = 0 is −(F/v) M⁻¹; at speed it vanishes."""
    F = np.array([0.18, 0.05])
    base = PeriodicSystem.from_cycle(seed_cycle)
    fric = friction_system(seed_cycle, F, 0.01)
    t_rest = np.array([0.1])  # inside the first dwell
    _, qd, _ = seed_cycle.joint_at(t_rest)
    assert np.all(qd == 0)
    M = seed_cycle.arm.mass_matrix(seed_cycle.joint_at(t_rest)[0][0])
    dA = fric.A(t_rest)[0] - base.A(t_rest)[0]
    np.testing.assert_allclose(dA[2:, 2:], -np.diag(F / 0.01) @ np.linalg.inv(M), rtol=1e-12)
    np.testing.assert_array_equal(dA[:2], 0.0)
    t_move = np.array([0.8])  # mid-move: |q̇| ≫ 0.01 rad/s, sech² underflows
    np.testing.assert_array_equal(fric.A(t_move), base.A(t_move))
    with pytest.raises(ValueError, match="coulomb"):
        friction_system(seed_cycle, [0.1], 0.01)


@pytest.mark.parametrize("engine", ["compiled", "mujoco"])
def test_recovery_prediction_with_friction_matches_the_plant(seed_cycle, engine):
    """The default plant (friction on) run open-loop from the Fig. 4 start.

    From cycle 3 on the slowest mode sets the decay per cycle. The prediction
    with the identified friction has it: measured 0.49 against 0.490 on the
    compiled plant and 0.50 against 0.513 on MuJoCo (whose dry friction is not
    the identified tanh). Without friction the prediction is 0.434 and 0.457:
    it recovers a cycle early.
    """
    params = ScaraPlantParams(engine=engine)
    res = run_repetitive(seed_cycle, law="model", cycles=8, open_loop_cycles=7, plant_params=params)
    assert res.prediction_model == "identified with friction"
    measured = res.deviation.max(axis=1)
    decay = np.mean(measured[3:] / measured[2:-1])
    rho_with = res.predicted.spectral_radius
    rho_without = res.predicted_without_friction.spectral_radius
    # 4 %: covers MuJoCo's 2.6 % and stays below the 8–11 % gap to the
    # frictionless prediction, so this cannot pass without the friction term.
    assert decay == pytest.approx(rho_with, rel=0.04)
    assert abs(decay - rho_without) > 0.06 * decay
    assert res.cycles_to_recover == res.predicted.cycles_to_recover
    assert res.predicted_without_friction.cycles_to_recover < res.cycles_to_recover
