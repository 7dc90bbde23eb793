"""The mechanics of a planar arm as CasADi expressions: mass matrix, potential,
the Hamiltonian drift and the inverse-dynamics residual, shared by
:class:`~repetita.models.arm.Arm` and :mod:`repetita.models.planar_compiled`.
"""

from __future__ import annotations

import casadi as cs

from repetita.models.params import ArmParams

__all__ = ["hamiltonian_drift", "inverse_dynamics_rhs", "planar_mechanics"]


def _link_angles(params: ArmParams, q):
    """Absolute link angles as CasADi expressions."""
    if params.angles == "absolute":
        return [q[i] for i in range(params.n)]
    out, acc = [], 0
    for i in range(params.n):
        acc = acc + q[i]
        out.append(acc)
    return out


def planar_mechanics(params, q):
    """Mass matrix, potential, tip and link points of a planar arm.

    Parameters
    ----------
    params : ArmParams
        Or any object with its ``links`` (``mass``, ``length``, ``com``,
        ``inertia``, ``stiffness``, ``rest_angle``), ``angles``, ``gravity`` and
        ``n``, whose numbers may be CasADi symbols
        (:mod:`repetita.models.planar_compiled`).
    q : casadi.SX, shape (n,)
        Joint coordinates.

    Returns
    -------
    M : casadi.SX, shape (n, n)
    V : casadi.SX
        Springs and gravity, J.
    tip : casadi.SX, shape (2,)
    points : casadi.SX, shape (n + 1, 2)
        Base, joints and tip.
    """
    n = params.n
    phi = _link_angles(params, q)
    joints = [cs.SX.zeros(2)]
    coms = []
    for i, lk in enumerate(params.links):
        e = cs.vertcat(cs.cos(phi[i]), cs.sin(phi[i]))
        coms.append(joints[-1] + lk.com * e)
        joints.append(joints[-1] + lk.length * e)
    M = cs.SX.zeros(n, n)
    V = 0
    for i, lk in enumerate(params.links):
        Jc = cs.jacobian(coms[i], q)
        Jphi = cs.jacobian(phi[i], q)
        M += lk.mass * (Jc.T @ Jc) + lk.inertia * (Jphi.T @ Jphi)
        V += 0.5 * lk.stiffness * (q[i] - lk.rest_angle) ** 2
        V += lk.mass * params.gravity * coms[i][1]
    return M, V, joints[-1], cs.horzcat(*joints).T


def hamiltonian_drift(p, qdot, V, q, damp):
    """``H``, ``∂H/∂q`` and ``f = (q̇, −∂H/∂q − D q̇)`` from ``q̇ = M⁻¹ p`` (seed 000, eq. 3).

    Parameters
    ----------
    p : casadi.SX, shape (n,)
        Momenta.
    qdot : casadi.SX, shape (n,)
        ``M(q)⁻¹ p``.
    V : casadi.SX
        Potential.
    q : casadi.SX, shape (n,)
        Joint coordinates.
    damp : callable
        ``damp(v)`` is ``D v``: a product with the damping matrix, or with
        its diagonal as symbols.

    Returns
    -------
    H, dHdq, f : casadi.SX
        Shapes (), (n,) and (2n,).
    """
    H = 0.5 * cs.dot(p, qdot) + V
    dHdq = cs.gradient(H, q)
    return H, dHdq, cs.vertcat(qdot, -dHdq - damp(qdot))


def inverse_dynamics_rhs(M, dHdq, q, p, qd, qdd, damp):
    """``G u`` of a motion: ``ṗ + ∂H/∂q + D q̇`` with ``ṗ = (∂(M q̇)/∂q) q̇ + M q̈``.

    Parameters
    ----------
    M : casadi.SX, shape (n, n)
        Mass matrix in ``q``.
    dHdq : casadi.SX, shape (n,)
        ``∂H/∂q`` in ``(q, p)``.
    q, p, qd, qdd : casadi.SX, shape (n,)
        The symbols of the coordinates, momenta, velocities and accelerations.
    damp : callable
        ``damp(v)`` is ``D v``, as for :func:`hamiltonian_drift`.

    Returns
    -------
    casadi.SX, shape (n,)
        The joint torques, Nm.
    """
    p_of = M @ qd
    pdot = cs.jacobian(p_of, q) @ qd + M @ qdd
    dHdq_at = cs.substitute(dHdq, p, p_of)
    return pdot + dHdq_at + damp(qd)
