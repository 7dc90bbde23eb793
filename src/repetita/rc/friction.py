"""Coulomb friction in the linearisation of a cycle.

The plant's friction torque on joint ``j`` is ``−F_j tanh(q̇_j / v_c)``
(:mod:`repetita.plants.model_rc`; :func:`~repetita.rc.identify.identify_mismatch`
estimates ``F_j``). It is not part of the Hamiltonian arm, but it has a
linearisation along the cycle like every other term:

    ∂/∂x [−F tanh(q̇/v_c)] = −diag(F / v_c · sech²(q̇/v_c)) ∂q̇/∂x,

added to the momentum rows of ``A(t)``; ``∂q̇/∂x`` is the top block row of
``A`` itself (``q̇ = ∂H/∂p``). While the arm moves, ``sech²`` is zero to
machine precision and nothing changes. While it rests (the pick and the
place) the term is a viscous damping ``F / v_c``, 18 and 5 Nms/rad on the
default plant against 7.5 and 0.56 of the motors: friction holds the arm
where it stopped, the linear picture of a dead band. Rest intervals keep a
constant ``A`` (``q̇ = 0`` there).
"""

from __future__ import annotations

import numpy as np

from repetita.cycles import Cycle
from repetita.floquet import PeriodicSystem

__all__ = ["friction_system"]


def friction_system(cycle: Cycle, coulomb, velocity: float = 0.01) -> PeriodicSystem:
    """The cycle's linearisation with the smoothed Coulomb friction (module docstring).

    Parameters
    ----------
    cycle : Cycle
        The cycle on its model.
    coulomb : array_like, shape (n,)
        Coulomb friction of each joint, Nm (negative estimates count as 0).
    velocity : float
        Velocity scale of the ``tanh``, rad/s.

    Returns
    -------
    PeriodicSystem
        ``A(t)`` of size ``2n``, with the cycle's rest intervals and states.
    """
    F = np.clip(np.asarray(coulomb, float), 0.0, None)
    n = cycle.arm.n
    if F.shape != (n,):
        raise ValueError(f"coulomb needs {n} values, one per joint")
    if not velocity > 0:
        raise ValueError("velocity must be positive")
    base = PeriodicSystem.from_cycle(cycle)

    def A_fn(t):
        A = base.A(t)
        _, qdot, _ = cycle.joint_at(t)
        gain = F / velocity / np.cosh(np.clip(qdot / velocity, -350, 350)) ** 2  # (K, n)
        out = A.copy()
        out[:, n:, :] -= gain[:, :, None] * A[:, :n, :]
        return out

    return PeriodicSystem(cycle.period, A_fn, base.n, base.rest, base.breakpoints, base.state_fn)
