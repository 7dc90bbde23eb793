"""The recommended ILC laws stay converged over a long run (issue 20, item 3).

A law that contracts in its first trials can still drift or burst later, when a slow
mode of the learning map or the round-off of its update builds up. docs/ilc.md,
"Over 200 trials", runs each law for 200 trials on three plants
(``benchmarks/bench_ilc_long.py``); this keeps the smallest case that can show it: the
two recommended laws on the nominal 3R arm and example 1 for 60 trials, with every
window of 10 trials judged, not only the last one.
"""

import numpy as np
import pytest

from repetita.ilc.run import run_ilc
from repetita.models import deluca3r
from repetita.paths import example_path
from repetita.plants.factory import make_ilc_plant
from repetita.settled import judge_window

TRIALS = 60
WINDOW = 10


@pytest.mark.parametrize("law", ["norm-optimal", "deluca-designed"])
def test_recommended_law_stays_converged_over_60_trials(law):
    # Measured (2 cores): norm-optimal 3.0 s, window of trials 51-60 median 2.52e-4, max
    # 2.67e-4 of trial 1's RMS error, still falling (growth -0.11); deluca-designed 6.0 s,
    # flat at 7.29e-4. The 200-trial runs of the benchmark end at 9.3e-5 and 7.3e-4.
    res = run_ilc(make_ilc_plant(deluca3r(), example_path("straight")), law, TRIALS)
    ratio = res.rms_error / res.rms_error[0]
    assert res.rms_error.size == TRIALS and res.success, res.message
    v = res.verdict
    assert v.first == TRIALS - WINDOW + 1 and v.converged, v.reason
    # The seed's own target (Fig. 6: two orders of magnitude), held by the whole window.
    assert v.max <= 0.01
    # Every window from trials 11-20 on: no burst and no growth anywhere in the run, not
    # only at its end, so a burst that came and went would fail here.
    windows = [judge_window(ratio[:k], window=WINDOW) for k in range(2 * WINDOW, TRIALS + 1)]
    assert not any(w.bursting or w.growing for w in windows)
    # Staying converged: the last window is no worse than the first full one (trials 11-20).
    assert v.max <= windows[0].max
    assert np.all(np.isfinite(ratio))
