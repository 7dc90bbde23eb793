"""Seed 002 example 1: Cartesian ILC of a straight line on the 3R arm.

De Luca & Mataloni (seed 002): the planar 3R arm follows the straight line of
eq. 31, (0.5, 0) to (0.1, 0.4) m in 1 s, under the Cartesian feedback of
eq. 18. The task-space feedforward is learned over the trials twice: with the
learning law of eq. 19 (data of eq. 30) and, for comparison, with
norm-optimal ILC on the lifted linearisation of the same closed loop.

Usage::

    python examples/redundant_ilc.py [TRIALS]

Prints the RMS path error of every trial for both laws. Runs in a few seconds.
"""

from __future__ import annotations

import sys

from repetita.ilc.run import run_ilc
from repetita.models import deluca3r
from repetita.paths import straight_path
from repetita.plants.model_ilc import RedundantArmPlant


def main(argv: list[str]) -> int:
    trials = int(argv[1]) if len(argv) > 1 else 10
    plant = RedundantArmPlant(deluca3r(), straight_path())
    results = {method: run_ilc(plant, method, trials) for method in ("deluca", "norm-optimal")}
    print(f"path: {plant.path.name}, {plant.t.size} samples, T_c = {plant.dt:g} s")
    print(f"{'trial':>5} " + " ".join(f"{m + ' rms [m]':>20}" for m in results))
    for k in range(trials):
        row = []
        for res in results.values():
            row.append(f"{res.rms_error[k]:20.4e}" if k < res.rms_error.size else " " * 20)
        print(f"{k + 1:>5} " + " ".join(row))
    for method, res in results.items():
        print(f"{method}: trial {res.rms_error.size} / trial 1 = {res.final_over_initial:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
