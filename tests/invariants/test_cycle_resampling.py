"""``Cycle.resampled``: the same motion on a controller's grid.

The seed cycle is a quintic rest-to-rest motion, which the cycle's quintic
Hermite interpolant reproduces exactly; resampled, it must still be that
motion (at any time, not only at the samples), on a uniform grid of whole
steps that fills the period once, with the same Floquet multipliers.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.floquet import floquet


@pytest.mark.parametrize("dt", [0.002, 0.0021])
def test_resampled_is_the_same_motion_on_a_uniform_grid(seed_cycle, dt):
    cyc = seed_cycle.resampled(dt)
    T = seed_cycle.period
    n = round(T / dt)  # whole steps in one period, the step rounded to fit
    assert cyc.period == T
    assert len(cyc.t) == n
    np.testing.assert_allclose(cyc.t, np.arange(n) * (T / n), rtol=0, atol=1e-12)
    assert cyc.t[-1] < T
    # Between samples, at times of neither grid: the quintic moves are reproduced
    # exactly by both interpolants, so only round-off remains (as in test_cycles).
    t = np.random.default_rng(0).uniform(0, T, 50)
    for a, b, tol in zip(cyc.joint_at(t), seed_cycle.joint_at(t), (1e-12, 1e-10, 3e-8)):
        np.testing.assert_allclose(a, b, rtol=0, atol=tol)
    # Where the grids share a time (every 2 ms for dt = 2 ms), the input is the
    # original's inverse-dynamics input.
    if n == 1600:
        np.testing.assert_allclose(cyc.u, seed_cycle.u[::2], rtol=0, atol=1e-8)
    assert cyc.rest == seed_cycle.rest


def test_resampled_cycle_has_the_same_multipliers(seed_cycle):
    # The linearisation depends only on the motion, which is the same: the two
    # analyses differ only by where the interpolants' round-off falls.
    a = floquet(seed_cycle).multipliers
    b = floquet(seed_cycle.resampled(0.002)).multipliers
    np.testing.assert_allclose(b, a, rtol=1e-7, atol=1e-10)
