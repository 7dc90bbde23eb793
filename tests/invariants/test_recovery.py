"""The open-loop recovery prediction against independent computations.

* an arm held still (A constant): the prediction equals ``J expm(A t) δx``
  from scipy's ``expm``, and the radius the SVD of that matrix;
* the seed cycle: the prediction against the nonlinear flow, integrated by
  RK4 from the perturbed start (a second algorithm, no linearisation);
* the radius against a brute-force search over start directions.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.linalg import expm

from repetita.cycles import Cycle, pick_place_times
from repetita.models import Arm
from repetita.models.presets import scara_params
from repetita.recovery import cycles_to_recover, predict_recovery, recovery_radius
from repetita.simulate import simulate_fixed_step


@pytest.fixture(scope="module")
def held_cycle():
    """The SCARA held still at its springs' rest, with a spring on joint 2 too (stable)."""
    p = scara_params()
    links = (p.links[0], dataclasses.replace(p.links[1], stiffness=0.8, rest_angle=0.9))
    arm = Arm(dataclasses.replace(p, links=links))
    T, n = 1.3, 40
    q = np.tile([0.0, 0.9], (n, 1))
    z = np.zeros((n, 2))
    # At the springs' rest with zero input this is an equilibrium, so A(t) is constant.
    return Cycle(arm, T, np.linspace(0, T, n, endpoint=False), q, z, z, z, ((0.0, T),))


def _lti_gain(cycle, t, k):
    """``J e^{A (t + kT)} [I 0]``: gripper offset per joint offset of a still arm."""
    A = cycle.arm.jacobian(cycle.x[0])
    J = cycle.arm.task_jacobian(cycle.q[0])
    Phi = expm(A * (t + k * cycle.period))
    return J @ Phi[:2, :2]


def test_still_arm_prediction_is_the_matrix_exponential(held_cycle):
    times = (0.3, 1.1)
    dq = np.array([0.02, -0.01])
    pred = predict_recovery(held_cycle, np.r_[dq, 0, 0], cycles=6, times=times)
    expected = [[np.linalg.norm(_lti_gain(held_cycle, t, k) @ dq) for t in times] for k in range(6)]
    # Rest intervals use one exact exponential per interval, so only rounding
    # separates the two: 1e-9 relative.
    np.testing.assert_allclose(pred.deviation, expected, rtol=1e-9)
    assert pred.spectral_radius < 1


def test_still_arm_radius_is_the_worst_singular_value(held_cycle):
    times = (0.3, 1.1)
    N = 2
    rad = recovery_radius(held_cycle, N, tol=1e-3, times=times)
    J0inv = np.linalg.inv(held_cycle.arm.task_jacobian(held_cycle.q[0]))
    # The largest singular value over k ≥ N: the decay is monotone for this
    # overdamped arm after a few cycles, so 200 cycles cover it.
    worst = max(
        np.linalg.svd(_lti_gain(held_cycle, t, k) @ J0inv, compute_uv=False)[0]
        for t in times
        for k in range(N, 200)
    )
    # Same matrices, built by expm instead of the Floquet grid: 1e-9 relative.
    assert rad.radius == pytest.approx(1e-3 / worst, rel=1e-9)


@pytest.fixture(scope="module")
def nonlinear_deviation(seed_cycle):
    """Gripper distance at pick and place between a perturbed and the unperturbed RK4 run."""
    c = seed_cycle
    K = 5
    tp = pick_place_times(c)
    checks = np.concatenate([k * c.period + tp for k in range(K)])
    # RK4 steps on every input sample (the input's kinks) and on the checked times.
    grid = np.union1d(
        np.concatenate([k * c.period + c.t for k in range(K)] + [[K * c.period]]), checks
    )
    idx = np.searchsorted(grid, checks)

    def gripper(x0):
        sim = simulate_fixed_step(c.arm, x0, c.input_at, grid)
        return c.arm.end_effector(sim.x[idx, :2]).reshape(K, 2, 2)

    ref = gripper(c.arm.state(c.q[0], c.qd[0]))

    def deviation(d):
        x0 = c.arm.state(c.q[0] + d[:2], c.qd[0] + d[2:])
        return np.linalg.norm(gripper(x0) - ref, axis=2)

    return deviation


@pytest.mark.parametrize("size", [1e-5, 1e-4])
def test_seed_cycle_prediction_matches_the_nonlinear_flow(seed_cycle, nonlinear_deviation, size):
    d = size * np.array([1.0, -1.0, 0.0, 0.0])
    pred = predict_recovery(seed_cycle, d, cycles=5)
    sim = nonlinear_deviation(d)
    rel = np.max(np.abs(sim - pred.deviation) / pred.deviation)
    # What separates them is the second-order term, ~3·|Δq| relative here
    # (measured 3.0e-5 at 1e-5 rad and 3.0e-4 at 1e-4 rad); 10·|Δq| leaves
    # room while a wrong Φ, J or time would be off by far more.
    assert rel < 10 * size


def test_seed_cycle_prediction_error_is_second_order(seed_cycle, nonlinear_deviation):
    """Ten times the knock, ten times the relative error: the residual is quadratic."""
    errs = []
    for size in (1e-4, 1e-3):
        d = size * np.array([1.0, -1.0, 0.0, 0.0])
        pred = predict_recovery(seed_cycle, d, cycles=5)
        errs.append(np.max(np.abs(nonlinear_deviation(d) - pred.deviation) / pred.deviation))
    # A quadratic residual gives exactly 10; RK4's own error (< 1e-9 m) does
    # not reach the 1e-4 rad run, so 8 to 12 leaves only the third-order term.
    assert 8 < errs[1] / errs[0] < 12


def test_radius_against_brute_force_over_directions(seed_cycle):
    N, tol = 2, 1e-3
    rad = recovery_radius(seed_cycle, N, tol=tol)
    J0pinv = np.linalg.pinv(seed_cycle.arm.task_jacobian(seed_cycle.q[0]))

    def recovers(dp):
        dq = J0pinv @ dp
        pred = predict_recovery(seed_cycle, np.r_[dq, 0, 0], tol=tol, cycles=40)
        return pred.cycles_to_recover is not None and pred.cycles_to_recover <= N

    angles = np.linspace(0, np.pi, 73)
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    # Just inside the radius every direction recovers in N cycles ...
    assert all(recovers(0.999 * rad.radius * d) for d in dirs)
    assert all(recovers(-0.999 * rad.radius * d) for d in dirs)
    # ... and just outside, the worst direction does not.
    assert not recovers(1.001 * rad.radius * rad.direction)
    # The joint-space radius bounds the same set for joint offsets.
    for d in dirs:
        dq = 0.999 * rad.joint_radius * d
        pred = predict_recovery(seed_cycle, np.r_[dq, 0, 0], tol=tol, cycles=40)
        assert pred.cycles_to_recover is not None and pred.cycles_to_recover <= N
    # It is tight: some joint direction 0.5 % further out does not recover.
    outside = [
        predict_recovery(seed_cycle, np.r_[1.005 * rad.joint_radius * d, 0, 0], tol=tol, cycles=40)
        for d in dirs
    ]
    assert any(p.cycles_to_recover is None or p.cycles_to_recover > N for p in outside)


def test_radius_grows_with_the_cycles_allowed(seed_cycle):
    radii = [recovery_radius(seed_cycle, N).radius for N in (0, 1, 2, 4, 8)]
    assert np.all(np.diff(radii) > 0)
    # Eventually the growth per cycle is 1/ρ: the largest multiplier sets it.
    rho = recovery_radius(seed_cycle, 8).spectral_radius
    r12, r13 = (recovery_radius(seed_cycle, N).radius for N in (12, 13))
    # 5 % allows the other multipliers' share that is left after 12 cycles.
    assert r13 / r12 == pytest.approx(1 / rho, rel=0.05)


def test_cycles_to_recover_counts_the_last_excursion():
    dev = np.array([[3.0, 0.5], [0.5, 0.5], [2.0, 0.1], [0.1, 0.1], [0.05, 0.0]])
    assert cycles_to_recover(dev, 1.0) == 3
    assert cycles_to_recover(dev, 5.0) == 0
    assert cycles_to_recover(dev, 0.01) is None


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"perturbation": (0.1, 0.1)}, "perturbation must be 4"),
        ({"perturbation": (0.1, 0, 0, 0), "tol": 0.0}, "tol must be a positive"),
        ({"perturbation": (0.1, 0, 0, 0), "cycles": 0}, "cycles must be at least 1"),
        ({"perturbation": (0.1, 0, 0, 0), "times": (5.0,)}, "times must lie in"),
    ],
)
def test_bad_input_names_the_problem(seed_cycle, kwargs, match):
    with pytest.raises(ValueError, match=match):
        predict_recovery(seed_cycle, **kwargs)


def test_plant_without_friction_recovers_as_the_identified_model_predicts(seed_cycle):
    """The simulated plant, run open-loop from the Fig. 4 start, against the prediction.

    The model law identifies the plant's stiffness, damping and gain; with the
    plant's Coulomb friction switched off (the identified friction is then
    near zero), the
    plant's deviation must shrink per cycle as the identified cycle's
    multipliers say, and recover in the same number of cycles.
    """
    from repetita.plants.rc_params import ScaraPlantParams
    from repetita.rc.run import run_repetitive

    params = dataclasses.replace(ScaraPlantParams(), coulomb=(0.0, 0.0))
    res = run_repetitive(seed_cycle, law="model", cycles=8, open_loop_cycles=8, plant_params=params)
    assert res.prediction_model == "identified with friction"
    measured = res.deviation.max(axis=1)
    predicted = res.predicted.deviation.max(axis=1)
    # From cycle 2 on the slowest mode dominates both. Measured 0.436 per cycle
    # against 0.434 predicted; 2 % covers the identification error (stiffness
    # and damping within 1 %) but not the nominal model's 0.62.
    np.testing.assert_allclose(
        measured[3:] / measured[2:-1], res.predicted.spectral_radius, rtol=0.02
    )
    np.testing.assert_allclose(measured[2:], predicted[2:], rtol=0.1)
    assert res.cycles_to_recover == res.predicted.cycles_to_recover
