"""The refined default grid of ``floquet``: the former refinement against the current one.

Run: ``python benchmarks/bench_floquet_refine.py``

* former: each halving of the step rebuilt every step matrix, the rest
  intervals' exponentials in the same stack as the Magnus steps (so a long
  dwell set the scaling and squaring of every step), and the whole sequence
  ``Φ(t_k)`` by a Python loop at every grid;
* current: :func:`repetita.floquet.floquet`, which computes the rest steps once
  for all grids, exponentiates the Magnus steps apart from them, takes the ρ
  of a grid that only feeds the error estimate from a product of neighbours,
  and builds ``Φ(t_k)`` of the kept grid only.

The Magnus steps themselves cannot be reused from one grid to the next (see
``repetita.floquet._refined_grid``). Both versions run in this process, in
turns, on the same systems: the seed-000 SCARA cycle, the Panda cycle of
``tests/invariants/test_floquet_spatial.py`` (when example-robot-data and
Pinocchio are installed) and the seed cycle refined to ``rtol = 1e-10`` (two
halvings instead of one). The multipliers must agree to 1e-10 relative, the
tightest tolerance of the Floquet tests (``test_lti_monodromy_is_expm``).
Prints a table and one JSON line.
"""

from __future__ import annotations

import json
import time

import numpy as np

from repetita.cycles import rest_to_rest, seed_cycle
from repetita.floquet import (
    MAX_REFINED_STEPS,
    RHO_ATOL,
    RHO_RTOL,
    PeriodicSystem,
    expm_batch,
    floquet,
    magnus4_exponent,
    time_grid,
)

#: Agreement asked of the multipliers, relative to the largest: the tightest
#: tolerance of tests/invariants/test_floquet.py.
AGREEMENT = 1e-10

HOME = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785])
AWAY = HOME + np.array([0.6, 0.3, 0.2, 0.3, -0.3, -0.3, 0.4])


def former_steps(system, t, constant):
    """The former step matrices: one stack for the Magnus and the rest steps."""
    h = np.diff(t)
    t0 = t[:-1]
    gauss = np.concatenate([t0 + h * (0.5 - np.sqrt(3) / 6), t0 + h * (0.5 + np.sqrt(3) / 6)])
    A = system.A(gauss)
    omega = magnus4_exponent(A[: len(h)], A[len(h) :], h[:, None, None])
    if np.any(constant):
        mid = 0.5 * (t0[constant] + t[1:][constant])
        omega[constant] = system.A(mid) * h[constant][:, None, None]
    return expm_batch(omega)


def former_grid(system, h):
    """``(t, Φ, μ)`` of one grid as the former refinement made it."""
    t, constant = time_grid(system, h)
    steps = former_steps(system, t, constant)
    Phi = np.empty((len(t), system.n, system.n))
    Phi[0] = np.eye(system.n)
    for k, S in enumerate(steps):
        Phi[k + 1] = S @ Phi[k]
    mu = np.linalg.eigvals(Phi[-1])
    return t, Phi, mu[np.argsort(-np.abs(mu), kind="stable")]


def former_floquet(system, rtol=RHO_RTOL, atol=RHO_ATOL):
    """The former refinement: ``(t, Φ, μ, estimate)`` (finite systems only)."""
    h = system.period / 500.0
    t, Phi, mu = former_grid(system, h)
    estimate = None
    while True:
        h /= 2.0
        if int(np.sum(~time_grid(system, h)[1])) > MAX_REFINED_STEPS:
            break
        t2, Phi2, mu2 = former_grid(system, h)
        rho1, rho2 = float(np.abs(mu[0])), float(np.abs(mu2[0]))
        t, Phi, mu = t2, Phi2, mu2
        estimate = abs(rho1 - rho2) / 15.0
        if estimate <= rtol * rho2 + atol:
            break
    return t, Phi, mu, estimate


def best_times(fns, repeat):
    """Best wall time of each function, called in turns so that load hits both alike."""
    best = [np.inf] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def cases():
    seed = PeriodicSystem.from_cycle(seed_cycle())
    out = [("seed cycle", seed, RHO_RTOL), ("seed cycle, rtol 1e-10", seed, 1e-10)]
    try:
        from repetita.models import Arm, load_params
        from repetita.models.robot_data import bundled_robot, example_robot_dir

        if example_robot_dir() is not None:
            arm = Arm(load_params(bundled_robot("panda.toml")))
            panda = rest_to_rest(arm, [HOME, AWAY], dwell=0.2, move=0.8)
            out.insert(1, ("Panda cycle", PeriodicSystem.from_cycle(panda), RHO_RTOL))
    except ImportError:
        pass  # the Panda needs the robots and urdf extras
    return out


def main():
    rows = []
    for name, system, rtol in cases():
        t_old, Phi_old, mu_old, est_old = former_floquet(system, rtol)  # also the warm-up
        new = floquet(system, rtol=rtol)
        agreement = float(np.max(np.abs(new.multipliers - mu_old)) / np.abs(mu_old[0]))
        former_s, current_s = best_times(
            [
                lambda s=system, r=rtol: former_floquet(s, r),
                lambda s=system, r=rtol: floquet(s, rtol=r),
            ],
            repeat=10,
        )
        rows.append(
            {
                "case": name,
                "steps": len(new.t) - 1,
                "same_grid": bool(np.array_equal(new.t, t_old)),
                "former_s": former_s,
                "current_s": current_s,
                "ratio": former_s / current_s,
                "multiplier_agreement": agreement,
                "phi_difference": float(np.max(np.abs(new.Phi - Phi_old))),
                "estimate_former": est_old,
                "estimate_current": new.error_estimate,
            }
        )
    print(
        f"{'case':<26}{'steps':>7}{'former [ms]':>13}{'current [ms]':>14}{'ratio':>7}"
        f"{'max |Δμ|/ρ':>13}"
    )
    for r in rows:
        print(
            f"{r['case']:<26}{r['steps']:>7}{1e3 * r['former_s']:>13.2f}"
            f"{1e3 * r['current_s']:>14.2f}{r['ratio']:>7.2f}{r['multiplier_agreement']:>13.1e}"
        )
    ok = all(r["same_grid"] and r["multiplier_agreement"] <= AGREEMENT for r in rows)
    print(f"same grids and multipliers within {AGREEMENT:g} of ρ: {'yes' if ok else 'NO'}")
    print(json.dumps({"benchmark": "floquet_refinement", "cases": rows, "agree": ok}))


if __name__ == "__main__":
    main()
