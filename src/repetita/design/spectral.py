"""Symbolic (CasADi) monodromy pieces and the smooth stand-in for the spectral radius.

The spectral radius ``ρ(Φ) = max |μ_i|`` of the monodromy is not differentiable
where the largest multipliers collide or swap, which is exactly where a
minimiser of ρ tends to go (several multipliers of equal modulus). The design
therefore minimises the smooth surrogate

    J(Φ) = (1 / 2k) log ‖Φ^k‖_F²,    k = 2^s,

which is differentiable wherever ``Φ^k ≠ 0`` and satisfies ``ρ(Φ) ≤ ‖Φ^k‖_F^{1/k}``
for every k, with equality in the limit ``k → ∞`` (Gelfand's formula). For a
diagonalisable ``Φ = V diag(μ) V⁻¹``, ``‖Φ^k‖_F²`` is a positive combination of
the ``|μ_i|^{2k}``: a soft maximum of the multiplier moduli whose sharpness
grows with k, and which also penalises the transient growth of a very
non-normal Φ. The default ``k = 16`` keeps the stand-in within a few per cent
of ρ while its gradient still sees every multiplier near the top. The
derivatives are exact (CasADi's algorithmic differentiation); ρ itself is
evaluated exactly afterwards by :func:`repetita.floquet.floquet` on the final
cycle, and that is the figure every result reports.
"""

from __future__ import annotations

import math

import casadi as cs
import numpy as np

from repetita.floquet import magnus4_exponent

__all__ = [
    "EXPM_TOLERANCE",
    "expm_sx",
    "magnus4_step",
    "spectral_surrogate",
    "squarings_for",
    "surrogate_value",
    "taylor_radius",
]


#: Relative backward error allowed in one Taylor step of :func:`expm_sx`: the
#: unit round-off, so that the design's step exponentials are as exact as
#: numpy's and only the Magnus truncation separates them from the analysis.
EXPM_TOLERANCE = 2.0**-53


def taylor_radius(order: int = 8, tol: float = EXPM_TOLERANCE) -> float:
    """Largest ``‖Y‖₁`` for which the degree-``order`` Taylor polynomial is exact to ``tol``.

    ``T_m(Y) = exp(Y + ΔY)`` with ``ΔY ≈ −Y^{m+1}/(m+1)!`` to leading order, so
    the relative backward error ``‖ΔY‖/‖Y‖`` is about ``‖Y‖^m/(m+1)!`` and
    stays below ``tol`` for ``‖Y‖ ≤ θ_m = ((m+1)! tol)^{1/m}`` (Al-Mohy and
    Higham, SIAM J. Matrix Anal. Appl. 31, 2009, eq. 3.1; θ₈ ≈ 0.05 for the
    unit round-off). Squaring keeps the relative backward error:
    ``T_m(Y)^{2^s} = exp(2^s (Y + ΔY))``.

    Parameters
    ----------
    order : int
        Taylor degree m.
    tol : float
        Relative backward error.

    Returns
    -------
    float
        ``θ_m``.
    """
    return float((math.factorial(order + 1) * tol) ** (1.0 / order))


def squarings_for(norm: float, order: int = 8, tol: float = EXPM_TOLERANCE) -> int:
    """The number of squarings ``s`` with ``norm / 2^s ≤ θ_m`` (:func:`taylor_radius`).

    Parameters
    ----------
    norm : float
        A bound on ``‖X‖₁`` of the exponent (dimensionless, ``h A``).
    order : int
        Taylor degree m.
    tol : float
        Relative backward error.

    Returns
    -------
    int
        ``max(0, ⌈log₂(norm / θ_m)⌉)``.

    Raises
    ------
    ValueError
        When ``norm`` is not a finite non-negative number.
    """
    norm = float(norm)
    if not (np.isfinite(norm) and norm >= 0.0):
        raise ValueError(f"the exponent's norm bound must be finite, got {norm!r}")
    theta = taylor_radius(order, tol)
    return 0 if norm <= theta else math.ceil(math.log2(norm / theta))


def expm_sx(X, norm_bound: float | None = None, *, squarings: int | None = None, order: int = 8):
    """Matrix exponential of a small symbolic matrix by scaling and squaring.

    ``exp(X) = (T_m(X / 2^s))^(2^s)`` with the Taylor polynomial ``T_m`` of
    degree ``order``. A symbolic exponent has no norm to choose ``s`` from
    while the graph is built, so the caller states a bound on ``‖X‖₁`` over
    the states the graph will be evaluated at, and ``s`` follows from it
    (:func:`squarings_for`): each halving of the bound's excess costs one
    matrix product, and an exponent within the bound is exact to round-off
    (relative backward error). A fixed ``s`` overflows as soon as an arm has
    a mode much faster than the step (a light wrist with real damping, a
    motor's back-EMF: ``‖hA‖`` in the hundreds).

    Parameters
    ----------
    X : casadi SX, MX or DM, or ndarray, shape (n, n)
        The exponent, dimensionless (``h A`` or a Magnus exponent).
    norm_bound : float, optional
        Bound on ``‖X‖₁`` (largest column sum of absolute values). Needed
        for a symbolic ``X`` unless ``squarings`` is given; for a numeric
        ``X`` its own norm is used.
    squarings : int, optional
        ``s`` itself, overriding the bound.
    order : int
        Taylor degree m.

    Returns
    -------
    casadi expression, shape (n, n)

    Raises
    ------
    ValueError
        For a symbolic ``X`` without a bound or a number of squarings.
    """
    if squarings is None:
        if norm_bound is None:
            if isinstance(X, (cs.SX, cs.MX)):
                raise ValueError("a symbolic exponent needs norm_bound or squarings")
            norm_bound = float(np.max(np.sum(np.abs(np.asarray(cs.DM(X))), axis=0)))
        squarings = squarings_for(norm_bound, order)
    if isinstance(X, np.ndarray):
        X = cs.DM(X)
    n = X.shape[0]
    Y = X / 2.0**squarings
    E = cs.DM.eye(n) + Y
    term = Y
    for i in range(2, order + 1):
        term = term @ Y / i
        E = E + term
    for _ in range(squarings):
        E = E @ E
    return E


def magnus4_step(A1, A2, h: float, norm_bound: float | None = None, *, squarings=None):
    """Transition matrix of one step, fourth-order Magnus (as :mod:`repetita.floquet`).

    ``expm(h/2 (A₁ + A₂) + √3/12 h² [A₂, A₁])`` with ``A₁, A₂`` at the Gauss
    points ``t0 + h (1/2 ∓ √3/6)``.

    Parameters
    ----------
    A1, A2 : casadi SX or MX, shape (n, n)
        ``A`` at the two Gauss points, 1/s. Callers may pass ``h A`` and
        ``h = 1`` to keep a symbolic step length out of ``h``.
    h : float
        Step length, s.
    norm_bound : float, optional
        Bound on ``‖Ω‖₁`` of the Magnus exponent, passed to :func:`expm_sx`.
    squarings : int, optional
        Passed to :func:`expm_sx`.

    Returns
    -------
    casadi SX or MX, shape (n, n)
        The step transition matrix (Taylor exponential, :func:`expm_sx`).
    """
    return expm_sx(magnus4_exponent(A1, A2, h), norm_bound, squarings=squarings)


def spectral_surrogate(Phi, squarings: int = 4):
    """``J = log ‖Φ^k‖_F² / (2k)`` with ``k = 2^squarings`` (see the module docstring).

    ``exp(J)`` is an upper bound on the spectral radius of ``Phi``.

    Parameters
    ----------
    Phi : casadi SX or MX, shape (n, n)
    squarings : int
        ``k = 2^squarings``; 4 gives k = 16.
    """
    P = Phi
    for _ in range(squarings):
        # Repeated squaring: k = 16 costs four products. With ρ between 1e-3 and
        # 1e3, Φ^16 stays far inside the double range.
        P = P @ P
    return cs.log(cs.sumsqr(P)) / (2.0 * 2**squarings)


def surrogate_value(Phi: np.ndarray, squarings: int = 4) -> float:
    """``exp(J)`` of :func:`spectral_surrogate` for a numeric monodromy (an upper bound on ρ).

    Parameters
    ----------
    Phi : ndarray, shape (n, n)
        Monodromy matrix.
    squarings : int
        ``k = 2^squarings``.

    Returns
    -------
    float
        ``‖Φ^k‖_F^(1/k) ≥ ρ(Φ)``.
    """
    k = 2**squarings
    return float(np.linalg.norm(np.linalg.matrix_power(np.asarray(Phi, float), k)) ** (1.0 / k))
