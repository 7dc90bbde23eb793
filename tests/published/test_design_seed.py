"""Seed 000, §3.3 and §4.1: the optimised pick-and-place cycle of the SCARA arm.

The seed optimises a piecewise-linear input of 20 pieces within ±5 V and
reports a largest multiplier modulus of 0.70 (§4.1). Our targets: the
joint-space parametrisation (b) reaches ρ ≤ 0.62 and the seed's own
parametrisation (a) ρ ≤ 0.70, both within ±5 V, with the arm at rest at pick
and place. The spectral radius is recomputed here by the Floquet module on
the final cycle, not taken from the optimiser's own model.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.design import default_task, optimize_cycle
from repetita.floquet import floquet


@pytest.fixture(scope="module")
def task():
    return default_task()


@pytest.fixture(scope="module")
def joint(task):
    return optimize_cycle(task, parametrization="joint")


@pytest.fixture(scope="module")
def pwl(task):
    return optimize_cycle(task, parametrization="pwl")


def test_joint_space_design_beats_the_seed(joint):
    assert joint.success, joint.message
    # Target of the issue: 0.62, against the seed's 0.70 (§4.1).
    assert joint.spectral_radius <= 0.62
    # Independent evaluation: Floquet with twice as many Magnus steps as the default.
    again = floquet(joint.cycle, max_step=joint.cycle.period / 2000)
    assert again.spectral_radius == pytest.approx(joint.spectral_radius, abs=1e-6)


def test_piecewise_linear_design_reaches_the_seed_figure(task, pwl):
    # Seed 000, §3.3: 20 linear pieces, |u| <= 5 V; §4.1: max multiplier modulus 0.70.
    assert pwl.success, pwl.message
    assert pwl.spectral_radius <= 0.70
    from repetita.design.piecewise_input import PiecewiseLinearInput

    inp = PiecewiseLinearInput(task, pieces=20).periodic_input(pwl.theta)
    # 20 pieces over the moves plus one constant piece per dwell.
    assert len(inp.t) == 22
    dwell_nodes = [np.isclose(inp.t, t0).nonzero()[0][0] for t0, _ in task.rest_intervals()]
    for i in dwell_nodes:
        np.testing.assert_array_equal(inp.u[i], inp.u[i + 1])  # held during the dwell


@pytest.mark.parametrize("name", ["joint", "pwl"])
def test_input_bound_holds_everywhere(request, task, name):
    result = request.getfixturevalue(name)
    from repetita.design.optimize import parametrization_for

    par = parametrization_for(task, name)
    # A grid ten times finer than the optimiser's own check (40000 points per period).
    t = np.linspace(0.0, task.period, 80001)[:-1]
    u = par.input_at(result.theta, t)
    assert np.max(np.abs(u)) <= 5.0 * (1 + 1e-9)
    # The samples stored in the cycle (and written to CSV) too.
    assert np.max(np.abs(result.cycle.u)) <= 5.0 * (1 + 1e-9)


def test_joint_space_design_rests_exactly_at_pick_and_place(task, joint):
    # Target: at rest to 1e-9; by construction the dwell samples are exact.
    c = joint.cycle
    for kind, t0, d, k, _ in task.segments():
        if kind != "dwell":
            continue
        sel = (c.t >= t0 - 1e-12) & (c.t <= t0 + d + 1e-12)
        assert sel.sum() >= 150
        assert np.max(np.abs(c.q[sel] - task.q[k])) <= 1e-9
        assert np.max(np.abs(c.qd[sel])) <= 1e-9
    assert joint.rest_error <= 1e-9


def test_piecewise_linear_orbit_passes_the_waypoints_at_rest(task, pwl):
    # The orbit is found by shooting the input alone; the equality constraints of the
    # NLP (polished with a finer integration) make it stand still at the waypoints.
    # 1e-7 covers the difference between the polish's RK4 (2.2 ms) and the shooting's
    # RK4 (1 ms) integrations.
    assert pwl.rest_error <= 1e-7
