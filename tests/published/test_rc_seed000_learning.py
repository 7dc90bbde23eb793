"""Repetitive control on the simulated SCARA against seed 000 §4.2 (Fig. 5) and §3.4.

Both laws run on the default plant (documented mismatch, 2000-count encoders,
filtered velocity, 2 ms delay), the same for both.
"""

import numpy as np
import pytest

from repetita.plants.model_rc import ScaraPlant
from repetita.plants.rc_params import ScaraPlantParams
from repetita.rc.model_law import ModelRC, ModelRCSettings
from repetita.rc.run import run_repetitive
from repetita.rc.seed_law import SeedRC, SeedRCGains
from repetita.trials import run_learning


@pytest.fixture(scope="module")
def seed_result(seed_cycle):
    # Judged against the seed's own hardware level (Fig. 5: 2.5 cm at place), not 1 mm.
    return run_repetitive(seed_cycle, law="seed", cycles=40, open_loop_cycles=6, tol=0.025)


@pytest.fixture(scope="module")
def model_result(seed_cycle):
    return run_repetitive(seed_cycle, law="model", cycles=12, open_loop_cycles=8)


def test_rc_seed_law_reaches_seed_hardware_accuracy_within_40_cycles(seed_result):
    """Seed 000 §4.2 / Fig. 5: about 1 cm at pick and 2.5 cm at place after about 40 cycles.

    Checked on the 40th learning cycle and on the input learned in 40 cycles,
    run open-loop until settled (what the seed reports after learning). While
    α > 0 the per-cycle error still fluctuates by several mm: over cycles 31–40
    the window's max is 10.4 mm at pick and 12.6 mm at place (docs/repetitive.md),
    within the 2.5 cm the run is judged on, with no burst and no growth.
    """
    assert seed_result.success and seed_result.verdict.converged
    assert seed_result.verdict.max <= 0.025
    assert seed_result.pick_error[-1] <= 0.01
    assert seed_result.place_error[-1] <= 0.025
    assert seed_result.steady_error[0] <= 0.01
    assert seed_result.steady_error[1] <= 0.025
    # It did learn: the first cycles on the mismatched plant are far off.
    assert seed_result.place_error[0] > 0.1


#: The seed law's figures on the default plant (docs/repetitive.md, "Results"), m:
#: pick and place error at cycle 10, and of the learned input run open-loop, settled.
SEED_LAW_CYCLE10 = (0.0391, 0.0393)
SEED_LAW_SETTLED = (0.0079, 0.0059)


def test_rc_seed_law_figures(seed_result):
    """The seed law's own figures on the default plant, as a regression bound.

    The run is deterministic (the default sensor adds no noise) and its
    integration converged: 2 or 4 RK4 substeps per sample give the same figures
    to four digits. At cycle 10 the error is still set by the law's P and D
    gains and its schedule α(k), smoothly: 5 % is twenty times the rounding of
    the figure and a third of what a schedule one cycle late does (+14 %). The settled figures are
    those of the input learned by cycle 40 and move more with the law's details
    (the per-cycle error fluctuates by several mm while α > 0): 10 %, against
    −21 % for the late schedule.
    """
    np.testing.assert_allclose(
        [seed_result.pick_error[9], seed_result.place_error[9]], SEED_LAW_CYCLE10, rtol=0.05
    )
    np.testing.assert_allclose(seed_result.steady_error, SEED_LAW_SETTLED, rtol=0.10)
    # Cycle 40, seed 000 §4.2's "after about 40 cycles": 0.79 / 1.19 mm measured.
    assert max(seed_result.pick_error[-1], seed_result.place_error[-1]) <= 1.5e-3


def test_rc_model_law_follows_the_whole_cycle(model_result, seed_cycle):
    """The model law's 12th cycle against the cycle itself, at every sample.

    Pick and place are in dwells, where a motion late by a sample is not seen;
    over the whole cycle it is. The cycle is sampled here at ``t_k = k dt``,
    independently of the plant. One sample of lateness (the sensor's delay not
    undone) costs the RMS gripper distance of the cycle from itself shifted by
    one sample (1.27 mm); the learned motion must stay below 40 % of that
    (measured 0.13 mm; with the delay not compensated 1.44 mm). The 2000-count
    encoder reads 3 mrad steps, but the least-squares update averages them over
    the 1600 samples.
    """
    arm = seed_cycle.arm
    trial = model_result.history.trials[-1]
    t = np.arange(len(trial.t)) * (trial.t[1] - trial.t[0])
    q, _, _ = seed_cycle.joint_at(t)
    q_late, _, _ = seed_cycle.joint_at(t + (trial.t[1] - trial.t[0]))

    def rms(a, b):
        return np.sqrt(np.mean(np.sum((arm.end_effector(a) - arm.end_effector(b)) ** 2, axis=1)))

    assert rms(trial.extras["q"], q) < 0.4 * rms(q_late, q)


def test_rc_model_law_1mm_within_10_cycles(model_result):
    """Issue target: ≤ 1 mm at pick and place within 10 cycles, same plant and noise.

    Checked on cycles 10 to 12, so it has to stay there.
    """
    assert model_result.success
    assert np.max(model_result.pick_error[9:]) <= 1e-3
    assert np.max(model_result.place_error[9:]) <= 1e-3
    assert model_result.place_error[0] > 0.1


def test_rc_model_law_beats_seed_law(seed_result, model_result):
    """Same plant and noise: the model law after 10 cycles beats the seed law after 40."""
    model10 = max(model_result.pick_error[9], model_result.place_error[9])
    assert model10 < max(seed_result.steady_error)
    assert max(model_result.steady_error) < max(seed_result.steady_error)


def test_rc_model_law_identifies_the_mismatch(seed_cycle):
    """The identified gain, stiffness and friction errors match the plant's defaults.

    Tolerances: gain within 2 %, stiffness within 0.03 Nm/rad (a tenth of the
    smaller uncertainty bound of seed 000 §3.3), friction within 0.02 Nm; the
    estimate comes from one cycle of 2000-count encoder data.
    """
    p = ScaraPlantParams()
    plant = ScaraPlant(seed_cycle, p)
    learner = ModelRC(seed_cycle, plant.dt, ModelRCSettings(delay=p.sensor.delay))
    learner.update(plant.run(plant.initial_feedforward()))
    est = learner.estimate
    np.testing.assert_allclose(est.gain_scale, p.gain_scale, rtol=0.02)
    np.testing.assert_allclose(est.extra_stiffness, p.extra_stiffness, atol=0.03)
    np.testing.assert_allclose(est.coulomb, p.coulomb, atol=0.02)


@pytest.mark.xfail(
    strict=True,
    reason=(
        "target not met: measured 6 cycles from the 0.1 rad start; the cycle's largest "
        "multiplier (0.43-0.62) takes a start back to 1 mm in 2 cycles only from about 1 mm off"
    ),
)
def test_rc_open_loop_recovers_within_2_cycles(model_result):
    """Issue target: back within 1 mm in ≤ 2 cycles from the Fig. 4 style perturbed start."""
    assert model_result.cycles_to_recover is not None and model_result.cycles_to_recover <= 2


def test_rc_open_loop_recovery_is_set_by_the_cycle(model_result, seed_cycle):
    """Why the 2-cycle target is out of reach: the cycle, not the learning, sets it.

    The linear prediction on the identified model needs more than 2 cycles
    for the same start, agrees with the plant within a cycle (the model's
    identified Coulomb friction holds the arm in the dwells as the plant's
    does; tests/invariants/test_friction.py), and the largest start the
    cycle brings back to 1 mm in 2 cycles is about 1 mm at the gripper,
    against the 1.75 cm of the perturbed start.
    """
    res = model_result
    assert res.predicted.cycles_to_recover is not None
    assert res.predicted.cycles_to_recover > 2
    assert abs(res.cycles_to_recover - res.predicted.cycles_to_recover) <= 1
    arm = seed_cycle.arm
    q0 = res.reference[0, :2]
    start = arm.end_effector(q0 + res.perturbation[:2]) - arm.end_effector(q0)
    start_offset = np.linalg.norm(start)
    # (0.1, −0.1) rad at the seed cycle's start moves the gripper by 1.75 cm.
    assert 0.017 < start_offset < 0.018
    assert res.radius.cycles == 2
    assert res.radius.radius < 0.1 * start_offset


def test_rc_open_loop_perturbation_dies_out(seed_result, model_result):
    """Seed 000 Fig. 4: with the feedback off, the perturbed arm returns to the cycle.

    The deviation from the unperturbed learned motion shrinks cycle after
    cycle once the first transient has passed (open-loop stability).
    """
    for result in (seed_result, model_result):
        dev = result.deviation.max(axis=1)
        assert np.all(np.diff(dev[1:]) < 0)
        assert dev[-1] < 0.25 * dev[0]


def test_rc_too_high_gains_diverge_and_the_best_input_is_kept(seed_cycle):
    """Seed 000 §3.4 warns the law is stable only for gains that are not too high.

    Five times Table 2 diverges; run_learning stops and keeps the best input,
    which here is that of the first cycle (the nominal model's input).
    """
    plant = ScaraPlant(seed_cycle)
    ff0 = plant.initial_feedforward()
    history = run_learning(plant, SeedRC(plant.dt, SeedRCGains(scale=5.0)), 30)
    assert not history.success
    assert len(history.trials) < 30
    rms = history.rms_error
    best = int(np.argmin(rms))
    np.testing.assert_array_equal(history.feedforward, history.trials[best].feedforward)
    assert rms[-1] > 10 * rms[best]
    np.testing.assert_array_equal(history.trials[0].feedforward, ff0)
