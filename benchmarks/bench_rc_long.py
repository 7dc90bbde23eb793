"""Learning that stays converged: both repetitive-control laws for 200 cycles on three plants.

The demo's cycle (the default task designed within |u| ≤ 5 V) learned with each law on

* ``default``: the documented default plant (mismatch, extra joint-2 stiffness, encoders);
* ``no-stiffness``: the same without the extra stiffness (``extra_stiffness = [0, 0]``);
* ``noisy``: the default plant with white noise of 1e-4 rad (0.07 mm at the 0.7 m reach)
  on the joint angles before the encoder's quantisation.

Per run it prints the window figures of cycles 31–40 and 191–200 (median, max, trend,
burst), the max |u| per motor against the 5 V bound, and the verdict. Baseline in the same
run: the seed law as published (seed 000 eqs. 13–20, Table 2), next to the model law; with
``--seed-filter`` the seed law runs once more with the option of docs/repetitive.md.

Run: ``python benchmarks/bench_rc_long.py [--cycles 200] [--plants default,no-stiffness,noisy]``
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from repetita.design import default_task
from repetita.design.run import design
from repetita.plants.rc_params import ScaraPlantParams
from repetita.rc.run import run_repetitive
from repetita.settled import judge_window


def plants() -> dict[str, ScaraPlantParams]:
    """The three plants of the long runs."""
    base = ScaraPlantParams()
    return {
        "default": base,
        "no-stiffness": dataclasses.replace(base, extra_stiffness=(0.0, 0.0)),
        "noisy": dataclasses.replace(
            base, sensor=dataclasses.replace(base.sensor, position_noise=1e-4)
        ),
    }


def _window(worst: np.ndarray, last: int, tol: float) -> str:
    v = judge_window(worst[:last], window=10, target=tol)
    return (
        f"cycles {v.first}-{v.first + v.window - 1}: median {1e3 * v.median:7.3f} mm, "
        f"max {1e3 * v.max:7.3f} mm, trend {1e3 * v.trend:+.3f} mm/cycle, "
        f"{'burst' if v.bursting else 'no burst'}, {'growing' if v.growing else 'not growing'}"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycles", type=int, default=200)
    ap.add_argument("--plants", default="default,no-stiffness,noisy")
    ap.add_argument("--laws", default="seed,model")
    args = ap.parse_args()
    t0 = time.perf_counter()
    res = design(default_task())
    cycle = res.cycle
    took = time.perf_counter() - t0
    print(f"designed cycle: {res.message} ({took:.1f} s); bound {cycle.input_bound}")
    for name in args.plants.split(","):
        params = plants()[name]
        for law in args.laws.split(","):
            t0 = time.perf_counter()
            r = run_repetitive(
                cycle, law=law, plant_params=params, cycles=args.cycles, open_loop_cycles=1
            )
            wall = time.perf_counter() - t0
            worst = np.maximum(r.pick_error, r.place_error)
            n = len(worst)
            print(f"== {name}, {law} law, {n} cycles, {wall:.0f} s wall")
            for last in sorted({min(40, n), n}):
                print("  " + _window(worst, last, r.recover_tol))
            peak = " / ".join(f"{v:.3f}" for v in r.max_abs_input_learning)
            print(f"  max |u| over all cycles {peak} V (bound {cycle.input_bound})")
            print(f"  success {r.success}: {r.message}")


if __name__ == "__main__":
    main()
