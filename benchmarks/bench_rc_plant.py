"""Speed of the simulated SCARA: 300 s of repetitive control (94 cycles of 3.2 s).

Target: at least 500× real time, i.e. 300 s of learning in ≤ 0.6 s.
The plant time is the best of 5 repeats. Baseline in the same run: the same
plant dynamics integrated by scipy's ``solve_ivp`` (RK45, rtol 1e-6) sample by
sample with the same zero-order-hold input; it is timed on 2 cycles and scaled
to 94.

Run: ``python benchmarks/bench_rc_plant.py``
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from repetita.cycles import seed_cycle
from repetita.plants.model_rc import ScaraPlant
from repetita.rc.seed_law import SeedRC

LEARNING_TIME = 300.0


def main() -> None:
    cycle = seed_cycle()
    plant = ScaraPlant(cycle)  # default mismatch and sensors
    n_cycles = int(np.ceil(LEARNING_TIME / cycle.period))
    ff = plant.initial_feedforward()
    plant.run(ff)  # warm-up: load the compiled library
    # Best of 5 repeats, as timeit does: the machine may be shared.
    times = []
    for _ in range(5):
        plant.reset()
        t0 = time.perf_counter()
        for k in range(n_cycles):
            plant.run(ff, k)
        times.append(time.perf_counter() - t0)
    t_plant = min(times)

    plant.reset()
    learner = SeedRC(plant.dt)
    t0 = time.perf_counter()
    u = ff
    for k in range(n_cycles):
        u = learner.update(plant.run(u, k))
    t_loop = time.perf_counter() - t0

    fn = plant.model.xdot
    x = plant.state
    n_base = 2
    t0 = time.perf_counter()
    for _ in range(n_base):
        for k in range(plant.N):
            uk = ff[k]
            sol = solve_ivp(
                lambda t, y, uk=uk: fn(y, uk).full().ravel(), (0, plant.dt), x, rtol=1e-6
            )
            x = sol.y[:, -1]
    t_base = (time.perf_counter() - t0) * n_cycles / n_base

    print(f"plant compiled to machine code: {plant.compiled}")
    print(f"{n_cycles} cycles = {n_cycles * cycle.period:.1f} s of arm time")
    print(
        f"plant only:         {t_plant:.3f} s  ({n_cycles * cycle.period / t_plant:.0f}x real time)"
    )
    print(
        f"plant + seed law:   {t_loop:.3f} s  ({n_cycles * cycle.period / t_loop:.0f}x real time)"
    )
    print(f"solve_ivp baseline: {t_base:.1f} s  (scaled from {n_base} cycles)")
    print(f"ratio baseline / plant: {t_base / t_plant:.0f}x")
    print(f"target 300 s in <= 0.6 s: {'met' if t_plant <= 0.6 else 'NOT met'}")


if __name__ == "__main__":
    main()
