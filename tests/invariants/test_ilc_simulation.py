"""Invariants of the simulated redundant arm under Cartesian feedback (seed 002)."""

from dataclasses import replace

import casadi as cs
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from repetita.ilc.loop import linearised_loop
from repetita.models import deluca3r
from repetita.paths import straight_line, straight_path
from repetita.plants.cartesian import CartesianGains, feedback_function
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.plants.protocol import Plant


@pytest.fixture(scope="module")
def arm():
    return deluca3r()


@pytest.fixture(scope="module")
def plant(arm):
    return RedundantArmPlant(arm, straight_path())


def _smooth_feedforward(t):
    return np.column_stack([20 * np.sin(3 * t), -10 * np.cos(2 * t)])


def test_plant_follows_the_protocol(plant):
    assert isinstance(plant, Plant) and plant.resets


def test_compiled_rk4_matches_adaptive_integration(arm, plant):
    # Independent integrator: scipy's adaptive RK45 at rtol 1e-10 on the same law
    # (feedforward interpolated linearly, as the plant does). 8 RK4 steps per 25 ms
    # (h = 3.1 ms against closed-loop time constants above 14 ms) leave a global
    # error of order 1e-8 rad; 1e-6 allows for it.
    t = plant.t
    v = _smooth_feedforward(t)
    X = plant.simulate(v)
    law = feedback_function(arm, plant.gains)
    path = plant.path

    def rhs(tt, x):
        p, pd, _, phi = path.sample([tt])
        vv = np.array([np.interp(tt, t, v[:, j]) for j in range(2)])
        u = np.asarray(law(x, p[0], pd[0], phi[0], vv)[0]).ravel()
        return arm.dynamics(x, u)

    sol = solve_ivp(rhs, (0, t[-1]), plant.x0, t_eval=t, rtol=1e-10, atol=1e-12, max_step=0.0125)
    assert np.abs(sol.y.T - X).max() < 1e-6


def test_lifted_jacobian_matches_finite_differences(plant):
    # Central differences with h = 1e-4 N on a map that is smooth in v: truncation
    # O(h²) ~ 1e-10 of the entries (max ~2e-4 m/N); 1e-9 absolute covers it.
    v = _smooth_feedforward(plant.t)
    G = plant.lifted_jacobian(v)
    rng = np.random.default_rng(0)
    h = 1e-4
    for j in rng.choice(G.shape[1], 6, replace=False):
        dv = np.zeros(G.shape[1])
        dv[j] = h
        dv = dv.reshape(v.shape)
        ep = plant.run(v + dv).extras["task_error"].ravel()
        em = plant.run(v - dv).extras["task_error"].ravel()
        assert np.allclose(G[:, j], (ep - em) / (2 * h), atol=1e-9)


def test_regulation_lyapunov_function_decreases(arm):
    # Theorem of seed 002 (eqs. 5-7): for a fixed p_d, V = ½eᵀK_P e + ½q̇ᵀB q̇ never
    # increases and e -> 0. A "path" that stays at one point 0.1 m away from the
    # start does this; RK4 error is far below the decrease per sample.
    q0 = np.array([-np.pi / 2, 0.0, np.pi / 2])
    target = arm.end_effector(q0) + np.array([0.06, 0.08])
    hold = replace(straight_line(target, target + 1e-9, duration=6.0), q0=tuple(q0))
    plant = RedundantArmPlant(arm, hold, CartesianGains(rotate=False), dt=0.05)
    tr = plant.run(plant.initial_feedforward())
    q, qd = tr.extras["q"], tr.extras["qd"]
    e = tr.extras["task_error"]
    B = arm.mass_matrix(q)
    V = 0.5 * 200 * np.sum(e**2, axis=1) + 0.5 * np.einsum("ki,kij,kj->k", qd, B, qd)
    assert np.all(np.diff(V) <= 1e-9)
    assert np.linalg.norm(e[-1]) < 1e-3 * np.linalg.norm(e[0])


def test_eq26_matches_the_state_space_linearisation(arm):
    # Independent of eq. 26: linearise the full closed loop (momentum form + law of
    # eq. 18) by automatic differentiation and evaluate C (jωI − A)⁻¹ (B_p + jω B_v).
    gains = CartesianGains()
    q = np.array([0.0, np.pi / 2, np.pi])
    phi = 0.4
    law = feedback_function(arm, gains)
    x = cs.SX.sym("x", 6)
    pd = cs.SX.sym("pd", 2)
    vd = cs.SX.sym("vd", 2)
    xdot = arm.cs_dynamics(x, law(x, pd, vd, phi, cs.DM.zeros(2))[0])
    xbar = np.concatenate([q, np.zeros(3)])
    pbar = arm.end_effector(q)
    jac = cs.Function(
        "j", [x, pd, vd], [cs.jacobian(xdot, x), cs.jacobian(xdot, pd), cs.jacobian(xdot, vd)]
    )
    A, Bp, Bv = (np.asarray(m) for m in jac(xbar, pbar, np.zeros(2)))
    C = np.hstack([arm.task_jacobian(q), np.zeros((2, 3))])
    loop = linearised_loop(arm, gains, q, phi)
    omega = np.array([0.05, 1.0, 7.0, 40.0, 120.0])
    W = loop.W(omega)
    for k, w in enumerate(omega):
        ref = C @ np.linalg.solve(1j * w * np.eye(6) - A, Bp + 1j * w * Bv)
        assert np.allclose(W[k], ref, rtol=1e-9, atol=1e-12)
    # Static gain 1: the Theorem's e -> 0 for a constant reference.
    assert np.allclose(loop.W([1e-7])[0], np.eye(2), atol=1e-5)


def test_stronger_avoidance_keeps_the_arm_farther_from_the_singularity(arm):
    # Eq. 33 adds g·∇ln H (eq. 34 with numerator g): over ten learning trials of the
    # §5 path the smallest H(q) must grow with g, and link 1 must swing farther
    # (the "large motion of the first joint" of Fig. 18).
    from repetita.ilc.run import run_ilc
    from repetita.paths import singular_path
    from repetita.plants.cartesian import SingularityAvoidance

    h_min, q1_end = [], []
    for g in (0.0, 0.25, 2.5, 10.0):
        avoid = SingularityAvoidance(g) if g else None
        res = run_ilc(RedundantArmPlant(arm, singular_path(), avoidance=avoid), trials=10)
        h_min.append(min(tr.extras["manipulability"].min() for tr in res.history.trials))
        q1_end.append(res.history.trials[-1].extras["q"][-1, 0])
    assert np.all(np.diff(h_min) > 0)
    assert np.all(np.diff(q1_end) < 0)
