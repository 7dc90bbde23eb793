"""Semidefinite programs for the certificates, built with cvxpy and solved by Clarabel.

* :class:`SlotProblem`: the step of the optimised certificate. For a fixed
  ``ε₀`` and a set of "slots" (a sample, a vertex and a sign each), find
  parameters ``θ`` of ``Q(t)`` near the current ``θ_c`` that maximise the
  margin τ in

      Q_k(θ) ∓ ε₀ S_{v,k}(θ) ⪰ τ B_k,   Q_i(θ) ⪰ τ B_i,   Σ_i tr Q_i = const,
      ‖θ − θ_c‖ ≤ r,

  with margin matrices ``B`` (the identity, or the current ``Q``).

  The trust region keeps the step where the constraints left out of the
  working set still hold; ``Q_i ⪰ τ I`` at the nodes keeps ``Q(t)`` positive
  definite between the slots. It is assembled for Clarabel directly; the
  same problem written in cvxpy is the reference (``backend="cvxpy"``).

  The slot data are cvxpy Parameters, so the problem is compiled once and
  re-solved with new samples and a new ε₀ (disciplined parametrised
  programming).
* :func:`direct_sdp_certificate`: the approach §2.3 of seed 000 calls
  expensive, used as an independent reference: a piecewise-linear ``M(t)``
  with free nodes, C4 imposed at the samples, ε found by bisection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SOLVER", "SlotProblem", "direct_sdp_certificate", "svec_rows"]

#: The conic solver for every LMI in the package (cvxpy's name for Clarabel).
SOLVER = "CLARABEL"
# cvxpy statuses accepted as solved (cp.OPTIMAL, cp.OPTIMAL_INACCURATE). cvxpy and
# clarabel are imported where used: importing cvxpy costs about a second, which
# every command-line call would pay otherwise.
_OK = ("optimal", "optimal_inaccurate")


@dataclass(frozen=True)
class _Csc:
    """A matrix in compressed sparse column form, with the attributes Clarabel reads.

    ``scipy.sparse.csc_matrix`` carries the same five attributes, but importing
    scipy.sparse costs about 0.1 s (its array-API layer imports all of numpy's
    submodules), more than the rest of a certificate's set-up.
    """

    data: np.ndarray
    indices: np.ndarray
    indptr: np.ndarray
    nnz: int
    shape: tuple[int, int]
    #: Sorted row indices, no duplicates: what :meth:`from_dense` builds.
    has_canonical_format: bool = True

    @classmethod
    def from_dense(cls, X) -> _Csc:
        """The nonzeros of a dense (m, n) array, column by column, rows ascending."""
        X = np.asarray(X, float)
        cols, rows = np.nonzero(X.T)
        counts = np.bincount(cols, minlength=X.shape[1])
        indptr = np.concatenate([[0], np.cumsum(counts)])
        return cls(X[rows, cols], rows, indptr, len(rows), X.shape)


def svec_rows(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row-major indices and weights of Clarabel's scaled upper-triangle ``svec``.

    ``svec(X) = w * vec(X)[idx]``: the upper triangle stacked column by column,
    off-diagonal entries scaled by √2 so that ``⟨svec X, svec Y⟩ = tr(X Y)``.

    Parameters
    ----------
    n : int
        Matrix size.

    Returns
    -------
    idx : ndarray of int, shape (n(n+1)/2,)
        Indices into the row-major ``vec(X)``.
    w : ndarray, shape (n(n+1)/2,)
        1 on the diagonal, √2 off it.
    """
    idx, w = [], []
    for j in range(n):
        for i in range(j + 1):
            idx.append(i * n + j)
            w.append(1.0 if i == j else np.sqrt(2.0))
    return np.array(idx), np.array(w)


class SlotProblem:
    """``max τ`` over ``θ`` subject to LMIs at a working set of slots.

    Parameters
    ----------
    n : int
        State dimension.
    n_params : int
        Length of ``θ``.
    segment_maps : ndarray, shape (S, n*n, n_params)
        ``vec Q_i = segment_maps[i] @ θ`` (row-major vec), the node matrices
        of ``Q(t)``.
    trace_row : ndarray, shape (n_params,)
        ``Σ_i tr Q_i = trace_row @ θ``.
    trace_value : float
        The normalisation of that sum.
    backend : {"clarabel", "cvxpy"}
        ``"clarabel"`` assembles the conic form directly (a few ms);
        ``"cvxpy"`` states the same problem in cvxpy and lets it compile to
        Clarabel, which costs about 0.4 s per solve for 100 slots (and 3–4 s
        for a parametrised, DPP version), too slow for the 2 s target; it is
        kept as the readable reference that the tests compare against.
    """

    def __init__(self, n, n_params, segment_maps, trace_row, trace_value, backend="clarabel"):
        if backend not in ("clarabel", "cvxpy"):
            raise ValueError(f"unknown backend {backend!r}")
        self.n, self.n_params = n, n_params
        self.segment_maps = np.asarray(segment_maps, float)
        self.trace_row = np.asarray(trace_row, float)
        self.trace_value = float(trace_value)
        self.backend = backend

    def solve(self, eps0, Q_slots, S_slots, center, radius, scale=None):
        """Solve ``max τ`` for one ε₀ (see the module docstring).

        Parameters
        ----------
        eps0 : float
        Q_slots, S_slots : ndarray, shape (L, n*n, n_params)
            ``vec Q_k = Q_slots[l] @ θ`` and ``± vec S_{v,k} = S_slots[l] @ θ``
            (the slot's sign included).
        center : ndarray, shape (n_params,)
        radius : float
            The trust region ``‖θ − center‖ ≤ radius``.
        scale : ndarray, shape (L + S, n, n), optional
            The matrices ``B`` of the margins ``… ⪰ τ B`` (slots, then nodes);
            default the identity.

        Returns
        -------
        theta : ndarray, shape (n_params,), or None if the solver failed
        tau : float or None
        """
        C = np.asarray(Q_slots, float) - float(eps0) * np.asarray(S_slots, float)
        C = np.concatenate([C, self.segment_maps], axis=0)
        B = np.broadcast_to(np.eye(self.n), (len(C), self.n, self.n)) if scale is None else scale
        if self.backend == "cvxpy":
            return self._solve_cvxpy(C, B, center, radius)
        return self._solve_clarabel(C, B, center, radius)

    def _solve_cvxpy(self, C, B, center, radius):
        import cvxpy as cp

        n = self.n
        theta, tau = cp.Variable(self.n_params), cp.Variable()
        cons = []
        for Cl, Bl in zip(C, B):
            X = cp.reshape(Cl @ theta, (n, n), order="C")
            cons.append(0.5 * (X + X.T) - tau * Bl >> 0)
        cons.append(self.trace_row @ theta == self.trace_value)
        cons.append(cp.norm(theta - center) <= radius)
        prob = cp.Problem(cp.Maximize(tau), cons)
        try:
            with _sigint_after():
                prob.solve(solver=SOLVER)
        except cp.error.SolverError:
            return None, None
        if prob.status not in _OK:
            return None, None
        return np.asarray(theta.value), float(tau.value)

    def _solve_clarabel(self, C, B, center, radius):
        import clarabel

        n, P = self.n, self.n_params
        idx, w = svec_rows(n)
        # Symmetrise the rows, then take the scaled upper triangle.
        Ct = C.reshape(-1, n, n, P)
        Ct = 0.5 * (Ct + np.swapaxes(Ct, 1, 2))
        sv = Ct.reshape(-1, n * n, P)[:, idx, :] * w[None, :, None]  # (L, d, P)
        L, d = sv.shape[0], len(idx)
        eye_sv = np.asarray(B, float).reshape(L, n * n)[:, idx] * w[None, :]
        # Variables x = (θ, τ); each cone's slack is s = b − A x.
        A_psd = np.concatenate([-sv.reshape(L * d, P), eye_sv.reshape(L * d, 1)], axis=1)
        A_eq = np.append(self.trace_row, 0.0)[None, :]
        A_soc = np.zeros((P + 1, P + 1))
        A_soc[1:, :P] = -np.eye(P)
        A = np.vstack([A_eq, A_soc, A_psd])
        b = np.concatenate(
            [[self.trace_value], [radius], -np.asarray(center, float), np.zeros(L * d)]
        )
        q = np.zeros(P + 1)
        q[-1] = -1.0
        cones = [clarabel.ZeroConeT(1), clarabel.SecondOrderConeT(P + 1)]
        cones += [clarabel.PSDTriangleConeT(n)] * L
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        # The step only has to point uphill: its result is re-checked in closed
        # form, so a 1e-7 gap is plenty and saves about a third of the iterations.
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-7
        with _sigint_after():
            solver = clarabel.DefaultSolver(
                _Csc.from_dense(np.zeros((P + 1, P + 1))), q, _Csc.from_dense(A), b, cones, settings
            )
            sol = solver.solve()
        if str(sol.status) not in ("Solved", "AlmostSolved"):
            return None, None
        x = np.asarray(sol.x)
        return x[:P], float(x[P])


def _sigint_after():
    """Hold a SIGINT until a Clarabel solve returns, then raise it.

    Clarabel's Rust code calls back into Python for LAPACK; a KeyboardInterrupt
    raised inside that call panics in Rust and prints its backtrace. One solve
    takes milliseconds to seconds, so the interrupt still comes promptly.
    """
    from repetita import interrupt

    return interrupt.deferred()


def direct_sdp_certificate(A, Delta_v, nodes, eps_hi, rtol=1e-3, per_segment=4):
    """Largest ε for which a piecewise-linear ``M(t)`` meets C4 at the samples (reference).

    ``M`` is linear between ``nodes`` (periodic: ``M(T) = M(0)``), so ``Ṁ`` is
    constant on each segment. For a fixed ε, ``M_i ⪰ I`` and
    ``M A + Ṁ + Aᵀ M + ε (Δ_vᵀ M + M Δ_v) ⪯ −I`` at ``per_segment`` samples in
    each segment (both vertex signs) is an LMI feasibility problem; ε is
    bisected. This is the dense parametrisation seed 000 §2.3 avoids as
    expensive; here it serves as an independent check on small systems.

    Parameters
    ----------
    A : callable
        ``A(times)`` → (K, n, n).
    Delta_v : callable
        ``Delta_v(times)`` → (V, K, n, n), one vertex per ± pair.
    nodes : ndarray, shape (S+1,)
        Node times from 0 to the period.
    eps_hi : float
        Upper end of the bisection (must be infeasible or the answer is capped).
    rtol : float
        Relative width of the final bracket.
    per_segment : int
        Samples per segment where C4 is imposed (both ends included).

    Returns
    -------
    float
        The largest feasible ε found (0 if even ε = 0 is infeasible).
    """
    import cvxpy as cp

    nodes = np.asarray(nodes, float)
    S = len(nodes) - 1
    n = A(nodes[:1]).shape[1]
    Ms = [cp.Variable((n, n), symmetric=True) for _ in range(S)]
    eps = cp.Parameter(nonneg=True)
    cons = [Mi >> np.eye(n) for Mi in Ms]
    for i in range(S):
        a, b = nodes[i], nodes[i + 1]
        Ma, Mb = Ms[i], Ms[(i + 1) % S]
        Md = (Mb - Ma) / (b - a)
        ts = np.linspace(a, b, per_segment)
        Ak = A(ts)
        Dk = Delta_v(ts)
        for j, tj in enumerate(ts):
            w = (tj - a) / (b - a)
            Mt = (1 - w) * Ma + w * Mb
            base = Mt @ Ak[j] + Ak[j].T @ Mt + Md
            for v in range(Dk.shape[0]):
                Sv = Dk[v, j].T @ Mt + Mt @ Dk[v, j]
                for sign in (1.0, -1.0):
                    X = base + sign * eps * Sv
                    cons.append(0.5 * (X + X.T) << -np.eye(n))
    prob = cp.Problem(cp.Minimize(0), cons)

    def feasible(e):
        eps.value = e
        try:
            with _sigint_after():
                prob.solve(solver=SOLVER)
        except cp.error.SolverError:
            return False
        return prob.status in _OK

    if not feasible(0.0):
        return 0.0
    lo, hi = 0.0, float(eps_hi)
    if feasible(hi):
        return hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return lo
