"""Inverse kinematics of the tip point within the joint limits, and Cartesian pick and place.

:func:`inverse_kinematics` solves, with IPOPT,

    min ½ ‖q − q_ref‖²   subject to   tip(q) = point,   lower ≤ θ(q) ≤ upper,

so that a redundant arm takes the solution nearest a reference posture and no
joint leaves its limits (read from the URDF/MJCF file; ``θ = S q``). A point
that no posture within the limits reaches is bad input: a second problem
finds the closest reachable point, and the error names the distance.

:func:`held_rest` then lets such a posture settle with its tip held: the least potential
energy (springs and gravity) on the postures that reach the point, so that what the
springs and gravity push is a force at the tip, which a Cartesian law holds, and nothing
is left in the self-motion that only the joint damping resists.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as cs
import numpy as np

from repetita.errors import InputError

__all__ = ["cartesian_waypoints", "held_rest", "inverse_kinematics"]

_OPTS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-12}


def _limits(arm):
    """Joint-limit rows ``lower ≤ S q ≤ upper`` of a chain (none for planar arms)."""
    if not hasattr(arm.params, "limits"):
        return None, None, None
    S, lower, upper, _ = arm.params.limits()
    return S, lower, upper


def inverse_kinematics(arm, point, q_ref=None, *, where: str = "point") -> np.ndarray:
    """A posture whose tip is at ``point``, nearest ``q_ref`` within the joint limits.

    Parameters
    ----------
    arm : Arm
        Planar (2-D tip) or spatial chain (3-D tip).
    point : array_like, shape (2,) or (3,)
        Tip position in the world, m.
    q_ref : array_like, shape (n,), optional
        Reference posture (and start of the solver); default the middle of
        the limits where they are finite, else 0.
    where : str
        Name of the point in error messages (e.g. ``"pick point"``).

    Returns
    -------
    ndarray, shape (n,)
        Model coordinates, rad (m for prismatic joints).

    Raises
    ------
    InputError
        When no posture within the limits reaches the point (the message
        gives the closest distance), or the point has the wrong dimension.
    """
    point = np.asarray(point, float).reshape(-1)
    n = arm.n
    q = cs.SX.sym("q", n)
    tip = arm.cs_end_effector(q)
    if point.shape != (tip.shape[0],) or not np.all(np.isfinite(point)):
        raise InputError(f"{where}: need {tip.shape[0]} finite coordinates, got {point.tolist()}")
    S, lower, upper = _limits(arm)
    if q_ref is None:
        q_ref = np.zeros(n)
        if S is not None:
            bounded = np.isfinite(lower) & np.isfinite(upper)
            # Only the bounded coordinates are averaged: -inf + inf of a continuous
            # joint would be NaN, and numpy's warning text would reach the terminal.
            mid = np.zeros_like(lower)
            mid[bounded] = 0.5 * (lower[bounded] + upper[bounded])
            q_ref = np.linalg.solve(S, mid)
    q_ref = np.asarray(q_ref, float).reshape(n)
    g = [tip - point]
    lbg = [np.zeros(point.size)]
    ubg = [np.zeros(point.size)]
    if S is not None:
        g.append(cs.mtimes(cs.DM(S), q))
        # IPOPT takes ±inf as "no bound".
        lbg.append(lower)
        ubg.append(upper)
    nlp = {"x": q, "f": 0.5 * cs.sumsqr(q - q_ref), "g": cs.vertcat(*g)}
    solver = cs.nlpsol("ik", "ipopt", nlp, _OPTS)
    bounds = {"lbg": np.concatenate(lbg), "ubg": np.concatenate(ubg)}

    def solve(x0):
        qs = np.array(solver(x0=x0, **bounds)["x"]).ravel()
        err = float(np.linalg.norm(arm.end_effector(qs) - point))
        inside = S is None or bool(
            np.all(S @ qs >= lower - 1e-9) and np.all(S @ qs <= upper + 1e-9)
        )
        return qs if solver.stats()["success"] and err <= 1e-9 and inside else None

    start = q_ref
    if S is not None and np.array_equal(S, np.eye(n)):
        start = np.clip(q_ref, lower, upper)  # start inside the limits
    # Fewer joints than coordinates (a planar arm in space): the equality
    # constraints are dependent and IPOPT refuses them; only the closest-point
    # problem below is well posed, and a point on the arm's plane is reached.
    qs = solve(start) if n >= point.size else None
    if qs is not None:
        return qs
    # Closest reachable point within the limits: for the message, and as a
    # feasible start when the first solve stalled.
    near = {"x": q, "f": cs.sumsqr(tip - point)}
    if S is not None:
        near["g"] = cs.mtimes(cs.DM(S), q)
    solver_near = cs.nlpsol("near", "ipopt", near, _OPTS)
    kw = {"lbg": lower, "ubg": upper} if S is not None else {}
    qn = np.array(solver_near(x0=start, **kw)["x"]).ravel()
    if n < point.size:
        # Gauss-Newton steps take the least-squares solution from IPOPT's
        # tolerance (a residual near 1e-6 m) to round-off.
        for _ in range(5):
            r = arm.end_effector(qn) - point
            qn = qn - np.linalg.lstsq(arm.task_jacobian(qn), r, rcond=None)[0]
    gap = float(np.linalg.norm(arm.end_effector(qn) - point))
    if gap <= 1e-9:
        if n < point.size:
            inside = S is None or bool(
                np.all(S @ qn >= lower - 1e-9) and np.all(S @ qn <= upper + 1e-9)
            )
            if inside:
                return qn
        qs = solve(qn) if n >= point.size else None
        if qs is not None:
            return qs
    raise InputError(
        f"{where} {tuple(round(float(c), 6) for c in point)} is out of reach of "
        f"'{arm.params.name}' within its joint limits (closest {1e3 * gap:.1f} mm away)"
    )


def held_rest(arm, point, q_start) -> np.ndarray:
    """The posture in which ``arm`` comes to rest from ``q_start`` with its tip held at ``point``.

    Solves, with IPOPT from ``q_start``,

        min V(q)   subject to   tip(q) = point,   lower ≤ θ(q) ≤ upper,

    with ``V`` the arm's potential energy (its springs and gravity). At the solution
    ``∇V = Jᵀ λ`` away from the limits: the springs and gravity push only along the task
    directions, a tip force ``λ`` that the Cartesian feedback of eq. 18 holds with a
    small error. Elsewhere on the same postures the push has a part in the null space of
    ``Jᵀ`` (the self-motion of a redundant arm, e.g. a wrist joint that does not move
    the tip): eq. 18 does not act there, only the joint damping does, and the arm starts
    the trial with that part unopposed. The minimum is local, in the branch of
    ``q_start``; an arm without springs or gravity keeps ``q_start``.

    Parameters
    ----------
    arm : Arm
        A spatial chain or a planar arm.
    point : array_like, shape (2,) or (3,)
        Tip position in the world, m; ``q_start`` reaches it.
    q_start : array_like, shape (n,)
        A posture with its tip at ``point`` within the limits (e.g. from
        :func:`inverse_kinematics`), model coordinates, rad.

    Returns
    -------
    ndarray, shape (n,)
        Model coordinates, rad (m for prismatic joints): the solution, or ``q_start``
        when IPOPT does not return a posture that reaches the point within the limits
        with no more potential energy than ``q_start``'s.
    """
    point = np.asarray(point, float).reshape(-1)
    q_start = np.asarray(q_start, float).reshape(-1)
    n = arm.n
    q = cs.SX.sym("q", n)
    # At rest (momentum zero) the Hamiltonian is the potential energy.
    V = arm.cs_energy(cs.vertcat(q, cs.SX.zeros(n)))
    S, lower, upper = _limits(arm)
    g, lbg, ubg = [arm.cs_end_effector(q) - point], [np.zeros(point.size)], [np.zeros(point.size)]
    if S is not None:
        g.append(cs.mtimes(cs.DM(S), q))
        lbg.append(lower)
        ubg.append(upper)
    solver = cs.nlpsol("rest", "ipopt", {"x": q, "f": V, "g": cs.vertcat(*g)}, _OPTS)
    qs = np.array(solver(x0=q_start, lbg=np.concatenate(lbg), ubg=np.concatenate(ubg))["x"])
    qs = qs.ravel()
    energy = cs.Function("V", [q], [V])
    reached = float(np.linalg.norm(arm.end_effector(qs) - point)) <= 1e-9
    inside = S is None or bool(np.all(S @ qs >= lower - 1e-9) and np.all(S @ qs <= upper + 1e-9))
    lower_energy = float(energy(qs)) <= float(energy(q_start))
    if solver.stats()["success"] and reached and inside and lower_energy:
        return qs
    return q_start


def cartesian_waypoints(arm, points: Sequence, q_ref=None) -> np.ndarray:
    """Joint waypoints of Cartesian pick and place points (for ``rest_to_rest``).

    Each point is solved by :func:`inverse_kinematics` with the previous
    solution as the reference posture, so consecutive postures stay close.

    Parameters
    ----------
    arm : Arm
    points : sequence of (2,) or (3,) positions, m
        Pick, place, ... in cycle order.
    q_ref : array_like, shape (n,), optional
        Reference posture for the first point.

    Returns
    -------
    ndarray, shape (len(points), n)

    Raises
    ------
    InputError
        For the first point out of reach, named by its position in the list.
    """
    out = []
    ref = q_ref
    for k, p in enumerate(points, start=1):
        qk = inverse_kinematics(arm, p, ref, where=f"waypoint {k}")
        out.append(qk)
        ref = qk
    return np.array(out)
