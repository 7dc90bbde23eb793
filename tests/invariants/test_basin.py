"""The sampled basin of attraction, checked by an independent simulation on both sides of it."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.basin import basin_of_attraction
from repetita.cycles import rest_to_rest
from repetita.models.arm import Arm, ArmParams, Link
from repetita.simulate import simulate


@pytest.fixture(scope="module")
def pendulum_cycle():
    # A damped pendulum in a vertical plane swinging 0.4 rad from hanging down:
    # stable (ρ ≈ 0.018), and a knock past about half a turn takes it over the
    # top, so its basin is finite, unlike the SCARA's (no gravity, springs only).
    link = Link(mass=1.0, length=0.5, com=0.25, inertia=0.02, damping=0.3)
    arm = Arm(ArmParams(links=(link,), gravity=9.81, name="pendulum"))
    return rest_to_rest(arm, [[-np.pi / 2], [-np.pi / 2 + 0.4]], 0.3, 0.8)


@pytest.fixture(scope="module")
def basin(pendulum_cycle):
    return basin_of_attraction(pendulum_cycle, max_offset=2 * np.pi - 0.1, n_random=0)


def _final_error(cycle, offset, periods=12):
    """Joint error after ``periods`` open-loop periods by DOP853 (not the basin's RK4)."""
    x0 = cycle.arm.state(cycle.q[0] + offset, cycle.qd[0])
    T = cycle.period
    t = np.linspace(0.0, periods * T, 40 * periods + 1)
    res = simulate(cycle.arm, x0, cycle.input_at, t)
    return abs(res.x[-1, 0] - cycle.q[0, 0])


def test_basin_is_finite_and_reported_with_the_linear_radius(basin):
    assert basin.worst.beyond is not None
    # The edge is the upright posture less the swing: between 2.5 rad and π + 0.4.
    assert 2.5 < basin.radius < np.pi + 0.4
    assert basin.linear_radius > 0
    d = basin.to_dict()
    assert d["sampled_estimate"] is True
    assert "sampled estimate" in basin.message


def test_one_start_inside_and_one_outside_by_simulation(pendulum_cycle, basin):
    w = basin.worst
    inside = 0.9 * w.radius * w.direction
    outside = min(1.1 * w.beyond, basin.max_offset) * w.direction
    # Back on the cycle: ρ¹² ≈ 1e-21 for the linear part, so well below 1 mrad.
    assert _final_error(pendulum_cycle, inside) < 1e-3
    # Over the top: it does not come back to the same posture (a turn away, or still moving).
    assert _final_error(pendulum_cycle, outside) > 0.1


def test_the_plot_and_parallel_runs_agree(pendulum_cycle, basin):

    fig = basin.plot()
    assert fig.axes[0].get_xlabel().startswith("offset along the slowest")
    par = basin_of_attraction(
        pendulum_cycle,
        max_offset=2 * np.pi - 0.1,
        n_random=0,
        workers=2,
        loader=_pendulum_again,
    )
    assert [r.radius for r in par.rays] == pytest.approx([r.radius for r in basin.rays], rel=1e-12)


def _pendulum_again():
    link = Link(mass=1.0, length=0.5, com=0.25, inertia=0.02, damping=0.3)
    arm = Arm(ArmParams(links=(link,), gravity=9.81, name="pendulum"))
    return rest_to_rest(arm, [[-np.pi / 2], [-np.pi / 2 + 0.4]], 0.3, 0.8)
