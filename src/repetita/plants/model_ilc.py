"""The ILC plant on the model engine: the arm under Cartesian PD control (with
damping and singularity avoidance), reset to the start of every trial (seed 002, eqs. 12-16).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as cs
import numpy as np

from repetita.models import Arm, motor_torques
from repetita.paths import CartesianPath, start_configuration
from repetita.plants.cartesian import (
    CartesianGains,
    SingularityAvoidance,
    feedback_function,
    task_dimension,
)
from repetita.plants.mismatch import for_joints
from repetita.plants.protocol import Trial

__all__ = ["RedundantArmPlant"]


@dataclass(frozen=True)
class _Grid:
    t: np.ndarray  # (N,) sample times
    stage: np.ndarray  # (N-1, 2S+1) RK4 stage times per interval


class RedundantArmPlant:
    """The closed loop of eq. 18 on a simulated arm, one trial per :meth:`run`.

    Parameters
    ----------
    arm : Arm
        The arm (input: generalised forces in absolute angles).
    path : CartesianPath
        Desired end-effector motion; the trial lasts ``path.duration``.
    gains : CartesianGains
        Feedback gains (eq. 29 by default) and the task rotation switch.
    q0 : array_like, shape (n,), optional
        Start configuration, at rest. Default
        :func:`~repetita.paths.start_configuration`: ``path.q0``, else
        :func:`~repetita.paths.rest_configuration` of the first point.
    dt : float
        Learning sample time T_c, s (seed: 0.025).
    substeps : int
        RK4 steps per sample interval.
    avoidance : SingularityAvoidance, optional
        Add the term of eqs. 33–34.
    torque_limit : array_like, shape (n,), or float, optional
        The actuators' limit on each joint torque, N m (the motor joints θ of a planar
        arm in absolute angles, eq. 20; a chain's joints): the law's torque saturates
        there, as an amplifier does. None: no limit.

    Attributes
    ----------
    resets : bool
        True: every trial starts at rest at ``q0``.
    t : ndarray, shape (N,)
        Sample times 0, T_c, ..., T.

    Notes
    -----
    The trial's signals are recorded at the sample times. :meth:`run`
    returns a :class:`~repetita.plants.protocol.Trial` whose ``feedforward`` and
    ``feedback`` are the task-frame forces ``v`` and ``u'`` (N, d), ``y`` and
    ``y_ref`` the actual and desired end-effector positions (N, d), and whose
    ``extras`` hold ``path_error`` (tangential and normal (and binormal)
    components of the error, with or without rotation in the law),
    ``task_error`` and ``task_error_rate`` (rotated like the
    forces), ``q``, ``qd``, ``u`` (generalised forces), ``torques``
    (joint torques ``S⁻ᵀ u``; ``u_θ = Tᵀ u`` for the planar arm),
    ``manipulability`` and ``tangent_angle`` (for a spatial path the law's
    frame input, the rows of R, (N, 9)). d = 2 for a planar arm, 3 for a
    spatial chain (:attr:`task_dim`).
    """

    resets = True

    def __init__(
        self,
        arm: Arm,
        path: CartesianPath,
        gains: CartesianGains | None = None,
        q0=None,
        *,
        dt: float = 0.025,
        substeps: int = 8,
        avoidance: SingularityAvoidance | None = None,
        torque_limit=None,
    ):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError("dt must be positive")
        if substeps < 1:
            raise ValueError("substeps must be at least 1")
        self.arm = arm
        self.path = path
        d = self.task_dim = task_dimension(arm)
        if path.dim != d:
            raise ValueError(f"the path has {path.dim} coordinates, the arm's tip {d}")
        self.gains = gains or CartesianGains()
        self.avoidance = avoidance
        if torque_limit is not None and np.size(torque_limit) == 0:
            torque_limit = None
        # One value for all joints or one each, as every per-joint plant setting.
        self.torque_limit = (
            None
            if torque_limit is None
            else np.array(for_joints(np.atleast_1d(torque_limit), arm.n, "torque_limit"), float)
        )
        if self.torque_limit is not None and not np.all(self.torque_limit > 0):
            raise ValueError("torque_limit must be positive (N m)")
        self.dt = float(dt)
        self.substeps = int(substeps)
        n_int = round(path.duration / dt)
        if n_int < 2 or abs(n_int * dt - path.duration) > 1e-9 * max(1.0, path.duration):
            raise ValueError(
                f"the trial length {path.duration:g} s must be a multiple (≥ 2) of dt = {dt:g} s"
            )
        self.q0 = np.asarray(start_configuration(arm, path) if q0 is None else q0, float)
        if self.q0.shape != (arm.n,):
            raise ValueError(f"q0 needs {arm.n} angles")
        t = np.arange(n_int + 1) * self.dt
        h = self.dt / self.substeps
        stage = t[:-1, None] + 0.5 * h * np.arange(2 * self.substeps + 1)[None, :]
        self._grid = _Grid(t, stage)
        p, v, _, phi = path.sample(stage.ravel())
        S2 = 2 * self.substeps + 1
        # Reference per interval: rows (pd, vd, frame) at each stage time, planar
        # (pd_x, pd_y, vd_x, vd_y, phi). Flattened stage-major so that CasADi's
        # column-major reshape reads (width, S2).
        ref = np.concatenate([p, v, phi.reshape(p.shape[0], -1)], axis=1)
        self._width = ref.shape[1]
        self._ref = ref.reshape(n_int, S2 * self._width).T  # (width*S2, N-1)
        self.p_ref, self.v_ref, _, self.phi_ref = path.sample(t)

    # -- the protocol -------------------------------------------------------------------
    @property
    def t(self) -> np.ndarray:
        """Sample times of one trial, shape (N,), s."""
        return self._grid.t

    @property
    def x0(self) -> np.ndarray:
        """Initial state ``(q0, 0)``."""
        return np.concatenate([self.q0, np.zeros(self.arm.n)])

    def initial_feedforward(self) -> np.ndarray:
        """``v_0 = 0`` (seed 002, §5), shape (N, d)."""
        return np.zeros((self.t.size, self.task_dim))

    def run(self, feedforward: np.ndarray, index: int = 0) -> Trial:
        """Run one trial from rest at ``q0`` with task-frame feedforward ``v`` (N, d).

        Parameters
        ----------
        feedforward : ndarray, shape (N, d)
            The feedforward force v at the sample times :attr:`t`, in the task
            frame of the law (tangential, normal(, binormal); world axes
            without rotation), N; d = 2 planar, 3 spatial.
        index : int
            Trial number, 0-based, stored in the returned trial.

        Returns
        -------
        Trial
            The recorded signals (see the class Notes).

        Raises
        ------
        ValueError
            When ``feedforward`` does not have shape (N, d).
        """
        v = np.asarray(feedforward, float)
        shape = (self.t.size, self.task_dim)
        if v.shape != shape:
            raise ValueError(f"feedforward must have shape {shape}, got {v.shape}")
        X = self.simulate(v)
        return self._record(X, v, index)

    # -- simulation ---------------------------------------------------------------------
    def simulate(self, feedforward: np.ndarray) -> np.ndarray:
        """States at the sample times, shape (N, 2n), for feedforward (N, d).

        Parameters
        ----------
        feedforward : ndarray, shape (N, d)
            Task-frame feedforward force v at the sample times, N; linear in
            time between samples.

        Returns
        -------
        ndarray, shape (N, 2n)
            States ``x = (q, p)``: absolute angles, rad, and momenta
            ``p = M(q) q̇``, kg m²/s. Row 0 is :attr:`x0`.
        """
        v = np.asarray(feedforward, float)
        Xs = self._trial_function(self.x0, self._ref, v[:-1].T, v[1:].T)
        X = np.asarray(Xs.full()).T
        return np.vstack([self.x0, X])

    @cached_property
    def _free_law(self) -> cs.Function:
        """Eq. 18 (+ eq. 33) without the actuators' limit."""
        return feedback_function(self.arm, self.gains, self.avoidance)

    @cached_property
    def _law(self) -> cs.Function:
        """The law the plant runs: :attr:`_free_law` with each joint torque saturated at
        :attr:`torque_limit` (``u = M⁻¹ sat(M u)``, ``M`` :attr:`torque_map`)."""
        free = self._free_law
        if self.torque_limit is None:
            return free
        ins = [cs.SX.sym(f"i{i}", *free.size_in(i)) for i in range(free.n_in())]
        outs = free(*ins)
        M = self.torque_map
        lim = cs.DM(self.torque_limit)
        tau = cs.fmin(cs.fmax(cs.DM(M) @ outs[0], -lim), lim)
        return cs.Function("saturated_feedback", ins, [cs.DM(np.linalg.inv(M)) @ tau, *outs[1:]])

    @cached_property
    def torque_map(self) -> np.ndarray:
        """``M`` (n, n) with joint torques ``τ = M u`` of the generalised forces ``u``
        (:meth:`_joint_torques`: ``S⁻ᵀ`` of a chain's coordinate map, ``Tᵀ`` on a planar
        arm in absolute angles, eq. 20, else the identity)."""
        return self._joint_torques(np.eye(self.arm.n)).T

    @cached_property
    def _free_law_sensitivity(self) -> cs.Function:
        """``(x, pd, pd_dot, phi, v) -> (u, ∂u/∂v)`` of the free law, mapped over the samples."""
        free = self._free_law
        ins = [cs.SX.sym(f"i{i}", *free.size_in(i)) for i in range(free.n_in())]
        u = free(*ins)[0]
        f = cs.Function("free_u", ins, [u, cs.reshape(cs.jacobian(u, ins[4]), -1, 1)])
        return f.map(self.t.size)

    def torque_sensitivity(self, trial: Trial) -> tuple[np.ndarray, np.ndarray]:
        """The free law's joint torques along ``trial`` and their sensitivity to the feedforward.

        The law is linear in the feedforward ``v`` (``u = Jᵀ Rᵀ (u′ + v) − …``, eq. 18),
        so along the same states ``τ(v′) = τ + A (v′ − v)`` exactly: the prediction the
        learning keeps within :attr:`torque_limit` (:mod:`repetita.ilc.bounded`).

        Parameters
        ----------
        trial : Trial
            A trial of this plant (its states ``x`` and feedforward).

        Returns
        -------
        tau : ndarray, shape (N, n)
            Joint torques of the free law, N m.
        A : ndarray, shape (N, n, d)
            ``∂τ/∂v`` at each sample, N m per N.
        """
        n, d, N = self.arm.n, self.task_dim, self.t.size
        u, du = (
            np.asarray(o.full())
            for o in self._free_law_sensitivity(
                np.asarray(trial.x).T,
                self.p_ref.T,
                self.v_ref.T,
                self._frame_ref,
                np.asarray(trial.feedforward, float).T,
            )
        )
        M = self.torque_map
        tau = u.T @ M.T
        # CasADi's column-major jacobian (n, d) per sample, flattened to n·d rows.
        dudv = du.T.reshape(N, d, n).transpose(0, 2, 1)
        return tau, np.einsum("ij,kjl->kil", M, dudv)

    @cached_property
    def _trial_function(self) -> cs.Function:
        """``(x0, REF, V0, V1) -> X``: the compiled trial (RK4 + feedback, mapaccum)."""
        return self._step.mapaccum("trial", self.t.size - 1, [0], [0])

    @cached_property
    def _step(self) -> cs.Function:
        """``(x, ref, v0, v1) -> x⁺``: ``substeps`` RK4 steps over one sample interval."""
        arm, S, d, w = self.arm, self.substeps, self.task_dim, self._width
        nx = arm.nx
        h = self.dt / S
        x = cs.SX.sym("x", nx)
        ref = cs.SX.sym("ref", w * (2 * S + 1))
        v0 = cs.SX.sym("v0", d)
        v1 = cs.SX.sym("v1", d)
        R = cs.reshape(ref, w, 2 * S + 1)

        def rhs(xx, j):
            # j indexes half-steps within the interval; v is linear in time.
            lam = j / (2.0 * S)
            v = (1 - lam) * v0 + lam * v1
            u = self._law(xx, R[0:d, j], R[d : 2 * d, j], R[2 * d :, j], v)[0]
            return arm.cs_dynamics(xx, u)

        xk = x
        for i in range(S):
            j = 2 * i
            k1 = rhs(xk, j)
            k2 = rhs(xk + 0.5 * h * k1, j + 1)
            k3 = rhs(xk + 0.5 * h * k2, j + 1)
            k4 = rhs(xk + h * k3, j + 2)
            xk = xk + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        return cs.Function("interval", [x, ref, v0, v1], [xk])

    # -- recorded signals --------------------------------------------------------------
    @cached_property
    def _law_at_samples(self) -> cs.Function:
        """The law mapped over the N samples of a trial, built once per plant."""
        return self._law.map(self.t.size)

    @cached_property
    def _path_rotation(self) -> np.ndarray:
        """The path's frame rotation at the samples, (N, d, d): the same every trial."""
        return self.path.frame_rotation(self.t)

    def _record(self, X: np.ndarray, v: np.ndarray, index: int) -> Trial:
        u, up, e, edot, H = (
            np.asarray(o.full()).T
            for o in self._law_at_samples(X.T, self.p_ref.T, self.v_ref.T, self._frame_ref, v.T)
        )
        q, qd = self.arm.split(X)
        y = self.arm.end_effector(q)
        extras = {
            "task_error": e,
            "task_error_rate": edot,
            "q": q,
            "qd": qd,
            "u": u,
            "torques": self._joint_torques(u),
            "manipulability": H.ravel(),
            "tangent_angle": self.phi_ref.copy(),
            # Tangential and normal (and binormal) error whether or not the law rotates (Fig. 6).
            "path_error": np.einsum("kij,kj->ki", self._path_rotation, self.p_ref - y),
        }
        return Trial(index, self.t.copy(), v.copy(), up, y, self.p_ref.copy(), X, extras)

    @property
    def _frame_ref(self) -> np.ndarray:
        """The law's frame input at the samples, shape (k, N) (k = 1 planar, 9 spatial)."""
        return self.phi_ref.reshape(self.t.size, -1).T

    def _joint_torques(self, u: np.ndarray) -> np.ndarray:
        """Torques on the joint angles θ = S q from generalised forces u: ``S⁻ᵀ u`` (eq. 20)."""
        P = self.arm.params
        if hasattr(P, "coordinate_map"):
            return np.linalg.solve(P.coordinate_map.T, u.T).T
        return motor_torques(u) if P.angles == "absolute" else u

    # -- linearisation for norm-optimal ILC -----------------------------------------------
    def trial_sensitivities(self, feedforward: np.ndarray | None = None):
        """Per-interval sensitivities of the trial map along the trial driven by ``feedforward``.

        The trial's linearisation as a time-varying system: ``δx_0 = 0``,
        ``δx_{k+1} = A_k δx_k + B0_k δv_k + B1_k δv_{k+1}`` and
        ``δ(R e)_k = C_k δx_k``. Exact: CasADi's automatic differentiation of
        the compiled RK4 step and of the law's error. O(N) memory, unlike
        :meth:`lifted_jacobian`; used by norm-optimal ILC
        (:func:`repetita.ilc.lifted.lifted_trial_map`).

        Parameters
        ----------
        feedforward : ndarray, shape (N, d), optional
            Task-frame feedforward v of the trial to linearise along, N;
            default :meth:`initial_feedforward` (zero).

        Returns
        -------
        A : ndarray, shape (N−1, nx, nx)
        B0, B1 : ndarray, shape (N−1, nx, d)
            State per unit of v at the interval's start and end.
        C : ndarray, shape (N, d, nx)
            ``∂(R e)(t_k)/∂x_k``.
        """
        N, nx, d = self.t.size, self.arm.nx, self.task_dim
        v = self.initial_feedforward() if feedforward is None else np.asarray(feedforward, float)
        X = self.simulate(v)
        A, B0, B1 = self._step_sensitivities(X[:-1].T, self._ref, v[:-1].T, v[1:].T)
        A = np.asarray(A.full()).reshape(nx, N - 1, nx).transpose(1, 0, 2)
        B0 = np.asarray(B0.full()).reshape(nx, N - 1, d).transpose(1, 0, 2)
        B1 = np.asarray(B1.full()).reshape(nx, N - 1, d).transpose(1, 0, 2)
        Cx = self._error_sensitivity(X.T, self.p_ref.T, self.v_ref.T, self._frame_ref, v.T).full()
        Cx = np.asarray(Cx).reshape(d, N, nx).transpose(1, 0, 2)
        return A, B0, B1, Cx

    def lifted_jacobian(self, feedforward: np.ndarray | None = None) -> np.ndarray:
        """``∂ vec(R e) / ∂ vec(v)`` of the trial map along the trial driven by ``feedforward``.

        The lifted linearisation of the closed loop (default: the trial without
        feedforward) as a dense matrix: (dN)² numbers, for small cases and
        tests; norm-optimal ILC works on :meth:`trial_sensitivities` instead.
        Rows are the task-frame error samples, columns the feedforward
        samples, both time-major (sample k, component j at ``dk + j``, d = 2
        planar, 3 spatial); shape (dN, dN). The per-interval sensitivities
        are chained along the trajectory.

        Parameters
        ----------
        feedforward : ndarray, shape (N, d), optional
            Task-frame feedforward v of the trial to linearise along, N;
            default :meth:`initial_feedforward` (zero).

        Returns
        -------
        ndarray, shape (dN, dN)
            ``G[dk + i, dl + j] = ∂(R e)_i(t_k) / ∂v_j(t_l)``, m/N. The first
            d rows are zero: the state at ``t_0`` does not depend on v.
        """
        N, nx, d = self.t.size, self.arm.nx, self.task_dim
        A, B0, B1, Cx = self.trial_sensitivities(feedforward)
        G = np.zeros((d * N, d * N))
        S = np.zeros((nx, d * N))  # ∂x_k/∂vec(v); x_0 does not depend on v
        for k in range(1, N):
            S = A[k - 1] @ S
            S[:, d * (k - 1) : d * k] += B0[k - 1]
            S[:, d * k : d * k + d] += B1[k - 1]
            G[d * k : d * k + d] = Cx[k] @ S
        return G

    @cached_property
    def _step_sensitivities(self) -> cs.Function:
        """Mapped ``(∂x⁺/∂x, ∂x⁺/∂v0, ∂x⁺/∂v1)`` of one sample interval."""
        x, ref, v0, v1 = (cs.SX.sym(n, *self._step.size_in(i)) for i, n in enumerate("xrab"))
        xn = self._step(x, ref, v0, v1)
        jac = cs.Function(
            "step_jac",
            [x, ref, v0, v1],
            [cs.jacobian(xn, x), cs.jacobian(xn, v0), cs.jacobian(xn, v1)],
        )
        return jac.map(self.t.size - 1)

    @cached_property
    def _error_sensitivity(self) -> cs.Function:
        """Mapped ``∂(R e)/∂x`` of the feedback law's error output."""
        ins = [cs.SX.sym(f"i{i}", *self._law.size_in(i)) for i in range(5)]
        e = self._law(*ins)[2]
        return cs.Function("de_dx", ins, [cs.jacobian(e, ins[0])]).map(self.t.size)

    def rotation(self) -> np.ndarray:
        """World-to-task rotations at the samples, shape (N, d, d) (identity without rotation)."""
        if not self.gains.rotate:
            d = self.task_dim
            return np.broadcast_to(np.eye(d), (self.t.size, d, d)).copy()
        return self.path.frame_rotation(self.t)
