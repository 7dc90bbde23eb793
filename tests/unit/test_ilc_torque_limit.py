"""Cartesian ILC within the actuators' torque limit (repetita.ilc.bounded)."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.ilc.bounded import project_feedforward
from repetita.ilc.run import run_ilc
from repetita.models.loader import load_arm
from repetita.paths import example_path
from repetita.plants.factory import make_ilc_plant
from repetita.plants.ilc_params import ILCPlantParams, ilc_plant_params_from_mapping


def test_the_projection_is_the_nearest_feedforward_within_the_limit():
    """Against scipy's trust-constr on the same problem: a second algorithm."""
    from scipy.optimize import LinearConstraint, minimize

    rng = np.random.default_rng(3)
    N, n, d = 6, 3, 2
    A = rng.normal(size=(N, n, d))
    v = rng.normal(size=(N, d))
    tau = rng.uniform(-1.0, 1.0, size=(N, n))
    limit = np.full(n, 1.2)
    v_new = v + 2.0 * rng.normal(size=(N, d))  # far enough to leave the limit
    out = project_feedforward(v_new, v, tau, A, limit)
    pred = tau + np.einsum("kij,kj->ki", A, out - v)
    # Clarabel's tolerance (1e-8) on the constraint.
    assert np.all(np.abs(pred) <= limit + 1e-7)
    C = np.zeros((N * n, N * d))
    for k in range(N):
        C[k * n : (k + 1) * n, k * d : (k + 1) * d] = A[k]
    off = (tau - np.einsum("kij,kj->ki", A, v)).ravel()
    ref = minimize(
        lambda x: 0.5 * np.sum((x - v_new.ravel()) ** 2),
        v.ravel(),
        jac=lambda x: x - v_new.ravel(),
        hess=lambda x: np.eye(N * d),
        constraints=[LinearConstraint(C, -np.tile(limit, N) - off, np.tile(limit, N) - off)],
        method="trust-constr",
        options={"gtol": 1e-12, "xtol": 1e-12, "maxiter": 5000},
    )
    # Two solvers of the same convex QP: agree to their tolerances (1e-6 here).
    np.testing.assert_allclose(out.ravel(), ref.x, atol=1e-6)
    # An update that fits is returned as it is.
    small = v + 1e-6 * rng.normal(size=(N, d))
    assert project_feedforward(small, v, tau, A, np.full(n, 10.0)) is small


def test_a_last_trial_beyond_the_limit_is_never_asked_for_more():
    """Where the feedback alone exceeded the limit, the bound is the last torque."""
    A = np.ones((1, 1, 1))
    tau = np.array([[3.0]])
    out = project_feedforward(np.array([[1.0]]), np.zeros((1, 1)), tau, A, np.array([2.0]))
    assert out[0, 0] <= 1e-7  # the torque may not grow past 3 N m; v = 0 is allowed


@pytest.fixture(scope="module")
def straight():
    return load_arm("deluca3r"), example_path("straight")


def test_the_torque_sensitivity_is_the_laws_own(straight):
    """``A = ∂τ/∂v`` against a central difference of the free law at the trial's states
    (the law is linear in v: the difference is exact to rounding, 1e-9 relative)."""
    arm, path = straight
    plant = make_ilc_plant(arm, path)
    rng = np.random.default_rng(0)
    trial = plant.run(rng.normal(size=(plant.t.size, 2)), 0)
    tau, A = plant.torque_sensitivity(trial)
    np.testing.assert_allclose(tau, trial.extras["torques"], rtol=1e-12, atol=1e-12)
    k, h = 17, 1e-3
    for j in range(2):
        dv = np.zeros(2)
        dv[j] = h
        args = [trial.x[k], plant.p_ref[k], plant.v_ref[k], plant._frame_ref[:, k]]
        up = np.asarray(plant._free_law(*args, trial.feedforward[k] + dv)[0]).ravel()
        dn = np.asarray(plant._free_law(*args, trial.feedforward[k] - dv)[0]).ravel()
        fd = plant.torque_map @ (up - dn) / (2 * h)
        np.testing.assert_allclose(A[k][:, j], fd, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("method", ["deluca-designed", "norm-optimal"])
def test_learning_stays_within_the_torque_limit_and_still_converges(straight, method):
    """Seed 002's example 1 with the limit at 0.8 of the free run's largest torques.

    Measured over 10 trials: deluca-designed's free torques peak at 29.2 / 27.2 / 8.62
    N m; within 0.8 of them every update is projected, joint 1 sits on its limit for
    0.175 s of the last trial, and the RMS error still falls to 0.0097 of trial 1 (0.0009
    free). norm-optimal (29.9 / 24.3 / 4.51 N m free) takes its bounded step every trial
    and reaches 0.013 (0.0009 free). Both within the default target 0.1.
    """
    arm, path = straight
    free = run_ilc(make_ilc_plant(arm, path), method, 10)
    limit = 0.8 * free.max_abs_input_learning
    res = run_ilc(
        make_ilc_plant(arm, path, params=ILCPlantParams(torque_limit=tuple(limit))),
        method,
        10,
    )
    # The plant saturates: no torque beyond the limit at any sample of any trial (the
    # saturation is exact; 1e-9 N m for the map to joint torques and back).
    for tr in res.history.trials:
        assert np.all(np.abs(tr.extras["torques"]) <= limit + 1e-9)
    d = res.summary()["input"]
    assert d["bound"] == pytest.approx(list(limit), rel=1e-15)
    assert d["projected_trials"] and max(d["active_s"]) > 0
    assert res.success and res.verdict.max <= 0.1
    assert res.rms_error[-1] > free.rms_error[-1]  # the limit costs accuracy


def test_a_plant_file_gives_the_torque_limit_one_value_or_one_per_joint():
    assert ilc_plant_params_from_mapping({"torque_limit": 20}).torque_limit == (20.0,)
    p = ilc_plant_params_from_mapping({"torque_limit": [20, 20, 5]})
    assert p.torque_limit == (20.0, 20.0, 5.0)
    with pytest.raises(ValueError, match="torque_limit must be positive"):
        ILCPlantParams(torque_limit=(20.0, 0.0, 5.0))


def _random_map(rng, N=8, d=2, nx=3):
    from repetita.ilc.lifted import LiftedTrialMap

    return LiftedTrialMap(
        A=0.5 * rng.normal(size=(N - 1, nx, nx)),
        B0=rng.normal(size=(N - 1, nx, d)),
        B1=rng.normal(size=(N - 1, nx, d)),
        C=rng.normal(size=(N, d, nx)),
    )


def _dense(G):
    cols = [G.apply(np.eye(G.size)[i]).ravel() for i in range(G.size)]
    return np.array(cols).T


def test_the_bounded_norm_optimal_step_is_the_free_step_where_the_limit_is_slack():
    """Without an active limit the sparse QP (states as unknowns) gives the Riccati
    sweep's free step: two algorithms for the same minimiser (Clarabel's 1e-8)."""
    from repetita.ilc.bounded import bounded_norm_optimal_step
    from repetita.ilc.laws import NormOptimalLearner

    rng = np.random.default_rng(5)
    G = _random_map(rng)
    N, d, n = G.samples, G.inputs, 3
    e = rng.normal(size=(N, d))
    law = NormOptimalLearner(G, weight=1.0, effort=0.1)
    free = np.reshape(law._solve(e), (N, d))
    A = rng.normal(size=(N, n, d))
    tau = np.zeros((N, n))
    step = bounded_norm_optimal_step(G, 1.0, 0.1, e, tau, A, np.full(n, 1e6))
    np.testing.assert_allclose(step, free, atol=1e-6)


def test_the_bounded_norm_optimal_step_in_state_space_equals_the_dense_one():
    """With the limit active: the sparse form against the dense QP in δv alone, and the
    predicted torque within the limit (to Clarabel's tolerance)."""
    from repetita.ilc.bounded import bounded_norm_optimal_step

    rng = np.random.default_rng(6)
    G = _random_map(rng)
    N, d, n = G.samples, G.inputs, 3
    e = 3.0 * rng.normal(size=(N, d))
    A = rng.normal(size=(N, n, d))
    tau = rng.uniform(-0.5, 0.5, size=(N, n))
    limit = np.full(n, 1.0)
    sparse = bounded_norm_optimal_step(G, 1.0, 0.01, e, tau, A, limit)
    dense = bounded_norm_optimal_step(_dense(G), 1.0, 0.01, e, tau, A, limit)
    np.testing.assert_allclose(sparse, dense, atol=1e-6)
    pred = tau + np.einsum("kij,kj->ki", A, sparse)
    assert np.all(np.abs(pred) <= limit + 1e-7)
    # The limit is active: the free step would have left it.
    free = bounded_norm_optimal_step(G, 1.0, 0.01, e, tau, A, np.full(n, 1e6))
    assert np.abs(tau + np.einsum("kij,kj->ki", A, free)).max() > 1.5


def test_a_torque_limit_of_another_length_than_the_joints_is_bad_input(straight):
    arm, path = straight
    with pytest.raises(ValueError, match="torque_limit needs 3 values, one per joint"):
        make_ilc_plant(arm, path, params=ILCPlantParams(torque_limit=(20.0, 20.0)))
