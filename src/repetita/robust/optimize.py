"""The optimised certificate: the largest ε a quadratic certificate of this family reaches.

Every periodic ``M(t) ≻ 0`` with ``N = M A + Ṁ + Aᵀ M ≺ 0`` is the periodic
solution of ``M A + Ṁ + Aᵀ M = −Q(t)`` for ``Q = −N``, so searching over
``Q(t) ≻ 0`` searches over all such certificates. ``Q`` is taken
piecewise linear in time (periodic hat functions on ``segments`` equal
segments) with a free symmetric matrix ``Q_i ⪰ 0`` at each node; ``M`` then
depends linearly on the ``S · n(n+1)/2`` parameters ``θ`` and is precomputed
once per basis element (:func:`~repetita.robust.certificate.periodic_lyapunov`).

With ``N = −Q`` exactly, C4 at the vertex v and sample k reads
``Q_k(θ) ∓ ε S_{v,k}(θ) ≻ 0``, linear in θ for fixed ε: maximising ε is a
generalised eigenvalue problem. It is solved by a Dinkelbach-type iteration:
given the best ε₀ so far, an SDP (:class:`~repetita.robust.lmi.SlotProblem`,
solved by Clarabel) maximises the margin at ε₀, measured relative to the
current ``Q``, on a working set of samples and within a trust region; the
new θ is then re-checked in closed form on every sample
(:func:`~repetita.robust.certificate.sample_eps`), and the samples where it is
tightest join the working set. Only closed-form values are ever reported, so
the result is the exact sampled-C4 bound of the returned ``M(t)``.
"""

from __future__ import annotations

import numpy as np

from repetita.robust.certificate import (
    Certificate,
    _finish,
    pair_bounds,
    periodic_lyapunov,
    positive_definite,
    vertex_perturbations,
)
from repetita.robust.lmi import SlotProblem
from repetita.robust.system import CertificateGrid

__all__ = [
    "STRUCTURES",
    "hat_basis",
    "optimized_certificate",
    "q_at",
    "structured_basis",
    "symmetric_basis",
]


def symmetric_basis(n: int) -> np.ndarray:
    """An orthonormal basis of symmetric n×n matrices (Frobenius), shape (n(n+1)/2, n, n).

    Parameters
    ----------
    n : int
        Matrix size.

    Returns
    -------
    ndarray, shape (n(n+1)/2, n, n)
        ``e_a e_aᵀ`` and ``(e_a e_bᵀ + e_b e_aᵀ)/√2`` for ``a < b``, row by row.
    """
    out = []
    for a in range(n):
        for b in range(a, n):
            E = np.zeros((n, n))
            if a == b:
                E[a, a] = 1.0
            else:
                E[a, b] = E[b, a] = 1.0 / np.sqrt(2.0)
            out.append(E)
    return np.array(out)


#: Families of ``Q_i`` the optimised certificate can search (see :func:`structured_basis`).
STRUCTURES = ("full", "pairs", "diagonal")


def structured_basis(n: int, structure: str = "full") -> np.ndarray:
    """An orthonormal basis of the symmetric matrices a node ``Q_i`` may take.

    Parameters
    ----------
    n : int
        Matrix size.
    structure : {"full", "pairs", "diagonal"}
        ``"full"``: every symmetric matrix (:func:`symmetric_basis`,
        n(n+1)/2 elements); ``"diagonal"``: diagonal matrices (n); ``"pairs"``:
        the diagonal and the entries coupling state ``i`` with ``i + n/2``
        (3n/2 elements; for an arm's ``(q, p)`` state, each joint's position
        with its own momentum).

    Returns
    -------
    ndarray, shape (B, n, n)
    """
    if structure == "full":
        return symmetric_basis(n)
    if structure not in STRUCTURES:
        raise ValueError(f"unknown structure {structure!r} (known: {', '.join(STRUCTURES)})")
    out = list(np.eye(n)[:, :, None] * np.eye(n)[:, None, :])
    if structure == "pairs":
        if n % 2:
            raise ValueError(f"'pairs' needs an even state dimension, got {n}")
        for i in range(n // 2):
            E = np.zeros((n, n))
            E[i, i + n // 2] = E[i + n // 2, i] = 1.0 / np.sqrt(2.0)
            out.append(E)
    return np.array(out)


def hat_basis(t: np.ndarray, period: float, segments: int) -> np.ndarray:
    """Periodic piecewise-linear hat functions on ``segments`` equal segments.

    Parameters
    ----------
    t : ndarray, shape (K,)
        Times, s (wrapped into one period).
    period : float
        s.
    segments : int
        Number of equal segments, hence of nodes (node i at ``i T / segments``).

    Returns
    -------
    ndarray, shape (segments, K)
        ``h_i(t_k)``; they sum to 1 at every time.
    """
    s = np.mod(np.asarray(t, float), period) / period * segments
    s = np.where(np.isclose(s, segments), 0.0, s)
    i0 = np.floor(s).astype(int) % segments
    w = s - np.floor(s)
    H = np.zeros((segments, len(s)))
    H[i0, np.arange(len(s))] += 1.0 - w
    H[(i0 + 1) % segments, np.arange(len(s))] += w
    return H


def q_at(nodes: np.ndarray, t: np.ndarray, period: float) -> np.ndarray:
    """``Q(t)`` of the optimised certificate at any times, from its node matrices.

    Parameters
    ----------
    nodes : ndarray, shape (S, n, n)
        ``Q_i`` at ``i T / S`` (``info["Q_nodes"]``).
    t : ndarray, shape (K,)
        Times, s.
    period : float
        s.

    Returns
    -------
    ndarray, shape (K, n, n)
        The periodic piecewise-linear interpolation (the hat functions of :func:`hat_basis`).
    """
    H = hat_basis(t, period, len(nodes))
    return np.tensordot(H.T, np.asarray(nodes, float), axes=1)


class _Family:
    """Precomputed ``M`` of every basis element of ``Q(t)``."""

    def __init__(self, grid: CertificateGrid, segments: int, structure: str = "full"):
        n = grid.steps.shape[1]
        E = structured_basis(n, structure)
        self.H = hat_basis(grid.t, grid.period, segments)  # (S, K+1)
        nb = len(E)
        K1 = len(grid.t)
        self.n, self.segments, self.nb, self.E = n, segments, nb, E
        self.P = segments * nb
        Qb = np.einsum("ik,bxy->ibkxy", self.H, E).reshape(self.P, K1, n, n)
        self.Mb = periodic_lyapunov(grid.steps, grid.t, Qb)  # (P, K+1, n, n)
        self.Mflat = self.Mb.reshape(self.P, -1)
        self.Dv = vertex_perturbations(grid.Delta, grid.bounds)  # (V, K+1, n, n)
        self.DvT = np.swapaxes(self.Dv, -1, -2)
        # vec Q_i = maps[i] @ θ; θ is ordered (segment, basis element).
        Ev = E.reshape(nb, n * n).T
        self.segment_maps = np.zeros((segments, n * n, self.P))
        for i in range(segments):
            self.segment_maps[i][:, i * nb : (i + 1) * nb] = Ev
        self.trace_row = np.tile(np.trace(E, axis1=1, axis2=2), segments)

    def identity_theta(self) -> np.ndarray:
        """θ for ``Q(t) = I``."""
        one = np.array([1.0 if np.count_nonzero(Eb) == 1 else 0.0 for Eb in self.E])
        return np.tile(one, self.segments)

    def evaluate(self, theta):
        """``(eps_bar (K+1,), plus (V,K+1), minus (V,K+1), M (K+1,n,n))`` for θ (closed form)."""
        n = self.n
        Qn = np.tensordot(theta.reshape(self.segments, self.nb), self.E, axes=1)  # nodes
        Q = np.tensordot(self.H.T, Qn, axes=1)
        M = (theta @ self.Mflat).reshape(-1, n, n)
        S = self.DvT @ M[None] + M[None] @ self.Dv
        plus, minus, ok = pair_bounds(-Q, S)
        ok &= positive_definite(M)
        plus = np.where(ok[None], plus, 0.0)
        minus = np.where(ok[None], minus, 0.0)
        eps_bar = np.minimum(plus.min(axis=0), minus.min(axis=0))
        return eps_bar, plus, minus, M

    def slot_data(self, triples):
        """Slot matrices (L, n*n, P) of ``vec Q_k`` and ``± vec S_{v,k}`` for ``(k, v, sign)``."""
        n, P = self.n, self.P
        Qs, Ss = [], []
        for k, v, sg in triples:
            Qs.append(np.tensordot(self.H[:, k], self.segment_maps, axes=1))
            Mk = self.Mb[:, k]  # (P, n, n)
            Sk = self.DvT[v, k][None] @ Mk + Mk @ self.Dv[v, k][None]
            Ss.append(sg * Sk.reshape(P, n * n).T)
        return np.array(Qs), np.array(Ss)


def _local_minima(curves: np.ndarray) -> list[tuple[float, int, int]]:
    """``(value, curve, k)`` at the periodic local minima of each curve (C, K+1)."""
    out = []
    c = curves[:, :-1]  # the last sample repeats the first (periodic)
    left, right = np.roll(c, 1, axis=1), np.roll(c, -1, axis=1)
    for ci, k in zip(*np.nonzero((c <= left) & (c <= right))):
        out.append((float(c[ci, k]), int(ci), int(k)))
    return out


def _tight_triples(plus, minus, n_take):
    """Up to ``n_take`` ``(k, v, sign)``: the local minima of every bound curve, smallest first."""
    V = plus.shape[0]
    curves = np.vstack([plus, minus])
    cand = sorted(_local_minima(curves))[:n_take]
    return [(k, ci % V, 1.0 if ci < V else -1.0) for _, ci, k in cand]


def _cover_triples(fam, plus, minus, per_node):
    """Samples at every node of ``Q(t)``, for the ``per_node`` tightest vertices and signs there.

    Every vertex at every node would be ``2^m`` slots per node (768 on a
    7-joint arm with 6 segments), and the SDP's cost grows faster than its
    number of cones; the vertices that bind elsewhere join the working set as
    the closed-form check finds them.
    """
    K = fam.H.shape[1] - 1
    V = plus.shape[0]
    curves = np.vstack([plus, minus])
    # sorted(set()) rather than np.unique, which imports numpy.ma (~10 ms) on first use.
    ks = sorted(set(np.round(np.arange(fam.segments) * K / fam.segments).astype(int).tolist()))
    out = []
    for k in ks:
        for ci in np.argsort(curves[:, k], kind="stable")[:per_node]:
            out.append((int(k), int(ci) % V, 1.0 if ci < V else -1.0))
    return out


def _row(triple, V):
    """Row of ``vstack([plus, minus])`` for a ``(k, v, sign)`` triple."""
    return triple[1] + (0 if triple[2] > 0 else V)


def _line_search(fam, theta0, theta1, e0, steps=(1.0, 0.5, 0.25)):
    """The best of ``θ₀ + α(θ₁ − θ₀)`` over a few step lengths α, by closed-form ε.

    The super-level sets ``{θ : ε(θ) ≥ e}`` are convex (LMIs in θ), so ε is
    quasi-concave along the segment: if a long step loses, a shorter one is the
    place to look. Returns ``(θ, ε, α, evaluation at α = 1, evaluation at θ or None)``.
    """
    best_a, best_e, best_eval, full = 0.0, e0, None, None
    for alpha in steps:
        ev = fam.evaluate(theta0 + alpha * (theta1 - theta0))
        if alpha == 1.0:
            full = ev
        e = float(ev[0].min())
        if e > best_e:
            best_a, best_e, best_eval = alpha, e, ev
        elif best_a > 0:
            break  # quasi-concave: past the peak
    return theta0 + best_a * (theta1 - theta0), best_e, best_a, full, best_eval


def optimized_certificate(
    grid: CertificateGrid,
    segments: int = 6,
    n_slots: int = 16,
    max_iter: int = 40,
    rtol: float = 2e-3,
    backend: str = "clarabel",
    trace: list | None = None,
    relative: bool = True,
    structure: str = "full",
    per_node: int = 4,
) -> Certificate:
    """Maximise the certified ε over piecewise-linear ``Q(t)`` (see the module docstring).

    Parameters
    ----------
    grid : CertificateGrid
        With ``steps``.
    segments : int
        Number of equal time segments of ``Q(t)``.
    n_slots : int
        Number of tightest (sample, vertex, sign) LMIs that start the working
        set, besides samples at every node of ``Q(t)``.
    max_iter : int
        Largest number of SDP solves.
    rtol : float
        Stop after a successful SDP step that improves ε by less than this fraction.
    backend : {"clarabel", "cvxpy"}
        How the SDP steps are passed to Clarabel (see :class:`~repetita.robust.lmi.SlotProblem`).
    trace : list, optional
        If given, gets one ``(iteration, slots, tau, eps, alpha, radius)`` per step.
    relative : bool
        Measure each SDP's margins relative to the current ``Q`` (the metric of
        the generalised eigenvalue problem); False measures them in absolute
        terms.
    structure : {"full", "pairs", "diagonal"}
        The family of each node ``Q_i`` (:func:`structured_basis`).
    per_node : int
        (Vertex, sign) pairs, the tightest there, that start the working set
        at each node of ``Q(t)`` (all ``2^m`` of them on a 2-parameter box).

    Returns
    -------
    Certificate
        ``info`` holds ``iterations``, ``segments``, ``eps_start`` (``Q = I``),
        ``sdp_failures``, ``theta`` and ``Q_nodes`` (the node matrices, for :func:`q_at`).
    """
    fam = _Family(grid, segments, structure)
    theta = fam.identity_theta()
    ev_cur = fam.evaluate(theta)
    eps_bar, plus, minus, M = ev_cur
    V = plus.shape[0]
    best = float(eps_bar.min())
    eps_start = best
    info = {"segments": segments, "eps_start": eps_start, "iterations": 0, "sdp_failures": 0}
    if not best > 0:
        return _finish("optimized", grid.t, eps_bar, M, info, "the Q = I start")
    problem = SlotProblem(
        fam.n, fam.P, fam.segment_maps, fam.trace_row, float(fam.trace_row @ theta), backend
    )
    cover = _cover_triples(fam, plus, minus, per_node)
    work = list(dict.fromkeys(cover + _tight_triples(plus, minus, n_slots)))
    radius = 0.5 * float(np.linalg.norm(theta))
    for it in range(1, max_iter + 1):
        Qs, Ss = fam.slot_data(work)
        info["iterations"] = it
        scale = None
        if relative:
            # Margins relative to the current Q: the step is then measured in
            # the metric of the generalised eigenvalue problem itself.
            scale = np.concatenate(
                [
                    (Qs @ theta).reshape(-1, fam.n, fam.n),
                    (fam.segment_maps @ theta).reshape(-1, fam.n, fam.n),
                ]
            )
        theta_sdp, tau = problem.solve(best, Qs, Ss, theta, radius, scale)
        if theta_sdp is None:
            info["sdp_failures"] += 1
            break
        if tau <= 1e-9 * max(1.0, float(np.max(np.abs(theta)))):
            break  # no θ beats ε₀ even on the working set: ε₀ is optimal there
        theta_new, e_new, alpha, ev_sdp, ev_new = _line_search(fam, theta, theta_sdp, best)
        gain = (e_new - best) / best
        if trace is not None:
            trace.append((it, len(work), tau, e_new, alpha, radius))
        if e_new > best:
            theta, best, ev_cur = theta_new, e_new, ev_new
        # Trust region: widen after a full step, shrink after a short one.
        radius *= 2.0 if alpha > 0.9 else (1.0 if alpha > 0.3 else 0.5)
        if 0 <= gain < rtol and alpha > 0:
            break  # converged: a successful step that barely helps
        # The working set gains the samples where the SDP step and the current
        # iterate are tightest, and loses those far from binding (bound above
        # 3 ε under the current θ), which keeps each SDP small.
        _, p_sdp, m_sdp, _ = ev_sdp
        _, p_cur, m_cur, _ = ev_cur
        add = _tight_triples(p_sdp, m_sdp, 8) + _tight_triples(p_cur, m_cur, 8)
        curves = np.vstack([p_cur, m_cur])
        work = [w for w in dict.fromkeys(work + add) if curves[_row(w, V), w[0]] < 3 * best]
    eps_bar, _, _, M = ev_cur  # the evaluation of θ, kept with it
    info["theta"] = theta
    info["Q_nodes"] = np.tensordot(theta.reshape(fam.segments, fam.nb), fam.E, axes=1)
    return _finish("optimized", grid.t, eps_bar, M, info)
