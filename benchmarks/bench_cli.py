"""Start-up and whole-process speed of the command line, each beside a plain baseline.

Run: ``PYTHONPATH=$PWD/src python benchmarks/bench_cli.py [--runs 7] [--json]``

Every command runs as a whole process (``python -m repetita ...``) next to its
baseline, interleaved run by run, so that both see the same load on a shared
machine; the table gives the medians and their ratio:

* ``repetita floquet CYCLE.csv --json`` against
  ``python -c "import numpy, scipy.linalg, casadi"`` (target ratio ≤ 1.3);
* ``repetita --help`` against ``python -c "import numpy"`` (target ≤ 0.7);
* ``repetita optimize --no-plots --json`` on the default task (target: ≤ 1.5 s
  of wall time), beside the numerics import baseline;
* ``repetita learn rc --law model --cycles 40 --no-plots --json``: 128 s of
  simulated motion (40 cycles of 3.2 s), target ≥ 300× real time, beside the
  same baseline.

Then the same learning in this process, ``run_repetitive`` with its set-up
(the plant, the learner and its lifted cycle map built every call): simulated
seconds over wall seconds, target ≥ 1000×. Every process, and this one, run
with the single-thread BLAS that ``repetita.cli`` sets.

The one thing kept between calls and processes is the on-disk cache of
compiled CasADi functions (:mod:`repetita.models.compiled`; the plant's cycle
is compiled C). The rows above run with the cache warm, as any second use of
the command does. The cold figures run with ``REPETITA_CACHE`` pointing at an
empty folder: one whole process (``learn rc, cold cache``) and the first
in-process call, each of which compiles the plant.
"""

from __future__ import annotations

import os

# As repetita.cli does, before numpy is imported here (in-process measure).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

#: Learning cycles of the RC rows, and the seed cycle's period (s).
RC_CYCLES = 40
PERIOD = 3.2
RC_FLAGS = ("--no-plots", "--json")


def _env() -> dict:
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    src = str(Path(__file__).resolve().parents[1] / "src")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _cpu_children() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _wall(argv, env, cwd) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of one whole process."""
    c0, t0 = _cpu_children(), time.perf_counter()
    proc = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True)
    dt, cpu = time.perf_counter() - t0, _cpu_children() - c0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}):\n{proc.stderr}")
    return dt, cpu


def _pair(cmd, base, runs, env, cwd):
    """Median (wall, CPU) of ``cmd`` and of ``base``, run alternately after one warm-up each."""
    _wall(cmd, env, cwd)
    _wall(base, env, cwd)
    a, b = [], []
    for _ in range(runs):
        a.append(_wall(cmd, env, cwd))
        b.append(_wall(base, env, cwd))
    med = [statistics.median(col) for col in (*zip(*a), *zip(*b))]
    return med[0], med[1], med[2], med[3]


def _in_process(runs: int, cold_cache: str) -> tuple[float, float, float]:
    """First and median wall time, and median CPU time, of ``run_repetitive`` (model law,
    set-up included); the first call starts from the empty compile cache ``cold_cache``."""
    from repetita.cycles import seed_cycle
    from repetita.rc.run import run_repetitive

    os.environ["REPETITA_CACHE"] = cold_cache
    times, cpu = [], []
    for _ in range(runs + 1):
        c0, t0 = time.process_time(), time.perf_counter()
        run_repetitive(seed_cycle(), law="model", cycles=RC_CYCLES)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return times[0], statistics.median(times[1:]), statistics.median(cpu[1:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7, help="runs of each command (default 7)")
    ap.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    args = ap.parse_args()
    runs = max(args.runs, 1)
    env = _env()
    py = sys.executable
    rep = [py, "-m", "repetita"]
    numerics = [py, "-c", "import numpy, scipy.linalg, casadi"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cycle_csv = Path(tmp) / "cycle.csv"
        subprocess.run(
            [
                py,
                "-c",
                "import sys; from repetita.cycles import seed_cycle; "
                "from repetita.formats import write_cycle_csv; "
                "write_cycle_csv(sys.argv[1], seed_cycle())",
                str(cycle_csv),
            ],
            env=env,
            check=True,
        )
        cases = [
            ("floquet --json", [*rep, "floquet", str(cycle_csv), "--json"], numerics),
            ("--help", [*rep, "--help"], [py, "-c", "import numpy"]),
            (
                "optimize --no-plots --json",
                [*rep, "optimize", "--no-plots", "--json", "-o", str(Path(tmp) / "opt.csv")],
                numerics,
            ),
            (
                "learn rc (model, 40 cycles)",
                [*rep, "learn", "rc", "--law", "model", "--cycles", str(RC_CYCLES), *RC_FLAGS],
                numerics,
            ),
        ]
        cold_env = dict(env, REPETITA_CACHE=str(Path(tmp) / "cold-process"))
        rc_cmd = cases[-1][1]
        t_cold, cpu_cold = _wall(rc_cmd, cold_env, tmp)
        for name, cmd, base in cases:
            t_cmd, cpu_cmd, t_base, cpu_base = _pair(cmd, base, runs, env, tmp)
            rows.append(
                {
                    "command": name,
                    "median_s": t_cmd,
                    "cpu_s": cpu_cmd,
                    "baseline": base[-1] if base[1] == "-c" else " ".join(base),
                    "baseline_median_s": t_base,
                    "baseline_cpu_s": cpu_base,
                    "ratio": t_cmd / t_base,
                    "ratio_cpu": cpu_cmd / cpu_base,
                }
            )
        first, median, cpu = _in_process(runs, str(Path(tmp) / "cold-in-process"))
    by = {r["command"]: r for r in rows}
    sim = RC_CYCLES * PERIOD
    by["floquet --json"].update(target="ratio <= 1.3", ok=by["floquet --json"]["ratio"] <= 1.3)
    by["--help"].update(target="ratio <= 0.7", ok=by["--help"]["ratio"] <= 0.7)
    opt = by["optimize --no-plots --json"]
    opt.update(target="<= 1.5 s", ok=opt["median_s"] <= 1.5)
    rc = by["learn rc (model, 40 cycles)"]
    rc["realtime_factor"] = sim / rc["median_s"]
    rc.update(target=">= 300x real time", ok=rc["realtime_factor"] >= 300)
    rows.append(
        {
            "command": "learn rc, cold cache",
            "median_s": t_cold,
            "cpu_s": cpu_cold,
            "realtime_factor": sim / t_cold,
            "target": "none (one run)",
            "ok": None,
        }
    )
    rows.append(
        {
            "command": "run_repetitive in-process",
            "median_s": median,
            "cpu_s": cpu,
            "first_call_s": first,
            "realtime_factor": sim / median,
            "target": ">= 1000x real time",
            "ok": sim / median >= 1000,
        }
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    if args.json:
        print(json.dumps({"bench": "cli", "runs": runs, "load_1min": load, "rows": rows}))
        return
    print(f"median of {runs} interleaved runs each; 1-min load average {load:.1f}")
    print("wall and CPU (user + system) seconds; targets are on wall time")
    head = f"{'command':28s} {'wall':>6s} {'cpu':>6s} {'baseline':>35s} {'wall':>6s} {'cpu':>6s}"
    print(head + f" {'ratio':>5s} {'cpu':>5s} {'x real':>6s}  {'target':18s} ok")
    for r in rows:
        base = r.get("baseline", "")
        t_base = f"{r['baseline_median_s']:.3f}" if "baseline_median_s" in r else ""
        c_base = f"{r['baseline_cpu_s']:.3f}" if "baseline_cpu_s" in r else ""
        ratio = f"{r['ratio']:.2f}" if "ratio" in r else ""
        r_cpu = f"{r['ratio_cpu']:.2f}" if "ratio_cpu" in r else ""
        speed = f"{r['realtime_factor']:.0f}" if "realtime_factor" in r else ""
        print(
            f"{r['command']:28s} {r['median_s']:6.3f} {r['cpu_s']:6.3f} {base:>35s} "
            f"{t_base:>6s} {c_base:>6s} {ratio:>5s} {r_cpu:>5s} {speed:>6s}  "
            f"{r['target']:18s} {'' if r['ok'] is None else 'yes' if r['ok'] else 'NO'}"
        )
    print(
        f"in-process first call (empty compile cache, cold process): {first:.3f} s, "
        f"{sim / first:.0f}x real time"
    )


if __name__ == "__main__":
    main()
