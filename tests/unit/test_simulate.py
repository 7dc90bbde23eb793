"""Simulation modes against the exact solution of a linear one-link arm."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from repetita.models.arm import Arm, ArmParams, Link
from repetita.simulate import simulate, simulate_fixed_step, simulate_sampled

# One link in a horizontal plane with a spring and a damper: M is constant, so
# the arm is the linear system I θ̈ = −k θ − c θ̇ + u, with p = I θ̇.
LINK = Link(mass=1.2, length=0.5, com=0.2, inertia=0.03, stiffness=2.0, damping=0.4)
I_TOTAL = 0.03 + 1.2 * 0.2**2


def _arm():
    return Arm(ArmParams(links=(LINK,)))


def _A_B():
    # State (θ, p): θ̇ = p / I, ṗ = −k θ − c p / I + u.
    A = np.array([[0.0, 1.0 / I_TOTAL], [-2.0, -0.4 / I_TOTAL]])
    B = np.array([[0.0], [1.0]])
    return A, B


def test_sampled_mode_is_the_exact_zero_order_hold():
    arm = _arm()
    A, B = _A_B()
    dt = 0.002
    rng = np.random.default_rng(0)
    u = rng.normal(size=(400, 1))
    x0 = np.array([0.3, -0.1])
    res = simulate_sampled(arm, x0, u, dt)
    # Exact ZOH discretisation: expm of the augmented matrix [[A, B], [0, 0]] dt.
    E = expm(np.block([[A, B], [np.zeros((1, 3))]]) * dt)
    Ad, Bd = E[:2, :2], E[:2, 2:]
    x = x0.copy()
    for k in range(400):
        x = Ad @ x + Bd @ u[k]
    # RK4 with four sub-steps of 0.5 ms on rates of about 10 1/s: local error
    # (h λ)⁵/120 ≈ 1e-13, global about 1e-11.
    np.testing.assert_allclose(res.x[-1], x, atol=1e-10)
    assert res.x.shape == (401, 2)


def test_adaptive_and_fixed_step_match_the_exact_response_to_a_sine():
    arm = _arm()
    A, B = _A_B()
    w = 3.0

    def u(t):
        return np.sin(w * np.atleast_1d(t))[:, None]

    # Exact response: homogeneous part plus the steady sinusoid.
    H = np.linalg.solve(1j * w * np.eye(2) - A, B[:, 0])

    def x_exact(t):
        xs = np.imag(np.outer(np.exp(1j * w * t), H))
        return xs

    x0 = x_exact(np.array([0.0]))[0] + np.array([0.1, 0.0])
    t = np.linspace(0.0, 2.0, 201)
    hom = np.array([expm(A * tk) @ np.array([0.1, 0.0]) for tk in t])
    exact = x_exact(t) + hom
    adaptive = simulate(arm, x0, u, t)
    # DOP853 at rtol 1e-9.
    np.testing.assert_allclose(adaptive.x, exact, atol=1e-8)
    fixed = simulate_fixed_step(arm, x0, u, np.linspace(0.0, 2.0, 2001))
    # RK4 with h = 1 ms: global error O(h⁴) ≈ 1e-11.
    np.testing.assert_allclose(fixed.x[::10], exact, atol=1e-9)
