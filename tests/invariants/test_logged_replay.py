"""Replaying logged trials reconstructs the learner: the next feedforward from the
log equals the one the direct simulation computed.

Each case simulates k trials on a simulated plant (the SCARA of seed 000 for
repetitive control, the 3R arm of seed 002 for ILC), writes them with
``write_trial_csv``, rebuilds the reference and the learner without the
simulated plant, and replays the files through ``LoggedPlant``.

Tolerance. ``write_trial_csv`` writes each float64 with ``repr``, the shortest
text that parses back to the same float64, so the CSV round trip is exact. The
reference is rebuilt by the same functions on the same grid and every learner
is deterministic, so the replay repeats the same floating-point operations on
the same numbers: the difference measured is exactly 0. The tolerance,
1e-12 of the largest feedforward, leaves room only for a change of
summation order in BLAS; any logged value read back wrong, a reference off by
one sample or a learner state not rebuilt is many orders larger.
"""

import numpy as np
import pytest

from repetita.cycle_samples import cycle_reference
from repetita.cycles import seed_cycle
from repetita.hardware import LoggedPlant, LogInfo, next_feedforward, write_log
from repetita.ilc.run import make_learner as ilc_learner
from repetita.models import deluca3r
from repetita.paths import example_path
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.plants.model_rc import ScaraPlant
from repetita.rc.run import learner_for, make_learner
from repetita.trials import run_learning

REL = 1e-12  # see the module docstring


def _assert_same(a, b):
    np.testing.assert_allclose(a, b, rtol=0, atol=REL * np.abs(b).max())


@pytest.fixture(scope="module")
def cycle():
    return seed_cycle()


@pytest.mark.parametrize("law", ["seed", "model"])
def test_rc_replay_gives_the_simulated_next_feedforward(law, cycle, tmp_path):
    # 4 cycles: the model law identifies the mismatch after cycle 0, so its
    # replay has to rebuild the identification and the re-lifted map too.
    plant = ScaraPlant(cycle)
    direct = run_learning(plant, make_learner(law, plant, cycle), 4)
    assert direct.success
    info = LogInfo(False, ("q1", "q2", "qd1", "qd2"), ("rad",) * 2 + ("rad/s",) * 2, 1)
    write_log(tmp_path / "all", info, direct.trials)
    write_log(tmp_path / "first3", info, direct.trials[:3])

    dt = cycle.period / len(plant.t)  # the grid as the CLI rebuilds it from a log
    t, ref = cycle_reference(cycle, dt)
    for folder, expected in (
        ("all", direct.feedforward),
        ("first3", direct.trials[3].feedforward),
    ):
        logged = LoggedPlant(tmp_path / folder, t, ref)
        learner = learner_for(law, cycle, dt, delay=info.delay)
        ff, history = next_feedforward(logged, learner)
        _assert_same(ff, expected)
        np.testing.assert_allclose(
            history.rms_error, direct.rms_error[: len(history.trials)], rtol=REL
        )


@pytest.mark.parametrize(
    ("example", "method"),
    [("straight", "deluca"), ("parabola", "deluca"), ("parabola", "p")],
)
def test_ilc_replay_gives_the_simulated_next_feedforward(example, method, tmp_path):
    # deluca (eq. 19) learns from the logged feedback u'; the P law from the
    # task-frame error, which the log rebuilds from y with the frame R(p_d)
    # (the parabola's frame turns along the path).
    plant = RedundantArmPlant(deluca3r(), example_path(example))
    direct = run_learning(plant, ilc_learner(method, plant), 5)
    write_log(tmp_path, LogInfo(True, ("x", "y"), ("m", "m")), direct.trials)

    model = RedundantArmPlant(deluca3r(), example_path(example))  # never run
    logged = LoggedPlant(tmp_path, model.t, model.p_ref, frame=model.rotation())
    ff, history = next_feedforward(logged, ilc_learner(method, model))
    _assert_same(ff, direct.feedforward)
    np.testing.assert_allclose(history.rms_error, direct.rms_error, rtol=REL)


def test_replay_with_another_law_is_refused(cycle, tmp_path):
    # The logged inputs came from the seed law; the model law proposes other
    # inputs from cycle 1 on, and the check names that trial.
    from repetita.errors import InputError

    plant = ScaraPlant(cycle)
    direct = run_learning(plant, make_learner("seed", plant, cycle), 2)
    info = LogInfo(False, ("q1", "q2", "qd1", "qd2"), ("rad",) * 2 + ("rad/s",) * 2, 1)
    write_log(tmp_path, info, direct.trials)
    t, ref = cycle_reference(cycle, plant.dt)
    logged = LoggedPlant(tmp_path, t, ref)
    with pytest.raises(InputError, match=r"trial_001\.csv: logged ff\d differs"):
        next_feedforward(logged, learner_for("model", cycle, plant.dt, delay=1))
