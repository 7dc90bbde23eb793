"""A cycle sampled at a control step: reference states, nominal feedforward,
the samples of pick and place.
"""

from __future__ import annotations

import numpy as np

from repetita.cycles import Cycle, pick_place_times, samples_per_period

__all__ = ["cycle_reference", "nominal_feedforward", "pick_place_indices"]


def cycle_reference(cycle: Cycle, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and desired ``(q, q̇)`` of one cycle, as a plant records them.

    The same grid and reference as :class:`~repetita.plants.model_rc.ScaraPlant`
    (``t_k = k dt``, k = 0 … N−1), without building a simulated plant.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle; its period must be a whole number of samples.
    dt : float
        Sample time, s.

    Returns
    -------
    t : ndarray, shape (N,)
        s.
    reference : ndarray, shape (N, 2n)
        Desired joint angles (rad) and velocities (rad/s).
    """
    n_samples = samples_per_period(cycle.period, dt)
    t = np.arange(n_samples) * dt
    q, qd, _ = cycle.joint_at(t)
    return t, np.hstack([q, qd])


def nominal_feedforward(cycle: Cycle, dt: float) -> np.ndarray:
    """The nominal model's input held over each sample, (N, m): the usual first cycle.

    The inverse-dynamics input at the middle of each hold interval, as
    :meth:`~repetita.plants.model_rc.ScaraPlant.initial_feedforward`
    (second-order accurate in ``dt`` under a zero-order hold).

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the nominal model.
    dt : float
        Sample time, s.

    Returns
    -------
    ndarray, shape (N, m)
        In the arm's input unit (V for the SCARA).
    """
    t, _ = cycle_reference(cycle, dt)
    return cycle.zoh_input(t, dt)


def pick_place_indices(cycle: Cycle, t: np.ndarray) -> tuple[int, int]:
    """Sample indices of the pick and the place on the grid ``t``.

    The samples nearest :func:`~repetita.cycles.pick_place_times` (the middles
    of the cycle's two dwells).

    Parameters
    ----------
    cycle : Cycle
        Gives the rest intervals.
    t : ndarray, shape (N,)
        Sample times of one cycle, s.

    Returns
    -------
    (int, int)
        Indices into ``t`` nearest the pick and the place times.
    """
    t = np.asarray(t, float)
    idx = [int(np.argmin(np.abs(t - tk))) for tk in pick_place_times(cycle)]
    return idx[0], idx[1]
