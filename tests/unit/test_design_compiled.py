"""The design NLP with the task's numbers as parameters, and its compiled derivatives."""

from __future__ import annotations

from dataclasses import replace

import casadi as cs
import numpy as np
import pytest
from scipy.linalg import expm

from repetita.design.joint_space import JointSpaceMoves
from repetita.design.optimize import _derivative_options
from repetita.design.spectral import spectral_surrogate
from repetita.design.task import default_task


@pytest.fixture(scope="module")
def moves():
    return JointSpaceMoves(default_task())


def _nlp(par, theta, p=None):
    Phi, g = par.nlp(theta) if p is None else par.nlp(theta, p)
    return spectral_surrogate(Phi), g, Phi


def test_parameters_hold_the_task_and_give_the_same_nlp(moves):
    # The dwell blocks of p are exp(A(x_k) d) by scipy's expm (an independent
    # exponential); the moves' blocks are the waypoints and move times as written.
    task = moves.task
    p = moves.nlp_parameters()
    nx, n = moves.arm.nx, moves.arm.n
    x0 = moves.arm.state(task.q[0], np.zeros(n))
    ref = expm(moves.arm.jacobian(x0) * task.waypoints[0].dwell)
    # Two exponentials of the same 4x4 matrix (norm ~6, three squarings): round-off.
    np.testing.assert_allclose(p[: nx * nx].reshape(nx, nx), ref, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(p[nx * nx : nx * nx + 2 * n], np.ravel(task.q[[0, 1]]))
    assert p[nx * nx + 2 * n] == task.waypoints[0].move
    # The NLP with p as symbols, given these values, is the NLP with constants.
    theta = cs.MX.sym("theta", moves.n_params)
    P = cs.MX.sym("p", len(p))
    const = cs.Function("c", [theta], list(_nlp(moves, theta)))
    param = cs.Function("p", [theta, P], list(_nlp(moves, theta, P)))
    th = np.random.default_rng(1).normal(0.0, 0.05, moves.n_params)
    for a, b in zip(const(th), param(th, p)):
        # Same operations on the same numbers: equal to the last bits.
        np.testing.assert_allclose(a.full(), b.full(), rtol=1e-14, atol=0)


def test_compiled_derivatives_match_the_interpreted_ones(moves):
    # Independent: CasADi's own AD evaluated in its virtual machine.
    theta = cs.MX.sym("theta", moves.n_params)
    p = moves.nlp_parameters()
    P = cs.MX.sym("p", len(p))
    f, g, _ = _nlp(moves, theta, P)
    fast = _derivative_options(theta, P, f, g, moves.constraint_jacobian(theta, P), True)
    if "grad_f" not in fast:
        pytest.skip("no C compiler (or REPETITA_COMPILE=0): the NLP stays interpreted")
    grad = cs.Function("gf", [theta, P], [f, cs.gradient(f, theta)])
    jac = cs.Function("jg", [theta, P], [g, cs.jacobian(g, theta)])
    th = np.random.default_rng(2).normal(0.0, 0.05, moves.n_params)
    for compiled, interpreted in ((fast["grad_f"], grad), (fast["jac_g"], jac)):
        a, b = compiled(th, p), interpreted(th, p)
        assert a[1].sparsity() == b[1].sparsity()
        for x, y in zip(a, b):
            # The same expression graph, compiled C against the virtual machine:
            # the order of floating-point operations may differ, so round-off.
            scale = max(1.0, float(np.max(np.abs(y.full()))))
            np.testing.assert_allclose(x.full(), y.full(), rtol=0, atol=1e-12 * scale)


def test_tasks_of_one_structure_share_the_compiled_code(monkeypatch, tmp_path, moves):
    # The cache key is the C source: a task with other waypoints, dwell and move
    # times has the same source (its numbers are parameters), so no new library.
    # The step exponentials' squarings are part of the source: this task needs as
    # many as the seed task (its steps' norms round to the same multiple of 4).
    monkeypatch.setenv("REPETITA_CACHE", str(tmp_path))
    task = moves.task
    w = task.waypoints
    other = replace(task, waypoints=(replace(w[0], q=(0.3, 0.1), dwell=0.3, move=1.2), w[1]))
    assert JointSpaceMoves(other).squarings == moves.squarings
    libraries = []
    for t in (task, other):
        par = JointSpaceMoves(t)
        theta = cs.MX.sym("theta", par.n_params)
        p = cs.MX.sym("p", len(par.nlp_parameters()))
        f, g, _ = _nlp(par, theta, p)
        if "grad_f" not in _derivative_options(
            theta, p, f, g, par.constraint_jacobian(theta, p), True
        ):
            pytest.skip("no C compiler (or REPETITA_COMPILE=0)")
        libraries.append(sorted(x.name for x in tmp_path.glob("*.so")))
    assert len(libraries[0]) == 2  # grad_f and jac_g
    assert libraries[1] == libraries[0]
    assert not np.allclose(JointSpaceMoves(other).nlp_parameters(), moves.nlp_parameters())


@pytest.fixture(scope="module")
def limited_moves():
    """Seed 000's task on the SCARA as a chain with a speed and a position limit."""
    pytest.importorskip("pinocchio")
    from repetita.models import load_params
    from repetita.models.robot_data import bundled_robot

    chain = load_params(bundled_robot("scara.toml"))
    chain = chain.with_joint(0, velocity_limit=2.0).with_joint(1, lower=-10.0, upper=0.0)
    moves = JointSpaceMoves(replace(default_task(), params=chain, model="scara.toml"))
    assert moves.n_limits == 2
    return moves


@pytest.mark.parametrize("which", ["preset", "chain with limits"])
def test_constraint_jacobian_is_the_ad_jacobian(which, request):
    # Independent: CasADi's AD through the mapped input (and joint) functions, on
    # the NLP with constants and with parameters.
    moves = request.getfixturevalue("moves" if which == "preset" else "limited_moves")
    theta = cs.MX.sym("theta", moves.n_params)
    p = moves.nlp_parameters()
    P = cs.MX.sym("p", len(p))
    th = np.random.default_rng(4).normal(0.0, 0.05, moves.n_params)
    for sym, val in ((None, []), (P, p)):
        args = [theta] if sym is None else [theta, sym]
        _, g = moves.nlp(*args)
        ours = moves.constraint_jacobian(*args)
        ref = cs.jacobian(g, theta)
        assert ours.sparsity() == ref.sparsity()  # block diagonal, dense blocks
        fn = cs.Function("j", args, [ours, ref])
        a, b = fn(th, *([val] if sym is not None else []))
        # Forward AD of the same SX expressions in two orders: round-off only.
        scale = float(np.max(np.abs(b.full())))
        np.testing.assert_allclose(a.full(), b.full(), rtol=0, atol=1e-13 * scale)


def test_symbolic_parameters_need_single_dwell_steps(moves):
    theta = cs.MX.sym("theta", moves.n_params)
    p = cs.MX.sym("p", len(moves.nlp_parameters()))
    with pytest.raises(ValueError, match="dwell_steps = 1"):
        moves.transition_steps(theta, dwell_steps=4, p=p)


def test_a_derivative_beyond_the_source_limit_stays_interpreted(monkeypatch, tmp_path):
    """A function whose C is longer than max_source_bytes is not compiled (None)."""
    from repetita.models import compiled

    monkeypatch.setenv("REPETITA_CACHE", str(tmp_path))
    x = cs.SX.sym("x", 3)
    fn = cs.Function("small", [x], [cs.sin(x) * x])
    if compiled._compiler() is None:
        pytest.skip("no C compiler")
    assert compiled.compiled_function(fn, max_source_bytes=10) is None
    assert not any(tmp_path.iterdir())  # nothing was compiled
    fast = compiled.compiled_function(fn, max_source_bytes=1_000_000)
    assert fast is not None
    v = np.array([0.1, -0.7, 2.0])
    np.testing.assert_allclose(fast(v).full().ravel(), np.sin(v) * v, rtol=1e-15)
