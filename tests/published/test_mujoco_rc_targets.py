"""Repetitive control of the seed cycle on the MuJoCo SCARA plant (targets of the
MuJoCo plant; seed 000's hardware figures for the seed law).

The plant: the default mismatch (stiffness, damping, gain, Coulomb friction as
MuJoCo's frictionloss), encoders with delay, and a 0.2 kg payload held from the
pick to the place: a small part at the gripper, 16 % of link 2's inertia about
joint 2 (0.04 of 0.26 kg m²), well inside the motors' 24 V.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.models.mjcf_export import Payload
from repetita.plants.rc_params import ScaraPlantParams
from repetita.rc.run import run_repetitive

PLANT = ScaraPlantParams(engine="mujoco", payload=Payload(mass=0.2))


def test_model_law_reaches_1_mm_within_15_cycles(seed_cycle):
    """Target ≤ 15 cycles to 1 mm at pick and place (measured: 5, the law told the
    plant's payload; 12 when it was not)."""
    res = run_repetitive(seed_cycle, law="model", plant_params=PLANT, cycles=15, open_loop_cycles=1)
    assert res.success, res.message
    worst = np.maximum(res.pick_error, res.place_error)
    assert worst[-1] <= 1e-3, worst
    assert np.flatnonzero(worst <= 1e-3)[0] + 1 <= 15


@pytest.mark.parametrize(
    "plant", [PLANT, ScaraPlantParams(engine="mujoco")], ids=["payload", "bare"]
)
def test_seed_law_meets_the_seeds_figures_within_40_cycles(seed_cycle, plant):
    """Seed 000 §4.1: 1 cm at the pick, 2.5 cm at the place, judged over cycles 31–40 at the seed's
    2.5 cm (measured at cycle 40: 1.9 and
    1.0 mm with the payload, 1.9 and 1.6 mm without)."""
    res = run_repetitive(
        seed_cycle, law="seed", plant_params=plant, cycles=40, open_loop_cycles=1, tol=0.025
    )
    assert res.success, res.message
    assert res.pick_error[-1] <= 0.01
    assert res.place_error[-1] <= 0.025
