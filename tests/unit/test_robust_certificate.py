"""Unit tests of the certificate mathematics on systems with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov

from repetita.floquet import PeriodicSystem
from repetita.robust.certificate import (
    lyapunov_certificate,
    paper_certificate,
    periodic_lyapunov,
    rcef,
    sample_eps,
)
from repetita.robust.optimize import hat_basis, optimized_certificate, symmetric_basis
from repetita.robust.system import UncertainSystem, certificate_grid


def lti(A, Delta, bounds=(1.0,), period=1.0):
    A = np.asarray(A, float)
    return UncertainSystem.from_arrays([0.0], A[None], period, np.asarray(Delta, float), bounds)


def test_sample_eps_matches_bisection_on_eigenvalues():
    # Independent check: bisect ε on λ_max(N ± ε S) < 0 directly.
    rng = np.random.default_rng(1)
    n, K, V = 4, 5, 2
    X = rng.standard_normal((K, n, n))
    N = -(X @ np.swapaxes(X, 1, 2) + 0.1 * np.eye(n))
    Y = rng.standard_normal((V, K, n, n))
    S = Y + np.swapaxes(Y, -1, -2)
    eps = sample_eps(N, S)
    for k in range(K):

        def ok(e, k=k):
            return all(
                np.linalg.eigvalsh(N[k] + sg * e * S[v, k]).max() < 0
                for v in range(V)
                for sg in (1, -1)
            )

        lo, hi = 0.0, 1e3
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        # 80 halvings of 1e3 leave a bracket far below 1e-9 relative.
        assert eps[k] == pytest.approx(lo, rel=1e-9)


def test_sample_eps_zero_when_not_definite():
    N = np.array([np.diag([-1.0, 0.5])])
    S = np.array([[np.eye(2)]])
    assert sample_eps(N, S)[0] == 0.0
    # M not positive definite also voids the sample.
    assert sample_eps(-np.eye(2)[None], S, M=np.diag([1.0, -1.0])[None])[0] == 0.0


@pytest.mark.parametrize("a", [0.5, 2.0])
def test_scaled_identity_gives_a_for_every_method(a):
    # A = −aI, Δ = I: A + εI is stable iff ε < a, and M = I certifies every ε < a.
    us = lti(-a * np.eye(3), np.eye(3)[None])
    # Paper: Φ, log and L are exact for a constant A (rounding only).
    assert paper_certificate(certificate_grid(us, want="Phi")).eps_x == pytest.approx(a, rel=1e-10)
    # Lyapunov: the trapezoidal rule on 1000 steps of e^{-2at} errs by O((a h)²) ~ 1e-6.
    grid = certificate_grid(us)
    assert lyapunov_certificate(grid).eps_x == pytest.approx(a, rel=1e-5)
    assert optimized_certificate(grid, segments=1).eps_x == pytest.approx(a, rel=1e-5)


def test_non_normal_lti_optimized_reaches_spectral_abscissa():
    # A + εI is stable iff ε < −max Re λ(A) = 1; quadratic certificates exist for every
    # ε < 1, but M = lyap(A, I) is poor because A is far from normal.
    A = np.array([[-1.0, 10.0], [0.0, -2.0]])
    grid = certificate_grid(lti(A, np.eye(2)[None]))
    lyap = lyapunov_certificate(grid).eps_x
    opt = optimized_certificate(grid, segments=1).eps_x
    assert lyap < 0.2
    assert opt <= 1.0 + 1e-6  # cannot beat the true margin
    assert opt >= 0.97  # "nearly": within 3 % of the spectral abscissa


def test_paper_handles_negative_multipliers_with_a_complex_log():
    # First half period: a rotation by π; second half: decay rates 1 and 2. Then
    # Φ(T) = −diag(e^{−1/2}, e^{−1}) has two distinct negative eigenvalues, which
    # have no real logarithm. With Δ = I the system A + εI is stable iff
    # ε < −ln(e^{−1/2}) / T = 0.5, and eq. 9's M_y certifies exactly that.
    T = 1.0
    rot = np.array([[0.0, 2 * np.pi], [-2 * np.pi, 0.0]])
    decay = np.diag([-1.0, -2.0])

    def A_fn(t):
        t = np.atleast_1d(t)
        return np.where((np.mod(t, T) < T / 2)[:, None, None], rot, decay)

    system = PeriodicSystem(T, A_fn, 2, breakpoints=(T / 2,))
    us = UncertainSystem(
        system, lambda t: np.broadcast_to(np.eye(2), (1, len(t), 2, 2)), np.array([1.0]), ("shift",)
    )
    cert = paper_certificate(certificate_grid(us, want="Phi"))
    assert cert.info["complex_log"]
    # Rounding only: Φ is a product of exact matrix exponentials.
    assert cert.info["log_residual"] < 1e-12
    assert cert.eps_x == pytest.approx(0.5, rel=1e-8)


def test_periodic_lyapunov_lti_matches_scipy():
    A = np.array([[-1.0, 3.0], [0.0, -0.5]])
    Q = np.array([[2.0, 0.3], [0.3, 1.0]])
    t = np.linspace(0, 1.0, 201)
    steps = np.broadcast_to(expm(A * (t[1] - t[0])), (200, 2, 2))
    M = periodic_lyapunov(steps, t, np.broadcast_to(Q, (201, 2, 2))[None])[0]
    ref = solve_continuous_lyapunov(A.T, -Q)
    # Trapezoidal rule, h = 5e-3, rates ≤ 2/s: relative error ~ (2h)²/12 ≈ 1e-5.
    np.testing.assert_allclose(M, np.broadcast_to(ref, M.shape), rtol=3e-5, atol=0)


def test_periodic_lyapunov_time_varying_matches_ode():
    # Mathieu-type A(t): compare M(0) with Φ, W = ∫ΦᵀQΦ and the Stein equation,
    # all from a high-accuracy solve_ivp run (an independent integrator).
    from scipy.integrate import solve_ivp
    from scipy.linalg import solve_discrete_lyapunov

    T = 2 * np.pi

    def A_fn(t):
        t = np.atleast_1d(t)
        out = np.zeros((len(t), 2, 2))
        out[:, 0, 1] = 1.0
        out[:, 1, 0] = -(1.0 + 0.4 * np.cos(t))
        out[:, 1, 1] = -0.3
        return out

    def rhs(t, y):
        Phi = y[:4].reshape(2, 2)
        dPhi = A_fn(t)[0] @ Phi
        return np.concatenate([dPhi.ravel(), (Phi.T @ Phi).ravel()])

    sol = solve_ivp(
        rhs, (0, T), np.concatenate([np.eye(2).ravel(), np.zeros(4)]), rtol=1e-11, atol=1e-12
    )
    PhiT, W = sol.y[:4, -1].reshape(2, 2), sol.y[4:, -1].reshape(2, 2)
    ref = solve_discrete_lyapunov(PhiT.T, W)
    us = UncertainSystem(
        PeriodicSystem(T, A_fn, 2), lambda t: np.zeros((1, len(t), 2, 2)), np.array([1.0]), ("x",)
    )
    grid = certificate_grid(us, max_step=T / 2000)
    M = periodic_lyapunov(grid.steps, grid.t, np.broadcast_to(np.eye(2), (len(grid.t), 2, 2))[None])
    # h = π/1000: trapezoidal error O(h²) ≈ 1e-6 relative.
    np.testing.assert_allclose(M[0, 0], ref, rtol=1e-5)
    np.testing.assert_allclose(M[0, -1], M[0, 0], rtol=1e-12)


def test_rcef_known_matrix_and_basis_invariance():
    X = np.array([[2.0, 4.0], [1.0, 3.0], [5.0, 1.0]])
    R = rcef(X)
    # Columns span the same space, the first two rows are the identity (pivots).
    np.testing.assert_allclose(R[:2], np.eye(2), atol=1e-14)
    np.testing.assert_allclose(R[2], np.linalg.solve(X[:2].T, X[2]), rtol=1e-12)
    C = np.array([[0.3, -2.0], [1.1, 0.4]])
    np.testing.assert_allclose(rcef(X @ C), R, atol=1e-12)  # rcef depends on the span only
    Z = np.array([[0.0, 1.0], [0.0, 2.0], [1.0, 3.0]])
    np.testing.assert_allclose(rcef(Z), [[1, 0], [2, 0], [0, 1]], atol=1e-14)  # pivots rows 1, 3


def test_bases():
    H = hat_basis(np.linspace(0, 2.0, 41), 2.0, 5)
    np.testing.assert_allclose(H.sum(axis=0), 1.0)
    np.testing.assert_allclose(H[:, 0], H[:, -1])  # periodic
    E = symmetric_basis(3)
    G = np.einsum("aij,bij->ab", E, E)
    np.testing.assert_allclose(G, np.eye(6), atol=1e-15)


def test_certify_unstable_nominal_claims_nothing():
    from repetita.robust.api import certify

    us = lti(0.1 * np.eye(2), np.eye(2)[None])
    for method in ("paper", "lyapunov", "optimized"):
        res = certify(us, method=method, n_random=0)
        assert res.eps_x == 0.0 and not res.success
        assert res.sound is True  # no claim, so nothing to refute
        assert res.spectral_radius > 1
        assert "not stable" in res.message


def test_result_plot_marks_the_minimum():
    from repetita.robust.api import certify

    A = np.array([[-1.0, 10.0], [0.0, -2.0]])
    res = certify(lti(A, np.eye(2)[None]), method="lyapunov", n_random=0)
    fig = res.plot()
    ax = fig.axes[0]
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_xdata(), res.certificate.t)
    # The marker sits at (t_min, ε_x); the audit's ε_unstable is drawn as well.
    marker = ax.get_lines()[2]
    assert marker.get_xdata()[0] == res.certificate.t_min
    assert marker.get_ydata()[0] == res.eps_x
    assert any("audit" in t.get_text() for t in ax.get_legend().get_texts())


def test_csc_holder_matches_scipy_sparse():
    # The SDP's matrices reach Clarabel in this holder instead of scipy.sparse
    # (robust/lmi.py); the reference is scipy's own conversion, entry for entry.
    import scipy.sparse as sp

    from repetita.robust.lmi import _Csc

    rng = np.random.default_rng(3)
    X = rng.normal(size=(7, 5)) * (rng.random((7, 5)) < 0.4)
    X[:, 2] = 0.0  # an empty column
    ours, ref = _Csc.from_dense(X), sp.csc_matrix(X)
    assert ours.shape == ref.shape and ours.nnz == ref.nnz
    np.testing.assert_array_equal(ours.indptr, ref.indptr)
    np.testing.assert_array_equal(ours.indices, ref.indices)
    np.testing.assert_array_equal(ours.data, ref.data)
    assert _Csc.from_dense(np.zeros((3, 3))).nnz == 0
