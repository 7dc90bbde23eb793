"""Parametrisation (a): seed 000's piecewise-linear input (§3.3).

The input is continuous and piecewise linear in time. During each dwell it is
the constant holding input of the waypoint (``u = G⁻¹ ∂V/∂q``, the spring
torque), which keeps the arm at rest there. Each move is split into equal
pieces; the seed's 20 pieces are shared evenly by its two moves (10 each).
The nodes at the ends of a move equal the holding inputs, so the free
parameters are the interior nodes, ``(pieces − moves) × m`` values.

The seed gives 20 pieces over a 3.2 s cycle but does not say where the
breakpoints are. Pieces of equal length over the whole period (0.16 s) cannot
keep the input constant over a 0.2 s dwell, so this module reads them as
pieces of the moves, with the dwells held at the holding input.

The orbit starts at rest at each move's first waypoint and is integrated
through the move (classical RK4 sub-steps on each piece); the equality
constraints ask it to arrive at rest at the next waypoint. The monodromy inside
the optimisation is the product of the exact Jacobians of those RK4 steps
(the linearisation of the discretised flow) and the exact dwell exponentials.
The final cycle is the periodic orbit of the input found by Newton shooting
(:func:`repetita.cycles.find_periodic_orbit`) with an adaptive integrator, and
its multipliers come from :func:`repetita.floquet.floquet`.
"""

from __future__ import annotations

import casadi as cs
import numpy as np

from repetita.cycles import Cycle, PeriodicInput, find_periodic_orbit
from repetita.design.task import Task
from repetita.floquet import expm_batch

__all__ = ["PiecewiseLinearInput"]


class PiecewiseLinearInput:
    """Parametrisation (a) of a task's cycle.

    Parameters
    ----------
    task : Task
    pieces : int
        Linear pieces over all moves (seed 000: 20), split as evenly as possible.
    substeps : int
        RK4 sub-steps per piece in the optimisation.
    polish_substeps : int
        RK4 sub-steps per piece in :meth:`polish` (about 2 ms on the seed task).
    """

    name = "pwl"

    def __init__(self, task: Task, pieces: int = 20, substeps: int = 4, polish_substeps: int = 64):
        self.task = task
        self.arm = arm = task.arm
        self.moves = [(t0, d, a, b) for kind, t0, d, a, b in task.segments() if kind == "move"]
        M = len(self.moves)
        if pieces < M:
            raise ValueError(f"need at least one piece per move ({M} moves), got {pieces}")
        self.pieces = [pieces // M + (1 if m < pieces % M else 0) for m in range(M)]
        self.substeps = int(substeps)
        self.polish_substeps = int(polish_substeps)
        zeros = np.zeros(arm.n)
        self.hold = arm.inverse_dynamics(task.q, np.zeros_like(task.q), np.zeros_like(task.q))
        self.rest_states = np.array([arm.state(q, zeros) for q in task.q])
        self.n_params = sum(p - 1 for p in self.pieces) * arm.m
        self._piece = self._piece_function(self.substeps)
        self._dwell = {}
        for kind, _t0, d, k, _ in task.segments():
            if kind == "dwell":
                # numpy's exponential: scipy.linalg would add ~0.1 s of import to a design.
                self._dwell[k] = expm_batch((arm.jacobian(self.rest_states[k]) * d)[None])[0]

    def _piece_function(self, substeps: int, with_jacobian: bool = True) -> cs.Function:
        """``(x, u0, u1, h) → (x⁺, ∂x⁺/∂x)``: one linear piece by RK4 sub-steps.

        Without ``with_jacobian`` the second output is a zero placeholder.
        """
        arm = self.arm
        x = cs.SX.sym("x", arm.nx)
        u0 = cs.SX.sym("u0", arm.m)
        u1 = cs.SX.sym("u1", arm.m)
        h = cs.SX.sym("h")
        S = substeps
        dt = h / S
        y = x
        for i in range(S):
            ua = u0 + (u1 - u0) * (i / S)
            um = u0 + (u1 - u0) * ((i + 0.5) / S)
            ub = u0 + (u1 - u0) * ((i + 1) / S)
            k1 = arm.cs_dynamics(y, ua)
            k2 = arm.cs_dynamics(y + 0.5 * dt * k1, um)
            k3 = arm.cs_dynamics(y + 0.5 * dt * k2, um)
            k4 = arm.cs_dynamics(y + dt * k3, ub)
            y = y + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        J = cs.jacobian(y, x) if with_jacobian else cs.SX.zeros(arm.nx, arm.nx)
        return cs.Function("piece", [x, u0, u1, h], [y, J])

    # -- parameters ---------------------------------------------------------------------
    def nodes(self, theta):
        """Input nodes of each move, a list of (pieces_m + 1) rows of shape (m,).

        The first and last node of a move are the holding inputs of its waypoints.

        Parameters
        ----------
        theta : ndarray or casadi.MX, shape (n_params,)
            Interior input nodes, V or Nm, move by move, node by node.

        Returns
        -------
        list of list
            Per move, the ``pieces_m + 1`` nodes, V or Nm.
        """
        m_in = self.arm.m
        out, i = [], 0
        for m, (_, _, a, b) in enumerate(self.moves):
            rows = [self.hold[a]]
            for _ in range(self.pieces[m] - 1):
                rows.append(theta[i : i + m_in])
                i += m_in
            rows.append(self.hold[b])
            out.append(rows)
        return out

    def initial_guess(self) -> np.ndarray:
        """The quintic rest-to-rest cycle's input (inverse dynamics) sampled at the nodes."""
        from repetita.cycles import rest_to_rest

        task = self.task
        ref = rest_to_rest(
            self.arm,
            task.q,
            [w.dwell for w in task.waypoints],
            [w.move for w in task.waypoints],
            dt=min(w.move for w in task.waypoints) / 200,
        )
        theta = []
        for m, (t0, d, _, _) in enumerate(self.moves):
            tt = t0 + d * np.arange(1, self.pieces[m]) / self.pieces[m]
            q, qd, qdd = ref.joint_at(tt)
            theta.append(self.arm.inverse_dynamics(q, qd, qdd).ravel())
        lo, hi = self.bounds(np.asarray(self.task.input_bound))
        return np.clip(np.concatenate(theta), lo, hi)

    def random_guess(self, rng: np.random.Generator) -> np.ndarray:
        """The initial guess plus noise of a tenth of the input bound.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the normal draws.

        Returns
        -------
        ndarray, shape (n_params,)
            Clipped to the input bound.
        """
        bound = np.asarray(self.task.input_bound)
        scale = np.tile(0.1 * bound, self.n_params // self.arm.m)
        lo, hi = self.bounds(bound)
        return np.clip(self.initial_guess() + rng.normal(0.0, 1.0, self.n_params) * scale, lo, hi)

    def bounds(self, bound) -> tuple[np.ndarray, np.ndarray]:
        """Box bounds on the nodes: ``|u_j| ≤ bound_j``; exact for a linear interpolant.

        Parameters
        ----------
        bound : array_like, shape (m,)
            Input bound ``ū``, V or Nm.

        Returns
        -------
        lower, upper : ndarray, shape (n_params,)
        """
        b = np.tile(np.asarray(bound, float), self.n_params // self.arm.m)
        return -b, b

    # -- symbolic pieces of the NLP ----------------------------------------------------------
    def nlp(self, theta, piece=None):
        """Symbolic ``(Φ(T), g)``; ``g = 0`` are the arrivals at rest (2n per move).

        ``Φ(T)`` is the product of the exact dwell exponentials and the exact
        Jacobians of the RK4 pieces (seed 000, eq. 7 on the discretised flow).

        Parameters
        ----------
        theta : ndarray or casadi.MX, shape (n_params,)
            Interior input nodes, V or Nm, move by move, node by node.
        piece : casadi.Function, optional
            The piece integrator ``(x, u0, u1, h) → (x⁺, ∂x⁺/∂x)``; default
            the one with ``substeps`` RK4 sub-steps.

        Returns
        -------
        Phi : casadi.MX, shape (2n, 2n)
        g : casadi.MX, shape (moves·2n,)
            Arrival state minus the rest state of the next waypoint.
        """
        piece = piece or self._piece
        nx = self.arm.nx
        Phi = cs.MX.eye(nx)
        g = []
        nodes = self.nodes(theta)
        m = 0
        for kind, _t0, d, k, b in self.task.segments():
            if kind == "dwell":
                Phi = cs.DM(self._dwell[k]) @ Phi
                continue
            x = cs.MX(cs.DM(self.rest_states[k]))
            h = d / self.pieces[m]
            for i in range(self.pieces[m]):
                x, J = piece(x, nodes[m][i], nodes[m][i + 1], h)
                Phi = J @ Phi
            g.append(x - self.rest_states[b])
            m += 1
        return Phi, cs.vertcat(*g)

    def constraint_bounds(self, bound) -> tuple[np.ndarray, np.ndarray]:
        """``lbg = ubg = 0`` for the arrival constraints.

        Parameters
        ----------
        bound : array_like, shape (m,)
            Input bound ``ū``, V or Nm. Unused: the input bound is a box
            bound here (:meth:`bounds`).

        Returns
        -------
        lower, upper : ndarray, shape (moves·2n,)
            Zeros.
        """
        z = np.zeros(len(self.moves) * self.arm.nx)
        return z, z

    def polish(self, theta: np.ndarray, tol: float = 1e-11, max_iter: int = 8) -> np.ndarray:
        """Make the orbit arrive at rest under a finer integration than the NLP's.

        A chord (simplified Newton) iteration with least-norm steps on the arrival
        constraints: the residual comes from ``polish_substeps`` RK4 steps per
        piece, the Jacobian from the NLP's coarser integration (it differs by the
        discretisation error only, so the iteration still contracts fast). Nodes at
        the input bound stay there. The change to ``θ`` is of the order of the
        NLP's integration error, so the multipliers barely move.

        Parameters
        ----------
        theta : ndarray, shape (n_params,)
            Interior input nodes, V or Nm.
        tol : float
            Stop when every arrival residual is below this (rad, kg m²/s).
        max_iter : int
            Most chord iterations.

        Returns
        -------
        ndarray, shape (n_params,)
            The polished nodes.
        """
        theta = np.array(theta, float)
        th = cs.MX.sym("theta", self.n_params)
        _, g_fine = self.nlp(th, self._piece_function(self.polish_substeps, with_jacobian=False))
        _, g_coarse = self.nlp(th)
        residual = cs.Function("arrive", [th], [g_fine])
        jac = cs.Function("arrive_jac", [th], [cs.jacobian(g_coarse, th)])
        lo, hi = self.bounds(np.asarray(self.task.input_bound))
        J = jac(theta).full()
        for _ in range(max_iter):
            r = residual(theta).full().ravel()
            if np.max(np.abs(r)) < tol:
                break
            free = (theta > lo + 1e-9) & (theta < hi - 1e-9)
            step = np.zeros_like(theta)
            step[free] = -np.linalg.lstsq(J[:, free], r, rcond=None)[0]
            theta = np.clip(theta + step, lo, hi)
        return theta

    # -- numeric results ---------------------------------------------------------------------
    def periodic_input(self, theta: np.ndarray) -> PeriodicInput:
        """The input of the design as samples at its breakpoints (linear hold).

        Parameters
        ----------
        theta : ndarray, shape (n_params,)
            Interior input nodes, V or Nm.

        Returns
        -------
        PeriodicInput
        """
        theta = np.asarray(theta, float)
        nodes = self.nodes(theta)
        t, u = [], []
        m = 0
        for kind, t0, d, k, _ in self.task.segments():
            if kind == "dwell":
                t.append(t0)
                u.append(self.hold[k])
                continue
            for i in range(self.pieces[m]):
                t.append(t0 + d * i / self.pieces[m])
                u.append(np.asarray(nodes[m][i], float))
            m += 1
        return PeriodicInput(np.array(t), np.array(u), self.task.period, "linear")

    def input_at(self, theta: np.ndarray, t) -> np.ndarray:
        """The input at times ``t``, (len(t), m).

        Parameters
        ----------
        theta : ndarray, shape (n_params,)
            Interior input nodes, V or Nm.
        t : array_like, shape (K,)
            Times, s (periodic).

        Returns
        -------
        ndarray, shape (K, m)
            V or Nm.
        """
        return self.periodic_input(theta)(t)

    def cycle(self, theta: np.ndarray, dt: float = 1e-3) -> Cycle:
        """The periodic orbit of the designed input by shooting, from rest at waypoint 1.

        Parameters
        ----------
        theta : ndarray, shape (n_params,)
            Interior input nodes, V or Nm.
        dt : float
            Largest integration step of the shooting, s
            (``max_step`` of :func:`repetita.cycles.find_periodic_orbit`).

        Returns
        -------
        Cycle
            ``kind="input"``.

        Raises
        ------
        ConvergenceError
            When the shooting does not converge.
        """
        inp = self.periodic_input(theta)
        return find_periodic_orbit(self.arm, inp, self.rest_states[0], max_step=dt)
