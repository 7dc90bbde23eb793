"""Seed 000 end to end: design a cycle, certify it, learn it on the plant.

Wolfslag et al. (seed 000): the SCARA pick-and-place task of §4 is designed
for open-loop stability (§3.3), its robustness is certified and audited
(§2.3), and the open-loop input is learned by repetitive control on the
simulated arm with model mismatch and sensors (§4.2), then run with the
feedback off from a perturbed start (Fig. 4).

Usage::

    python examples/seed000_pipeline.py [OUTDIR]

Plots go to ``OUTDIR`` (default: a new temporary folder). Runs in about 10 s.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from repetita.design import default_task, design
from repetita.io import save_figure
from repetita.rc.run import run_repetitive
from repetita.robust import certify


def main(argv: list[str]) -> int:
    outdir = Path(argv[1]) if len(argv) > 1 else Path(tempfile.mkdtemp(prefix="repetita-"))
    outdir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    # 1. Design (§3.3): minimise the spectral radius of the monodromy matrix.
    task = default_task()
    result = design(task)
    if not result.success:
        print(f"design failed: {result.message}")
        return 1
    print(f"design: spectral radius = {result.spectral_radius:.4f} ({result.parametrization})")
    print(f"design: max |u| = {', '.join(f'{v:.3f}' for v in result.max_abs_input)}")

    # 2. Certificate and audit (§2.3): how much model error the cycle tolerates.
    rob = certify(result.cycle, task.uncertainty, "optimized", run_audit=True)
    print(f"certify: eps_x = {rob.eps_x:.4f} (method {rob.method})")
    eu = rob.audit.eps_unstable
    found = f"{eu:.4f}" if eu is not None else f"none up to {rob.audit.eps_max:g}"
    print(f"certify: audit eps_unstable = {found}, sound = {rob.sound}")

    # 3. Repetitive control on the simulated arm, then open loop (§4.2, Fig. 4).
    rc = run_repetitive(result.cycle, law="model", cycles=40, open_loop_cycles=10)
    pick, place, steady = rc.pick_error, rc.place_error, rc.steady_error
    print(f"learning: pick error first/last = {pick[0]:.4g} / {pick[-1]:.4g} m")
    print(f"learning: place error first/last = {place[0]:.4g} / {place[-1]:.4g} m")
    print(f"open loop: steady pick/place error = {steady[0]:.4g} / {steady[1]:.4g} m")
    print(f"open loop: cycles to recover = {rc.cycles_to_recover}")

    for name, fig in (
        ("design_joints", result.plot()),
        ("multipliers", result.floquet.plot()),
        ("eps_bar", rob.plot()),
        ("rc_errors", rc.plot()),
    ):
        save_figure(fig, outdir / f"{name}.png")
    print(f"plots: {outdir}")
    print(f"elapsed: {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
