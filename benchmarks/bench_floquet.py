"""Floquet analysis of the seed-000 SCARA cycle against a plain baseline.

Run: ``python benchmarks/bench_floquet.py``

* project: ``repetita.floquet.floquet(seed_cycle)`` (exact expm on the dwells,
  Magnus-4 steps on the moves, exact CasADi Jacobians);
* baseline: scipy ``solve_ivp`` (RK45, rtol 1e-8) on ``Φ̇ = A Φ`` over the whole
  period, with ``A`` from central finite differences of ``f``;
* reference for accuracy: DOP853 at rtol 1e-13 on ``Φ̇ = A Φ`` with the exact
  Jacobian, restarted on every segment boundary.

Both timings come from the same run, so the ratio is meaningful on a shared,
noisy machine. Prints a small table and one JSON line.
"""

from __future__ import annotations

import json
import time

import numpy as np
from scipy.integrate import solve_ivp

from repetita.cycles import seed_cycle
from repetita.floquet import floquet


def best_time(fn, repeat):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def baseline(cycle):
    arm = cycle.arm
    n = arm.nx
    h = 1e-6

    def A_fd(x):
        A = np.empty((n, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            A[:, j] = (arm.f(x + e) - arm.f(x - e)) / (2 * h)
        return A

    def rhs(t, y):
        x = cycle.state_at([t])[0]
        return (A_fd(x) @ y.reshape(n, n)).ravel()

    sol = solve_ivp(rhs, (0, cycle.period), np.eye(n).ravel(), rtol=1e-8, atol=1e-10)
    return np.linalg.eigvals(sol.y[:, -1].reshape(n, n))


def reference(cycle):
    arm = cycle.arm
    n = arm.nx
    cuts = sorted({0.0, cycle.period, *[b for iv in cycle.rest for b in iv]})
    Phi = np.eye(n)
    for a, b in zip(cuts[:-1], cuts[1:]):

        def rhs(t, y):
            A = arm.jacobian(cycle.state_at([t])[0])
            return (A @ y.reshape(n, n)).ravel()

        sol = solve_ivp(rhs, (a, b), Phi.ravel(), method="DOP853", rtol=1e-13, atol=1e-16)
        Phi = sol.y[:, -1].reshape(n, n)
    return np.linalg.eigvals(Phi)


def match(mu, ref):
    mu = mu[np.argsort(-np.abs(mu))]
    ref = ref[np.argsort(-np.abs(ref))]
    return float(np.max(np.abs(mu - ref)))


def main():
    cycle = seed_cycle()
    floquet(cycle)  # warm-up: builds the CasADi maps once
    t_proj, res = best_time(lambda: floquet(cycle), repeat=20)
    t_base, mu_base = best_time(lambda: baseline(cycle), repeat=1)
    mu_ref = reference(cycle)
    err_proj = match(res.multipliers, mu_ref)
    err_base = match(mu_base, mu_ref)
    ratio = t_base / t_proj
    print(f"{'method':<34}{'time [ms]':>12}{'max |Δμ| vs reference':>26}")
    print(f"{'repetita floquet (Magnus-4)':<34}{1e3 * t_proj:>12.2f}{err_proj:>26.2e}")
    print(f"{'baseline solve_ivp + FD Jacobian':<34}{1e3 * t_base:>12.2f}{err_base:>26.2e}")
    print(f"speed-up {ratio:.1f}x   (targets: < 20 ms, >= 20x, |Δμ| <= 1e-6)")
    print(
        json.dumps(
            {
                "benchmark": "floquet_seed_cycle",
                "project_s": t_proj,
                "baseline_s": t_base,
                "ratio": ratio,
                "multiplier_error_project": err_proj,
                "multiplier_error_baseline": err_base,
                "spectral_radius": res.spectral_radius,
            }
        )
    )


if __name__ == "__main__":
    main()
