"""Repetitive control on spatial chains: the n-joint plant and both laws."""

import dataclasses

import numpy as np
import pytest

from repetita.cycles import rest_to_rest, seed_cycle
from repetita.models.arm import Arm
from repetita.models.chain import chain_from_planar
from repetita.models.loader import load_params
from repetita.models.presets import scara, scara_params
from repetita.models.robot_data import bundled_robot, example_robot_dir
from repetita.plants.factory import make_scara_plant
from repetita.plants.rc_params import ScaraPlantParams
from repetita.plants.sensors import SensorParams
from repetita.rc.run import run_repetitive
from repetita.rc.seed_law import SeedRCGains

HOME = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785])
AWAY = HOME + np.array([0.6, 0.3, 0.2, 0.3, -0.3, -0.3, 0.4])


def _nominal(n, **changes):
    ones, zeros = (1.0,) * n, (0.0,) * n
    base = ScaraPlantParams(
        extra_stiffness=zeros,
        damping_scale=ones,
        gain_scale=ones,
        coulomb=zeros,
        mass_scale=ones,
        inertia_scale=ones,
        armature=zeros,
        sensor=SensorParams(counts_per_rev=0.0, delay=0),
    )
    return dataclasses.replace(base, **changes)


@pytest.fixture(scope="module")
def chain_cycle():
    """The SCARA as a voltage-driven spatial chain in absolute angles, a rest-to-rest cycle."""
    arm = Arm(chain_from_planar(scara_params()))
    return rest_to_rest(arm, [[0.3, 1.2], [1.0, 2.0]], dwell=0.2, move=0.6, dt=0.002)


def test_chain_plant_without_mismatch_follows_the_inverse_dynamics(chain_cycle):
    plant = make_scara_plant(chain_cycle, _nominal(2))
    trial = plant.run(plant.initial_feedforward())
    err = np.abs(trial.extras["q"] - plant.reference[:, :2]).max()
    # Zero-order hold of the mid-sample input (second order in dt = 2 ms) and
    # RK4: the nominal plant is the model, so only those errors remain; at
    # 1e-4 rad a 0.7 m arm is within 0.07 mm.
    assert err < 1e-4


def test_chain_plant_mismatch_is_the_replaced_chain(chain_cycle):
    params = chain_cycle.arm.params
    p = _nominal(
        2,
        extra_stiffness=(0.4, 1.1),
        damping_scale=(0.9, 1.2),
        gain_scale=(0.95, 1.05),
        mass_scale=(1.1, 0.8),
        inertia_scale=(1.2, 0.9),
    )
    plant = make_scara_plant(chain_cycle, p)
    # The same mismatch written by hand on the chain: springs, dampers and
    # bodies replaced, the motors' gains scaled on the input.
    ref = params
    for j, jt in enumerate(params.joints):
        b = params.bodies[j]
        ref = ref.with_joint(
            j,
            stiffness=jt.stiffness + p.extra_stiffness[j],
            motor=dataclasses.replace(
                jt.motor,
                kt=jt.motor.kt * p.gain_scale[j],
                damping=jt.motor.back_emf_damping * p.damping_scale[j],
            ),
            damping=jt.damping * p.damping_scale[j],
        )
        ref = ref.with_body(
            j, mass=b.mass * p.mass_scale[j], inertia=np.array(b.inertia) * p.inertia_scale[j]
        )
    arm = Arm(ref)
    rng = np.random.default_rng(1)
    for _ in range(3):
        x, u = rng.normal(size=4), rng.normal(size=2)
        got = np.asarray(plant.model.xdot(x, u)).ravel()
        # Round-off only: the same Hamiltonian built twice.
        np.testing.assert_allclose(got, arm.dynamics(x, u), rtol=1e-9, atol=1e-9)


def test_per_joint_lists_must_agree():
    with pytest.raises(ValueError, match="one value per joint"):
        _nominal(3, coulomb=(0.0, 0.0))


def test_seed_gain_rule_on_the_scara_is_table_2():
    arm = scara()
    gains = SeedRCGains.for_arm(arm, seed_cycle(arm).q[0])
    # Table 2 of seed 000, the rule's reference: recovered to round-off.
    np.testing.assert_allclose(gains.P, SeedRCGains().P, atol=1e-12)
    np.testing.assert_allclose(gains.D, SeedRCGains().D, atol=1e-12)


@pytest.mark.skipif(example_robot_dir() is None, reason="example-robot-data is not installed")
def test_model_law_brings_the_mismatched_panda_within_a_millimetre():
    arm = Arm(load_params(bundled_robot("panda.toml")))
    cycle = rest_to_rest(arm, [HOME, AWAY], dwell=0.3, move=0.9, dt=0.002)
    plant = ScaraPlantParams(
        extra_stiffness=(3.0,) * 4 + (1.0,) * 3,
        damping_scale=(1.1,) * 7,
        gain_scale=(0.95,) * 7,
        coulomb=(0.3,) * 4 + (0.1,) * 3,
        mass_scale=(1.05,) * 7,
        inertia_scale=(1.0,) * 7,
        armature=(0.0,) * 7,
        voltage_limit=87.0,
        sensor=SensorParams(counts_per_rev=2**18, delay=1),
    )
    res = run_repetitive(cycle, law="model", plant_params=plant, cycles=8, open_loop_cycles=2)
    worst = np.maximum(res.pick_error, res.place_error)
    # The nominal input misses the place by centimetres (5 % mass error on a
    # spring-held arm), so the bound below can fail; the target of 1 mm at
    # pick and place within 15 cycles is met well before 8 here.
    assert worst[0] > 0.01
    assert worst[-1] < 1e-3
    assert np.all(np.isfinite(res.feedforward))


@pytest.mark.skipif(example_robot_dir() is None, reason="example-robot-data is not installed")
def test_seed_law_with_the_gain_rule_learns_on_the_panda():
    from repetita.config import load_toml
    from repetita.panda_demo import panda_cycle
    from repetita.plants.rc_params import plant_params_from_mapping

    cycle = panda_cycle()
    plant = plant_params_from_mapping(load_toml(bundled_robot("panda-plant.toml")))
    gains = SeedRCGains.for_arm(cycle.arm, cycle.q[0])
    res = run_repetitive(
        cycle, law="seed", gains=gains, plant_params=plant, cycles=10, open_loop_cycles=1
    )
    # Measured: place error 36.6 mm in cycle 1, 9.7 mm in cycle 10 (6.3 mm at
    # 25, where α has faded); gains too high for a joint would diverge and
    # too low ones would leave the first error, so halving it is the check.
    # All ten cycles ran without diverging; 9.7 mm is not the 1 mm target, so the
    # run is not a success.
    assert res.history.success and res.stopped_at is None
    assert not res.success and "not converged" in res.message
    assert res.place_error[-1] < 0.5 * res.place_error[0]
