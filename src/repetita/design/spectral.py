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

import casadi as cs
import numpy as np

from repetita.floquet import magnus4_exponent

__all__ = [
    "expm_sx",
    "magnus4_step",
    "spectral_surrogate",
    "surrogate_value",
]


def expm_sx(X, squarings: int = 3, order: int = 8):
    """Matrix exponential of a small symbolic matrix by scaling and squaring.

    ``exp(X) = (T_order(X / 2^s))^(2^s)`` with the Taylor polynomial ``T_order``.
    The Magnus exponents here have ``‖X‖ ≲ 2`` (about 0.05 s times the SCARA's
    fastest rate of ~30 1/s), so after three halvings the truncation error is
    below ``0.25^9/9! ≈ 1e-11``.

    Parameters
    ----------
    X : casadi SX or MX, shape (n, n)
    squarings, order : int
    """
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


def magnus4_step(A1, A2, h: float):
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

    Returns
    -------
    casadi SX or MX, shape (n, n)
        The step transition matrix (Taylor exponential, :func:`expm_sx`).
    """
    return expm_sx(magnus4_exponent(A1, A2, h))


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
