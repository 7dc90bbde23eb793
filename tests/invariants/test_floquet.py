"""Floquet analysis against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from repetita.floquet import PeriodicSystem, floquet, transition_matrices


def _mathieu(a=1.3, b=0.9, c=0.2, omega=2.0):
    """Damped Mathieu equation x'' + c x' + (a + b cos ωt) x = 0 as ẋ = A(t) x."""

    def A_fn(t):
        t = np.atleast_1d(t)
        A = np.zeros((len(t), 2, 2))
        A[:, 0, 1] = 1.0
        A[:, 1, 0] = -(a + b * np.cos(omega * t))
        A[:, 1, 1] = -c
        return A

    return PeriodicSystem(2 * np.pi / omega, A_fn, 2), c


def _direct_perturbation(system, rtol=1e-12):
    """Monodromy by integrating each unit perturbation with an adaptive method."""
    n = system.n
    cols = []
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        sol = solve_ivp(
            lambda t, x: system.A(np.array([t]))[0] @ x,
            (0, system.period),
            e,
            method="DOP853",
            rtol=rtol,
            atol=1e-14,
        )
        cols.append(sol.y[:, -1])
    return np.column_stack(cols)


def test_lti_monodromy_is_expm():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(4, 4)) - 3 * np.eye(4)
    system = PeriodicSystem(1.7, lambda t: np.broadcast_to(A, (len(np.atleast_1d(t)), 4, 4)), 4)
    result = floquet(system)
    # A constant A makes every Magnus step an exact expm: only round-off of the
    # 1000-step product remains.
    np.testing.assert_allclose(result.monodromy, expm(A * 1.7), rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(
        np.sort(np.abs(result.multipliers)),
        np.sort(np.abs(np.linalg.eigvals(expm(A * 1.7)))),
        rtol=1e-10,
    )


def test_lti_rest_interval_is_one_exact_step():
    A = np.array([[0.0, 1.0], [-4.0, -0.3]])
    system = PeriodicSystem(
        2.0, lambda t: np.broadcast_to(A, (len(np.atleast_1d(t)), 2, 2)), 2, rest=((0.0, 2.0),)
    )
    t, Phi = transition_matrices(system)
    assert len(t) == 2
    np.testing.assert_allclose(Phi[-1], expm(2.0 * A), rtol=1e-13)


def test_mathieu_against_direct_perturbation():
    system, _ = _mathieu()
    result = floquet(system)
    reference = _direct_perturbation(system)
    # Magnus-4 with 1000 steps: local error O(h⁵‖A‖⁵) ≈ 1e-13, global ≈ 1e-10;
    # the reference integrates at rtol 1e-12.
    np.testing.assert_allclose(result.monodromy, reference, atol=1e-9)


def test_mathieu_liouville_determinant():
    """det Φ(T) = exp(∫ tr A dt) = exp(−c T): an analytic identity."""
    system, c = _mathieu()
    _, Phi = transition_matrices(system)
    dets = np.linalg.det(Phi)
    t, _ = transition_matrices(system)
    # Every step is expm of a matrix with trace −c h exactly, so the identity
    # holds to round-off at every grid time, not only at the period.
    np.testing.assert_allclose(dets, np.exp(-c * t), rtol=1e-11)


def test_mathieu_convergence_order_four():
    """Halving the step divides the error by about 2⁴ = 16 (Magnus-4)."""
    system, _ = _mathieu(b=2.5)
    ref = _direct_perturbation(system, rtol=1e-13)
    errs = [
        np.max(np.abs(transition_matrices(system, max_step=system.period / k)[1][-1] - ref))
        for k in (25, 50)
    ]
    assert 10 < errs[0] / errs[1] < 22


def test_sampled_system_against_direct_perturbation():
    system, _ = _mathieu()
    t = np.linspace(0, system.period, 40, endpoint=False)
    sampled = PeriodicSystem.from_samples(t, system.A(t), system.period)
    result = floquet(sampled)
    # The reference integrates the piecewise-linear A(t) that the .npz form means,
    # written here with np.interp entry by entry (wrapping from the last sample to
    # the first), not with the library's interpolation; kinks at the samples, so
    # restart at each one for full accuracy.
    knots = np.append(t, system.period)
    values = np.concatenate([system.A(t), system.A(t[:1])]).reshape(len(knots), 4)

    def A_lin(tt):
        return np.array([np.interp(tt, knots, values[:, i]) for i in range(4)]).reshape(2, 2)

    Phi = np.eye(2)
    for a, b in zip(knots[:-1], knots[1:]):
        cols = [
            solve_ivp(
                lambda tt, x: A_lin(tt) @ x,
                (a, b),
                Phi[:, j],
                method="DOP853",
                rtol=1e-12,
                atol=1e-14,
            ).y[:, -1]
            for j in range(2)
        ]
        Phi = np.column_stack(cols)
    np.testing.assert_allclose(result.monodromy, Phi, atol=1e-9)


def test_seed_cycle_monodromy_against_perturbed_nonlinear_simulation(seed_cycle):
    """Φ(T) of the linearisation against central differences of the nonlinear flow.

    The flow is a fixed-step RK4 simulation of the nonlinear arm with the exact
    inverse-dynamics input: no linearisation, no Magnus steps, no
    interpolation of the state.
    """
    from repetita.simulate import simulate_fixed_step

    cycle = seed_cycle
    arm = cycle.arm

    def u_exact(t):
        return arm.inverse_dynamics(*cycle.joint_at(t))

    t = np.linspace(0.0, cycle.period, 6401)
    x0 = cycle.x[0]
    eps = 1e-6
    cols = []
    for j in range(arm.nx):
        e = np.zeros(arm.nx)
        e[j] = eps
        xp = simulate_fixed_step(arm, x0 + e, u_exact, t).x[-1]
        xm = simulate_fixed_step(arm, x0 - e, u_exact, t).x[-1]
        cols.append((xp - xm) / (2 * eps))
    fd = np.column_stack(cols)
    result = floquet(cycle)
    # RK4 at h = 0.5 ms has a global error of about 2e-9 on Φ (measured against
    # the variational sweep); central differences add O(ε²) ≈ 1e-12 and
    # round-off ≈ 1e-16/ε ≈ 1e-10. 1e-7 leaves margin yet is 1e6 times smaller
    # than the entries.
    np.testing.assert_allclose(result.monodromy, fd, atol=1e-7)
    # The unperturbed run stays on the cycle: the input really is periodic.
    np.testing.assert_allclose(simulate_fixed_step(arm, x0, u_exact, t).x[-1], x0, atol=1e-9)
    assert result.stable and result.success


def test_multipliers_sorted_and_plot(seed_cycle):
    result = floquet(seed_cycle)
    mods = np.abs(result.multipliers)
    assert np.all(np.diff(mods) <= 0)
    assert result.spectral_radius == pytest.approx(mods[0])
    fig = result.plot()
    assert len(fig.axes[0].lines) >= 3
    np.testing.assert_allclose(np.exp(result.exponents[:3] * result.period), result.multipliers[:3])


def _sampled_with_a_dwell():
    """The Mathieu ``A`` sampled, held constant over samples 10 to 19: a rest run with
    breakpoints inside it, so that it is several constant steps on every grid."""
    system, _ = _mathieu()
    t = np.linspace(0, system.period, 40, endpoint=False)
    A = system.A(t)
    A[10:20] = A[10]
    return PeriodicSystem.from_samples(t, A, system.period)


@pytest.mark.parametrize("which", ["seed cycle", "sampled with a dwell"])
def test_refined_grid_is_the_fixed_grid_of_its_last_step(which, seed_cycle):
    """The refinement reuses the rest steps of its first grid on every finer one and
    takes ρ of the grids it refines past from a product in another order: the grid it
    keeps must still be the fixed grid of that step, to the last bit."""
    system = (
        PeriodicSystem.from_cycle(seed_cycle) if which == "seed cycle" else _sampled_with_a_dwell()
    )
    assert any(b > a for a, b in system.rest)
    refined = floquet(system)
    h = system.period / 500.0
    while len(transition_matrices(system, h)[0]) < len(refined.t):
        h /= 2.0
    fixed = floquet(system, max_step=h)
    assert refined.error_estimate is not None and len(refined.t) > 501  # it did refine
    np.testing.assert_array_equal(refined.t, fixed.t)
    np.testing.assert_array_equal(refined.Phi, fixed.Phi)
    np.testing.assert_array_equal(refined.multipliers, fixed.multipliers)
