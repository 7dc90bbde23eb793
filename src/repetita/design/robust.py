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

**A payload mass** (``[payload]`` of the task) enters the stand-in too. Its
``Δ`` is ``∂A_v/∂m`` of :mod:`repetita.robust.payload`: the hybrid cycle's
linearisation in velocity coordinates ``y = (q, q̇)``, nonzero in ``[pick,
place)`` and dependent on the cycle. The stand-in works in the bare arm's
``x = (q, p)``, ``p = M(q) q̇``; along the cycle ``δx = T(t) δy`` with

    T = [[I, 0], [∂(M(q) q̇)/∂q, M(q)]],

a time-varying change of coordinates that does not depend on the payload
mass, so a perturbation of ``A_v`` maps to ``Δ_x = T Δ_v T⁻¹`` (the ``Ṫ T⁻¹``
term of ``A_x = T A_v T⁻¹ + Ṫ T⁻¹`` has no ``m`` in it), and a Lyapunov
weight to ``Q_x = T⁻ᵀ Q_v T⁻¹`` (``V = yᵀ M_v y`` is one function in both
coordinates). In the dwells ``q̇ = 0`` and ``T = diag(I, M(q))``. The same map
sends the velocity-coordinate stiffness ``Δ`` to the constant one of ``(q,
p)`` (:func:`payload_vertex_matrices` is tested on that).

Each round freezes the payload's ``Δ_x(t_k)`` and ``Q_x(t_k)`` along the
round's starting cycle: ``Q_v`` is the full certificate's (stiffness and
payload, :func:`~repetita.robust.certify`), and the payload's ``Δ_x`` joins
the stiffness vertices with its bound ``b``. Within the round the stand-in
sees how the cycle's transition matrices weigh that frozen ``Δ_x``, not how
``Δ_x`` itself moves with the cycle (it moves in the loaded move only; in the
dwells it is fixed by the waypoints); the next round re-evaluates it. The
stand-in's nominal ``A`` stays the bare arm's, while ``Δ_v`` is taken on the
loaded arm. Every cycle is kept or rejected by the full certificate with the
payload mass, and the reported ε_x is that certificate's. Matrix parameters
have no velocity-coordinate form (:func:`~repetita.robust.payload_uncertain_system`)
and are refused next to a payload; a task whose only uncertainty is the
payload is refused too (the seed's design always has a stiffness part to
start from).
"""

from __future__ import annotations

import dataclasses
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
    _limit_excess,
    _relay,
    _rest_error,
    _Solver,
    optimize_cycle,
)
from repetita.design.spectral import spectral_surrogate, surrogate_value
from repetita.design.task import Task
from repetita.errors import InputError
from repetita.floquet import floquet

__all__ = [
    "certificate_Q",
    "coordinate_change",
    "payload_vertex_matrices",
    "robust_design",
    "robustness_proxy",
    "vertex_matrices",
]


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


def coordinate_change(cycle, t: np.ndarray) -> np.ndarray:
    """``T(t) = ∂x/∂y`` from velocity ``y = (q, q̇)`` to momentum ``x = (q, p)`` coordinates.

    ``p = M(q) q̇`` of the cycle's arm (the bare arm), so ``T = [[I, 0],
    [∂(M(q) q̇)/∂q, M(q)]]`` along the cycle (module docstring); exact CasADi
    Jacobian.

    Parameters
    ----------
    cycle : Cycle
    t : ndarray, shape (K,)
        Times, s.

    Returns
    -------
    ndarray, shape (K, 2n, 2n)
    """
    arm = cycle.arm
    n = arm.n
    q, v = cs.SX.sym("q", n), cs.SX.sym("v", n)
    y = cs.vertcat(q, v)
    fn = cs.Function("T", [q, v], [cs.jacobian(cs.vertcat(q, arm.cs_mass(q) @ v), y)])
    qs, qds, _ = cycle.joint_at(np.atleast_1d(np.asarray(t, float)))
    T = fn.map(len(qs), "serial")(qs.T, qds.T)
    return np.asarray(T).reshape(2 * n, len(qs), 2 * n).transpose(1, 0, 2)


def payload_vertex_matrices(task: Task, cycle, t: np.ndarray) -> np.ndarray:
    """The stand-in's vertices with the payload: ``Δ_x = T Δ_v T⁻¹`` at times ``t``, (V, K, 2n, 2n).

    All ``Δ_j`` (stiffness and damping parameters, then the payload mass) are
    those the certificate uses, :func:`~repetita.robust.payload_uncertain_system`
    in velocity coordinates along ``cycle``, carried to the bare arm's ``(q,
    p)`` by :func:`coordinate_change` (module docstring).

    Parameters
    ----------
    task : Task
        With ``uncertainty.payload``.
    cycle : Cycle
        The cycle the payload's ``Δ`` is evaluated along.
    t : ndarray, shape (K,)
        Times, s.

    Returns
    -------
    ndarray, shape (V, K, 2n, 2n)
        ``V = 2^m`` with ``m`` the number of parameters without the payload.

    Raises
    ------
    InputError
        For a task without a payload or with parameters other than stiffness
        and damping.
    """
    from repetita.robust.certificate import vertex_perturbations
    from repetita.robust.system import payload_uncertain_system

    unc = task.uncertainty
    if unc is None or unc.payload is None:
        raise InputError("payload_vertex_matrices needs a task with a payload")
    try:
        system = payload_uncertain_system(
            cycle, unc.payload.payload, unc.payload.mass_bounds, replace(unc, payload=None)
        )
    except ValueError as err:
        raise InputError(f"robust design with a payload: {err}") from None
    t = np.atleast_1d(np.asarray(t, float))
    T = coordinate_change(cycle, t)
    Delta = T @ system.delta_fn(t) @ np.linalg.inv(T)  # (m, K, 2n, 2n), broadcast over m
    return vertex_perturbations(Delta, system.bounds)


def robustness_proxy(steps, Delta_v: np.ndarray, power: int = 8, Q=None):
    """``log ε_proxy`` of the module docstring from symbolic step matrices.

    Parameters
    ----------
    steps : list of (E_k, h_k)
        Step transition matrices over one period (CasADi) and step lengths, s.
    Delta_v : ndarray, shape (V, n, n) or (V, K, n, n)
        Vertex perturbations, constant or one per step start ``t_k``.
    power : int
        ``p`` of the p-norm over samples and vertices.
    Q : ndarray, shape (K+1, n, n), optional
        A fixed positive definite ``Q(t_k)`` on the step grid (default ``I``). With
        ``Q ≠ I`` C4 reads ``ε ‖L_k S L_kᵀ‖₂ < 1`` with ``L_k = chol(Q_k)⁻¹``.
    """
    n = np.shape(Delta_v)[-1]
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
    Delta_v = np.asarray(Delta_v, float)
    if Delta_v.ndim == 3:
        Delta_v = np.broadcast_to(Delta_v[:, None], (len(Delta_v), K, n, n))
    terms = []
    for k in range(K):
        Mk = W[k] + P[k].T @ M0 @ P[k]
        for D in Delta_v[:, k]:
            S = cs.DM(D).T @ Mk + Mk @ cs.DM(D)
            terms.append(cs.sumsqr(L[k] @ S @ L[k].T))
    terms = cs.vertcat(*terms)
    # log of (Σ t^p)^(-1/(2p)), written with a shift for numerical range.
    logs = cs.log(terms)
    top = cs.mmax(logs)
    return -(top + cs.log(cs.sum1(cs.exp(power * (logs - top)))) / power) / 2.0


def certificate_Q(certificate, t: np.ndarray, period: float) -> np.ndarray | None:
    """``Q(t)`` of an optimised certificate of :mod:`repetita.robust` at times ``t``.

    The periodic piecewise-linear interpolation of the certificate's node
    matrices (:func:`repetita.robust.optimize.q_at`); None when it has none.

    Parameters
    ----------
    certificate : Certificate
        From :func:`repetita.robust.optimized_certificate` (``info`` holds
        ``Q_nodes``).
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
    from repetita.robust.optimize import q_at

    nodes = certificate.info.get("Q_nodes")
    if nodes is None:
        return None
    Q = q_at(nodes, t, period)
    # The nodes are symmetric; the interpolation's rounding is taken out before eigvalsh.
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
        With an ``uncertainty`` (stiffness or matrix entries, or stiffness
        entries and a payload mass: module docstring) and a target.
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
    # The design keeps to input_fraction of the bound; the cycle carries the whole bound.
    full, task = task, task.within_input_fraction()
    unc = task.uncertainty
    if unc.payload is not None and not unc.parameters:
        raise InputError(
            "robust design needs stiffness parameters next to the payload "
            "(the design starts from their stand-in; module docstring)"
        )
    # The constant vertices of the stiffness part; with a payload the stand-in's
    # vertices are rebuilt along each round's cycle (module docstring).
    Delta_v = vertex_matrices(replace(task, uncertainty=replace(unc, payload=None)))
    if start is None or start.parametrization != "joint":
        # With the whole task: the ρ-optimal start keeps to the same fraction of the
        # bound, and carries the whole bound as any designed cycle does.
        start = optimize_cycle(full, parametrization="joint", progress=progress)

    def certify_full(cycle):
        return certify(cycle, unc, "optimized", run_audit=False)

    report(IterationReport("certify start", 0, float("nan")))
    cert0 = certify_full(start.cycle)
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
        Q = certificate_Q(best["cert"].certificate, t_grid, task.period)
        Dv = Delta_v
        if unc.payload is not None:
            # The certificate's Q_v and the payload's Δ in velocity coordinates, carried
            # to the stand-in's (q, p) along this round's starting cycle.
            Dv = payload_vertex_matrices(task, best["cycle"], t_grid[:-1])
            if Q is not None:
                Ti = np.linalg.inv(coordinate_change(best["cycle"], t_grid))
                Q = np.swapaxes(Ti, -1, -2) @ Q @ Ti
                Q = 0.5 * (Q + np.swapaxes(Q, -1, -2))

        def objective(theta, Phi, Q=Q, Dv=Dv):
            steps = par.transition_steps(theta, dwell_steps=4)
            return -robustness_proxy(steps, Dv, power, Q)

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
        cert = certify_full(cycle)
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
            and _limit_excess(task, cycle.q, cycle.qd)[1] is None
        )
        if not (good and cert.eps_x > best["cert"].eps_x):
            break
        best = {
            "theta": theta,
            "cert": cert,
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
    # The cycle carries the bound it was designed within: learning on it keeps to it.
    cycle = dataclasses.replace(cycle, input_bound=tuple(map(float, full.input_bound)))
    if best["status"] != "start":
        message = (
            f"robust design: eps_x {cert.eps_x:.4g} (rho-optimal cycle: {cert0.eps_x:.4g}) "
            f"at spectral radius {fl.spectral_radius:.4g} <= {target:g}"
        )
        return DesignResult(
            task=full,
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
