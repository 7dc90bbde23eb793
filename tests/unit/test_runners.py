"""The runners over any plant and any law: run_repetitive(plant, learner, cycles) and
run_ilc(plant, learner, trials) give what the named laws give."""

from __future__ import annotations

import numpy as np

from repetita.cycles import seed_cycle
from repetita.ilc.run import make_learner as ilc_learner
from repetita.ilc.run import run_ilc
from repetita.models import deluca3r
from repetita.paths import example_path
from repetita.plants.factory import make_scara_plant
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.plants.rc_params import ScaraPlantParams
from repetita.rc.run import make_learner, run_repetitive


def test_run_repetitive_over_a_plant_and_a_learner_equals_the_named_law():
    cycle = seed_cycle()
    params = ScaraPlantParams()
    named = run_repetitive(cycle, law="model", plant_params=params, cycles=3, open_loop_cycles=1)
    plant = make_scara_plant(cycle, params)
    learner = make_learner("model", plant, cycle)
    given = run_repetitive(plant, learner, 3, open_loop_cycles=1)
    # The same plant and law built by the caller: the same arithmetic, bit for bit.
    assert given.law == "model"
    assert np.array_equal(given.pick_error, named.pick_error)
    assert np.array_equal(given.place_error, named.place_error)


def test_run_ilc_over_a_plant_and_a_learner_equals_the_named_law():
    plant = RedundantArmPlant(deluca3r(), example_path("straight"))
    named = run_ilc(plant, "deluca", 3)
    given = run_ilc(plant, ilc_learner("deluca", plant), 3)
    assert given.method == "DeLucaLearner"
    assert np.array_equal(given.rms_error, named.rms_error)
