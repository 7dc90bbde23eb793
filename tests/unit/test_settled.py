"""Convergence judged over a window (repetita.settled), on sequences whose verdict is known."""

import numpy as np
import pytest

from repetita.settled import judge_window


def test_a_flat_noisy_floor_is_converged():
    rng = np.random.default_rng(0)
    e = 0.5e-3 * (1 + 0.1 * rng.standard_normal(40))
    v = judge_window(e, target=1e-3)
    # Cycles 31–40: the median of a ±10 % floor is the floor, the max within 1.5x of it.
    assert v.converged and v.first == 31 and v.window == 10
    assert v.median == pytest.approx(0.5e-3, rel=0.1)


def test_a_decline_is_not_a_burst():
    # Halving every cycle: max/median over cycles 6–10 is 4, but the error only falls.
    e = 100.0 * 0.5 ** np.arange(10)
    v = judge_window(e)
    assert v.window == 5 and v.first == 6  # the second half of a 10-cycle run
    assert not v.bursting and not v.growing and v.converged


def test_the_seed_laws_spikes_are_a_burst():
    # The shape of the demo's seed-law run: quiet cycles and spikes up to 30 mm.
    e = np.r_[np.geomspace(0.1, 0.005, 30), [6, 29.96, 0.7, 8, 0.62, 5, 12, 0.9, 3, 8.08]] * 1e-3
    v = judge_window(e, target=1e-2, what="pick error", scale=1e3, unit="mm")
    # The median of the last ten is 5.5 mm; 29.96 mm is 5.4x that.
    assert v.bursting and not v.converged
    assert v.max == pytest.approx(29.96e-3) and v.median == pytest.approx(5.5e-3)
    assert "bursts" in v.reason and "30 mm" in v.reason  # three significant digits


def test_the_window_max_decides_within():
    e = np.r_[np.full(30, 0.5e-3), [0.5e-3] * 9 + [1.2e-3]]
    v = judge_window(e, target=1e-3)
    # The last value alone is above 1 mm: the max over the window is 1.2 mm.
    assert not v.within and not v.converged and "above the target" in v.reason


def test_growth_is_not_converged():
    # 1 → 2 over 20 cycles: over cycles 11–20 the line rises 0.47, 27 % of the median
    # 1.76, below the 50 % of growth_tol.
    assert not judge_window(np.linspace(1.0, 2.0, 20)).growing
    # 20 % more every cycle: over the last ten the line rises 1.8x the median.
    e = 1.2 ** np.arange(20)
    v = judge_window(e)
    assert v.growing and not v.converged and "grows" in v.reason
    # The slope against scipy's regression (a second implementation), to round-off.
    from scipy.stats import linregress

    fit = linregress(np.arange(10), e[10:])
    assert v.growth == pytest.approx(fit.slope * 9 / np.median(e[10:]), rel=1e-12)


def test_a_non_finite_value_is_never_converged():
    v = judge_window([1.0, 0.5, np.nan, 0.1])
    assert not v.converged and "not finite" in v.reason


def test_bad_arguments():
    with pytest.raises(ValueError, match="window"):
        judge_window([1.0], window=0)
    with pytest.raises(ValueError, match="no errors"):
        judge_window([])


def test_a_floor_far_below_its_target_does_not_grow_by_its_jitter():
    """Growth is measured against a tenth of the target where the floor is lower."""
    # A floor at 5e-4 whose last ten values climb by 60 % of it (the size of the wander
    # measured over 200 ILC trials with quantised encoders), against the target 0.1.
    e = np.r_[np.full(20, 5e-4), 5e-4 * np.linspace(0.8, 1.4, 10)]
    assert judge_window(e).growing  # on its own scale it rises by 0.63 of its median
    v = judge_window(e, target=0.1)
    assert not v.growing and v.converged
    assert v.growth == pytest.approx(v.trend * 9 / 0.01, rel=1e-12)
    # A divergence from a tenth of the target is still caught within one window.
    e = np.r_[np.full(20, 0.01), 0.01 * 1.1 ** np.arange(10)]
    assert judge_window(e, target=0.1).growing


def test_a_run_that_ends_worse_than_it_started_is_never_converged():
    """Whatever the target: 0.05 mm at cycle 1, then 1.28 m (a 1000 kg payload on the
    SCARA's MuJoCo plant did this), judged against a target of 10 m."""
    e = np.r_[5e-5, np.geomspace(1e-3, 1.279, 9), np.full(10, 1.279)]
    v = judge_window(e, target=10.0, what="pick/place error", scale=1e3, unit="mm")
    assert v.within and not v.growing  # the target alone would call it converged
    assert v.worse and not v.converged
    assert "ends worse than it started" in v.reason and "0.05 mm in cycle 1" in v.reason
    assert v.to_dict("m")["worse_than_start"] is True
    # A run that starts within a tenth of its target is not judged on the jitter below it.
    e = np.r_[1e-6, np.full(19, 2e-5)]
    assert not judge_window(e, target=1e-3).worse
    # Without a target: any median above the start.
    assert judge_window([1.0, 2.0, 2.0, 2.0]).worse
