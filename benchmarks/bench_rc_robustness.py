"""Robustness of both laws to the plant: the corners of seed 000's uncertainty box
(±0.3 Nm/rad on joint 1, 0…+1.0 Nm/rad on joint 2), the flexible link, a
coarser encoder and a longer delay. Baseline in the same run: the seed law.

Prints, per plant and law, the pick/place error at cycle 10 and 40 and the
first cycle from which both stay within 1 mm.

Run: ``python benchmarks/bench_rc_robustness.py``
"""

from __future__ import annotations

import dataclasses

import numpy as np

from repetita.cycles import seed_cycle
from repetita.plants.rc_params import FlexibleLink, ScaraPlantParams
from repetita.plants.sensors import SensorParams
from repetita.rc.run import run_repetitive
from repetita.recovery import cycles_to_recover


def _first(errors: np.ndarray, limit: float):
    """The 1-based cycle from which ``errors`` stay within ``limit``, or None."""
    k = cycles_to_recover(errors, limit)
    return None if k is None else k + 1


def _at(r, k: int) -> str:
    if k >= len(r.pick_error):
        return "stopped"
    return f"{1e3 * r.pick_error[k]:.2f}/{1e3 * r.place_error[k]:.2f}"


def plants() -> dict[str, ScaraPlantParams]:
    d = ScaraPlantParams()
    out = {"default": d}
    for k1 in (-0.3, 0.3):
        for k2 in (0.0, 1.0):
            out[f"stiffness ({k1:+.1f}, {k2:+.1f})"] = dataclasses.replace(
                d, extra_stiffness=(k1, k2)
            )
    out["flexible link 15 Hz"] = dataclasses.replace(d, flexible=FlexibleLink(), substeps=4)
    out["1000 counts, 3-sample delay"] = dataclasses.replace(
        d, sensor=SensorParams(counts_per_rev=1000, delay=3)
    )
    out["position noise 1e-4 rad"] = dataclasses.replace(
        d, sensor=SensorParams(position_noise=1e-4)
    )
    return out


def main() -> None:
    cycle = seed_cycle()
    print(
        f"{'plant':32s} {'law':5s} {'c10 pick/place mm':>18s} {'c40 pick/place mm':>18s} "
        f"{'<=1mm from':>10s}  status"
    )
    for name, params in plants().items():
        for law in ("seed", "model"):
            r = run_repetitive(cycle, law=law, plant_params=params, cycles=40, open_loop_cycles=1)
            worst = np.maximum(r.pick_error, r.place_error)
            c10 = _at(r, 9)
            c40 = _at(r, 39)
            first = _first(worst, 1e-3) if r.success else None
            print(f"{name:32s} {law:5s} {c10:>18s} {c40:>18s} {first!s:>10s}  {r.history.message}")


if __name__ == "__main__":
    main()
