"""Robustness certificates on SCARA cycles: speed, and how close to the audit they get.

Targets:

* ``paper`` on the 3.2 s seed cycle in under 50 ms (seed 000 reports 5 s);
* ``optimized`` in under 2 s;
* ``optimized`` sound and at least 85 % of the audit's ``eps_unstable`` on the
  SCARA cycles.

Baselines in the same run:

* for ``paper``: eq. 7 integrated the way the seed did (one RK45 run of
  ``Φ̇ = A Φ``, ``scipy.integrate.solve_ivp``, tolerances 1e-8), plus C4 at one
  sample solved as an LMI with cvxpy + Clarabel (the seed's "numerical LMI
  solver"), timed on 10 samples and scaled to the number of samples;
* for ``optimized``: the same algorithm with its SDP steps written in cvxpy
  (``backend="cvxpy"``) instead of assembled for Clarabel directly.

Times are the best of ``--repeat`` runs (default 3), after one warm-up run,
because the machine is shared. Run: ``python benchmarks/bench_robust.py``.

``--table-only`` prints only the bracket table of issue 21 (certificate with the
margin for the time sampling of C4, sampling audit, searching audit, exact
margins where known); ``--panda CSV`` adds the Panda demo cycle to it.
"""

from __future__ import annotations

import argparse
import time

import cvxpy as cp
import numpy as np
from scipy.integrate import solve_ivp

from repetita.cycles import rest_to_rest, seed_cycle
from repetita.models import scara
from repetita.robust.audit import audit
from repetita.robust.certificate import (
    lyapunov_certificate,
    paper_certificate,
    vertex_perturbations,
)
from repetita.robust.optimize import optimized_certificate
from repetita.robust.system import UncertainSystem, certificate_grid
from repetita.robust.uncertainty import SEED_UNCERTAINTY


def best_time(fn, repeat):
    fn()  # warm-up: CasADi maps and imports
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def paper_run(cycle):
    """Cycle to ε_x: linearisation, Δ_j, Φ(t) and Algorithm 1 (nothing cached)."""
    usys = UncertainSystem.from_cycle(cycle, SEED_UNCERTAINTY)
    return paper_certificate(certificate_grid(usys, want="Phi"))


def optimized_run(cycle, backend="clarabel"):
    """Cycle to ε_x with the optimised certificate (nothing cached)."""
    usys = UncertainSystem.from_cycle(cycle, SEED_UNCERTAINTY)
    return optimized_certificate(certificate_grid(usys), backend=backend)


def baseline_paper(cycle, n_lmi=10):
    """ode45-style Φ plus one cvxpy LMI per sample (timed on ``n_lmi`` samples).

    The LMI's data are those of C4 at the sample with ``M = I``: only its
    solve time matters here, not its value.
    """
    usys = UncertainSystem.from_cycle(cycle, SEED_UNCERTAINTY)
    sysn = usys.system
    n = sysn.n
    t0 = time.perf_counter()

    def rhs(t, y):
        return (sysn.A(np.array([t]))[0] @ y.reshape(n, n)).ravel()

    sol = solve_ivp(rhs, (0, sysn.period), np.eye(n).ravel(), rtol=1e-8, atol=1e-10)
    t_ode = time.perf_counter() - t0
    grid = certificate_grid(usys, want="Phi")
    ks = np.linspace(0, len(grid.t) - 1, n_lmi).astype(int)
    Dv = vertex_perturbations(grid.Delta, grid.bounds)
    t1 = time.perf_counter()
    for k in ks:
        eps = cp.Variable()
        Mk = np.eye(n)
        N = -np.eye(n)
        cons = []
        for v in range(Dv.shape[0]):
            S = Dv[v, k].T @ Mk + Mk @ Dv[v, k]
            S = 0.5 * (S + S.T)
            cons += [N + eps * S << 0, N - eps * S << 0]
        cp.Problem(cp.Maximize(eps), cons).solve(solver=cp.CLARABEL)
    t_lmi = (time.perf_counter() - t1) / n_lmi * len(grid.t)
    return t_ode, t_lmi, sol.t.size


def cycles(arm):
    return {
        "seed 3.2 s (dwell 0.2, move 1.4)": seed_cycle(arm),
        "fast 2.4 s (dwell 0.2, move 1.0)": rest_to_rest(
            arm, ((0.4, 0.1), (-0.2, -1.2)), dwell=0.2, move=1.0
        ),
        "three waypoints 3.6 s": rest_to_rest(
            arm, ((0.4, 0.1), (-0.2, -1.2), (0.3, -0.6)), dwell=0.2, move=1.0
        ),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--panda",
        default=None,
        metavar="CSV",
        help="also the Panda demo cycle (from repetita optimize panda-task.toml -o CSV); slow",
    )
    ap.add_argument("--table-only", action="store_true", help="only the bracket table")
    args = ap.parse_args()
    if args.table_only:
        extra = _panda_cases(args.panda) if args.panda else []
        issue_table(seed_cycle(scara()), extra, args.repeat)
        return
    arm = scara()
    all_cycles = cycles(arm)
    seed = all_cycles["seed 3.2 s (dwell 0.2, move 1.4)"]
    usys = UncertainSystem.from_cycle(seed, SEED_UNCERTAINTY)

    print("== speed on the 3.2 s seed cycle (stiffness joints 1, 2: 0.3, 1.0 Nm/rad) ==")
    t_paper, cert = best_time(lambda: paper_run(seed), args.repeat)
    t_grid, _ = best_time(
        lambda: certificate_grid(UncertainSystem.from_cycle(seed, SEED_UNCERTAINTY), want="Phi"),
        args.repeat,
    )
    t_ode, t_lmi, n_ode = baseline_paper(seed)
    print(f"paper, end to end      : {1e3 * t_paper:8.1f} ms   (target < 50 ms)")
    print(f"  eps_x = {cert.eps_x:.4g} on {len(cert.t)} samples")
    print(f"  of which Φ(t) and Δ  : {1e3 * t_grid:8.1f} ms   (repetita.floquet)")
    print(f"baseline RK45 Φ only    : {1e3 * t_ode:8.1f} ms   ({n_ode} steps)")
    print(f"baseline per-sample LMI : {1e3 * t_lmi:8.1f} ms   (cvxpy, scaled to all samples)")
    print(f"ratio baseline/paper    : {(t_ode + t_lmi) / t_paper:8.1f}x")

    t_opt, opt = best_time(lambda: optimized_run(seed), args.repeat)
    t0 = time.perf_counter()
    opt_cvx = optimized_run(seed, backend="cvxpy")
    t_cvx = time.perf_counter() - t0
    print(
        f"optimized, end to end  : {t_opt:8.2f} s    (target < 2 s; eps_x = {opt.eps_x:.4g}, "
        f"{opt.info['iterations']} SDP steps)"
    )
    print(f"baseline cvxpy steps   : {t_cvx:8.2f} s    (eps_x = {opt_cvx.eps_x:.4g})")
    print(f"ratio baseline/optimized: {t_cvx / t_opt:7.1f}x")

    print("\n== soundness and tightness on SCARA cycles ==")
    print(
        f"{'cycle':34s} {'rho':>6s} {'eps_unst':>9s} {'paper':>8s} {'lyap':>8s} "
        f"{'optim':>8s} {'opt/unst':>8s} {'sound':>6s} {'checked':>7s}"
    )
    for name, cyc in all_cycles.items():
        u = UncertainSystem.from_cycle(cyc, SEED_UNCERTAINTY)
        a = audit(u, eps_max=50.0, n_random=16, seed=0)
        p = paper_run(cyc).eps_x
        ly = lyapunov_certificate(certificate_grid(u)).eps_x
        o = optimized_run(cyc).eps_x
        eu = a.eps_unstable
        ratio = o / eu if eu else float("nan")
        sound = all(e < eu for e in (p, ly, o)) if eu else True
        print(
            f"{name:34s} {a.spectral_radius:6.3f} {eu:9.4g} {p:8.4g} {ly:8.4g} {o:8.4g} "
            f"{ratio:8.1%} {('yes' if o < eu else 'NO'):>6s} {a.systems_checked:7d}"
        )
        if not sound:
            print(f"{'':34s} (paper or lyapunov above eps_unstable)")
    print("\n== the paper's reduction tolerance on the seed cycle ==")
    a = audit(usys, eps_max=50.0, n_random=16, seed=0)
    grid = certificate_grid(usys, want="Phi")
    for tol in (1e-15, 1e-8, 1e-4, 1e-2, 0.5):
        c = paper_certificate(grid, tol=tol)
        print(
            f"tol {tol:7.0e}: rank {c.info['rank']}, eps_x = {c.eps_x:9.4g} = "
            f"{c.eps_x / a.eps_unstable:7.2f} x eps_unstable ({a.eps_unstable:.4g})"
        )


def issue_table(seed, extra_cycles, repeat):
    """The bracket per case: sampling audit, searching audit, verified certificate, times.

    The baseline of the search is the sampling audit of the same run (the
    search starts where it ends, so the ratio of their ε is ≤ 1 by construction;
    the time ratio is what the search costs on top).
    """
    from repetita.robust.api import certify
    from repetita.robust.uncertainty import UncertainParameter, Uncertainty

    cases = [("SCARA seed, seed box", seed, SEED_UNCERTAINTY, None, None)]
    for b, exact in ((0.8, 2.0), (1.6, 1.0)):
        unc = Uncertainty((UncertainParameter("stiffness", b, joint=0),))
        cases.append((f"SCARA seed, stiffness 1={b}", seed, unc, None, exact))
    cases += extra_cycles
    print("\n== the bracket: eps_x <= true margin <= eps_unstable ==")
    print(
        f"{'case':34s} {'eps_x':>10s} {'sampled':>10s} {'search':>12s} {'exact':>6s} "
        f"{'ratio':>7s} {'t_cert':>7s} {'t_samp':>7s} {'t_srch':>7s}"
    )
    for name, cyc, unc, max_step, exact in cases:
        usys = UncertainSystem.from_cycle(cyc, unc)
        t_cert, res = best_time(
            lambda usys=usys, max_step=max_step: certify(usys, run_audit=False, max_step=max_step),
            repeat,
        )
        t0 = time.perf_counter()
        a0 = audit(usys, max_step=max_step, search=False)
        t_samp = time.perf_counter() - t0
        t0 = time.perf_counter()
        a1 = audit(usys, max_step=max_step)
        t_srch = time.perf_counter() - t0
        eu = a1.eps_unstable
        ratio = res.eps_x / eu if eu else float("nan")
        ex = "-" if exact is None else f"{exact:g}"
        print(
            f"{name:34s} {res.eps_x:10.7g} {a0.eps_unstable or float('nan'):10.7g} "
            f"{eu or float('nan'):12.10g} {ex:>6s} {ratio:7.1%} {t_cert:7.2f} {t_samp:7.2f} "
            f"{t_srch:7.2f}"
        )


def _panda_cases(path):
    from repetita.formats import read_cycle_csv
    from repetita.models.loader import load_arm
    from repetita.models.robot_data import bundled_robot
    from repetita.panda_demo import CERTIFICATE_MAX_STEP, STIFFNESS_BOUNDS
    from repetita.robust.uncertainty import UncertainParameter, Uncertainty

    arm = load_arm(str(bundled_robot("panda.toml")))
    cyc = read_cycle_csv(path, arm)
    unc = Uncertainty(
        tuple(UncertainParameter("stiffness", b, joint=j) for j, b in enumerate(STIFFNESS_BOUNDS))
    )
    return [("Panda demo, stiffness 1-7", cyc, unc, CERTIFICATE_MAX_STEP, None)]


if __name__ == "__main__":
    main()
