"""Seed 002, §3.2 and §4: α̂ (eq. 27) designed from the linearised loop W(s) (eq. 26).

On example 1 (eq. 31, Fig. 6) and example 2 (eq. 32, Fig. 14), with the arm and
gains of eqs. 28-29 and T_c = 0.025 s, the learner of eq. 19 runs with filters
designed by ``filter_design.design_for_plant`` (the "deluca-designed" method)
instead of the numbers of eq. 30. The figures asserted are those measured
(docs/ilc.md, "Designing α̂ from W(s)"); the seed-data target of Fig. 6 stays a
strict expected failure in test_ilc_deluca_examples.py.
"""

import numpy as np
import pytest

from repetita.ilc.convergence import convergence_analysis
from repetita.ilc.filter_design import design_for_plant
from repetita.ilc.loop import linearised_loop
from repetita.ilc.run import run_ilc
from repetita.models import deluca3r
from repetita.paths import circle_path, parabola_path, straight_path
from repetita.plants.model_ilc import RedundantArmPlant


def _runs(path):
    plant = RedundantArmPlant(deluca3r(), path)
    design = design_for_plant(plant)
    designed = run_ilc(plant, "deluca-designed", 10, learner=design.learner())
    seed = run_ilc(plant, "deluca", 10)
    return plant, design, designed, seed


@pytest.fixture(scope="module")
def example1():
    return _runs(straight_path())


@pytest.fixture(scope="module")
def example2():
    return _runs(parabola_path())


@pytest.fixture(params=["example1", "example2"])
def runs(request):
    return request.getfixturevalue(request.param)


def test_designed_filters_satisfy_condition10_on_the_seed_arm(runs):
    # Condition (10) up to Nyquist at q0 by the independent convergence_analysis,
    # on the diagonal and on the full 2×2 W(jω) (the seed designs on the diagonal).
    plant, design, _, _ = runs
    loop = linearised_loop(plant.arm, plant.gains, plant.q0, plant.phi_ref[0])
    ca = convergence_analysis(loop, design.learner(), plant.dt)
    assert design.success and ca.success


def test_designed_filters_learn_faster_than_eq30(runs):
    # Trial 10 / trial 1 against eq. 30 in the same run (0.070 and 0.138): at least
    # 5× lower. Measured 0.0009 (ex. 1, 78× lower) and 0.0013 (ex. 2, 106× lower).
    _, _, designed, seed = runs
    assert designed.success
    assert designed.final_over_initial < seed.final_over_initial / 5


def test_simulated_rate_matches_the_designed_contraction(runs):
    # The per-trial factor of the first four updates (geometric mean of RMS ratios,
    # trials 1→5, before the eq. 11 floor) against the worst designed factor in the
    # band (diagonal, worst over the loops along the path). The design is a frozen-
    # configuration linear analysis and a worst case over frequency, so agreement
    # within a factor 1.5 either way is what to expect (measured 0.74 and 0.78: the
    # simulated rate is better than the worst case the design bounds).
    _, design, designed, _ = runs
    rms = designed.rms_error
    simulated = (rms[4] / rms[0]) ** (1 / 4)
    predicted = design.band_contraction.max()
    assert 1 / 1.5 < simulated / predicted < 1.5


def test_fig6_two_orders_of_magnitude_with_designed_filters(example1):
    # Example 1: the designed filters reach the seed's two orders of magnitude
    # (Fig. 6) within 10 trials (measured 0.0009, first below 1/100 at trial 5).
    # The run goes through make_learner("deluca-designed"), which must give the
    # design of the fixture (the design is deterministic).
    plant, design, _, _ = example1
    res = run_ilc(plant, "deluca-designed", 10)
    assert res.learner.alpha == design.alpha
    assert res.final_over_initial <= 0.01
    assert np.all(np.diff(res.rms_error[:5]) < 0)


def test_fig14_two_orders_of_magnitude_with_designed_filters(example2):
    # Example 2 (Figs. 14–16): measured 0.0013 of trial 1 at trial 10, first below
    # 1/100 at trial 7. With eq. 27's W(1) memory filters instead of the flat WCAM
    # the same design stops at 0.0149 (benchmarks/bench_ilc.py designed).
    _, _, designed, _ = example2
    assert designed.final_over_initial <= 0.01
    assert designed.rms_error[6] / designed.rms_error[0] <= 0.01


def test_flat_memory_filter_lowers_the_floor_of_eq11():
    """Eq. 11: the limit error scales with 1 − Fβ̂; the flat WCAM makes it O(ω⁴).

    Same path (example 2), same design procedure, only β̂ = F changed: W(1)
    (eq. 27) against wcam_flat(2). Measured at trial 10: 0.0149 and 0.0013.
    """
    from repetita.ilc.filters import wcam_order1

    plant = RedundantArmPlant(deluca3r(), parabola_path())
    w1 = run_ilc(plant, "deluca", 10, learner=design_for_plant(plant, beta=wcam_order1()).learner())
    flat = run_ilc(plant, "deluca-designed", 10)
    # A factor 5 between 0.0149 and 0.0013 leaves room for either to move by 2×.
    assert flat.final_over_initial < w1.final_over_initial / 5


@pytest.mark.xfail(
    strict=True,
    reason="circle (1 s, not in the seed) with designed filters: 0.070 of trial 1 after 10 "
    "trials; the error first grows to 1.6× trial 1 (trials 3-5), then falls below 1/100 at "
    "trial 13 (0.0016 at trial 19); norm-optimal ILC needs 6 trials",
)
def test_circle_two_orders_of_magnitude_with_designed_filters():
    plant = RedundantArmPlant(deluca3r(), circle_path())
    res = run_ilc(plant, "deluca-designed", 10)
    assert res.final_over_initial <= 0.01


def test_circle_with_designed_filters_within_20_trials():
    # Measured: first below 1/100 at trial 13, 0.0016 at trial 19; stays there.
    plant = RedundantArmPlant(deluca3r(), circle_path())
    res = run_ilc(plant, "deluca-designed", 20)
    rms = res.rms_error / res.rms_error[0]
    assert res.success
    assert np.all(rms[15:] <= 0.01)
