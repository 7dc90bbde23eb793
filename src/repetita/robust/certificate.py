"""Quadratic robustness certificates ``V = x̄ᵀ M(t) x̄`` for periodic systems (seed 000, §2.3).

A periodic ``M(t) ≻ 0`` certifies ``ε`` when constraint C4,

    N(t) + ε (Δ_vᵀ M + M Δ_v) ≺ 0,    N = M A + Ṁ + Aᵀ M,

holds at every vertex ``Δ_v = Σ_j s_j b_j Δ_j`` (``s ∈ {±1}^m``) of the box and
every time sample. At one sample the largest such ε is closed-form
(:func:`sample_eps`), so ``ε_x = min_k ε̄(t_k)`` needs no LMI solver.

Two ways to get ``M(t)`` live here:

* :func:`paper_certificate` — Algorithm 1 as published: the near-singular
  reduction (eqs. 11–12), the Floquet transform (eq. 8), ``M_y`` from eq. 9 and
  ``M(t)`` from eq. 10;
* :func:`lyapunov_certificate` — no reduction: the periodic solution of
  ``M A + Ṁ + Aᵀ M = −Q(t)`` (:func:`periodic_lyapunov`).

The optimised certificate (:mod:`repetita.robust.optimize`) maximises ε over
``Q(t)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from repetita.robust.system import CertificateGrid
from repetita.robust.uncertainty import vertex_signs

__all__ = [
    "Certificate",
    "lyapunov_certificate",
    "pair_bounds",
    "paper_certificate",
    "periodic_lyapunov",
    "positive_definite",
    "rcef",
    "sample_eps",
    "vertex_perturbations",
]

#: Eigenvalues of −N below this fraction of the largest count as zero: C4 is
#: then not met at that sample (ε̄ = 0) rather than met by rounding.
_DEFINITE_RTOL = 1e-12


@dataclass(frozen=True, eq=False)
class Certificate:
    """A robustness certificate: ``ε_x`` and the per-sample bound ``ε̄(t)``.

    Attributes
    ----------
    method : str
        ``"paper"``, ``"lyapunov"`` or ``"optimized"``.
    eps_x : float
        ``min_k ε̄(t_k)``: the certified fraction of the bounds (dimensionless).
    t : ndarray, shape (K+1,)
        Sample times, s.
    eps_bar : ndarray, shape (K+1,)
        Largest ε meeting C4 at each sample (``inf`` where the Δ-term vanishes).
    t_min : float
        Sample time where ``ε̄`` is smallest, s.
    M : ndarray, shape (K+1, r, r)
        The Lyapunov matrix at the samples (reduced coordinates for ``paper``
        with a reduction, ``r < n``).
    success : bool
        ``M ≻ 0`` and ``N ≺ 0`` at every sample (so ``ε_x > 0``).
    message : str
    info : dict
        Method details (rank and tolerance of the reduction, ``ε_y``, iterations, …).
    """

    method: str
    eps_x: float
    t: np.ndarray
    eps_bar: np.ndarray
    t_min: float
    M: np.ndarray
    success: bool
    message: str
    info: dict[str, Any] = field(default_factory=dict)

    def _repr_html_(self) -> str:
        """A short table and ε̄(t), for notebooks."""
        from repetita.report.notebook import notebook_html

        return notebook_html(
            self,
            f"Certificate ({self.method})",
            [
                ("certified ε_x", f"{self.eps_x:.6g}"),
                ("smallest at t (s)", f"{self.t_min:.4g}"),
            ],
        )

    def plot(self, ax=None):
        """``ε̄(t)`` over the cycle with the time where it is smallest.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.robust import eps_bar_plot

        return eps_bar_plot(self, ax=ax)


def _sym(X):
    return 0.5 * (X + np.swapaxes(X, -1, -2).conj())


def vertex_perturbations(Delta: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """``Δ_v(t_k) = Σ_j s_j b_j Δ_j(t_k)`` for one vertex of each ± pair.

    Parameters
    ----------
    Delta : ndarray, shape (m, K, n, n)
    bounds : ndarray, shape (m,)

    Returns
    -------
    ndarray, shape (2^(m−1), K, n, n)
    """
    signs = vertex_signs(len(bounds)) * np.asarray(bounds)[None, :]
    return np.einsum("vj,jkab->vkab", signs, Delta)


def pair_bounds(N: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Largest ε for ``N + ε S_v ≺ 0`` and for ``N − ε S_v ≺ 0``, per vertex and sample.

    With ``−N = W⁻ᵀ W⁻¹`` (``N ≺ 0``), ``N + ε S ≺ 0`` iff ``ε λ_max(Wᵀ S W) < 1``
    and ``N − ε S ≺ 0`` iff ``−ε λ_min(Wᵀ S W) < 1``: a generalised eigenvalue
    problem per vertex, solved in closed form.

    Parameters
    ----------
    N : ndarray, shape (K, n, n)
        ``M A + Ṁ + Aᵀ M`` at the samples (symmetric).
    S : ndarray, shape (V, K, n, n)
        ``Δ_vᵀ M + M Δ_v`` for one vertex of each ± pair.

    Returns
    -------
    plus, minus : ndarray, shape (V, K)
        The bounds for the vertices ``+s_v`` and ``−s_v`` (``inf`` if unbounded).
    ok : ndarray of bool, shape (K,)
        Where ``N`` is negative definite (elsewhere the bounds are meaningless).
    """
    N = _sym(np.asarray(N, float))
    S = _sym(np.asarray(S, float))
    w, U = np.linalg.eigh(-N)
    scale = np.max(np.abs(w), axis=-1)
    ok = w[:, 0] > _DEFINITE_RTOL * scale
    w_safe = np.where(ok[:, None], w, 1.0)
    W = U / np.sqrt(np.abs(w_safe))[:, None, :]
    G = np.swapaxes(W, -1, -2)[None] @ S @ W[None]
    lam = np.linalg.eigvalsh(_sym(G))
    hi, lo = lam[..., -1], -lam[..., 0]
    with np.errstate(divide="ignore"):
        plus = np.where(hi > 0, 1.0 / np.where(hi > 0, hi, 1.0), np.inf)
        minus = np.where(lo > 0, 1.0 / np.where(lo > 0, lo, 1.0), np.inf)
    return plus, minus, ok


def positive_definite(M: np.ndarray) -> np.ndarray:
    """Whether each ``M_k`` (K, n, n) is positive definite beyond rounding, (K,) bool.

    Parameters
    ----------
    M : ndarray, shape (K, n, n)
        Symmetrised before the test.

    Returns
    -------
    ndarray of bool, shape (K,)
        Smallest eigenvalue above a small relative tolerance times the largest
        eigenvalue modulus.
    """
    wm = np.linalg.eigvalsh(_sym(np.asarray(M, float)))
    return wm[:, 0] > _DEFINITE_RTOL * np.max(np.abs(wm), axis=-1)


def sample_eps(N: np.ndarray, S: np.ndarray, M: np.ndarray | None = None) -> np.ndarray:
    """Largest ε meeting C4 at every box vertex, per sample (closed form).

    Parameters
    ----------
    N : ndarray, shape (K, n, n)
        ``M A + Ṁ + Aᵀ M`` at the samples (symmetric).
    S : ndarray, shape (V, K, n, n)
        ``Δ_vᵀ M + M Δ_v`` for one vertex of each ± pair (see :func:`pair_bounds`).
    M : ndarray, shape (K, n, n), optional
        If given, samples where ``M`` is not positive definite get ε̄ = 0.

    Returns
    -------
    ndarray, shape (K,)
        ε̄ (0 where ``N`` is not negative definite, ``inf`` where all ``S`` vanish).
    """
    plus, minus, ok = pair_bounds(N, S)
    eps = np.minimum(plus.min(axis=0), minus.min(axis=0))
    if M is not None:
        ok &= positive_definite(M)
    return np.where(ok, eps, 0.0)


def _finish(method, t, eps_bar, M, info, what="M(t)") -> Certificate:
    k = int(np.argmin(eps_bar))
    eps_x = float(eps_bar[k])
    success = eps_x > 0
    if success:
        msg = f"certified eps_x = {eps_x:.4g} (smallest at t = {t[k]:.4g} s)"
    else:
        msg = f"no certificate: {what} fails C4 or positivity at t = {t[k]:.4g} s"
    return Certificate(method, eps_x, t, eps_bar, float(t[k]), M, success, msg, info)


# -- the periodic Lyapunov equation ---------------------------------------------------------------
def periodic_lyapunov(steps: np.ndarray, t: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Periodic solutions of ``M A + Ṁ + Aᵀ M = −Q(t)`` on a grid, for a stack of ``Q``.

    Along ``x̄(t)``, ``d/dt (x̄ᵀ M x̄) = −x̄ᵀ Q x̄``, so going backwards

        M(t_k) = F_kᵀ M(t_{k+1}) F_k + ∫ Φ(s, t_k)ᵀ Q(s) Φ(s, t_k) ds,

    with the step matrices ``F_k = Φ(t_{k+1}, t_k)`` (the integral by the
    trapezoidal rule). Only forward transition matrices appear, so this is well
    conditioned however small the singular values of ``Φ(T)`` are. Periodicity
    ``M(T) = M(0)`` is the Stein equation ``M₀ = Φ(T)ᵀ M₀ Φ(T) + W``, W the
    integral over one period.

    Parameters
    ----------
    steps : ndarray, shape (K, n, n)
        ``F_k``.
    t : ndarray, shape (K+1,)
        Grid times, s.
    Q : ndarray, shape (P, K+1, n, n)
        ``P`` right-hand sides at the grid times (symmetric).

    Returns
    -------
    ndarray, shape (P, K+1, n, n)
        ``M`` at the grid times; ``M[:, 0]`` equals ``M[:, -1]``.
    """
    Q = np.asarray(Q, float)
    P, K1, n, _ = Q.shape
    K = K1 - 1
    h = np.diff(t)
    nn = n * n
    Qf = Q.reshape(P, K1, nn)
    Mz = np.empty((K1, P, nn))
    G = np.empty((K1, n, n))
    Mz[K] = 0.0
    G[K] = np.eye(n)
    # Row-major vec: vec(Fᵀ X F) = vec(X) @ kron(F, F), one small GEMM per step;
    # the Kronecker products of all steps at once (the same products as np.kron).
    kron = np.einsum("kab,kcd->kacbd", steps, steps).reshape(K, nn, nn)
    for k in range(K - 1, -1, -1):
        Mz[k] = (Mz[k + 1] + 0.5 * h[k] * Qf[:, k + 1]) @ kron[k] + 0.5 * h[k] * Qf[:, k]
        G[k] = G[k + 1] @ steps[k]
    PhiT = G[0]
    # Stein equation for all right-hand sides at once.
    lhs = np.eye(nn) - np.kron(PhiT, PhiT).T
    M0 = np.linalg.solve(lhs, Mz[0].T).T.reshape(P, n, n)
    M0 = 0.5 * (M0 + np.swapaxes(M0, -1, -2))
    M = np.moveaxis(Mz.reshape(K1, P, n, n), 0, 1) + np.einsum("kba,pbc,kcd->pkad", G, M0, G)
    return 0.5 * (M + np.swapaxes(M, -1, -2))


def lyapunov_certificate(grid: CertificateGrid, Q: np.ndarray | None = None) -> Certificate:
    """The certificate from the periodic solution of ``M A + Ṁ + Aᵀ M = −Q``.

    With ``N = −Q`` exactly, C4 at each sample is the generalised eigenvalue
    problem of :func:`sample_eps`.

    Parameters
    ----------
    grid : CertificateGrid
        With ``steps``.
    Q : ndarray, shape (n, n) or (K+1, n, n), optional
        Positive definite; default the identity.
    """
    n = grid.steps.shape[1]
    K1 = len(grid.t)
    Q = np.eye(n) if Q is None else np.asarray(Q, float)
    Qk = np.broadcast_to(Q, (K1, n, n)) if Q.ndim == 2 else Q
    M = periodic_lyapunov(grid.steps, grid.t, Qk[None])[0]
    Dv = vertex_perturbations(grid.Delta, grid.bounds)
    S = np.swapaxes(Dv, -1, -2) @ M[None] + M[None] @ Dv
    eps_bar = sample_eps(-Qk, S, M)
    return _finish("lyapunov", grid.t, eps_bar, M, {})


# -- Algorithm 1 ----------------------------------------------------------------------------------
def rcef(X: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Reduced column echelon form of one matrix (Gauss–Jordan on the columns).

    Parameters
    ----------
    X : ndarray, shape (n, r)
    tol : float
        Pivots below ``tol · max|X|`` count as zero.

    Returns
    -------
    ndarray, shape (n, r)
        Columns of the same span, each with a leading 1 in a pivot row that is
        zero in every other column; zero columns last.
    """
    R = np.array(X, dtype=float).T  # row echelon form of Xᵀ is rcef(X)ᵀ
    rows, cols = R.shape
    thresh = tol * max(np.max(np.abs(R)), 1e-300)
    lead = 0
    for c in range(cols):
        if lead >= rows:
            break
        piv = lead + int(np.argmax(np.abs(R[lead:, c])))
        if abs(R[piv, c]) <= thresh:
            R[lead:, c] = 0.0
            continue
        R[[lead, piv]] = R[[piv, lead]]
        R[lead] /= R[lead, c]
        others = np.arange(rows) != lead
        R[others] -= np.outer(R[others, c], R[lead])
        lead += 1
    return R.T


def _expm_neg(Lam: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``exp(−t_k Λ)`` for all k, by eigen-decomposition (or expm if Λ is defective)."""
    # scipy.linalg is imported where the paper's method needs it: the other
    # certificates run without it, and its import costs ~0.1 s of a short command.
    from scipy.linalg import expm

    d, V = np.linalg.eig(Lam)
    if np.linalg.cond(V) < 1e8:
        Vinv = np.linalg.inv(V)
        return (V[None] * np.exp(-np.outer(t, d))[:, None, :]) @ Vinv[None]
    return expm(-t[:, None, None] * Lam[None])


def _log_monodromy(Phi_T: np.ndarray) -> np.ndarray:
    """A logarithm of the monodromy: principal branch on the eigenvalues.

    ``scipy.linalg.logm`` can return a valid but strongly non-normal logarithm
    when two eigenvalues sit on both sides of the negative real axis (a
    rotation by π per period). The eigen-decomposition gives the principal
    branch of each eigenvalue and keeps a normal monodromy's logarithm normal;
    ``logm`` is the fallback for defective (ill-conditioned) eigenvectors.
    """
    from scipy.linalg import logm

    d, V = np.linalg.eig(Phi_T)
    if np.all(d != 0) and np.linalg.cond(V) < 1e6:
        L = (V * np.log(d.astype(complex))) @ np.linalg.inv(V)
        if np.max(np.abs(L.imag)) <= 1e-12 * max(np.max(np.abs(L)), 1.0):
            return L.real
        return L
    return logm(Phi_T)


def paper_certificate(grid: CertificateGrid, tol: float = 1e-8) -> Certificate:
    """Algorithm 1 of seed 000: the robustness test as published.

    Steps (seed 000 numbering):

    1. ``Φ(t)`` (eq. 7), from :func:`repetita.floquet.transition_matrices`.
    2. If a singular value of ``Φ(T) = U Σ Vᵀ`` is below ``tol`` (absolute:
       ``Φ(0) = I`` sets the scale), keep the columns ``U_χ`` of the others
       and use the periodic basis ``x̄ = U rcef(Φ̃(t)) x̂`` with
       ``Φ̃ = Uᵀ Φ U_χ`` (eqs. 11–12). The errors along the dropped
       directions are assumed to stay zero (this is what can make the test
       unsound). In the reduced coordinates ``Φ̂ = U_χᵀ Φ U_χ`` is the
       transition matrix and ``Δ̂_j = U_χᵀ Δ_j U rcef(Φ̃)``: the oblique
       projection ``[I 0] Uᵀ`` that the echelon form implies.
    3. ``Λ = ln(Φ̂(T)) / T`` (eq. 8), the principal logarithm. When Φ̂(T) has
       negative or complex eigenvalues Λ is complex and so is ``M_y``
       (Hermitian); for real errors ``x̂ᵀ M x̂ = x̂ᵀ Re(M) x̂``, so C4 is
       checked on the real parts, which is exact for real trajectories.
    4. ``M_y`` from eq. 9 (with ``ᵀ`` read as ``ᴴ``). Normalisation: trace
       ``M_y = 1``. Then the optimum is ``M_y ∝ X`` with ``Λᴴ X + X Λ = −I``
       (every feasible ``M_y`` dominates ``X`` up to scale), so eq. 9 is a
       Lyapunov equation, and ``ε_y = 1 / tr X``. C4 is homogeneous in M, so
       the normalisation does not change ``ε_x``.
    5. ``M(t) = L⁻ᴴ M_y L⁻¹`` (eq. 10), ``L = Φ̂(t) Φ̂(T)^{−t/T}``; with
       ``L̇ = Â L − L Λ`` the left side of C4 is
       ``M Â + Ṁ + Âᵀ M = L⁻ᴴ (Λᴴ M_y + M_y Λ) L⁻¹ = −ε_y L⁻ᴴ L⁻¹``, exactly.
    6. ``ε_x = min_k ε̄(t_k)`` by :func:`sample_eps`.

    Parameters
    ----------
    grid : CertificateGrid
        With ``Phi``.
    tol : float
        Singular values of ``Φ(T)`` below it are treated as zero.
    """
    from scipy.linalg import expm, solve_continuous_lyapunov

    Phi, t, T = grid.Phi, grid.t, grid.period
    n = Phi.shape[1]
    U, sv, _ = np.linalg.svd(Phi[-1])
    r = max(int(np.sum(sv >= tol)), 1)
    Uc = U[:, :r]
    Phit = np.swapaxes(U, 0, 1)[None] @ Phi @ Uc[None]  # (K+1, n, r), eq. 11
    Phih = Phit[:, :r, :]  # = U_χᵀ Φ U_χ
    # rcef(Φ̃) = Φ̃ (top block)⁻¹ while the top block is invertible: the pivot
    # rows stay the first r rows, as at t = 0 where Φ̃ = [I; 0].
    cond = np.linalg.cond(Phih)
    if not np.all(cond < 1e14):
        # U_χᵀ Φ(t) U_χ singular: the echelon basis jumps there and L(t)⁻¹ does
        # not exist, so Algorithm 1 has no certificate to offer.
        k = int(np.argmax(np.where(np.isfinite(cond), cond, np.inf)))
        info = {"rank": r, "n": n, "tol": tol, "singular_values": sv}
        eps0 = np.zeros_like(t)
        cert = _finish("paper", t, eps0, np.zeros((len(t), r, r)), info, "the reduced basis")
        msg = f"no certificate: the reduced transition matrix is singular at t = {t[k]:.4g} s"
        return dataclasses.replace(cert, t_min=float(t[k]), message=msg)
    R = Phit @ np.linalg.inv(Phih)
    P = U[None] @ R  # periodic basis, eq. 12
    PhihT = Phih[-1]
    with np.errstate(all="ignore"):
        Lam = _log_monodromy(PhihT) / T
    if not np.all(np.isfinite(Lam)):
        info = {"rank": r, "tol": tol, "singular_values": sv}
        return _finish("paper", t, np.zeros_like(t), np.zeros((len(t), r, r)), info, "log Φ(T)")
    if np.iscomplexobj(Lam) and np.max(np.abs(Lam.imag)) <= 1e-12 * max(np.max(np.abs(Lam)), 1):
        Lam = Lam.real
    X = solve_continuous_lyapunov(Lam.conj().T, -np.eye(r))
    X = 0.5 * (X + X.conj().T)
    eps_y = 1.0 / float(np.trace(X).real)
    My = X * eps_y  # trace 1
    L = Phih @ _expm_neg(Lam, t)
    Linv = np.linalg.inv(L)
    LinvH = np.swapaxes(Linv, -1, -2).conj()
    Mh = (LinvH @ My[None] @ Linv).real
    Nh = (-eps_y * (LinvH @ Linv)).real
    Dv = vertex_perturbations(grid.Delta, grid.bounds)
    Dh = Uc.T[None, None] @ Dv @ P[None]
    S = np.swapaxes(Dh, -1, -2) @ Mh[None] + Mh[None] @ Dh
    eps_bar = sample_eps(Nh, S, Mh)
    info = {
        "rank": r,
        "n": n,
        "tol": tol,
        "singular_values": sv,
        "eps_y": eps_y,
        "complex_log": bool(np.iscomplexobj(Lam)),
        "periodicity_defect": float(np.max(np.abs(R[-1] - R[0]))),
        "log_residual": float(np.max(np.abs(expm(T * Lam) - PhihT))),
    }
    return _finish("paper", t, eps_bar, Mh, info)
