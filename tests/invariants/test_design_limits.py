"""The joint-space design within a chain's joint limits, and the good-enough stop.

The limits are checked on the designed cycle's own samples with plain NumPy,
not with the optimiser's check, so the test is independent of the code that
imposes them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from repetita.design.optimize import GOOD_ENOUGH, optimize_cycle
from repetita.design.task import DesignOptions, default_task
from repetita.models import load_params
from repetita.models.robot_data import bundled_robot


@pytest.fixture(scope="module")
def chain_task():
    """Seed 000's task on the SCARA written as a chain (its relative joint coordinates)."""
    pytest.importorskip("pinocchio")
    chain = load_params(bundled_robot("scara.toml"))
    return dataclasses.replace(default_task(), params=chain, model="scara.toml")


@pytest.fixture(scope="module")
def free_design(chain_task):
    return optimize_cycle(chain_task)


def _joint_values(result):
    S = result.task.params.coordinate_map
    return result.cycle.q @ S.T, np.abs(result.cycle.qd @ S.T)


def test_the_design_keeps_the_joints_within_speed_and_position_limits(chain_task, free_design):
    theta, speed = _joint_values(free_design)
    # Limits the free design breaks: joint 1 at 80 % of its peak speed, and
    # joint 2 (relative angle) kept at or below 0 rad, which the free design
    # passes on its way (to +0.18 rad) while both waypoints (-0.3, -1.0 rad) are below.
    v1 = 0.8 * speed[:, 0].max()
    assert theta[:, 1].max() > 0.1
    limited = chain_task.params.with_joint(0, velocity_limit=v1).with_joint(
        1, lower=-10.0, upper=0.0
    )
    result = optimize_cycle(dataclasses.replace(chain_task, params=limited))
    assert result.success, result.message
    theta, speed = _joint_values(result)
    # The NLP imposes the limits on its grid and re-solves with narrowed limits
    # until the 1 ms samples hold them; 1e-9 is the relative rounding allowed.
    assert speed[:, 0].max() <= v1 * (1 + 1e-9)
    assert theta[:, 1].max() <= 1e-9
    # The limits bind: the limited cycle is slower at joint 1 and less stable.
    assert speed[:, 0].max() > 0.99 * v1
    assert result.spectral_radius > free_design.spectral_radius


def test_the_free_chain_design_is_the_preset_design(free_design):
    """The chain without limits gives seed 000's design on the preset (docs/design.md)."""
    preset = optimize_cycle(default_task())
    # Same model in other coordinates: the same NLP up to rounding (measured 2e-10).
    assert abs(free_design.spectral_radius - preset.spectral_radius) < 1e-7


def test_good_enough_stop_ends_at_the_first_feasible_iterate_below_it():
    task = default_task()
    full = optimize_cycle(task)
    stop = 0.6
    task = dataclasses.replace(
        task, design=dataclasses.replace(task.design, stop_spectral_radius=stop)
    )
    result = optimize_cycle(task)
    assert result.success and result.starts[0]["status"] == GOOD_ENOUGH
    assert result.iterations < full.iterations
    # exp(J) bounds the discretised monodromy's ρ from above (Gelfand), so that ρ
    # is at most the stop; the exact Floquet ρ of the 1 ms cycle differs from it by
    # the 4th-order Magnus discretisation (measured below 1e-4 relative on this task).
    assert result.starts[0]["rho"] <= stop
    assert result.spectral_radius <= stop * (1 + 1e-3)
    assert result.spectral_radius > full.spectral_radius


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.1, "0.5", True])
def test_stop_spectral_radius_must_be_in_0_1(bad):
    with pytest.raises(ValueError, match="stop_spectral_radius"):
        DesignOptions(stop_spectral_radius=bad)
