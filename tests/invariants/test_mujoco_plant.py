"""The MuJoCo SCARA plant against the compiled plant and against physics it must obey."""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.models.mjcf_export import Payload
from repetita.plants.factory import make_scara_plant
from repetita.plants.model_rc import ScaraPlant
from repetita.plants.mujoco_engine import INSTALL_HINT, require_mujoco
from repetita.plants.mujoco_rc import MujocoScaraPlant
from repetita.plants.rc_params import ScaraPlantParams, plant_params_from_mapping


def _velocities(plant: ScaraPlant, X: np.ndarray) -> np.ndarray:
    """(q, q̇) from the compiled plant's (q, p)."""
    arm = plant.model.arm
    return np.hstack([X[:, :2], arm.velocity(X[:, :2], X[:, 2:])])


def test_matching_settings_agree_to_the_integration_error(seed_cycle):
    """Same arm, no mismatch, friction or quantisation, RK4 on both: the two plants
    integrate the same ODE in different coordinates (hinge angles and velocities
    against absolute angles and momenta), so their difference over a cycle is
    the integration error, O(h⁴), and must shrink ~16× when h halves."""
    diffs, own = [], []
    for substeps in (2, 4):
        params = ScaraPlantParams.nominal(substeps=substeps)
        compiled = ScaraPlant(seed_cycle, params)
        mj = MujocoScaraPlant(
            seed_cycle, dataclasses.replace(params, engine="mujoco", integrator="RK4")
        )
        ff = compiled.initial_feedforward()
        a = _velocities(compiled, compiled.simulate(ff))
        b = mj.simulate(ff)
        diffs.append(np.abs(a - b).max())
        fine = ScaraPlant(seed_cycle, ScaraPlantParams.nominal(substeps=4 * substeps))
        own.append(np.abs(a - _velocities(fine, fine.simulate(ff))).max())
    # The compiled plant's own error at this step (against 4× finer steps) bounds
    # the size: two RK4 solutions of the same ODE differ by at most the sum of
    # their errors, each of the same order. Factor 3 for the different
    # coordinates' error constants (measured: the difference is 0.5–1.1 × own).
    assert diffs[0] <= 3 * own[0]
    assert diffs[1] <= 3 * own[1]
    # Fourth order: halving h divides the difference by 16; ≥ 8 allows for the
    # round-off floor (1e-14) and the pre-asymptotic constant.
    assert diffs[0] / diffs[1] >= 8
    # And it is an integration error, not a model error: tiny on the 0.5 rad scale.
    assert diffs[0] < 1e-9


def test_friction_is_a_dead_band_on_the_absolute_angle(seed_cycle):
    """MuJoCo's frictionloss on the tendon q2 holds the arm against a torque below
    the Coulomb level and gives way above it (a property of dry friction)."""
    base = ScaraPlantParams.nominal(engine="mujoco", coulomb=(0.0, 0.05))
    plant = MujocoScaraPlant(seed_cycle, base)
    gain = seed_cycle.arm.params.links[1].motor.voltage_gain
    moved = []
    for torque in (0.5 * 0.05, 2.0 * 0.05):
        # q1 = 0 is joint 1's spring rest: no reaction through link 1.
        plant.reset(np.array([0.0, 1.0, 0.0, 0.0]))
        u = np.zeros((plant.N, 2))
        u[:, 1] = torque / gain
        X = plant.simulate(u)
        moved.append(abs(X[-1, 1] - 1.0))
    # Below: MuJoCo's soft friction creeps slowly (its constraint impedance);
    # above: the net 0.05 Nm accelerates 0.25 kg m² of link 2 against 0.56
    # Nms/rad of damping, ~0.1 rad/s, about 0.3 rad in a cycle.
    assert moved[0] < 1e-2 * moved[1]
    assert moved[1] > 0.05


def test_payload_is_held_from_pick_to_place(seed_cycle):
    """Before the pick the motion is that without payload; after it, it differs."""
    params = ScaraPlantParams.nominal(engine="mujoco")
    bare = MujocoScaraPlant(seed_cycle, params)
    loaded = MujocoScaraPlant(seed_cycle, dataclasses.replace(params, payload=Payload(mass=0.2)))
    ff = bare.initial_feedforward()
    a, b = bare.simulate(ff), loaded.simulate(ff)
    k = bare.pick_index
    np.testing.assert_allclose(b[: k + 1], a[: k + 1], rtol=0, atol=1e-15)
    assert np.abs(b[k + 1 :] - a[k + 1 :]).max() > 1e-3


def test_mass_scale_changes_both_plants_alike(seed_cycle):
    """mass_scale / inertia_scale are one setting of both engines: with them the
    plants still agree to the integration error."""
    params = ScaraPlantParams.nominal(mass_scale=(1.1, 0.9), inertia_scale=(0.9, 1.1))
    compiled = ScaraPlant(seed_cycle, params)
    mj = MujocoScaraPlant(
        seed_cycle, dataclasses.replace(params, engine="mujoco", integrator="RK4")
    )
    ff = compiled.initial_feedforward()
    a = _velocities(compiled, compiled.simulate(ff))
    b = mj.simulate(ff)
    nominal = ScaraPlant(seed_cycle, ScaraPlantParams.nominal())
    c = _velocities(nominal, nominal.simulate(ff))
    # The mismatch moves the motion by ~1e-2 rad; the engines differ by ~1e-11
    # (first test): 1e-9 separates the two by orders of magnitude.
    assert np.abs(a - c).max() > 1e-3
    assert np.abs(a - b).max() < 1e-9


def test_plant_toml_selects_the_engine(seed_cycle):
    params = plant_params_from_mapping(
        {
            "engine": "mujoco",
            "coulomb": [0.2, 0.05],
            "mass_scale": [1.05, 0.95],
            "inertia_scale": [1.0, 1.1],
            "payload": {"mass": 0.2},
            "sensor": {"counts_per_rev": 2000},
        }
    )
    assert params.mass_scale == (1.05, 0.95)
    assert params.payload == Payload(mass=0.2)
    assert isinstance(make_scara_plant(seed_cycle, params), MujocoScaraPlant)
    assert isinstance(make_scara_plant(seed_cycle, ScaraPlantParams()), ScaraPlant)
    with pytest.raises(InputError, match="engine"):
        plant_params_from_mapping({"engine": "bullet"})
    with pytest.raises(InputError, match="payload"):
        plant_params_from_mapping({"payload": {"mass": 0.2}})  # compiled engine
    with pytest.raises(InputError, match="mass_scale"):
        plant_params_from_mapping({"engine": "mujoco", "mass_scale": [1.0, 1.0, 1.0]})
    # one value stands for every joint
    one = plant_params_from_mapping({"engine": "mujoco", "mass_scale": 1.05}).for_joints(2)
    assert one.mass_scale == (1.05, 1.05)


def test_missing_mujoco_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(InputError) as info:
        require_mujoco()
    assert str(info.value) == INSTALL_HINT
    assert 'pip install "repetita[mujoco]"' in INSTALL_HINT


def test_both_engines_give_the_speed_limit_check_the_true_joint_velocities(seed_cycle):
    """A trial's ``extras["qd"]`` (what the joint-limit check reads) is the true q̇ on
    both engines: the compiled plant's from its momenta, MuJoCo's from its states. The
    same ODE, so they agree to the integration error (< 1e-9 rad/s, the test above), and
    a speed limit below the cycle's peak speed is found crossed on both."""
    from repetita.plants.joint_limits import JointLimits, trial_crossing

    params = ScaraPlantParams.nominal(substeps=4)
    compiled = ScaraPlant(seed_cycle, params)
    compiled._limited = True  # the SCARA preset states no limits; ask for q̇ all the same
    mj = MujocoScaraPlant(
        seed_cycle, dataclasses.replace(params, engine="mujoco", integrator="RK4")
    )
    ff = compiled.initial_feedforward()
    a, b = compiled.run(ff, 0), mj.run(ff, 0)
    assert np.abs(a.extras["qd"] - b.extras["qd"]).max() < 1e-9
    peak = np.abs(b.extras["qd"]).max(axis=0)
    limits = JointLimits(
        ("j1", "j2"), np.eye(2), np.full(2, -np.inf), np.full(2, np.inf), 0.9 * peak
    )
    hits = [trial_crossing(limits, tr) for tr in (a, b)]
    assert all(h is not None and h.kind == "speed" for h in hits)
    assert hits[0].sample == hits[1].sample and hits[0].joint == hits[1].joint
