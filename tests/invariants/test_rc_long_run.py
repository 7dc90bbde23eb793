"""The model law stays converged within the input bound over a window: the smallest case."""

import numpy as np


def test_the_model_law_stays_converged_within_5_v_without_the_extra_stiffness():
    """The smallest case of the long runs: the demo's designed cycle (within 5 V), the
    plant without its extra stiffness (on which the seed law does not settle), 30 cycles.

    Measured: within 1 mm from cycle 7, cycles 21–30 median 0.050 mm, max 0.079 mm,
    trend −4.4e-6 m per cycle; the input at 5.000 V, the bound, never beyond it.
    benchmarks/bench_rc_long.py runs 200 cycles on this plant and two others
    (docs/repetitive.md). The window judges the run: within 1 mm, no burst, no growth.
    """
    import dataclasses

    from repetita.design import default_task
    from repetita.design.optimize import optimize_cycle
    from repetita.plants.rc_params import ScaraPlantParams
    from repetita.rc.run import run_repetitive

    cycle = optimize_cycle(default_task()).cycle
    plant = dataclasses.replace(ScaraPlantParams(), extra_stiffness=(0.0, 0.0))
    res = run_repetitive(cycle, law="model", plant_params=plant, cycles=30, open_loop_cycles=1)
    v = res.verdict
    assert (v.first, v.window) == (21, 10)
    assert v.converged and not v.bursting and not v.growing and v.max <= 1e-3
    # The bound the design kept to, kept by learning at every sample of every cycle
    # (the bounded QP's solution, to Clarabel's tolerance).
    assert tuple(res.input_bound) == (5.0, 5.0)
    assert np.all(res.max_abs_input_learning <= 5.0 + 1e-9)
