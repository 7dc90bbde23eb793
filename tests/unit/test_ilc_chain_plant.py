"""The ILC plant file on a spatial chain: masses, inertias, springs and dampers per joint."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.models import Arm, deluca3r, load_params
from repetita.models.robot_data import bundled_robot, example_robot_dir
from repetita.paths import circle3d_path, example_path
from repetita.plants.cartesian import default_gains
from repetita.plants.factory import make_ilc_plant
from repetita.plants.ilc_params import ILCPlantParams, ilc_plant_params_from_mapping

needs_panda = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)

MISMATCH = {
    "mass_scale": [1.1, 0.9, 1.05, 0.95, 1.2, 0.8, 1.1],
    "inertia_scale": [0.9, 1.1, 1.0, 1.2, 0.85, 1.15, 0.9],
    "extra_stiffness": [2.0, -5.0, 1.0, 3.0, 0.5, -1.0, 0.2],
    "damping_scale": [1.2, 0.8, 1.1, 0.9, 1.3, 0.7, 1.0],
}


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    return Arm(load_params(bundled_robot("panda.toml")))


@needs_panda
def test_chain_plant_is_the_model_with_the_replaced_joints_and_bodies(panda):
    # Independent construction: the Panda's own ChainParams with every joint and body
    # changed by hand (with_joint / with_body, i.e. dataclasses.replace), against the
    # plant that the plant file builds. Same Hamiltonian twice: round-off only.
    params = ilc_plant_params_from_mapping(MISMATCH)
    plant = make_ilc_plant(panda, circle3d_path(), default_gains(panda), params=params)
    ref = panda.params
    for j, (jt, b) in enumerate(zip(ref.joints, ref.bodies)):
        ref = ref.with_joint(
            j,
            stiffness=jt.stiffness + MISMATCH["extra_stiffness"][j],
            damping=jt.damping * MISMATCH["damping_scale"][j],
        )
        ref = ref.with_body(
            j,
            mass=b.mass * MISMATCH["mass_scale"][j],
            inertia=np.array(b.inertia) * MISMATCH["inertia_scale"][j],
        )
    arm = Arm(ref)
    rng = np.random.default_rng(3)
    for _ in range(3):
        x, u = rng.normal(scale=0.5, size=14), rng.normal(size=7)
        got = plant.arm.dynamics(x, u)
        np.testing.assert_allclose(got, arm.dynamics(x, u), rtol=1e-9, atol=1e-9)
        # The mismatch acts: the model's dynamics differ from the plant's.
        assert np.max(np.abs(got - panda.dynamics(x, u))) > 1e-2
    # The model-based laws keep the nominal chain.
    assert plant.model_plant.arm is panda and plant.arm.params.name == "panda-plant"


@needs_panda
def test_chain_plant_list_lengths_and_engine(panda):
    with pytest.raises(ValueError, match="mass_scale needs 7 values"):
        make_ilc_plant(panda, circle3d_path(), params=ILCPlantParams(mass_scale=(1.1, 0.9)))
    # one value holds for every joint
    plant = make_ilc_plant(panda, circle3d_path(), params=ILCPlantParams(mass_scale=1.1))
    assert plant.arm.params.bodies[3].mass == pytest.approx(1.1 * panda.params.bodies[3].mass)


def test_planar_arm_takes_springs_and_dampers_too():
    # deluca3r has no springs: extra_stiffness puts one on each joint coordinate.
    plant = make_ilc_plant(
        deluca3r(),
        example_path("straight"),
        params=ILCPlantParams(extra_stiffness=(1.0, 2.0, 3.0)),
    )
    assert [lk.stiffness for lk in plant.arm.params.links] == [1.0, 2.0, 3.0]
    with pytest.raises(InputError, match="damping_scale"):
        ilc_plant_params_from_mapping({"damping_scale": [1.0, 0.0, 1.0]})
