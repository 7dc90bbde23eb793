"""Robust design: a cycle with a larger certified ε_x at a bounded spectral radius.

The figure to raise is the certified robustness ε_x of the optimised
certificate of :mod:`repetita.robust` (``certify(..., method="optimized")``),
which is itself an optimisation (a sequence of SDPs over ``Q(t)``) and has no
derivative with respect to the cycle. The design therefore alternates, for a
few rounds:

1. certify the current cycle and take the certificate's ``Q(t)``
   (:func:`certificate_Q`);
2. with ``Q(t)`` fixed, maximise a smooth lower bound of what that ``Q``
   certifies, with exact CasADi derivatives, subject to ρ ≤ target and the
   input bounds;
3. certify the new cycle; stop when ε_x no longer grows.

The stand-in (seed 000, §2.3, constraint C4 with the periodic Lyapunov matrix):

* ``M(t)`` is the periodic solution of ``Ṁ + Aᵀ M + M A = −Q``: with the step
  transition matrices ``E_k`` of the grid, ``M_k = E_kᵀ M_{k+1} E_k + h_k (Q_k +
  E_kᵀ Q_{k+1} E_k)/2`` backwards from ``M_K = M_0``, and ``M_0`` from the Stein
  equation ``M_0 = Φ(T)ᵀ M_0 Φ(T) + W``;
* C4 at a vertex ``Δ_v = Σ_j s_j b_j Δ_j`` then reads ``−Q_k + ε S_{k,v} ≺ 0``
  for both signs, ``S = Δ_vᵀ M_k + M_k Δ_v``, i.e. ``ε ‖L_k S L_kᵀ‖₂ < 1`` with
  ``L_k = chol(Q_k)⁻¹``;
* spectral norms are bounded by Frobenius norms, and their maximum over samples
  and vertices by a p-norm (p = 8), which gives the smooth lower bound

      ε_proxy = (Σ_{k,v} ‖L_k S_{k,v} L_kᵀ‖_F^{2p})^{−1/(2p)}  ≤  min_k 1/max_v ‖L_k S_{k,v} L_kᵀ‖₂.

ρ ≤ target is imposed through the spectral stand-in of
:mod:`repetita.design.spectral` (an upper bound on the discretised ρ). The
first round starts from the ρ-optimal cycle. Because the stand-in is not the
optimised certificate itself, the result keeps whichever cycle has the larger
certified ε_x, and the reported ε_x always comes from :mod:`repetita.robust`.

Only constant ``Δ_j`` (``stiffness`` and ``matrix`` uncertainties) and the
joint-space parametrisation are supported in the stand-in.

**A payload mass** (``[payload]`` of the task) is taken by the certificate,
not by the stand-in: its ``Δ`` lives in the hybrid cycle's velocity
coordinates and changes with the cycle (:mod:`repetita.robust.payload`),
while the stand-in differentiates constant ``Δ_v`` in the bare arm's ``(q,
p)``. So with a payload the stand-in and its ``Q(t)`` use the stiffness and
matrix parameters only (the certificate of that part), and every cycle is
judged, kept or rejected by the full certificate with the payload mass
(``certify(cycle, task.uncertainty, "optimized")``), recomputed on each
round's cycle; the reported ε_x is that certificate's. The payload steers the
choice between rounds, not the steps within one. A task whose only
uncertainty is the payload has no stand-in and is refused.
"""

from __future__ import annotations

import time
from dataclasses import replace

import casadi as cs
import numpy as np

from repetita.design.optimize import (
    SOLVED,
    DesignResult,
    IterationReport,
    Progress,
    _enforce_bound,
    _relay,
    _rest_error,
    _Solver,
    optimize_cycle,
)
from repetita.design.spectral import spectral_surrogate, surrogate_value
from repetita.design.task import Task
from repetita.errors import InputError
from repetita.floquet import floquet

__all__ = ["certificate_Q", "robust_design", "robustness_proxy", "vertex_matrices"]


def vertex_matrices(task: Task) -> np.ndarray:
    """``Δ_v = Σ_j s_j b_j Δ_j`` for one sign pattern of each ± pair, (V, 2n, 2n).

    The ``Δ_j`` come from the task's uncertainty itself; only state-independent
    ones (stiffness and matrix entries) can be held constant over the design.

    Parameters
    ----------
    task : Task
        With an uncertainty of stiffness or matrix parameters only.

    Returns
    -------
    ndarray, shape (V, 2n, 2n)
        The vertex perturbations, ``V = 2^(m−1)``.

    Raises
    ------
    InputError
        For an uncertainty that depends on the state.
    """
    from repetita.robust.certificate import vertex_perturbations

    unc = task.uncertainty
    if unc.payload is not None:
        raise InputError(
            "the payload's Δ is not constant; robust_design judges it by the certificate "
            "(vertex_matrices takes the task without the payload)"
        )
    for p in unc.parameters:
        if p.kind not in ("stiffness", "matrix"):
            raise InputError(
                f"robust design supports stiffness and matrix uncertainties, not {p.kind!r}"
            )
    arm = task.arm
    Delta = unc.delta_function(arm)(np.zeros((1, arm.nx)))  # (m, 1, 2n, 2n), constant
    return vertex_perturbations(Delta, unc.bounds)[:, 0]


def robustness_proxy(steps, Delta_v: np.ndarray, power: int = 8, Q=None):
    """``log ε_proxy`` of the module docstring from symbolic step matrices.

    Parameters
    ----------
    steps : list of (E_k, h_k)
        Step transition matrices over one period (CasADi) and step lengths, s.
    Delta_v : ndarray, shape (V, n, n)
    power : int
        ``p`` of the p-norm over samples and vertices.
    Q : ndarray, shape (K+1, n, n), optional
        A fixed positive definite ``Q(t_k)`` on the step grid (default ``I``). With
        ``Q ≠ I`` C4 reads ``ε ‖L_k S L_kᵀ‖₂ < 1`` with ``L_k = chol(Q_k)⁻¹``.
    """
    n = Delta_v.shape[1]
    K = len(steps)
    if Q is None:
        Q = np.broadcast_to(np.eye(n), (K + 1, n, n))
    Qd = [cs.DM(Qk) for Qk in Q]
    L = [cs.DM(np.linalg.inv(np.linalg.cholesky(Qk))) for Qk in Q]
    # Backwards with M_K = 0: W_k, and P_k = Φ(T, t_k); trapezoidal rule for the
    # integral of Φ(s, t_k)ᵀ Q(s) Φ(s, t_k) over each step.
    W = [None] * (K + 1)
    P = [None] * (K + 1)
    W[-1] = cs.MX.zeros(n, n)
    P[-1] = cs.MX.eye(n)
    for k in range(K - 1, -1, -1):
        E, h = steps[k]
        W[k] = E.T @ W[k + 1] @ E + 0.5 * h * (Qd[k] + E.T @ Qd[k + 1] @ E)
        P[k] = P[k + 1] @ E
    Phi = P[0]
    # Stein equation M0 = Φᵀ M0 Φ + W0, in vectorised form.
    A = cs.DM.eye(n * n) - cs.kron(Phi.T, Phi.T)
    M0 = cs.reshape(cs.solve(A, cs.vec(W[0])), n, n)
    M0 = 0.5 * (M0 + M0.T)
    terms = []
    for k in range(K):
        Mk = W[k] + P[k].T @ M0 @ P[k]
        for D in Delta_v:
            S = cs.DM(D).T @ Mk + Mk @ cs.DM(D)
            terms.append(cs.sumsqr(L[k] @ S @ L[k].T))
    terms = cs.vertcat(*terms)
    # log of (Σ t^p)^(-1/(2p)), written with a shift for numerical range.
    logs = cs.log(terms)
    top = cs.mmax(logs)
    return -(top + cs.log(cs.sum1(cs.exp(power * (logs - top)))) / power) / 2.0


def certificate_Q(certificate, t: np.ndarray, period: float) -> np.ndarray | None:
    """``Q(t)`` of an optimised certificate of :mod:`repetita.robust` at times ``t``.

    Rebuilt from the certificate's parameters (hat functions in time times a
    symmetric basis, :mod:`repetita.robust.optimize`); None when it has none.

    Parameters
    ----------
    certificate : Certificate
        From :func:`repetita.robust.optimized_certificate` (``info`` holds
        ``theta`` and ``segments``).
    t : ndarray, shape (K,)
        Times, s.
    period : float
        Period of the cycle, s.

    Returns
    -------
    ndarray, shape (K, n, n) or None
        ``Q(t)`` symmetrised; None also when it is not positive definite at
        every ``t``.
    """
    from repetita.robust.optimize import hat_basis, symmetric_basis

    info = certificate.info
    if "theta" not in info or "segments" not in info:
        return None
    segments = int(info["segments"])
    n = certificate.M.shape[-1]
    E = symmetric_basis(n)
    nodes = np.tensordot(np.asarray(info["theta"]).reshape(segments, len(E)), E, axes=1)
    Q = np.tensordot(hat_basis(t, period, segments).T, nodes, axes=1)
    Q = 0.5 * (Q + np.swapaxes(Q, -1, -2))
    if np.any(np.linalg.eigvalsh(Q)[:, 0] <= 0):
        return None
    return Q


def robust_design(
    task: Task,
    start: DesignResult | None = None,
    progress: Progress | None = None,
    *,
    power: int = 8,
    rounds: int = 3,
) -> DesignResult:
    """Maximise the certified ε_x subject to ρ ≤ ``task.target_spectral_radius``.

    Parameters
    ----------
    task : Task
        With an ``uncertainty`` (stiffness or matrix entries, and optionally a
        payload mass: module docstring) and a target.
    start : DesignResult, optional
        The ρ-optimal joint-space design to start from (computed if None).
    progress : callable, optional
    power : int
        ``p`` of the stand-in.
    rounds : int
        Rounds of (fix ``Q(t)`` from the current certificate, re-optimise the cycle,
        certify); they stop early when ε_x does not grow.

    Returns
    -------
    DesignResult
        ``objective = "robust"``; ``eps_x`` and ``certificate`` from
        ``repetita.robust.certify(method="optimized")``. ``starts`` records the
        ρ-optimal start and the robust solve with their certified ε_x.
    """
    from repetita.robust import certify

    if task.uncertainty is None:
        raise InputError("robust design needs an uncertainty in the task")
    target = task.target_spectral_radius
    if target is None:
        raise InputError("robust design needs target_spectral_radius in the task")
    report = progress or (lambda r: None)
    t0 = time.perf_counter()
    unc = task.uncertainty
    if unc.payload is not None and not unc.parameters:
        raise InputError(
            "robust design needs stiffness or matrix parameters next to the payload "
            "(the payload is judged by the certificate only; module docstring)"
        )
    # The stand-in's part of the uncertainty: without the payload (module docstring).
    proxy_unc = replace(unc, payload=None)
    Delta_v = vertex_matrices(replace(task, uncertainty=proxy_unc))
    if start is None or start.parametrization != "joint":
        start = optimize_cycle(task, parametrization="joint", progress=progress)

    def certify_both(cycle):
        """The full certificate (judges and reports) and the stand-in's (gives Q(t))."""
        full = certify(cycle, unc, "optimized", run_audit=False)
        if unc.payload is None:
            return full, full
        return full, certify(cycle, proxy_unc, "optimized", run_audit=False)

    report(IterationReport("certify start", 0, float("nan")))
    cert0, cert0_q = certify_both(start.cycle)
    from repetita.design.optimize import parametrization_for

    par = parametrization_for(task, "joint")
    h = np.array([hk for _, hk in par.transition_steps(np.zeros(par.n_params), dwell_steps=4)])
    t_grid = np.concatenate([[0.0], np.cumsum(h)])
    bound = np.asarray(task.input_bound, float)

    def rho_constraint(theta, Phi):
        return spectral_surrogate(Phi), np.array([-np.inf]), np.array([np.log(target)])

    best = {
        "theta": start.theta,
        "cert": cert0,
        "cert_q": cert0_q,
        "cycle": start.cycle,
        "floquet": start.floquet,
        "umax": start.max_abs_input,
        "status": "start",
        "f": np.nan,
    }
    records = [
        {
            "stage": "rho-optimal start",
            "rho": start.spectral_radius,
            "eps_x": float(cert0.eps_x),
            "iterations": start.iterations,
        }
    ]
    iterations = start.iterations
    for r in range(rounds):
        # Fix Q(t) at the optimised certificate of the current best cycle: the stand-in
        # then matches that certificate's C4 at the start of the round.
        Q = certificate_Q(best["cert_q"].certificate, t_grid, task.period)

        def objective(theta, Phi, Q=Q):
            steps = par.transition_steps(theta, dwell_steps=4)
            return -robustness_proxy(steps, Delta_v, power, Q)

        solver = _Solver(par, objective, rho_constraint, max_iter=task.design.max_iter)
        stage = f"robust {r + 1}/{rounds}"
        report(IterationReport(stage, 0, float("nan")))
        theta, f, status, its = solver.solve(
            best["theta"], *par.bounds(bound), *par.constraint_bounds(bound), _relay(report, stage)
        )
        theta, f, status, its2, umax = _enforce_bound(par, solver, task, theta, f, status, report)
        iterations += its + its2
        report(IterationReport(f"certify {r + 1}/{rounds}", 0, float("nan")))
        cycle = par.cycle(theta)
        fl = floquet(cycle)
        cert, cert_q = certify_both(cycle)
        records.append(
            {
                "stage": stage,
                "status": status,
                "iterations": its + its2,
                "rho": fl.spectral_radius,
                "eps_x": float(cert.eps_x),
                "eps_proxy": float(np.exp(-f)),
            }
        )
        good = (
            status in SOLVED
            and bool(np.all(umax <= bound * (1 + 1e-9)))
            and fl.spectral_radius <= target
        )
        if not (good and cert.eps_x > best["cert"].eps_x):
            break
        best = {
            "theta": theta,
            "cert": cert,
            "cert_q": cert_q,
            "cycle": cycle,
            "floquet": fl,
            "umax": umax,
            "status": status,
            "f": f,
            "solver": solver,
        }
    records = tuple(records)
    elapsed = time.perf_counter() - t0
    cert, fl, cycle, theta, umax = (best[k] for k in ("cert", "floquet", "cycle", "theta", "umax"))
    if best["status"] != "start":
        message = (
            f"robust design: eps_x {cert.eps_x:.4g} (rho-optimal cycle: {cert0.eps_x:.4g}) "
            f"at spectral radius {fl.spectral_radius:.4g} <= {target:g}"
        )
        return DesignResult(
            task=task,
            parametrization="joint",
            objective="robust",
            cycle=cycle,
            floquet=fl,
            theta=theta,
            spectral_radius=fl.spectral_radius,
            surrogate=surrogate_value(best["solver"].Phi_fn(theta).full()),
            max_abs_input=umax,
            rest_error=_rest_error(task, cycle),
            eps_x=float(cert.eps_x),
            elapsed_s=elapsed,
            iterations=iterations,
            starts=records,
            success=True,
            message=message,
            certificate=cert,
        )
    message = (
        f"kept the rho-optimal cycle: the robust solve did not raise the certified eps_x "
        f"({records[-1]['eps_x']:.4g} <= {cert0.eps_x:.4g})"
    )
    return replace(
        start,
        objective="robust",
        eps_x=float(cert0.eps_x),
        certificate=cert0,
        elapsed_s=elapsed,
        starts=records,
        message=message,
        iterations=iterations,
    )
