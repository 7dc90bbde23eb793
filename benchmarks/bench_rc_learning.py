"""Learning targets on the default plant, both laws, same noise.

Prints the pick and place errors per cycle, the settled open-loop error of
the learned input and the open-loop recovery from the perturbed start.
Baseline in the same run: the seed law (eqs. 13-20, Table 2).

Run: ``python benchmarks/bench_rc_learning.py``
"""

from __future__ import annotations

import time

import numpy as np

from repetita.cycles import seed_cycle
from repetita.rc.run import run_repetitive
from repetita.recovery import cycles_to_recover


def _first(errors: np.ndarray, limit: float):
    """The 1-based cycle from which ``errors`` stay within ``limit``, or None."""
    k = cycles_to_recover(errors, limit)
    return None if k is None else k + 1


def main() -> None:
    cycle = seed_cycle()
    for law, n in (("seed", 40), ("model", 20)):
        t0 = time.perf_counter()
        r = run_repetitive(cycle, law=law, cycles=n, open_loop_cycles=8)
        dt = time.perf_counter() - t0
        worst = np.maximum(r.pick_error, r.place_error)
        print(f"== {law} law, {n} cycles ({dt:.1f} s wall) : {r.message}")
        print("cycle  pick[mm]  place[mm]")
        for k in range(n):
            print(f"{k + 1:5d}  {1e3 * r.pick_error[k]:8.2f}  {1e3 * r.place_error[k]:9.2f}")
        print(
            f"cycle 10: pick {1e3 * r.pick_error[9]:.2f} mm, place {1e3 * r.place_error[9]:.2f} mm"
        )
        print(f"first cycle from which both stay <= 1 mm: {_first(worst, 1e-3)}")
        print(
            f"first cycle from which pick <= 1 cm and place <= 2.5 cm: "
            f"{_first(np.maximum(r.pick_error / 0.01, r.place_error / 0.025), 1.0)}"
        )
        print(
            f"settled open-loop error of the learned input: pick {1e3 * r.steady_error[0]:.2f} mm, "
            f"place {1e3 * r.steady_error[1]:.2f} mm"
        )
        print("open loop from the perturbed start, deviation from the learned motion [mm]:")
        print(np.round(1e3 * r.deviation.max(axis=1), 3))
        print(f"cycles to recover within 1 mm: {r.cycles_to_recover}")
        print(
            f"predicted on the {r.prediction_model} model (largest multiplier "
            f"{r.predicted.spectral_radius:.3f}): {r.predicted.cycles_to_recover}; deviation [mm]:"
        )
        print(np.round(1e3 * r.predicted.deviation.max(axis=1), 3))
        print(
            f"largest start at rest within 1 mm from cycle {r.radius.cycles} on: "
            f"{1e3 * r.radius.radius:.2f} mm at the gripper, {1e3 * r.radius.joint_radius:.2f} mrad"
        )


if __name__ == "__main__":
    main()
