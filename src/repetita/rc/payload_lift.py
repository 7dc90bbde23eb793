"""A payload in the model law's model: the hybrid cycle sampled for the lifted map.

The payload (:class:`~repetita.models.mjcf_export.Payload`) is held from the
pick sample to the place sample of the controller's grid
(:func:`~repetita.cycle_samples.pick_place_indices`, as the simulated
plants switch it). Between them the model is the loaded arm
(:func:`~repetita.hybrid.payload_arm`); at both switches the state jumps by
the linearised jump ``J`` of :mod:`repetita.hybrid` (identity on ``q``,
``M⁺ M⁻⁻¹`` on ``p`` at rest), so the lifted map's monodromy is the hybrid
cycle's (seed 000 §5.3).
"""

from __future__ import annotations

import numpy as np

from repetita.cycles import Cycle
from repetita.floquet import PeriodicSystem
from repetita.models.arm import Arm

__all__ = ["held_samples", "hybrid_lift"]


def held_samples(cycle: Cycle, dt: float) -> np.ndarray:
    """Which samples of one cycle carry the payload, (N,) bool.

    Parameters
    ----------
    cycle : Cycle
        Gives the pick and place dwells.
    dt : float
        Sample time, s.

    Returns
    -------
    ndarray of bool, shape (N,)
        True from the pick sample up to (not including) the place sample.
    """
    from repetita.hybrid import held_mask

    a, b, n_samples = _switch_samples(cycle, dt)
    return held_mask(a, b, n_samples)


def _switch_samples(cycle: Cycle, dt: float) -> tuple[int, int, int]:
    """Pick and place samples on the controller's grid, and its N samples."""
    from repetita.cycle_samples import pick_place_indices

    n_samples = round(cycle.period / dt)
    a, b = pick_place_indices(cycle, np.arange(n_samples) * dt)
    return a, b, n_samples


def hybrid_lift(cycle: Cycle, payload, dt: float) -> tuple[PeriodicSystem, dict[int, np.ndarray]]:
    """``A(t)`` of the two modes along the cycle, and the jumps at the switches.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the arm without payload.
    payload : Payload
    dt : float
        Sample time, s.

    Returns
    -------
    system : PeriodicSystem
        ``A(t)`` of the loaded arm (at the cycle's positions and velocities)
        from the pick sample to the place sample, of the bare arm elsewhere.
    jumps : dict of int to ndarray (2n, 2n)
        ``{k: J}``: the jump applied at the start of sample ``k``.

    Raises
    ------
    ValueError
        When the pick is not after the first sample and before the place.
    """
    from repetita.hybrid import _jump_function, payload_arm

    bare = cycle.arm
    loaded = Arm(payload_arm(bare.params, payload))
    a, b, _ = _switch_samples(cycle, dt)
    if not 0 < a < b:
        raise ValueError("the payload needs the pick after the first sample and before the place")
    ta, tb = a * dt, b * dt
    nx = bare.nx

    def A_fn(t):
        t = np.atleast_1d(np.asarray(t, float))
        A = bare.jacobian(cycle.state_at(t)).reshape(len(t), nx, nx)
        tau = np.mod(t, cycle.period)
        # Steps end on the switch samples: a step from t_a on is loaded.
        inside = (tau >= ta - 1e-12) & (tau < tb - 1e-12)
        if np.any(inside):
            q, qd, _ = cycle.joint_at(t[inside])
            A[inside] = loaded.jacobian(loaded.state(q, qd)).reshape(-1, nx, nx)
        return A

    rest = []
    for r0, r1 in cycle.rest:
        cuts = [r0] + [x for x in (ta, tb) if r0 < x < r1] + [r1]
        rest += list(zip(cuts[:-1], cuts[1:]))
    system = PeriodicSystem(cycle.period, A_fn, nx, tuple(rest), (ta, tb))
    jumps = {}
    for k, before, after in ((a, bare, loaded), (b, loaded, bare)):
        q, qd, _ = cycle.joint_at(np.array([k * dt]))
        jumps[k] = np.asarray(_jump_function(before, after)(before.state(q[0], qd[0]))[1])
    return system, jumps
