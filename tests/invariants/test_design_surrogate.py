"""The design's smooth stand-in for the spectral radius against the eigenvalues.

``exp J(Φ) = ‖Φ^k‖_F^{1/k}`` (k = 2^s) bounds ρ(Φ) from above and tends to it
as k grows (Gelfand's formula). For ``Φ = V diag(μ) V⁻¹`` with one dominant
multiplier the bound is ``ρ (c + Σ_{i>1} c_i |μ_i/ρ|^{2k})^{1/2k}``, with c the
squared norm of the dominant eigenprojection: it is checked here against ρ from
``numpy.linalg.eigvals``, a different algorithm.
"""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest

from repetita.design.spectral import spectral_surrogate, surrogate_value


def _monodromy(rho=0.7, seed=3):
    """A non-normal Φ = V diag(μ) V⁻¹ with ρ = 0.7 and the others at most 0.4."""
    rng = np.random.default_rng(seed)
    V = np.eye(4) + 0.3 * rng.normal(size=(4, 4))
    return V @ np.diag([rho, -0.4, 0.2, 0.05]) @ np.linalg.inv(V), V


@pytest.mark.parametrize("squarings", [3, 4, 6])
def test_surrogate_bounds_and_tends_to_the_spectral_radius(squarings):
    Phi, V = _monodromy()
    rho = np.abs(np.linalg.eigvals(Phi)).max()
    P = cs.SX.sym("P", 4, 4)
    J = cs.Function("J", [P], [spectral_surrogate(P, squarings)])
    symbolic = float(np.exp(float(J(Phi))))
    # The CasADi expression and its numpy twin are the same number up to round-off.
    assert symbolic == pytest.approx(surrogate_value(Phi, squarings), rel=1e-12)
    k = 2**squarings
    # ρ ≤ ‖Φ^k‖_F^{1/k} (Gelfand), and ‖Φ^k‖_F ≤ ‖V‖₂ ‖diag(μ)^k‖_F ‖V⁻¹‖₂
    # = cond(V) ρ^k (1 + Σ (μ_i/ρ)^{2k})^{1/2} ≤ 2 cond(V) ρ^k, as |μ_i/ρ| ≤ 4/7.
    assert rho <= symbolic <= rho * (2 * np.linalg.cond(V)) ** (1.0 / k)


def test_surrogate_of_a_normal_matrix_is_its_spectral_radius():
    # Diagonal Φ: ‖Φ^k‖_F^{1/k} = ρ (1 + Σ (μ_i/ρ)^{2k})^{1/2k}; with μ = (0.5, 0.1) and
    # k = 16 the correction is (1 + 0.2^32)^{1/32} - 1 ≈ 1e-24: ρ to round-off.
    Phi = np.diag([0.5, 0.1])
    P = cs.SX.sym("P", 2, 2)
    J = cs.Function("J", [P], [spectral_surrogate(P, 4)])
    assert float(np.exp(float(J(Phi)))) == pytest.approx(0.5, rel=1e-14)
    assert surrogate_value(Phi, 4) == pytest.approx(0.5, rel=1e-14)
