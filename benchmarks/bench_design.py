"""Cycle optimisation on the seed-000 task against a plain baseline (seed 000, §3.3).

Run: ``python benchmarks/bench_design.py [--repeat R]``

* project (b): ``optimize_cycle(task, parametrization="joint")`` — IPOPT with exact
  CasADi gradients of the spectral stand-in and of the input constraints,
  including the input-bound re-solves and the exact Floquet evaluation;
* project (a): the same for the seed's piecewise-linear input of 20 pieces;
* baseline: scipy SLSQP with finite-difference gradients on the *same* NLP as (b)
  (same stand-in, same constraint grid, same start), then the same exact
  evaluation. It has no re-solve for the bound between grid points, so its
  max |u| on the fine grid may exceed 5 V.

The figure of merit is the optimisation time (target ≤ 2 s for (b)); wall and
CPU (process) times are both printed because the machine is shared. BLAS is
limited to one thread: on 4×4 matrices its threads only add overhead, and both
sides get the same setting. Prints a table and one JSON line.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import time

import casadi as cs
import numpy as np
from scipy.optimize import minimize

from repetita.design import default_task, optimize_cycle
from repetita.design.optimize import _max_abs_input, parametrization_for
from repetita.design.spectral import spectral_surrogate
from repetita.floquet import floquet


def timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def baseline(task):
    """SLSQP with finite-difference gradients on the NLP of parametrisation (b)."""
    par = parametrization_for(task, "joint")
    theta = cs.MX.sym("theta", par.n_params)
    Phi, g = par.nlp(theta)
    f_fn = cs.Function("f", [theta], [spectral_surrogate(Phi)])
    g_fn = cs.Function("g", [theta], [g])
    bound = np.asarray(task.input_bound)
    _, ub = par.constraint_bounds(bound)

    res = minimize(
        lambda x: float(f_fn(x)),
        par.initial_guess(),
        method="SLSQP",
        constraints=[
            {"type": "ineq", "fun": lambda x: ub - np.asarray(g_fn(x)).ravel()},
            {"type": "ineq", "fun": lambda x: ub + np.asarray(g_fn(x)).ravel()},
        ],
        options={"maxiter": 300, "ftol": 1e-8},
    )
    rho = floquet(par.cycle(res.x)).spectral_radius
    return {
        "rho": rho,
        "iterations": int(res.nit),
        "evaluations": int(res.nfev),
        "max_abs_input": _max_abs_input(par, res.x, task).tolist(),
        "message": str(res.message),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each project design")
    args = ap.parse_args(argv)
    task = default_task()
    optimize_cycle(task, parametrization="joint")  # warm the imports and CasADi plugins

    rows = {}
    for name in ("joint", "pwl"):
        runs = [
            timed(lambda n=name: optimize_cycle(task, parametrization=n))
            for _ in range(args.repeat)
        ]
        wall = min(r[0] for r in runs)
        cpu = min(r[1] for r in runs)
        res = runs[0][2]
        rows[name] = {
            "wall_s": wall,
            "cpu_s": cpu,
            "rho": res.spectral_radius,
            "iterations": res.iterations,
            "max_abs_input": res.max_abs_input.tolist(),
            "rest_error": res.rest_error,
            "success": res.success,
        }
    bw, bc, base = timed(lambda: baseline(task))
    rows["baseline_slsqp_fd"] = {"wall_s": bw, "cpu_s": bc, **base}

    print(f"{'design':<20}{'wall s':>9}{'cpu s':>9}{'rho':>9}{'iters':>7}   max|u| [V]")
    for name, r in rows.items():
        umax = ", ".join(f"{v:.4f}" for v in r["max_abs_input"])
        print(
            f"{name:<20}{r['wall_s']:>9.3f}{r['cpu_s']:>9.3f}{r['rho']:>9.4f}"
            f"{r['iterations']:>7d}   {umax}"
        )
    ratio_wall = bw / rows["joint"]["wall_s"]
    ratio_cpu = bc / rows["joint"]["cpu_s"]
    print(f"baseline / project (b): wall {ratio_wall:.1f}x, cpu {ratio_cpu:.1f}x")
    target = rows["joint"]["wall_s"] <= 2.0
    print(
        f"target (b) <= 2 s wall: {'met' if target else 'NOT met'} "
        f"({rows['joint']['wall_s']:.2f} s); (a) takes {rows['pwl']['wall_s']:.2f} s"
    )
    print(json.dumps({"bench": "design", **rows, "ratio_wall": ratio_wall, "ratio_cpu": ratio_cpu}))


if __name__ == "__main__":
    main()
