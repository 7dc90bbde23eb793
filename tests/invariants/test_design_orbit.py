"""Independent checks of an optimised cycle: it is a true periodic orbit of its input.

The design builds the joint-space cycle (parametrisation b) from inverse
dynamics and evaluates its multipliers with the Floquet module. Here the cycle
is checked by other routes: forward simulation of the arm with the designed
input, Newton shooting of the input read back from CSV, and the decay of a
perturbation of the nonlinear motion.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.design import default_task, optimize_cycle
from repetita.design.optimize import parametrization_for
from repetita.floquet import floquet
from repetita.formats import read_cycle_csv, write_cycle_csv
from repetita.simulate import simulate


@pytest.fixture(scope="module")
def task():
    return default_task()


@pytest.fixture(scope="module")
def design(task):
    return optimize_cycle(task, parametrization="joint")


@pytest.fixture(scope="module")
def par(task):
    return parametrization_for(task, "joint")


def test_forward_simulation_arrives_at_rest(task, design, par):
    # Integrate ẋ = f(x) + B u(t) from rest at pick with the exact designed input
    # (inverse dynamics of the profile, evaluated at the integrator's times): the
    # arm must arrive at rest at place. DOP853 at rtol 1e-12 leaves ~1e-10 of error
    # over the 1.4 s move (the fast joint-1 mode is damped, not amplified).
    arm = task.arm
    t0, d = 0.2, 1.4
    x0 = arm.state(task.q[0], np.zeros(2))
    sim = simulate(
        arm,
        x0,
        lambda t: par.input_at(design.theta, t),
        np.linspace(t0, t0 + d, 8),
        rtol=1e-12,
        atol=1e-14,
    )
    x_end = sim.x[-1]
    np.testing.assert_allclose(x_end, arm.state(task.q[1], np.zeros(2)), atol=1e-8)
    q, qd, _ = par.joint_at(design.theta, sim.t)
    np.testing.assert_allclose(sim.x, arm.state(q, qd), atol=1e-8)


def test_csv_input_only_gives_the_same_orbit_and_multipliers(tmp_path, task, design, par):
    # Write the cycle, read back only (t, u) as a periodic input, find its orbit by
    # shooting: the orbit and the spectral radius must match the design.
    errors = []
    for dt in (1e-3, 5e-4):
        path = tmp_path / f"cycle-{dt:g}.csv"
        write_cycle_csv(path, par.cycle(design.theta, dt=dt), input_only=True)
        orbit = read_cycle_csv(path, task.arm)
        assert orbit.kind == "input"
        q_design, qd_design, _ = design.cycle.joint_at(orbit.t)
        errors.append(np.max(np.abs(orbit.q - q_design)))
        rho = floquet(orbit).spectral_radius
        assert rho == pytest.approx(design.spectral_radius, abs=1e-4)  # target of the issue
        np.testing.assert_allclose(orbit.qd, qd_design, atol=2e-4)
    # The only difference is the linear interpolation of u between the CSV samples,
    # an O(h²) error: with the 1 ms samples the orbit agrees to 1e-4 rad, and halving
    # the step divides the difference by four (3 to 5 allows for higher-order terms).
    assert errors[0] < 1e-4
    assert 3.0 < errors[0] / errors[1] < 5.0


def test_perturbation_decays_by_the_largest_multiplier(task, design, par):
    # The monodromy against the nonlinear flow: start on the orbit plus a small step
    # along the eigenvector of the largest multiplier; after one period the step is
    # that multiplier times as large (to O(|δ|) from the nonlinearity).
    arm = task.arm
    result = design.floquet
    mu, V = np.linalg.eig(result.monodromy)
    i = int(np.argmax(np.abs(mu)))
    assert abs(mu[i].imag) < 1e-12  # the seed task's dominant multiplier is real
    v = np.real(V[:, i])
    x_orbit = arm.state(task.q[0], np.zeros(2))
    delta = 1e-6 * v / np.max(np.abs(v))
    T = task.period
    # Both runs use the design's exact input; only their difference matters.
    sims = [
        simulate(
            arm,
            x0,
            lambda t: par.input_at(design.theta, t),
            np.array([0.0, T]),
            rtol=1e-10,
            atol=1e-13,
            breakpoints=[0.2, 1.6, 1.8],
        )
        for x0 in (x_orbit, x_orbit + delta)
    ]
    growth = (sims[1].x[-1] - sims[0].x[-1]) / delta
    # Components where delta is tiny carry integrator noise; compare the large ones.
    big = np.abs(delta) > 1e-7
    np.testing.assert_allclose(growth[big], mu[i].real, rtol=1e-3)
