"""The payload mass as an uncertain parameter of a pick-and-place cycle.

Between the pick and the place the arm carries a payload
(:class:`~repetita.models.mjcf_export.Payload`, merged into the last link by
:func:`~repetita.hybrid.payload_arm`); outside it carries nothing. Both
switches happen at rest by default (:mod:`repetita.hybrid`). In the momentum coordinates
``(q, p)`` of the model the state jumps there by ``p⁺ = M⁺ M⁻⁻¹ p``, which a
continuous-time certificate (seed 000 §2.3) cannot express; in velocity
coordinates ``y = (q, q̇)`` the jump of an at-rest switch is the identity. So
this module writes the hybrid cycle's linearisation in velocity coordinates,

    ẏ = A_v(t) y,   A_v = ∂(q̇, q̈(q, q̇, u; mode))/∂(q, q̇),

with the loaded arm's ``A_v`` in ``[pick, place)`` and the bare arm's
elsewhere, evaluated along the desired cycle with each mode's
inverse-dynamics input (the input repetitive control converges to, as in the
``matched`` Monte Carlo). Floquet multipliers do not depend on the
coordinates, and the change ``(q, p) ↦ (q, q̇)`` is periodic, so without a
payload this system has the multipliers of
:meth:`~repetita.floquet.PeriodicSystem.from_cycle`.

The payload mass ``m = m₀ + δ`` enters through ``M(q)`` and ``M(q)⁻¹``, not
affinely, so its ``Δ`` is the first-order term ``∂A_v/∂m`` at ``m₀``
(a central difference of two exact CasADi Jacobians; the truncation error is
``O(h²)`` relative, far below anything the certificate resolves), zero
outside ``[pick, place)``. The certificate and audit of
:func:`~repetita.robust.certify` then handle it as they handle stiffness.
Stiffness and damping parameters are carried over to the same coordinates:
with the matched feedforward their extra torque vanishes on the cycle and
``Δ = [[0, 0], [−M(q)⁻¹ e_j e_jᵀ, 0]]`` (stiffness) or ``[[0, 0], [0,
−M(q)⁻¹ e_j e_jᵀ]]`` (damping), with the mode's ``M``.
"""

from __future__ import annotations

import casadi as cs
import numpy as np

from repetita.cycles import Cycle, pick_place_times
from repetita.floquet import PeriodicSystem
from repetita.hybrid import payload_arm
from repetita.models.arm import Arm
from repetita.models.mjcf_export import Payload
from repetita.robust.memo import _Memo

__all__ = ["payload_system", "velocity_jacobian"]


def velocity_jacobian(arm: Arm) -> cs.Function:
    """``(q, q̇, u) → ∂(q̇, q̈)/∂(q, q̇)``: the arm's linearisation in velocity coordinates.

    Parameters
    ----------
    arm : Arm

    Returns
    -------
    casadi.Function
        Inputs ``q`` (n,), ``q̇`` (n,), ``u`` (m,); output (2n, 2n), 1/s and 1/s².
    """
    n = arm.n
    q, v, u = cs.SX.sym("q", n), cs.SX.sym("v", n), cs.SX.sym("u", arm.m)
    x = cs.vertcat(q, arm.cs_mass(q) @ v)
    y = cs.vertcat(q, v)
    f = cs.vertcat(v, arm.cs_acceleration(x, u))
    return cs.Function("A_v", [q, v, u], [cs.jacobian(f, y)])


def _mode_jacobian(arm: Arm, jac: cs.Function, cycle: Cycle, t: np.ndarray) -> np.ndarray:
    """``A_v`` of one mode along the cycle, (K, 2n, 2n); ``jac`` from :func:`velocity_jacobian`."""
    q, qd, qdd = cycle.joint_at(t)
    u = arm.inverse_dynamics(q, qd, qdd)
    fn = jac.map(len(t), "serial")
    return np.asarray(fn(q.T, qd.T, u.T)).reshape(2 * arm.n, len(t), 2 * arm.n).transpose(1, 0, 2)


def _mode_mass(bare: Arm, loaded: Arm, q: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """``M(q)`` of the mode at each sample, (K, n, n): the loaded arm's where ``inside``."""
    n = bare.n
    M = bare.mass_matrix(q).reshape(len(q), n, n)
    if np.any(inside):
        M[inside] = loaded.mass_matrix(q[inside]).reshape(-1, n, n)
    return M


def _switch_times(cycle: Cycle, switch_times) -> tuple[float, float]:
    times = pick_place_times(cycle) if switch_times is None else switch_times
    t_pick, t_place = (float(v) for v in times)
    if not t_pick < t_place:
        raise ValueError("the payload needs the pick before the place within the period")
    return t_pick, t_place


def _rest_pieces(cycle: Cycle, t_pick: float, t_place: float) -> tuple:
    """The cycle's rest intervals cut at the switches (``A_v`` is constant on each piece)."""
    pieces = []
    for a, b in cycle.rest:
        cuts = [a] + [s for s in (t_pick, t_place) if a < s < b] + [b]
        pieces += list(zip(cuts[:-1], cuts[1:]))
    return tuple(pieces)


def _velocity_system(cycle: Cycle, A_fn, t_pick: float, t_place: float) -> PeriodicSystem:
    """The hybrid cycle's ``A_v`` as a periodic system whose states are ``(q, q̇)``."""

    def state_fn(t):
        q, qd, _ = cycle.joint_at(t)
        return np.hstack([q, qd])

    rest = _rest_pieces(cycle, t_pick, t_place)
    return PeriodicSystem(cycle.period, _Memo(A_fn), 2 * cycle.n, rest, (t_pick, t_place), state_fn)


def _held_at(cycle: Cycle, t: np.ndarray, t_pick: float, t_place: float) -> np.ndarray:
    tau = np.mod(t, cycle.period)
    return (tau >= t_pick) & (tau < t_place)


def _hybrid_A(cycle: Cycle, loaded: Arm, t_pick: float, t_place: float):
    """``t ↦ A_v(t)``, (K, 2n, 2n): the loaded arm's in ``[pick, place)``, the bare arm's else."""

    # Built once: the symbolic Jacobians cost more than evaluating them.
    jac_bare, jac_loaded = velocity_jacobian(cycle.arm), velocity_jacobian(loaded)

    def A_fn(t):
        t = np.atleast_1d(np.asarray(t, float))
        A = _mode_jacobian(cycle.arm, jac_bare, cycle, t)
        inside = _held_at(cycle, t, t_pick, t_place)
        if np.any(inside):
            A[inside] = _mode_jacobian(loaded, jac_loaded, cycle, t[inside])
        return A

    return A_fn


def payload_system(
    cycle: Cycle,
    payload: Payload,
    *,
    coulomb=None,
    friction_velocity: float = 0.01,
    switch_times=None,
) -> PeriodicSystem:
    """The hybrid cycle's nominal linearisation in velocity coordinates (module docstring).

    The system :func:`payload_uncertain_system` certifies, without its
    uncertain parameters, optionally with the plant's smoothed Coulomb
    friction ``−F tanh(q̇/v_c)`` linearised as in
    :mod:`repetita.rc.friction`: in velocity coordinates it adds
    ``−M(q)⁻¹ diag(F/v_c · sech²(q̇/v_c))`` to ``∂q̈/∂q̇``, with the mode's ``M``.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the arm without payload.
    payload : Payload
        Held in ``[pick, place)``.
    coulomb : array_like, shape (n,), optional
        Coulomb friction of each joint, Nm (negative values count as 0); default none.
    friction_velocity : float
        Velocity scale ``v_c`` of the ``tanh``, rad/s.
    switch_times : (float, float), optional
        Times of the pick and the place, s; default
        :func:`~repetita.cycles.pick_place_times`.

    Returns
    -------
    PeriodicSystem
        ``A_v(t)`` of size ``2n`` in ``(q, q̇)``; its states are ``(q, q̇)`` of the cycle.
    """
    t_pick, t_place = _switch_times(cycle, switch_times)
    bare = cycle.arm
    n = bare.n
    loaded = Arm(payload_arm(bare.params, payload))
    base = _hybrid_A(cycle, loaded, t_pick, t_place)
    A_fn = base
    if coulomb is not None:
        F = np.clip(np.asarray(coulomb, float), 0.0, None)
        if F.shape != (n,):
            raise ValueError(f"coulomb needs {n} values, one per joint")
        if not friction_velocity > 0:
            raise ValueError("friction_velocity must be positive")

        def A_fn(t):
            t = np.atleast_1d(np.asarray(t, float))
            A = base(t)
            q, qd, _ = cycle.joint_at(t)
            M = _mode_mass(bare, loaded, q, _held_at(cycle, t, t_pick, t_place))
            v = np.clip(qd / friction_velocity, -350, 350)
            gain = F / friction_velocity / np.cosh(v) ** 2  # (K, n), Nms/rad
            # −M⁻¹ diag(gain): column j of M⁻¹ scaled by joint j's gain.
            A[:, n:, n:] -= np.linalg.inv(M) * gain[:, None, :]
            return A

    return _velocity_system(cycle, A_fn, t_pick, t_place)
