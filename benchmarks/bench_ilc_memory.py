"""Peak memory of Cartesian ILC against the length of the path (issue 23).

Run: ``python benchmarks/bench_ilc_memory.py`` (a few minutes on 2 cores), or
``python benchmarks/bench_ilc_memory.py quick`` for the 3R rows only (``panda``: the
Panda rows only). Every row is
one ``repetita learn ilc --path P.csv --trials 2`` command in its own process,
its peak resident set size read in that process by ``resource.getrusage``
(``ru_maxrss``). The paths repeat a path of the project end to end, at the
default sample time of 25 ms:

* the 3R arm of seed 002 (``deluca3r``): the 1 s circle of radius 0.2 m, repeated
  to 10, 20 and 100 s, with the default law (eq. 19) and with norm-optimal ILC;
* the Panda (``data/robots/panda.toml``): the 2 s tilted circle ``circle3d``,
  repeated to 60 s, with both laws.

The same run compares the norm-optimal law in the dense form it replaced
(``NormOptimalLearner(-plant.lifted_jacobian())``: G, GᵀG and its Cholesky
factor, (dN)² numbers each) with the state-space form (``lifted_trial_map``, a
Riccati sweep) on the 10 s and 20 s 3R paths, in-process in a child each, and
prints the ratio and the largest difference of their first update. A child that
only imports repetita gives the baseline that every figure includes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PANDA = ROOT / "src" / "repetita" / "data" / "robots" / "panda.toml"
DT = 0.025


def _repeated_csv(path, duration: float, out: Path) -> Path:
    """``path`` repeated end to end for ``duration`` s, sampled every 25 ms, as a CSV."""
    t = np.arange(round(duration / DT) + 1) * DT
    p = path.position(np.mod(t, path.duration))
    p[-1] = path.position([path.duration])[0] if duration % path.duration == 0 else p[-1]
    cols = "t,x,y" if p.shape[1] == 2 else "t,x,y,z"
    np.savetxt(out, np.column_stack([t, p]), delimiter=",", header=cols, comments="")
    return out


def _run(cmd: list[str]) -> tuple[float, str, list[str]]:
    """(wall time in s, stdout, last stderr line) of one command."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    return time.perf_counter() - t0, res.stdout, res.stderr.strip().splitlines()[-1:]


def _measure(argv: list[str]) -> dict:
    """Run ``argv`` in a fresh interpreter that reports its own peak RSS."""
    code = (
        "import resource, runpy, sys, json\n"
        "sys.argv = sys.argv[1:]\n"
        "status = 0\n"
        "try:\n"
        "    runpy.run_module(sys.argv[0], run_name='__main__')\n"
        "except SystemExit as exc:\n"
        "    status = exc.code or 0\n"
        "rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "print(json.dumps({'rss_mb': rss / 1024, 'status': status}), file=sys.stderr)\n"
    )
    wall, out, err = _run([sys.executable, "-c", code, *argv])
    info = json.loads(err[0]) if err and err[0].startswith("{") else {"rss_mb": float("nan")}
    return info | {"wall_s": wall, "stdout": out}


def _cli(path_csv: Path, method: str, model: str | None = None) -> dict:
    argv = ["repetita", "learn", "ilc", "--path", str(path_csv), "--method", method]
    argv += ["--trials", "2", "--json"] + (["--model", model] if model else [])
    res = _measure(argv)
    try:
        summary = json.loads(res["stdout"])
        res["rms_mm"] = [1e3 * v for v in summary["rms_error_m"]]
    except (ValueError, KeyError):
        res["rms_mm"] = []
    return res


_DENSE_CHILD = """
import json, resource, sys, numpy as np
from repetita.models.loader import load_arm
from repetita.paths import csv_path
from repetita.plants.cartesian import default_gains
from repetita.plants.factory import make_ilc_plant
from repetita.ilc.laws import NormOptimalLearner
from repetita.ilc.lifted import lifted_trial_map
arm = load_arm("deluca3r")
plant = make_ilc_plant(arm, csv_path(sys.argv[1]), default_gains(arm), None, None)
trial = plant.run(plant.initial_feedforward())
G = -plant.lifted_jacobian() if sys.argv[2] == "dense" else lifted_trial_map(plant)
law = NormOptimalLearner(G, weight=1.0, effort=1e-8)
dv = law.update(trial)
np.save(sys.argv[3], dv)
print(json.dumps({"rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def _dense_against_state_space(path_csv: Path, tmp: Path) -> tuple[dict, dict, float]:
    rows = {}
    for form in ("dense", "state-space"):
        out = tmp / f"dv_{form}.npy"
        t0 = time.perf_counter()
        res = subprocess.run(
            [sys.executable, "-c", _DENSE_CHILD, str(path_csv), form, str(out)],
            capture_output=True,
            text=True,
            check=True,
        )
        rows[form] = json.loads(res.stdout) | {"wall_s": time.perf_counter() - t0}
    a, b = (np.load(tmp / f"dv_{f}.npy") for f in ("dense", "state-space"))
    return rows["dense"], rows["state-space"], float(np.abs(a - b).max() / np.abs(a).max())


def main(which: str = "all") -> None:
    from repetita.paths import circle3d_path, circle_path

    tmp = Path(tempfile.mkdtemp(prefix="bench_ilc_memory_"))
    base = _measure(["repetita", "--version"])
    print(f"baseline (the same child running repetita --version): {base['rss_mb']:.0f} MB")
    print(f"load average (1 min): {os.getloadavg()[0]:.1f}")
    print()
    print("| arm | path | samples | law | peak RSS (MB) | wall (s) | RMS trial 1, 2 (mm) |")
    print("|---|---|---|---|---|---|---|")
    cases = [("deluca3r", None, circle_path(), T) for T in (10, 20, 100)] * (which != "panda")
    if which != "quick":
        cases.append(("panda", str(PANDA), circle3d_path(), 60))
    for name, model, base_path, T in cases:
        csv = _repeated_csv(base_path, T, tmp / f"{name}_{T}s.csv")
        for method in ("deluca", "norm-optimal"):
            r = _cli(csv, method, model)
            rms = ", ".join(f"{v:.3g}" for v in r["rms_mm"]) or f"exit {r.get('status')}"
            print(
                f"| {name} | {base_path.name} × {T / base_path.duration:g} ({T} s) | "
                f"{round(T / DT) + 1} | {method} | {r['rss_mb']:.0f} | {r['wall_s']:.1f} | {rms} |"
            )
    print()
    print("norm-optimal law, dense form against state-space form (first update, 3R arm):")
    print("| path | dense (MB) | state-space (MB) | dense / state-space | max |Δv| / max |v| |")
    print("|---|---|---|---|---|")
    for T in (10, 20) if which != "panda" else ():
        csv = _repeated_csv(circle_path(), T, tmp / f"deluca3r_{T}s.csv")
        dense, ss, diff = _dense_against_state_space(csv, tmp)
        print(
            f"| circle × {T} ({T} s) | {dense['rss_mb']:.0f} | {ss['rss_mb']:.0f} | "
            f"{dense['rss_mb'] / ss['rss_mb']:.2f} | {diff:.1e} |"
        )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "all")
