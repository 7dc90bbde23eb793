"""Streamed simulation (one period at a time) against one sweep, and the blow-up check."""

from __future__ import annotations

import numpy as np
import pytest


def _joined(pieces):
    t = np.concatenate([p.t[:-1] for p in pieces] + [pieces[-1].t[-1:]])
    x = np.vstack([p.x[:-1] for p in pieces] + [pieces[-1].x[-1:]])
    return t, x


def test_pieces_equal_one_sweep(seed_cycle):
    from repetita.cycles import step_grid
    from repetita.simulate import run_cycle_input, simulate_fixed_step

    arm = seed_cycle.arm
    x0 = arm.state(np.array([0.2, 0.5]), np.zeros(2))
    pieces = list(run_cycle_input(seed_cycle, x0, 2))
    assert len(pieces) == 2 and all(p.success for p in pieces)
    T = seed_cycle.period
    one = step_grid(np.append(seed_cycle.t, T), 1e-3)[:-1]
    grid = np.append(np.concatenate([one, one + T]), 2 * T)
    whole = simulate_fixed_step(arm, x0, seed_cycle.input_at, grid)
    t, x = _joined(pieces)
    np.testing.assert_allclose(t, whole.t, rtol=0, atol=1e-12)
    # The same RK4 steps, restarted at the period: equal up to round-off.
    np.testing.assert_allclose(x, whole.x, rtol=0, atol=1e-11)


def test_sampled_pieces_equal_one_run(seed_cycle):
    from repetita.simulate import run_cycle_input, simulate_sampled

    dt = 1 / 7  # a rate that does not divide the period: the pieces are not whole periods
    pieces = list(run_cycle_input(seed_cycle, seed_cycle.x[0], 2, rate=7))
    k = round(2 * seed_cycle.period / dt)
    whole = simulate_sampled(
        seed_cycle.arm, seed_cycle.x[0], seed_cycle.input_at(np.arange(k) * dt), dt
    )
    t, x = _joined(pieces)
    np.testing.assert_allclose(t, whole.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, whole.x, rtol=0, atol=1e-11)


@pytest.mark.parametrize("rate", [None, 2.0])
def test_a_blow_up_stops_the_run_and_names_the_time(seed_cycle, rate):
    from repetita.simulate import STATE_BOUND, run_cycle_input

    arm = seed_cycle.arm
    if rate is None:
        x0 = arm.state(np.array([1e7, 0.0]), np.zeros(2))  # beyond the bound at once
    else:
        x0 = seed_cycle.x[0]  # 0.125 s RK4 steps are unstable for the stiff motor damping
    pieces = list(run_cycle_input(seed_cycle, x0, 50, rate=rate))
    assert not pieces[-1].success and all(p.success for p in pieces[:-1])
    assert len(pieces) < 50  # stopped, not run to the end
    bad = pieces[-1]
    k = np.flatnonzero(~np.all(np.isfinite(bad.x) & (np.abs(bad.x) <= STATE_BOUND), axis=1))[0]
    assert f"at t = {bad.t[k]:.6g} s" in bad.message
