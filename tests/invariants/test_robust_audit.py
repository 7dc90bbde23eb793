"""Certificates against the audit, and the audit against an independent integrator."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from repetita.floquet import PeriodicSystem
from repetita.robust.audit import audit
from repetita.robust.certificate import (
    lyapunov_certificate,
    paper_certificate,
    vertex_perturbations,
)
from repetita.robust.lmi import direct_sdp_certificate
from repetita.robust.optimize import optimized_certificate
from repetita.robust.system import UncertainSystem, certificate_grid
from repetita.robust.uncertainty import UncertainParameter, Uncertainty

# Damped Mathieu equation  ẍ + c ẋ + (a + b cos t) x = 0,  uncertain stiffness δ on a.
T, A0, B0, C0 = 2 * np.pi, 1.0, 0.4, 0.2
D_STIFF = np.array([[0.0, 0.0], [-1.0, 0.0]])


def mathieu_A(t, delta=0.0):
    t = np.atleast_1d(t)
    out = np.zeros((len(t), 2, 2))
    out[:, 0, 1] = 1.0
    out[:, 1, 0] = -(A0 + B0 * np.cos(t)) - delta
    out[:, 1, 1] = -C0
    return out


def mathieu_delta(t):
    return np.broadcast_to(D_STIFF, (1, len(np.atleast_1d(t)), 2, 2)).copy()


@pytest.fixture(scope="module")
def mathieu():
    return UncertainSystem(PeriodicSystem(T, mathieu_A, 2), mathieu_delta, np.array([1.0]), ("k",))


@pytest.fixture(scope="module")
def mathieu_audit(mathieu):
    return audit(mathieu, eps_max=5.0, n_random=4, seed=3)


def rho_ivp(delta):
    """Spectral radius of the Mathieu monodromy by solve_ivp (DOP853, tight tolerances)."""

    def rhs(t, y):
        k = A0 + B0 * np.cos(t) + delta
        x1, x2, v1, v2 = y  # columns (x, ẋ) of Φ, row-major
        return [v1, v2, -k * x1 - C0 * v1, -k * x2 - C0 * v2]

    sol = solve_ivp(rhs, (0, T), np.eye(2).ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    return max(abs(np.linalg.eigvals(sol.y[:, -1].reshape(2, 2))))


def test_audit_matches_bisection_on_vertex_monodromies(mathieu_audit):
    # Reference: scan each vertex ray δ = ±ε with solve_ivp in steps of 0.02 (finer
    # than any instability tongue of this damped equation) up to just past the
    # audit's answer, then bisect the first crossing of ρ = 1.
    first = np.inf
    top = 1.05 * mathieu_audit.eps_unstable
    for sign in (1.0, -1.0):
        grid = np.append(np.arange(0.02, top, 0.02), top)
        lo = 0.0
        for eps in grid:
            if rho_ivp(sign * eps) >= 1.0:
                hi = eps
                break
            lo = eps
        else:
            continue
        for _ in range(20):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if rho_ivp(sign * mid) >= 1.0 else (mid, hi)
        first = min(first, hi)
    assert np.isfinite(first)
    # The audit brackets to rtol = 1e-3 and reports an ε it found unstable, so it
    # lies in [first, first·(1 + 1e-3)] up to the two integrators' error (~1e-8).
    assert mathieu_audit.eps_unstable >= first * (1 - 1e-6)
    assert mathieu_audit.eps_unstable <= first * (1 + 1.5e-3)


def test_certificates_are_below_the_audit(mathieu, mathieu_audit):
    grid = certificate_grid(mathieu)
    eps_u = mathieu_audit.eps_unstable
    lyap = lyapunov_certificate(grid).eps_x
    opt = optimized_certificate(grid, segments=8).eps_x
    paper = paper_certificate(certificate_grid(mathieu, want="Phi")).eps_x
    for eps in (lyap, opt, paper):
        assert 0 < eps < eps_u
    assert opt >= lyap  # the optimiser starts from Q = I and only accepts gains


def test_optimized_against_direct_sdp(mathieu):
    # §2.3's "expensive" approach: a piecewise-linear M(t) on 12 nodes, C4 at 4 samples
    # per segment, bisection with cvxpy + Clarabel. Both are quadratic certificates of
    # the same sampled condition from different families, so they agree only up to the
    # richness of each: the optimised one must reach the SDP's value within 5 %, and
    # neither may pass the true margin.
    grid = certificate_grid(mathieu)
    opt = optimized_certificate(grid, segments=8).eps_x

    def Dv(t):
        return vertex_perturbations(mathieu_delta(t), np.array([1.0]))

    sdp = direct_sdp_certificate(mathieu_A, Dv, np.linspace(0, T, 13), eps_hi=1.0, rtol=2e-3)
    assert sdp > 0.1
    assert opt >= 0.95 * sdp


@pytest.mark.parametrize("kind", ["stiffness", "damping"])
def test_arm_deltas_equal_perturbed_jacobians(seed_cycle, kind):
    # Stiffness and damping enter the model affinely, so Δ_j must equal the change of
    # the exact Jacobian of the perturbed arm per unit of the parameter.
    arm = seed_cycle.arm
    x = seed_cycle.x[::400]
    for j in range(arm.n):
        unc = Uncertainty((UncertainParameter(kind, 1.0, joint=j),))
        D = unc.delta_function(arm)(x)[0]
        link = arm.params.links[j]
        step = 0.25
        if kind == "stiffness":
            params = arm.params.with_link(j, stiffness=link.stiffness + step)
        else:
            params = arm.params.with_link(j, damping=link.damping + step)
        other = type(arm)(params)
        ref = (other.jacobian(x) - arm.jacobian(x)) / step
        # Affine in the parameter: exact up to rounding of entries of size ≲ 1e2.
        np.testing.assert_allclose(D, ref, atol=1e-9)


def test_npz_system_round_trip(tmp_path, mathieu):
    # The sampled (.npz) form of a system gives the same certificate as the function
    # form when the samples are dense: linear interpolation errs by O(h²) ≈ 1e-5.
    from repetita.robust.system import load_uncertain_system

    t = np.linspace(0, T, 2000, endpoint=False)
    path = tmp_path / "m.npz"
    np.savez(path, t=t, A=mathieu_A(t), period=T, Delta=D_STIFF[None], bounds=[1.0])
    sampled = load_uncertain_system(path)
    a = lyapunov_certificate(certificate_grid(mathieu)).eps_x
    b = lyapunov_certificate(certificate_grid(sampled)).eps_x
    assert b == pytest.approx(a, rel=1e-3)
    assert dataclasses.is_dataclass(sampled)


def _fd_N(M, A, t):
    """``M A + Ṁ + Aᵀ M`` with Ṁ by central differences at the interior samples."""
    h = t[2:] - t[:-2]
    Md = (M[2:] - M[:-2]) / h[:, None, None]
    Mi, Ai = M[1:-1], A[1:-1]
    return Mi @ Ai + Md + np.swapaxes(Ai, 1, 2) @ Mi


def test_paper_analytic_mdot_matches_finite_differences(mathieu):
    # Without a reduction, eq. 10 and L̇ = A L − L Λ give N = −ε_y L⁻ᴴ L⁻¹ in closed
    # form. Differentiating the returned M(t) numerically must give the same C4 bound.
    grid = certificate_grid(mathieu, want="Phi")
    cert = paper_certificate(grid)
    assert cert.info["rank"] == 2
    U = np.linalg.svd(grid.Phi[-1])[0]  # the coordinates x̄ = U x̂ of the certificate
    A = U.T @ mathieu.system.A(grid.t) @ U
    N = _fd_N(cert.M, A, grid.t)
    D = U.T @ vertex_perturbations(grid.Delta, grid.bounds) @ U
    S = np.swapaxes(D, -1, -2)[:, 1:-1] @ cert.M[1:-1] + cert.M[1:-1] @ D[:, 1:-1]
    from repetita.robust.certificate import sample_eps

    # Central differences on h = 2π/500: O(h²) ≈ 2e-4 relative.
    np.testing.assert_allclose(sample_eps(N, S), cert.eps_bar[1:-1], rtol=2e-3)


def test_lyapunov_m_solves_the_periodic_equation(mathieu):
    # M A + Ṁ + Aᵀ M = −Q (Q = I) checked by differentiating M numerically.
    grid = certificate_grid(mathieu)
    cert = lyapunov_certificate(grid)
    N = _fd_N(cert.M, mathieu.system.A(grid.t), grid.t)
    # Trapezoid + central differences, both O(h²) with h = 2π/500.
    np.testing.assert_allclose(N, np.broadcast_to(-np.eye(2), N.shape), atol=2e-3)


def test_state_dependent_damping_certificates_are_sound(seed_cycle):
    # Damping enters through q̇ = M(q)⁻¹p, so Δ_j(t) changes along the cycle; every
    # method must still stay below what the audit finds.
    unc = Uncertainty(
        (UncertainParameter("damping", 1.0, joint=0), UncertainParameter("damping", 0.2, joint=1))
    )
    us = UncertainSystem.from_cycle(seed_cycle, unc)
    found = audit(us, eps_max=10.0, n_random=4, seed=1)
    assert found.eps_unstable is not None
    grid = certificate_grid(us)
    certs = [
        lyapunov_certificate(grid),
        optimized_certificate(grid),
        paper_certificate(certificate_grid(us, want="Phi")),
    ]
    for cert in certs:
        assert 0 < cert.eps_x < found.eps_unstable, cert.method
