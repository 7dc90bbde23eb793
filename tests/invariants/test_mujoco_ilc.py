"""The 3R arm of seed 002 on MuJoCo under Cartesian ILC."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.ilc.run import make_learner, run_ilc
from repetita.models import deluca3r
from repetita.paths import example_path
from repetita.plants.factory import make_ilc_plant
from repetita.plants.ilc_params import ILCPlantParams, ilc_plant_params_from_mapping
from repetita.plants.mujoco_ilc import MujocoRedundantPlant

#: ±10 % on the link masses and inertias (the target of the MuJoCo 3R plant).
MISMATCH = ILCPlantParams(
    engine="mujoco", mass_scale=(1.1, 0.9, 1.1), inertia_scale=(0.9, 1.1, 0.9)
)


@pytest.fixture(scope="module")
def arm():
    return deluca3r()


def test_matching_plant_converges_to_the_compiled_loop_at_first_order(arm):
    """No mismatch: the MuJoCo plant differs from the compiled closed loop only by
    its digital feedback, held over each physics step. A zero-order hold of
    the feedback is a first-order error in the step, so the difference must
    halve when the step halves (RK4 makes the integration error negligible:
    O(h⁴) ≈ 1e-10 here)."""
    path = example_path("circle")
    v = np.zeros((41, 2))
    v[:, 0] = 5 * np.sin(np.linspace(0, 6, 41))  # a feedforward that is not zero
    reference = make_ilc_plant(arm, path).model_plant.simulate(v)
    diffs = []
    for substeps in (10, 20, 40):
        params = ILCPlantParams(engine="mujoco", substeps=substeps, integrator="RK4")
        X = make_ilc_plant(arm, path, params=params).simulate(v)
        diffs.append(np.abs(X[:, :3] - reference[:, :3]).max())
    ratios = np.array(diffs[:-1]) / np.array(diffs[1:])
    # First order: ratio 2; measured 2.00 and 2.00. [1.8, 2.2] would fail for a
    # model error (ratio → 1) or a second-order scheme (ratio 4).
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios
    assert diffs[-1] < 1e-3  # 0.46 mrad at 0.625 ms: the hold, not the arm


def test_model_based_laws_use_the_models_lifted_matrix(arm):
    plant = make_ilc_plant(arm, example_path("straight"), params=MISMATCH)
    assert isinstance(plant, MujocoRedundantPlant)
    learner = make_learner("norm-optimal", plant)
    # The law keeps the model's lifted map in state-space form: it applies the
    # model's dense matrix, to the round-off of the same sums in another order.
    dense = -plant.model_plant.lifted_jacobian()
    v = np.random.default_rng(3).normal(size=dense.shape[0])
    np.testing.assert_allclose(
        learner.G.apply(v).ravel(), dense @ v, rtol=0, atol=1e-12 * np.abs(dense).sum(axis=1).max()
    )
    # The model's matrix is not the plant's: the plant's masses differ by 10 %.
    assert plant.model_plant.arm is arm


@pytest.mark.parametrize("example", ["straight", "parabola", "circle"])
def test_norm_optimal_learns_on_the_mismatched_mujoco_arm(arm, example):
    """Target: ≤ 1/100 of trial 1's RMS error in ≤ 15 trials with ±10 % link mass
    and inertia mismatch (measured: 4, 4 and 6 trials)."""
    plant = make_ilc_plant(arm, example_path(example), params=MISMATCH)
    result = run_ilc(plant, "norm-optimal", trials=15)
    assert result.success
    n = result.trials_to(0.01)
    assert n is not None and n <= 15, result.rms_error / result.rms_error[0]


def test_ilc_plant_settings():
    params = ilc_plant_params_from_mapping(
        {"engine": "mujoco", "mass_scale": [1.1, 0.9, 1.1], "coulomb": [0.5, 0.2, 0.1]}
    )
    assert params.coulomb == (0.5, 0.2, 0.1)
    with pytest.raises(InputError, match="coulomb"):
        ilc_plant_params_from_mapping({"coulomb": [0.5, 0.2, 0.1]})  # compiled engine
    with pytest.raises(InputError, match="unknown"):
        ilc_plant_params_from_mapping({"gain_scale": [0.9, 0.9, 0.9]})  # RC only


def test_feedback_through_quantised_encoders_still_learns(arm):
    """The [sensor] table: 2000 counts per joint revolution (3.1 mrad, coarse
    for a gearless joint), filtered velocity, one feedback step of delay. The
    sensor acts (the first trial's motion moves off the true-state loop's) and
    norm-optimal ILC still reaches 1/100 of trial 1's RMS error within 15
    trials (measured: 4, as without the sensor)."""
    params = ilc_plant_params_from_mapping(
        {
            "engine": "mujoco",
            "mass_scale": [1.1, 0.9, 1.1],
            "inertia_scale": [0.9, 1.1, 0.9],
            "sensor": {"counts_per_rev": 2000, "delay": 1},
        }
    )
    assert params.sensor.counts_per_rev == 2000
    path = example_path("straight")
    plant = make_ilc_plant(arm, path, params=params)
    v = np.zeros((plant.t.size, 2))
    ideal = make_ilc_plant(arm, path, params=MISMATCH).simulate(v)
    # Measured 3.8e-3 rad apart; 1e-6 is far above round-off and far below that.
    assert np.abs(plant.simulate(v)[:, :3] - ideal[:, :3]).max() > 1e-6
    result = run_ilc(plant, "norm-optimal", trials=15)
    assert result.success
    n = result.trials_to(0.01)
    assert n is not None and n <= 15, result.rms_error / result.rms_error[0]


def test_sensor_is_off_by_default_and_mujoco_only():
    # Off by default: the feedback reads the true state by the unchanged code
    # path (the default plant's trial was compared with the previous release:
    # bit-identical arrays).
    assert ILCPlantParams(engine="mujoco").sensor is None
    assert ilc_plant_params_from_mapping({"engine": "mujoco"}).sensor is None
    with pytest.raises(InputError, match="sensor"):
        ilc_plant_params_from_mapping({"sensor": {"delay": 1}})  # compiled engine
    with pytest.raises(InputError, match="unknown"):
        ilc_plant_params_from_mapping({"engine": "mujoco", "sensor": {"gear": 2}})
