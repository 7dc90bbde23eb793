"""The bounded learning step (repetita.signals.bounded) against independent solvers."""

import numpy as np
import pytest
from scipy.optimize import LinearConstraint, lsq_linear, minimize

from repetita.signals.bounded import active_intervals, bounded_step, project


def _problem(seed, n_rows=40, k=12):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n_rows, k))
    b = 10.0 * rng.standard_normal(n_rows)
    lam = 0.1
    return A, b, lam


def test_box_bound_matches_scipy_lsq_linear():
    # Identity basis: |u + z| ≤ ū is a box on z, which lsq_linear (a bounded-variable
    # least-squares solver, trust-region reflective) solves on its own.
    A, b, lam = _problem(0)
    k = A.shape[1]
    u = np.random.default_rng(1).uniform(-0.5, 0.5, (k, 1))
    bound = np.array([1.0])
    z = bounded_step(A.T @ A + lam * np.eye(k), -A.T @ b, np.eye(k), u, bound)
    ref = lsq_linear(
        np.vstack([A, np.sqrt(lam) * np.eye(k)]),
        np.concatenate([b, np.zeros(k)]),
        bounds=(-bound[0] - u[:, 0], bound[0] - u[:, 0]),
        tol=1e-12,
    )
    # Unbounded, the step leaves the box: the bound is active and the test means something.
    free = np.linalg.solve(A.T @ A + lam * np.eye(k), A.T @ b)
    assert np.max(np.abs(u[:, 0] + free)) > 1.5
    # Both interior-point (Clarabel, 1e-8) and TRF (1e-12) converge: agree to 1e-6.
    assert np.max(np.abs(z - ref.x)) < 1e-6


def test_hat_basis_matches_slsqp():
    # Two actuators, hats every 4 samples: the bound is on the interpolated samples, a
    # general linear constraint; scipy's trust-constr is the second solver.
    N, m, spacing = 24, 2, 4
    knots = N // spacing
    hats = np.zeros((N, knots))
    for i in range(N):
        s = i / spacing
        j = int(s) % knots
        w = s - int(s)
        hats[i, j] += 1 - w
        hats[i, (j + 1) % knots] += w
    B = np.kron(hats, np.eye(m))  # row-major samples, knot-major δw
    rng = np.random.default_rng(2)
    G = rng.standard_normal((N * m, N * m)) @ B
    e = 30.0 * rng.standard_normal(N * m)  # large enough that the free step leaves the bound
    lam = 0.05
    H = G.T @ G + lam * np.eye(B.shape[1])
    g = G.T @ e
    u = rng.uniform(-0.8, 0.8, (N, m))
    bound = np.array([1.0, 1.5])
    z = bounded_step(H, g, B, u, bound)
    ub = np.tile(bound, N)
    ref = minimize(
        lambda x: 0.5 * x @ H @ x + g @ x,
        np.zeros(B.shape[1]),
        jac=lambda x: H @ x + g,
        hess=lambda x: H,
        constraints=[LinearConstraint(B, -ub - u.ravel(), ub - u.ravel())],
        method="trust-constr",
        options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000},
    )
    assert ref.status in (1, 2)  # converged on the gradient or on the step
    nxt = u + (B @ z).reshape(N, m)
    assert np.all(np.abs(nxt) <= bound * (1 + 1e-7))  # Clarabel's feasibility tolerance
    assert np.any(np.abs(nxt) >= bound * (1 - 1e-6))  # and the bound is active
    # Two solvers of the same strictly convex QP (Clarabel's interior point and scipy's
    # trust-region SQP): the same minimiser to their tolerances.
    assert np.max(np.abs(z - ref.x)) < 1e-5


def test_projection_and_active_runs():
    u = np.array([[0.0, 2.0], [3.0, 2.0], [3.0, -1.0], [0.5, -4.0]])
    bound = np.array([2.5, 2.0])
    p = project(u, bound)
    assert np.array_equal(p, [[0.0, 2.0], [2.5, 2.0], [2.5, -1.0], [0.5, -2.0]])
    runs = active_intervals(p, bound, dt=0.002)
    got = [(r.actuator, r.first, r.last, r.sign) for r in runs]
    assert got == [(1, 0, 1, 1), (0, 1, 2, 1), (1, 3, 3, -1)]
    assert runs[1].duration == pytest.approx(0.004)
    assert project(u, None) is u and active_intervals(u, None, 0.002) == []
