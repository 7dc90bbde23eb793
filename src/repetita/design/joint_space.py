"""Parametrisation (b): smooth joint-space moves with free shape coefficients.

Each move from waypoint ``a`` to waypoint ``b`` over ``τ`` seconds is, in the
normalised time ``s = (t − t0)/τ ∈ [0, 1]``,

    q(s) = a + (b − a) h(s) + 64 s³ (1 − s)³ Σ_k c_k P_k(2s − 1),

with the minimum-jerk blend ``h(s) = 10s³ − 15s⁴ + 6s⁵`` and Legendre
polynomials ``P_k``. The bump ``s³(1 − s)³`` has zero value, slope and
curvature at both ends, so every choice of the coefficients ``c`` starts and
ends at rest with zero acceleration: the rest at pick and place holds exactly,
by construction, and the input (from inverse dynamics, the arm being fully
actuated) is continuous. With ``c = 0`` the move is the quintic of
:func:`repetita.cycles.rest_to_rest`. The factor 64 makes ``c_0`` the
deviation at mid-move, rad.

This replaces seed 000's piecewise-linear input (§3.3), for which the rest
constraints are equality constraints on a simulated orbit (see
:mod:`repetita.design.piecewise_input`).
"""

from __future__ import annotations

import casadi as cs
import numpy as np

from repetita.cycles import Cycle, joint_trajectory
from repetita.design.spectral import magnus4_step, squarings_for
from repetita.design.task import Task
from repetita.floquet import expm_batch, magnus4_exponent

__all__ = ["JointSpaceMoves"]


def _legendre(x, count: int) -> list:
    """``P_0(x) … P_{count−1}(x)`` by Bonnet's recursion (works on CasADi symbols)."""
    P = [1.0 + 0 * x, x]
    for j in range(1, count - 1):
        P.append(((2 * j + 1) * x * P[j] - j * P[j - 1]) / (j + 1))
    return P[:count]


class JointSpaceMoves:
    """Parametrisation (b) of a task's cycle.

    Parameters
    ----------
    task : Task
    coefficients : int
        Shape coefficients ``K`` per joint and move; ``θ`` has ``moves × n × K`` entries,
        ordered move by move, joint by joint.
    steps_per_move : int, optional
        Magnus steps per move for the monodromy inside the optimisation;
        default the task's ``[design] steps_per_move``.
    input_points : int
        ``P``: the input bound is imposed at ``s = 1/P, …, (P−1)/P`` of every move
        (17.5 ms apart on the seed task). The optimal input rides the bound with
        sharp turns, which can poke through between grid points; the optimiser
        checks a much finer grid afterwards and tightens the bound of the NLP.
    norm_margin : float
        The step exponentials are exact to round-off for Magnus exponents up to
        this many times the largest ``‖Ω‖₁`` of the start (the quintic cycle,
        :meth:`start_exponent_norm`); the number of squarings follows from it.

    Attributes
    ----------
    squarings : int
        Squarings of each step exponential: :func:`~repetita.design.spectral.squarings_for`
        of ``norm_margin`` times the start's norm, rounded up to a multiple of 4.
    """

    name = "joint"

    def __init__(
        self,
        task: Task,
        coefficients: int = 6,
        steps_per_move: int | None = None,
        input_points: int = 80,
        norm_margin: float = 4.0,
    ):
        self.task = task
        self.arm = arm = task.arm
        self.K = int(coefficients)
        self.steps = int(task.design.steps_per_move if steps_per_move is None else steps_per_move)
        self.input_points = int(input_points)
        self.moves = [(t0, d, a, b) for kind, t0, d, a, b in task.segments() if kind == "move"]
        n, K = arm.n, self.K
        self.n_params = len(self.moves) * n * K

        C = cs.SX.sym("C", n, K)
        qa = cs.SX.sym("qa", n)
        qb = cs.SX.sym("qb", n)
        tau = cs.SX.sym("tau")
        s = cs.SX.sym("s")
        blend = 10 * s**3 - 15 * s**4 + 6 * s**5
        basis = cs.vertcat(*_legendre(2 * s - 1, K))
        q = qa + (qb - qa) * blend + 64 * s**3 * (1 - s) ** 3 * (C @ basis)
        qd = cs.jacobian(q, s) / tau
        qdd = cs.jacobian(qd, s) / tau
        x = cs.vertcat(q, arm.cs_momentum(q, qd))
        args = [C, qa, qb, tau, s]
        self._joint = cs.Function("joint", args, [q, qd, qdd])
        self._input = cs.Function("u", args, [arm.cs_inverse_dynamics(q, qd, qdd)])
        A_of = cs.Function("A", args, [arm.cs_A(x)])
        ds = 1.0 / self.steps
        g1, g2 = s + (0.5 - np.sqrt(3) / 6) * ds, s + (0.5 + np.sqrt(3) / 6) * ds
        h = tau * ds  # step length, s; magnus4_step takes h A so that h stays symbolic
        self._A_of = A_of
        # The optimiser changes the moves' shapes, and with them the speeds in
        # A; the damping and stiffness terms M⁻¹D, M⁻¹K that set the fastest
        # modes change only with the postures. A margin of 4 (two more
        # squarings) covers what the shapes add; beyond it the exponential
        # degrades smoothly (backward error (ν/θ)^8 of round-off), and the
        # result's ρ is in any case recomputed by repetita.floquet.
        # Rounded up to a multiple of 4: the number of squarings is part of the
        # NLP's C source, the key of its compiled copy, and tasks of one arm with
        # other waypoints and times (a norm within a factor of 16) share it.
        need = squarings_for(norm_margin * self.start_exponent_norm())
        self.squarings = 4 * -(-need // 4)
        step = magnus4_step(
            A_of(*args[:4], g1) * h, A_of(*args[:4], g2) * h, 1.0, squarings=self.squarings
        )
        self._step = cs.Function("step", args, [step])
        self._steps_map = self._step.map(self.steps)
        self._input_map = self._input.map(self.input_points - 1)
        # ∂u/∂c at one point, transposed (c = a move's coefficients as in θ), for
        # constraint_jacobian: a per-point SX Jacobian instead of AD through the map.
        c = cs.SX.sym("c", n * K)
        u = self._input(cs.reshape(c, K, n).T, qa, qb, tau, s)
        jac_T = cs.Function("du_dc_T", [c, qa, qb, tau, s], [cs.jacobian(u, c).T])
        self._input_jac_map = jac_T.map(self.input_points - 1)
        self._maps: dict[int, cs.Function] = {}
        # Joint limits of a chain read from its file (the presets have none), narrowed
        # by the task's limit_fraction: the finite ones become constraints on the same
        # grid as the input bound.
        limits = task.design_limits()
        S, lo, hi, vmax = (
            limits
            if limits is not None
            else (np.eye(n), np.full(n, -np.inf), np.full(n, np.inf), np.full(n, np.inf))
        )
        pos = np.isfinite(lo) | np.isfinite(hi)
        vel = np.isfinite(vmax)
        self._S_pos, self._S_vel = cs.DM(S[pos]), cs.DM(S[vel])
        self._pos_bounds = (lo[pos], hi[pos])
        self._vel_bound = vmax[vel]
        #: Fraction of each joint's limits the NLP allows (position range about its
        #: middle, and speed); the optimiser lowers it when the motion pokes through
        #: between grid points.
        self.limit_scale = 1.0
        # The limited joint values S q and speeds S q̇ at one point, and their
        # Jacobian in c (both linear in c), mapped over the constraint grid.
        self.n_limits = int(pos.sum() + vel.sum())
        if self.n_limits:
            qc, qdc, _ = self._joint(cs.reshape(c, K, n).T, qa, qb, tau, s)
            lim = cs.vertcat(self._S_pos @ qc, self._S_vel @ qdc)
            args_c = [c, qa, qb, tau, s]
            self._limit_map = cs.Function("lim", args_c, [lim]).map(self.input_points - 1)
            self._limit_jac_map = cs.Function("dlim_dc_T", args_c, [cs.jacobian(lim, c).T]).map(
                self.input_points - 1
            )

    def start_exponent_norm(self) -> float:
        """Largest ``‖Ω‖₁`` of the Magnus steps of the start (``θ = 0``, the quintic cycle).

        Returns
        -------
        float
            Dimensionless: step length times the rates of ``A``.
        """
        s = (np.arange(self.steps) / self.steps)[:, None]
        ds = 1.0 / self.steps
        worst = 0.0
        for _t0, tau, a, b in self.moves:
            qa, qb = self.task.q[a], self.task.q[b]
            A = [
                np.array(self._A_of(np.zeros((self.arm.n, self.K)), qa, qb, tau, g))
                .reshape(self.arm.nx, self.steps, self.arm.nx)
                .transpose(1, 0, 2)
                for g in (
                    cs.DM((s + (0.5 - np.sqrt(3) / 6) * ds).T),
                    cs.DM((s + (0.5 + np.sqrt(3) / 6) * ds).T),
                )
            ]
            omega = magnus4_exponent(A[0], A[1], tau * ds)
            worst = max(worst, float(np.max(np.abs(omega).sum(axis=1))))
        return worst

    # -- parameters ---------------------------------------------------------------------
    def blocks(self, theta):
        """The coefficient matrices ``(n, K)`` of each move (NumPy or CasADi ``θ``).

        Parameters
        ----------
        theta : ndarray or casadi.SX/MX, shape (moves·n·K,)
            Shape coefficients ``c``, rad, move by move, joint by joint.

        Returns
        -------
        list of ndarray or casadi expression, each shape (n, K)
        """
        n, K = self.arm.n, self.K
        out = []
        for m in range(len(self.moves)):
            part = theta[m * n * K : (m + 1) * n * K]
            if isinstance(part, np.ndarray):
                out.append(part.reshape(n, K))
            else:
                out.append(cs.reshape(part, K, n).T)
        return out

    def initial_guess(self) -> np.ndarray:
        """``θ = 0``: the quintic rest-to-rest cycle."""
        return np.zeros(self.n_params)

    def random_guess(self, rng: np.random.Generator) -> np.ndarray:
        """A random start: mid-move deviations of a few hundredths of a radian.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the normal draws (standard deviation 0.05 rad).

        Returns
        -------
        ndarray, shape (moves·n·K,)
        """
        return rng.normal(0.0, 0.05, self.n_params)

    def bounds(self, bound) -> tuple[np.ndarray, np.ndarray]:
        """Box bounds on ``θ``: none, the input bound keeps the shapes in check.

        Parameters
        ----------
        bound : array_like, shape (m,)
            Input bound ``ū``, V or Nm. Unused here; the signature is shared with
            :class:`~repetita.design.piecewise_input.PiecewiseLinearInput`.

        Returns
        -------
        lower, upper : ndarray, shape (moves·n·K,)
            ``−inf`` and ``inf``.
        """
        return np.full(self.n_params, -np.inf), np.full(self.n_params, np.inf)

    # -- symbolic pieces of the NLP ----------------------------------------------------------
    def _move_args(self, m: int, Cm, p=None):
        if p is not None:
            return (Cm, *self._parameter_parts(p)[1][m])
        _, d, a, b = self.moves[m]
        return Cm, self.task.q[a], self.task.q[b], d

    def _dwell_matrix(self, k: int, d: float) -> np.ndarray:
        """``exp(A(x_k) d)``, (2n, 2n): transition matrix of a dwell of ``d`` s at waypoint k."""
        xk = self.arm.state(self.task.q[k], np.zeros(self.arm.n))
        # numpy's exponential: scipy.linalg would add ~0.1 s of import to a design.
        return expm_batch((self.arm.jacobian(xk) * d)[None])[0]

    def nlp_parameters(self) -> np.ndarray:
        """The task's numbers in the NLP as one vector ``p`` (see :meth:`nlp`).

        Dwell by dwell its transition matrix (row-major), and move by move
        ``(q_a, q_b, τ)``. With them as parameters the NLP's functions are the
        same for every task of one structure (model, waypoint count, dwells,
        coefficients), so one compiled copy serves them all
        (:mod:`repetita.design.optimize`).

        Returns
        -------
        ndarray, shape (dwells·4n² + moves·(2n+1),)
            Dimensionless transition matrices, rad and s.
        """
        parts, m = [], 0
        for kind, _t0, d, k, _ in self.task.segments():
            if kind == "dwell":
                parts.append(self._dwell_matrix(k, d).ravel())
                continue
            _, d, a, b = self.moves[m]
            parts.append(np.concatenate([self.task.q[a], self.task.q[b], [d]]))
            m += 1
        return np.concatenate(parts)

    def _parameter_parts(self, p):
        """``p`` of :meth:`nlp_parameters` split: dwell matrices, and ``(q_a, q_b, τ)`` per move."""
        n, nx = self.arm.n, self.arm.nx
        dwells, moves, i = [], [], 0
        for kind, *_ in self.task.segments():
            if kind == "dwell":
                dwells.append(cs.reshape(p[i : i + nx * nx], nx, nx).T)  # row-major
                i += nx * nx
            else:
                moves.append((p[i : i + n], p[i + n : i + 2 * n], p[i + 2 * n]))
                i += 2 * n + 1
        return dwells, moves

    def transition_steps(self, theta, dwell_steps: int = 1, p=None) -> list[tuple]:
        """Step transition matrices over one period, in order: ``[(E_k, h_k), …]``.

        Dwells are ``dwell_steps`` exact exponentials each; moves are the
        ``steps_per_move`` Magnus steps (4th order, two Gauss points,
        :func:`~repetita.design.spectral.magnus4_step`). ``E_k`` are CasADi
        expressions of ``theta``.

        Parameters
        ----------
        theta : ndarray or casadi.SX/MX, shape (moves·n·K,)
            Shape coefficients ``c``, rad, move by move, joint by joint.
        dwell_steps : int
            Equal steps per dwell (the exponential is exact for any number).
        p : casadi.MX, shape of :meth:`nlp_parameters`, optional
            The task's numbers as symbols (with ``dwell_steps = 1``); default
            they are constants.

        Returns
        -------
        list of (E, h)
            ``E`` (2n, 2n) the step transition matrix, ``h`` its length, s.
        """
        nx = self.arm.nx
        blocks = self.blocks(theta)
        s0 = cs.DM(np.arange(self.steps) / self.steps).T
        if p is not None and dwell_steps != 1:
            raise ValueError("symbolic task parameters need dwell_steps = 1")
        dwells = None if p is None else self._parameter_parts(p)[0]
        out, m, j = [], 0, 0
        for kind, _t0, d, k, _ in self.task.segments():
            if kind == "dwell":
                if dwells is None:
                    E = cs.DM(self._dwell_matrix(k, d / dwell_steps))
                else:
                    E, j = dwells[j], j + 1
                out += [(E, d / dwell_steps)] * dwell_steps
                continue
            E = self._steps_map(*self._move_args(m, blocks[m], p), s0)
            out += [(E[:, i * nx : (i + 1) * nx], d / self.steps) for i in range(self.steps)]
            m += 1
        return out

    def monodromy(self, theta, p=None):
        """Symbolic monodromy ``Φ(T)``, (2n, 2n): dwells exact, moves by Magnus steps.

        The product of :meth:`transition_steps` (seed 000, eq. 7).

        Parameters
        ----------
        theta : ndarray or casadi.SX/MX, shape (moves·n·K,)
            Shape coefficients ``c``, rad, move by move, joint by joint.
        p : casadi.MX, optional
            The task's numbers as symbols (:meth:`nlp_parameters`).

        Returns
        -------
        casadi.DM or casadi.MX, shape (2n, 2n)
        """
        Phi = cs.MX.eye(self.arm.nx) if isinstance(theta, cs.MX) else cs.DM.eye(self.arm.nx)
        for E, _ in self.transition_steps(theta, p=p):
            Phi = E @ Phi
        return Phi

    def nlp(self, theta, p=None):
        """Symbolic ``(Φ(T), g)`` with ``g`` the inputs and limited joints on the grid.

        ``g`` stacks, move by move and point by point, the m inputs at
        ``s = k/P``, ``k = 1 … P−1``; then, for a chain with joint limits in its
        file, move by move and point by point, the limited joint values ``S q``
        and the speeds ``S q̇`` of the joints with a velocity limit (linear in ``θ``). At
        ``s = 0, 1`` the arm rests at the waypoint, which the task check covers.

        Parameters
        ----------
        theta : ndarray or casadi.SX/MX, shape (moves·n·K,)
            Shape coefficients ``c``, rad, move by move, joint by joint.
        p : casadi.MX, optional
            The task's waypoints, move times and dwell transition matrices as
            symbols, to be given the values of :meth:`nlp_parameters`; default
            they are constants.

        Returns
        -------
        Phi : casadi expression, shape (2n, 2n)
        g : casadi expression, shape (moves·(P−1)·(m + l + v),)
            Inputs, V or Nm; ``l`` limited joint values, rad or m; ``v`` joint
            speeds, rad/s or m/s.
        """
        blocks = self.blocks(theta)
        s = self._input_grid()
        parts = [
            cs.vec(self._input_map(*self._move_args(m, blocks[m], p), s))
            for m in range(len(blocks))
        ]
        if self.n_limits:
            for m in range(len(self.moves)):
                part = self._coefficients(theta, m)
                parts.append(cs.vec(self._limit_map(*self._move_args(m, part, p), s)))
        return self.monodromy(theta, p), cs.vertcat(*parts)

    def _input_grid(self):
        """``s = k/P``, ``k = 1 … P−1``: where :meth:`nlp` bounds the input, (1, P−1)."""
        return cs.DM(np.arange(1, self.input_points) / self.input_points).T

    def _coefficients(self, theta, m: int):
        """Move ``m``'s coefficients as they sit in ``θ`` (joint by joint, K each)."""
        n, K = self.arm.n, self.K
        return theta[m * n * K : (m + 1) * n * K]

    def constraint_jacobian(self, theta, p=None):
        """``∂g/∂θ`` of the constraints ``g`` of :meth:`nlp`, the same matrix as ``jacobian(g, θ)``.

        Block diagonal in each part (inputs, then joint limits), a move's rows
        depending only on its own coefficients; each block stacks the per-point
        Jacobians ``∂u(s_k)/∂c`` (or of the limited joint values and speeds) of
        the SX functions. That is several times cheaper to evaluate, and to
        generate as C, than CasADi's differentiation through the mapped functions.

        Parameters
        ----------
        theta : casadi.MX, shape (moves·n·K,)
            Shape coefficients ``c``, rad, move by move, joint by joint.
        p : casadi.MX, optional
            The task's numbers as symbols, as in :meth:`nlp`.

        Returns
        -------
        casadi.MX, shape (moves·(P−1)·(m + l + v), moves·n·K)
            V/rad or Nm/rad for the inputs; rad/rad and 1/s for the limits.
        """
        s = self._input_grid()
        moves = range(len(self.moves))
        # Columns (point, row) of the maps' outputs are g's rows in order.
        rows = [
            cs.diagcat(
                *(
                    self._input_jac_map(*self._move_args(m, self._coefficients(theta, m), p), s).T
                    for m in moves
                )
            )
        ]
        if self.n_limits:
            rows.append(
                cs.diagcat(
                    *(
                        self._limit_jac_map(
                            *self._move_args(m, self._coefficients(theta, m), p), s
                        ).T
                        for m in moves
                    )
                )
            )
        return cs.vertcat(*rows)

    def constraint_bounds(self, bound) -> tuple[np.ndarray, np.ndarray]:
        """``−ū ≤ u ≤ ū`` and the joint limits, matching the order of :meth:`nlp`.

        Parameters
        ----------
        bound : array_like, shape (m,)
            Input bound ``ū``, V or Nm.

        Returns
        -------
        lower, upper : ndarray, shape (moves·(P−1)·(m + l + v),)
        """
        reps = (self.input_points - 1) * len(self.moves)
        b = np.tile(np.asarray(bound, float), reps)
        lo, hi = self._pos_bounds
        # Narrow both-sided limits about their middle; a one-sided one stays as it is.
        with np.errstate(invalid="ignore"):
            half = np.where(np.isfinite(hi - lo), 0.5 * (hi - lo), 0.0)
        cut = (1.0 - self.limit_scale) * half
        v = self._vel_bound * self.limit_scale
        # Per move and point, the limited joint values and then the speeds (nlp's order).
        lo = np.tile(np.concatenate([lo + cut, -v]), reps)
        hi = np.tile(np.concatenate([hi - cut, v]), reps)
        return np.concatenate([-b, lo]), np.concatenate([b, hi])

    # -- numeric results ---------------------------------------------------------------------
    def joint_at(self, theta: np.ndarray, t: np.ndarray):
        """``(q, q̇, q̈)`` at times ``t`` in one period, each (len(t), n).

        Parameters
        ----------
        theta : ndarray, shape (moves·n·K,)
            Shape coefficients ``c``, rad.
        t : array_like, shape (K,)
            Times, s (wrapped into one period).

        Returns
        -------
        q, qd, qdd : ndarray, shape (K, n)
            rad, rad/s, rad/s².
        """
        t = np.mod(np.atleast_1d(np.asarray(t, float)), self.task.period)
        n = self.arm.n
        q = np.empty((len(t), n))
        qd = np.zeros((len(t), n))
        qdd = np.zeros((len(t), n))
        blocks = self.blocks(np.asarray(theta, float))
        assigned = np.zeros(len(t), bool)
        m = 0
        for kind, t0, d, k, _ in self.task.segments():
            sel = (t >= t0 - 1e-12) & (t < t0 + d - 1e-12) & ~assigned
            if kind == "dwell":
                q[sel] = self.task.q[k]
            else:
                if np.any(sel):
                    s = np.clip((t[sel] - t0) / d, 0.0, 1.0)
                    fn = self._joint_map(int(sel.sum()))
                    Q, Qd, Qdd = fn(*self._move_args(m, blocks[m]), s[None, :])
                    q[sel], qd[sel], qdd[sel] = Q.full().T, Qd.full().T, Qdd.full().T
                m += 1
            assigned |= sel
        # Times within 1e-12 s of the period belong to the start of the cycle.
        q[~assigned] = self.task.q[0]
        return q, qd, qdd

    def _joint_map(self, count: int) -> cs.Function:
        """``self._joint`` mapped over ``count`` points, cached (an integrator asks for 1)."""
        fn = self._maps.get(count)
        if fn is None:
            fn = self._maps[count] = self._joint if count == 1 else self._joint.map(count)
        return fn

    def input_at(self, theta: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The exact input ``u(t)`` of the design (inverse dynamics), (len(t), m).

        Parameters
        ----------
        theta : ndarray, shape (moves·n·K,)
            Shape coefficients ``c``, rad.
        t : array_like, shape (K,)
            Times, s.

        Returns
        -------
        ndarray, shape (K, m)
            V or Nm.
        """
        q, qd, qdd = self.joint_at(theta, t)
        return self.arm.inverse_dynamics(q, qd, qdd)

    def cycle(self, theta: np.ndarray, dt: float = 1e-3) -> Cycle:
        """The designed cycle sampled every ``dt`` s (``kind="trajectory"``).

        Parameters
        ----------
        theta : ndarray, shape (moves·n·K,)
            Shape coefficients ``c``, rad.
        dt : float
            Sample spacing, s (at least 8 samples per period).

        Returns
        -------
        Cycle
        """
        period = self.task.period
        N = max(round(period / dt), 8)
        t = np.arange(N) * (period / N)
        q, qd, qdd = self.joint_at(theta, t)
        return joint_trajectory(self.arm, t, q, qd, qdd, period=period, where="design")
