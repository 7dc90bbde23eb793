"""Sweeps on Dask: parallel speed-up, scheduling overhead, and a 10,000-plant Monte Carlo.

Targets:

* a 16-job design sweep over 4 pick × 4 place points runs at least 1.7× faster
  on 2 workers than on 1 worker (both local clusters, started and warmed up
  before the clock starts, in the same run);
* the scheduling overhead per job, from a sweep of 200 trivial jobs, is at
  most 50 ms: the sweep's wall time per job against calling the same job
  function in a plain loop;
* 10,000 sampled plants of the SCARA seed cycle (the seed's uncertainty box
  at the certified ε_x, Coulomb friction of the simulated SCARA, knocks of up
  to 10 mrad), simulated open-loop for 10 cycles each, in at most 10 minutes
  on this 2-core machine, as a sweep of 4 Monte Carlo jobs on 2 workers; the
  fraction that recovers is reported next to ε_x. The baseline for the
  Monte Carlo is the same simulation in CasADi's virtual machine with one
  plant per call (no C compiler), timed on 50 plants, against the compiled,
  batched one on 1,000 plants, both on one core.

The machine is shared: the load average is printed with every figure.
Run: ``python benchmarks/bench_sweep.py`` (``--quick`` for a smaller run).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

PICKS = [[0.4, 0.1], [0.45, 0.05], [0.35, 0.15], [0.5, 0.0]]
PLACES = [[-0.2, -1.2], [-0.3, -1.0], [-0.25, -1.1], [-0.15, -1.3]]


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def cluster(n):
    import logging

    from dask.distributed import Client, LocalCluster

    c = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.CRITICAL,
    )
    client = Client(c)

    def warm():
        import repetita.design.run
        import repetita.robust.montecarlo  # noqa: F401

    client.run(warm)
    return c, client


def timed_sweep(data, client, folder):
    from repetita.sweep.run import run_sweep
    from repetita.sweep.spec import sweep_from_mapping

    spec = sweep_from_mapping(data, "bench")
    with tempfile.TemporaryDirectory(dir=folder) as out:
        t0 = time.perf_counter()
        result = run_sweep(spec, out, client=client)
        wall = time.perf_counter() - t0
        from repetita.sweep.table import ResultsTable

        return wall, result, ResultsTable(out).rows


def design_speedup(folder, quick):
    picks, places = (PICKS[:2], PLACES[:2]) if quick else (PICKS, PLACES)
    data = {
        "kind": "design",
        "options": {"plots": False},
        "vary": {"waypoints.pick.q": picks, "waypoints.place.q": places},
    }
    times, jobs_s = {}, {}
    for n in (1, 2):
        c, client = cluster(n)
        try:
            times[n], result, rows = timed_sweep(data, client, folder)
            print(f"  {n} worker(s): {times[n]:.1f} s, {result.message} ({load()})")
            for r in rows:
                if r["status"] != "ok":
                    print(f"    job {r['index']} {r['status']}: {r['error']}")
            # The jobs' own wall time on their workers against the sweep's: how much of
            # the workers' time went into jobs (1.0 = no idle worker, no overhead).
            busy = sum(r["elapsed_s"] for r in rows)
            jobs_s[n] = busy
            print(f"    jobs' own time {busy:.1f} s, busy fraction {busy / (n * times[n]):.2f}")
        finally:
            client.close()
            c.close()
    jobs = len(picks) * len(places)
    ratio = times[1] / times[2]
    print(f"design sweep of {jobs} jobs: speed-up {ratio:.2f}x on 2 workers (target >= 1.7x)")
    # Other processes on a shared machine slow each job down when two run at once.
    slow = jobs_s[2] / jobs_s[1]
    print(f"  the same jobs took {slow:.2f}x their one-worker time when two ran at once")
    return {
        "jobs": jobs,
        "one_worker_s": times[1],
        "two_workers_s": times[2],
        "speedup": ratio,
        "job_time_ratio": slow,
    }


def overhead(folder, n_jobs=200):
    from repetita.sweep.jobs import run_job
    from repetita.sweep.spec import sweep_from_mapping

    data = {"kind": "noop", "vary": {"value": {"from": 1, "to": n_jobs, "step": 1}}}
    jobs = sweep_from_mapping(data, "bench").jobs()
    t0 = time.perf_counter()
    for j in jobs:
        run_job(j)
    plain = time.perf_counter() - t0
    c, client = cluster(2)
    try:
        wall, result, _ = timed_sweep(data, client, folder)
    finally:
        client.close()
        c.close()
    assert result.counts["ok"] == n_jobs, result.message
    per_job = (wall - plain) / n_jobs
    print(
        f"{n_jobs} trivial jobs: sweep {wall:.2f} s, plain loop {plain:.3f} s; "
        f"overhead {1e3 * per_job:.1f} ms per job (target <= 50 ms) ({load()})"
    )
    return {"jobs": n_jobs, "sweep_s": wall, "plain_s": plain, "overhead_ms": 1e3 * per_job}


def montecarlo(folder, n_total, jobs=4):
    from repetita.cycles import seed_cycle
    from repetita.robust import SEED_UNCERTAINTY, certify
    from repetita.robust.montecarlo import monte_carlo

    cycle = seed_cycle()
    eps_x = certify(cycle, SEED_UNCERTAINTY, "optimized", run_audit=False).eps_x
    common = {"eps": eps_x, "cycles": 10, "knock_q": 0.01, "friction": [0.18, 0.05]}
    kw = dict(common, friction=(0.18, 0.05))
    # Baseline: the same simulation in CasADi's virtual machine (no C compiler),
    # one plant per call, on 50 plants.
    os.environ["REPETITA_NO_COMPILE"] = "1"
    try:
        t0 = time.perf_counter()
        monte_carlo(cycle, SEED_UNCERTAINTY, n_samples=50, batch=1, **kw)
        per_plant_plain = (time.perf_counter() - t0) / 50
    finally:
        del os.environ["REPETITA_NO_COMPILE"]
    monte_carlo(cycle, SEED_UNCERTAINTY, n_samples=10, **kw)  # compile once, outside the clock
    t0 = time.perf_counter()
    monte_carlo(cycle, SEED_UNCERTAINTY, n_samples=1000, **kw)
    per_plant_batched = (time.perf_counter() - t0) / 1000
    data = {
        "kind": "montecarlo",
        "options": dict(common, n_samples=n_total // jobs, plots=False),
        "vary": {"seed": list(range(jobs))},
    }
    c, client = cluster(2)
    try:
        wall, _, rows = timed_sweep(data, client, folder)
    finally:
        client.close()
        c.close()
    assert len(rows) == jobs and all(r["status"] == "ok" for r in rows)
    # Every job has the same number of plants: the mean of the fractions is the fraction.
    recovered = sum(r["fraction_recovered"] for r in rows) / len(rows)
    settled = sum(r["fraction_settled"] for r in rows) / len(rows)
    print(
        f"Monte Carlo, {n_total} plants x 10 cycles on 2 workers: {wall:.1f} s (target <= 600 s); "
        f"{100 * recovered:.1f} % back within 1 mm of pick and place, {100 * settled:.1f} % "
        f"settled, at eps = eps_x = {eps_x:.4f} ({load()})"
    )
    print(
        f"  one core: CasADi interpreter, one plant per call {1e3 * per_plant_plain:.1f} ms/plant; "
        f"compiled and batched {1e3 * per_plant_batched:.1f} ms/plant: "
        f"{per_plant_plain / per_plant_batched:.1f}x"
    )
    return {
        "plants": n_total,
        "wall_s": wall,
        "eps_x": eps_x,
        "fraction_recovered": recovered,
        "fraction_settled": settled,
        "plain_ms_per_plant": 1e3 * per_plant_plain,
        "batched_ms_per_plant": 1e3 * per_plant_batched,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 design jobs, 1,000 plants")
    parser.add_argument("--only", choices=("design", "overhead", "montecarlo"), default=None)
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    folder = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    out = {}
    print(f"start: {load()}")
    if args.only in (None, "design"):
        out["design"] = design_speedup(folder, args.quick)
    if args.only in (None, "overhead"):
        out["overhead"] = overhead(folder)
    if args.only in (None, "montecarlo"):
        out["montecarlo"] = montecarlo(folder, 1000 if args.quick else 10_000)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
