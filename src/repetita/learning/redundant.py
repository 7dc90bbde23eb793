"""A simulated redundant arm under Cartesian feedback, as an ILC plant (seed 002).

:class:`RedundantArmPlant` runs one trial of the arm of :mod:`repetita.models`
(normally :func:`repetita.models.deluca3r`) from rest at ``q0`` under the law
of eq. 18 (:mod:`repetita.learning.cartesian`) with a learned task-space
feedforward ``v``. Every trial starts from the same state (``resets=True``).

The whole trial is one compiled CasADi graph: fixed-step RK4 with the
feedback inside the step, unrolled over ``substeps`` steps per sample
interval and chained over the trial by ``mapaccum``. The feedforward is
interpolated linearly between its samples; the desired path is evaluated
exactly at every RK4 stage.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as cs
import numpy as np

from repetita.learning.api import Trial
from repetita.learning.cartesian import (
    CartesianGains,
    SingularityAvoidance,
    arm_joint_damping,
    feedback_function,
    task_dimension,
    task_rotation,
)
from repetita.learning.filters import trial_factors
from repetita.learning.paths import CartesianPath, rest_configuration
from repetita.models import Arm, motor_torques

__all__ = [
    "DEMO_CASES",
    "METHODS",
    "ConvergenceAnalysis",
    "ILCResult",
    "LinearisedLoop",
    "RedundantArmPlant",
    "convergence_analysis",
    "frame_matrix",
    "linearised_loop",
    "make_learner",
    "predicted_limit_error",
    "run_ilc",
    "run_redundant_demo",
    "task_names",
]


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
        Start configuration, at rest. Default ``path.q0``, else
        :func:`~repetita.learning.paths.rest_configuration` of the first point.
    dt : float
        Learning sample time T_c, s (seed: 0.025).
    substeps : int
        RK4 steps per sample interval.
    avoidance : SingularityAvoidance, optional
        Add the term of eqs. 33–34.

    Attributes
    ----------
    resets : bool
        True: every trial starts at rest at ``q0``.
    t : ndarray, shape (N,)
        Sample times 0, T_c, ..., T.

    Notes
    -----
    The trial's signals are recorded at the sample times. :meth:`run`
    returns a :class:`~repetita.learning.api.Trial` whose ``feedforward`` and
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
        self.dt = float(dt)
        self.substeps = int(substeps)
        n_int = round(path.duration / dt)
        if n_int < 2 or abs(n_int * dt - path.duration) > 1e-9 * max(1.0, path.duration):
            raise ValueError(
                f"the trial length {path.duration:g} s must be a multiple (≥ 2) of dt = {dt:g} s"
            )
        if q0 is None:
            q0 = (
                path.q0 if path.q0 is not None else rest_configuration(arm, path.position([0.0])[0])
            )
        self.q0 = np.asarray(q0, float)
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
    def _law(self) -> cs.Function:
        return feedback_function(self.arm, self.gains, self.avoidance)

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
    def lifted_jacobian(self, feedforward: np.ndarray | None = None) -> np.ndarray:
        """``∂ vec(R e) / ∂ vec(v)`` of the trial map along the trial driven by ``feedforward``.

        The lifted linearisation of the closed loop (default: the trial without
        feedforward). Rows are the task-frame error samples, columns the
        feedforward samples, both time-major (sample k, component j at
        ``dk + j``, d = 2 planar, 3 spatial); shape (dN, dN). Exact: the per-interval sensitivities
        of the compiled RK4 step come from CasADi's automatic differentiation
        and are chained along the trajectory. Used by norm-optimal ILC.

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
        v = self.initial_feedforward() if feedforward is None else np.asarray(feedforward, float)
        X = self.simulate(v)
        A, B0, B1 = self._step_sensitivities(X[:-1].T, self._ref, v[:-1].T, v[1:].T)
        A = np.asarray(A.full()).reshape(nx, N - 1, nx).transpose(1, 0, 2)
        B0 = np.asarray(B0.full()).reshape(nx, N - 1, d).transpose(1, 0, 2)
        B1 = np.asarray(B1.full()).reshape(nx, N - 1, d).transpose(1, 0, 2)
        Cx = self._error_sensitivity(X.T, self.p_ref.T, self.v_ref.T, self._frame_ref, v.T).full()
        Cx = np.asarray(Cx).reshape(d, N, nx).transpose(1, 0, 2)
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


# -- linearised closed loop and convergence analysis (seed 002, eqs. 10–11, 25–26) -------


@dataclass(frozen=True)
class LinearisedLoop:
    """The closed loop of eq. 25 linearised at rest at ``q̄`` (seed 002, eq. 26).

    Written for d task coordinates: d = 2 on a planar arm (the seed's), d = 3
    on a spatial chain (the three position rows of the tip Jacobian, R the
    path's frame with rows tangent, normal, binormal).

    Attributes
    ----------
    q : ndarray, shape (n,)
        Linearisation configuration q̄, rad.
    J : ndarray, shape (d, n)
        J̄ = J(q̄).
    B : ndarray, shape (n, n)
        B̄ = B(q̄), the inertia matrix.
    R : ndarray, shape (d, d)
        Task rotation R̄ (identity without rotation).
    KP, KV : ndarray, shape (d, d)
        Diagonal task-frame gains.
    KD : ndarray, shape (n, n)
        Joint damping of the law in the arm's coordinates (eq. 24).
    stiffness : ndarray, shape (n, n), optional
        The arm's own ``∂²V/∂q²`` at q̄ (springs and gravity), N m/rad;
        None: none (the seed's arm, eq. 26 as printed).
    damping : ndarray, shape (n, n), optional
        The arm's own joint damping on q̇ (``Arm.D``), N m s/rad; None: none.
    gain : ndarray, shape (n, n), optional
        The arm's input gain ``G`` of ``ṗ = … + G u`` (``Arm.G``); None: I.
    """

    q: np.ndarray
    J: np.ndarray
    B: np.ndarray
    R: np.ndarray
    KP: np.ndarray
    KV: np.ndarray
    KD: np.ndarray
    stiffness: np.ndarray | None = None
    damping: np.ndarray | None = None
    gain: np.ndarray | None = None

    @property
    def dim(self) -> int:
        """Number of task coordinates d."""
        return self.J.shape[0]

    def _z(self, s):
        KPh = self.R.T @ self.KP @ self.R
        KVh = self.R.T @ self.KV @ self.R
        n = self.B.shape[0]
        G = np.eye(n) if self.gain is None else self.gain
        D = np.zeros((n, n)) if self.damping is None else self.damping
        K = np.zeros((n, n)) if self.stiffness is None else self.stiffness
        Z = (
            np.multiply.outer(s**2, self.B)
            + np.multiply.outer(s, G @ (self.J.T @ KVh @ self.J + self.KD) + D)
            + G @ self.J.T @ KPh @ self.J
            + K
        )
        return Z, KPh, KVh, G

    def W(self, omega) -> np.ndarray:
        """``W(jω)`` from Δp_d to Δp in world axes (eq. 26), shape (K, d, d).

        ``W(s) = J̄ [s² B̄ + s (J̄ᵀ K̂_V J̄ + K_D) + J̄ᵀ K̂_P J̄]⁻¹ J̄ᵀ (s K̂_V + K̂_P)``
        with ``K̂ = R̄ᵀ K R̄``, at ``s = jω``. An arm with its own springs,
        gravity, damping or input gain adds its ``∂²V/∂q²`` to the bracket's
        constant term, its damping to the ``s`` term, and ``G`` in front of
        every term of the law (``G Jᵀ``); all are zero (G = I) on the seed's arm.

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            Dimensionless (m/m).
        """
        s = 1j * np.atleast_1d(np.asarray(omega, float))
        Z, KPh, KVh, G = self._z(s)
        rhs = G @ self.J.T @ (np.multiply.outer(s, KVh) + KPh)
        return self.J @ np.linalg.solve(Z, rhs)

    def W_task(self, omega) -> np.ndarray:
        """``R̄ W R̄ᵀ``: task-frame reference to task-frame position, shape (K, d, d).

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            Dimensionless (m/m).
        """
        return self.R @ self.W(omega) @ self.R.T

    def P_task(self, omega) -> np.ndarray:
        """Task-frame feedforward force ``v`` to task-frame position, shape (K, d, d), m/N.

        ``P(s) = R̄ J̄ Z(s)⁻¹ G J̄ᵀ R̄ᵀ`` with ``Z(s)`` the bracket of eq. 26, so
        that ``P C = W_task``.

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            m/N.
        """
        s = 1j * np.atleast_1d(np.asarray(omega, float))
        Z, _, _, G = self._z(s)
        return self.R @ self.J @ np.linalg.solve(Z, G @ self.J.T @ self.R.T)

    def C_task(self, omega) -> np.ndarray:
        """Feedback ``K_P + jω K_V`` in the task frame, shape (K, d, d), N/m.

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            N/m.
        """
        s = 1j * np.atleast_1d(np.asarray(omega, float))
        return np.multiply.outer(s, self.KV) + self.KP


def task_names(d: int, rotate: bool = True) -> tuple[str, ...]:
    """Names of the d task directions: tangential, normal(, binormal), or x, y(, z).

    Parameters
    ----------
    d : int
        Task dimension, 2 or 3.
    rotate : bool
        True: the path's frame (Fig. 3); False: world axes.

    Returns
    -------
    tuple of str
    """
    return (("tangential", "normal", "binormal") if rotate else ("x", "y", "z"))[:d]


def frame_matrix(phi, d: int, rotate: bool = True) -> np.ndarray:
    """The task rotation R̄ of one sample from the law's frame input, shape (d, d).

    Parameters
    ----------
    phi : float or array_like, shape (9,) or (3, 3)
        Planar (d = 2): the tangent angle, rad (:func:`task_rotation`).
        Spatial (d = 3): the rows tangent, normal, binormal of the path's
        frame, row-major (a row of ``CartesianPath.sample``'s φ) or as a matrix.
    d : int
        Task dimension, 2 or 3.
    rotate : bool
        False: the identity (the law without rotation).

    Returns
    -------
    ndarray, shape (d, d)

    Raises
    ------
    ValueError
        When ``phi`` does not fit ``d``, or a spatial frame is not a rotation.
    """
    if not rotate:
        return np.eye(d)
    if d == 2:
        phi = np.asarray(phi, float)
        if phi.size != 1:
            raise ValueError("a planar frame is one tangent angle")
        return task_rotation(phi.reshape(1))[0]
    R = np.asarray(phi, float)
    if d != 3 or R.size != 9:
        raise ValueError("a spatial frame is a 3x3 rotation (9 numbers)")
    R = R.reshape(3, 3)
    # A frame that is not orthonormal would make K̂ = Rᵀ K R something else than the law's.
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-8):
        raise ValueError("the spatial frame is not a rotation (R Rᵀ ≠ I)")
    return R


def linearised_loop(arm: Arm, gains: CartesianGains, q, phi=0.0) -> LinearisedLoop:
    """Linearise the law of eq. 25 on ``arm`` at rest at ``q`` (eq. 26), d task coordinates.

    The arm's own springs and gravity (``∂²V/∂q²`` at q̄, from the exact
    ``∂f/∂x`` at rest), damping and input gain enter the loop; the seed's
    3R arm has none, and its loop is eq. 26 as printed. The static load at
    q̄ (springs and gravity not balanced there) only enters through second
    derivatives of the tip and is left out, as in the seed's rest linearisation.

    Parameters
    ----------
    arm : Arm
        The arm; gives J̄ = J(q̄) (d × n: 2 rows planar, 3 spatial) and
        B̄ = B(q̄) (its mass matrix).
    gains : CartesianGains
        K_P, K_V, K_D (eq. 24) and the rotation switch.
    q : array_like, shape (n,)
        Linearisation configuration q̄, the arm's coordinates, rad.
    phi : float or array_like, shape (9,) or (3, 3)
        The path frame at the linearisation point (:func:`frame_matrix`):
        tangent angle, rad, on a planar arm; the 3×3 rotation (rows
        tangent, normal, binormal) on a spatial chain. Ignored without rotation.

    Returns
    -------
    LinearisedLoop
    """
    q = np.asarray(q, float)
    d = task_dimension(arm)
    n = arm.n
    A = arm.jacobian(np.concatenate([q, np.zeros(n)]))
    # At p = 0: ∂ṗ/∂q = −∂²V/∂q² (the kinetic and damping terms vanish with p).
    K = -A[n:, :n]
    G = np.asarray(arm.G, float)
    if G.shape != (n, n):
        raise ValueError("the linearised loop needs an input on every joint")
    return LinearisedLoop(
        q=q,
        J=arm.task_jacobian(q),
        B=arm.mass_matrix(q),
        R=frame_matrix(phi, d, gains.rotate),
        KP=np.diag(gains.kp),
        KV=np.diag(gains.kv),
        KD=arm_joint_damping(arm, gains.damping),  # the plant's K_D (eq. 24 for deluca3r)
        stiffness=0.5 * (K + K.T),
        damping=np.asarray(arm.D, float),
        gain=G,
    )


@dataclass(frozen=True)
class ConvergenceAnalysis:
    """Condition (10) of seed 002 for the learner of eq. 19 on a linearised loop.

    Attributes
    ----------
    omega : ndarray, shape (K,)
        Frequencies from near 0 to Nyquist π/T_c, rad/s.
    w : ndarray, shape (K, m), complex
        Diagonal elements of the task-frame ``W(jω)`` (eq. 26), the scalar
        loops the filters are designed for (seed 002, §4).
    alpha : ndarray, shape (K, m), complex
        α̂_j as implemented (discrete, with the shift).
    beta, smoothing : ndarray, shape (K,)
        β̂ and the outer W⁽ⁿ⁾ (real, zero phase); smoothing is 1 without it.
    contraction : ndarray, shape (K, m), complex
        ``β̂ − α̂_j w_jj``, the Nyquist curve of condition (10).
    filtered : ndarray, shape (K, m), complex
        ``W⁽ⁿ⁾ (β̂ − α̂_j w_jj)``: the per-trial factor of the implemented eq. 19.
    spectral : ndarray, shape (K,)
        Spectral radius of ``W⁽ⁿ⁾ (β̂ I − diag(α̂) W(jω))``, the full m×m loop (m = d).
    max_contraction, max_filtered : ndarray, shape (m,)
        Maxima over frequency of ``|contraction|`` and ``|filtered|``.
    success : bool
        True when condition (10) holds for the implemented update, i.e.
        ``max_filtered < 1`` in every direction and the coupled spectral
        radius stays below 1.
    message : str
    names : tuple of str
        Names of the task directions.
    """

    omega: np.ndarray
    w: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    smoothing: np.ndarray
    contraction: np.ndarray
    filtered: np.ndarray
    spectral: np.ndarray
    max_contraction: np.ndarray
    max_filtered: np.ndarray
    success: bool
    message: str
    names: tuple[str, ...] = ("tangential", "normal")

    def plot(self, ax=None):
        """Nyquist plot of ``β̂ − α̂ w`` per task direction with the unit circle.

        Delegates to :func:`repetita.plots.ilc.nyquist_plot`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.ilc import nyquist_plot

        return nyquist_plot(self, ax=ax)


def _learner_responses(learner, omega, dt, m: int = 2):
    """(alpha (K,m), beta (K,), smoothing (K,)) of a DeLucaLearner at ``omega``."""
    alphas = learner._alphas(m)
    alpha = np.column_stack([a.response(omega, dt) for a in alphas])
    beta = learner.beta.response(omega, dt)
    F = (
        learner.smoothing.response(omega, dt)
        if learner.smoothing is not None
        else np.ones_like(omega)
    )
    return alpha, beta, F


def convergence_analysis(
    loop: LinearisedLoop, learner, dt: float, omega=None, names=("tangential", "normal")
) -> ConvergenceAnalysis:
    """Check condition (10), ``|β̂ − α̂ w| < 1``, for ``learner`` on ``loop``.

    Parameters
    ----------
    loop : LinearisedLoop
        From :func:`linearised_loop` (eq. 26).
    learner : DeLucaLearner
        Gives α̂, β̂ and the outer WCAM filter.
    dt : float
        Sample time T_c, s.
    omega : array_like, optional
        Frequencies, rad/s; default 2000 points from 1e-3 to π/T_c.
    names : tuple of str
        Names of the task directions in the message.

    Returns
    -------
    ConvergenceAnalysis
    """
    if omega is None:
        omega = np.linspace(1e-3, np.pi / dt, 2000)
    omega = np.asarray(omega, float)
    Wt = loop.W_task(omega)
    m = Wt.shape[-1]
    if len(names) != m:
        names = tuple(f"direction {j + 1}" for j in range(m))
    w = np.diagonal(Wt, axis1=-2, axis2=-1)
    alpha, beta, F = _learner_responses(learner, omega, dt, m)
    contraction, filtered, spectral = trial_factors(alpha, beta, F, Wt)
    max_c = np.abs(contraction).max(axis=0)
    max_f = np.abs(filtered).max(axis=0)
    ok = bool(np.all(max_f < 1) and spectral.max() < 1)
    msg = (
        "max |β̂ − α̂w| = "
        + ", ".join(f"{c:.3f} ({n})" for c, n in zip(max_c, names))
        + "; with the outer WCAM "
        + ", ".join(f"{c:.3f}" for c in max_f)
        + f"; coupled {spectral.max():.3f}: "
        + ("condition (10) holds" if ok else "condition (10) fails")
    )
    return ConvergenceAnalysis(
        omega, w, alpha, beta, F, contraction, filtered, spectral, max_c, max_f, ok, msg, names
    )


def predicted_limit_error(loop: LinearisedLoop, learner, t, p_ref) -> np.ndarray:
    """The limit error of eq. 11 for a reference sampled on ``t``, task frame, shape (N, d).

    The trial is treated as one period of a repeated motion, as the seed's
    frequency-domain analysis does. To make that period continuous the
    deviation ``p_d − p_d(0)`` is extended by its mirror image (there and
    back); the result is the first half. Per frequency, with the task-frame
    maps of eq. 26 and the implemented filters (F the outer WCAM):

        v = F (α̂ C e + β̂ v),   e = (I − W) r − P v
        ⇒ e∞ = [I + P diag(α̂) C F / (1 − F β̂)]⁻¹ (I − W) r,

    which is eq. 11 with ``β → Fβ̂``, ``α → Fα̂`` (``P C = W``, ``1/(1+pc) = I − W``).
    Where ``1 − Fβ̂ = 0`` the learning is exact (eq. 12) and ``e∞ = 0``.

    Parameters
    ----------
    loop : LinearisedLoop
        From :func:`linearised_loop` (eq. 26).
    learner : DeLucaLearner
        Gives α̂, β̂ and the outer WCAM filter F.
    t : array_like, shape (N,)
        Uniform sample times of the trial, s.
    p_ref : array_like, shape (N, d)
        Desired end-effector positions at ``t``, world axes, m.

    Returns
    -------
    ndarray, shape (N, d)
        The predicted limit error, task frame, m.
    """
    t = np.asarray(t, float)
    dt = float(t[1] - t[0])
    r = (np.asarray(p_ref, float) - p_ref[0]) @ loop.R.T
    ext = np.concatenate([r, r[-2:0:-1]], axis=0)
    M = ext.shape[0]
    spec = np.fft.rfft(ext, axis=0)
    omega = 2 * np.pi * np.fft.rfftfreq(M, dt)
    om = np.maximum(omega, 1e-9)  # W(0) is the limit s → 0; evaluate just above it
    Wt, P, C = loop.W_task(om), loop.P_task(om), loop.C_task(om)
    m = Wt.shape[-1]
    alpha, beta, F = _learner_responses(learner, om, dt, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = F / (1 - F * beta + 0j)
        K = P @ (alpha[:, :, None] * C) * gain[:, None, None]
    out = np.zeros_like(spec)
    for k in range(len(om)):
        if not np.isfinite(gain[k]):
            continue  # 1 − Fβ̂ = 0: the learning is exact there (eq. 12), e∞ = 0
        out[k] = np.linalg.solve(np.eye(m) + K[k], (np.eye(m) - Wt[k]) @ spec[k])
    e = np.fft.irfft(out, n=M, axis=0)
    return e[: r.shape[0]]


# -- running a Cartesian ILC experiment ---------------------------------------------------

#: Learning laws by CLI name.
METHODS = ("deluca", "deluca-designed", "p", "pd", "norm-optimal")


def make_learner(method: str, plant: RedundantArmPlant, model: Arm | None = None):
    """The learner ``method`` for ``plant``, with documented defaults.

    ``deluca``: eq. 19 with the data of eq. 30; ``deluca-designed``: eq. 19
    with α̂_j designed from W(s) (eq. 26) by
    :func:`~repetita.learning.filter_design.design_lead_lag` (default band
    and bounds) and the flat second-order WCAM as β̂ and outer filter
    (:func:`~repetita.learning.filters.wcam_flat`); ``p``/``pd``: gains
    equal to the feedback's K_P (and K_V), one sample of lead;
    ``norm-optimal``: the lifted linearisation along the trial without
    feedforward, q = 1, r = 1e-8 N⁻², computed on ``model`` (an arm with
    the same kinematics; default the plant's ``model_plant`` when it has
    one, as the plants of :func:`~repetita.learning.ilc_plant.make_ilc_plant`
    do, else the plant's own arm, i.e. an exact model).

    ``deluca-designed`` designs for the worst case over the loop of eq. 26
    linearised at ``q0`` and along the nominal trial without feedforward
    (:func:`~repetita.learning.filter_design.design_for_plant`), all on
    ``model``. The seed linearises at one point; with eq. 27's filters a
    design at ``q0`` alone made example 2 and the circle diverge, because
    the loop changes along the path (docs/ilc.md).

    Parameters
    ----------
    method : {"deluca", "deluca-designed", "p", "pd", "norm-optimal"}
        The learning law (:data:`METHODS`).
    plant : RedundantArmPlant
        The plant to learn on; gives the gains and, for norm-optimal and
        deluca-designed, the path, gains, start, sample time and avoidance
        of the model.
    model : Arm, optional
        Arm on which norm-optimal ILC computes its lifted model and
        deluca-designed its linearised loops; ignored by the other laws.

    Returns
    -------
    Learner
        A :class:`~repetita.learning.ilc.DeLucaLearner`,
        :class:`~repetita.learning.ilc.PLearner`,
        :class:`~repetita.learning.ilc.PDLearner` or
        :class:`~repetita.learning.ilc.NormOptimalLearner`.

    Raises
    ------
    ValueError
        For an unknown method.
    """
    from repetita.learning.ilc import DeLucaLearner, NormOptimalLearner, PDLearner, PLearner

    g = plant.gains
    if method == "deluca":
        return DeLucaLearner()
    if method == "p":
        return PLearner(gain=g.kp)
    if method == "pd":
        return PDLearner(kp=g.kp, kd=g.kv)
    if method in ("norm-optimal", "deluca-designed"):
        # A plant that is not its own model carries the model's compiled plant.
        nominal = getattr(plant, "model_plant", plant)
        if model is not None:
            nominal = RedundantArmPlant(
                model,
                plant.path,
                plant.gains,
                plant.q0,
                dt=plant.dt,
                substeps=plant.substeps,
                avoidance=plant.avoidance,
            )
        if method == "norm-optimal":
            return NormOptimalLearner(-nominal.lifted_jacobian(), weight=1.0, effort=1e-8)
        from repetita.learning.filter_design import design_for_plant

        return design_for_plant(nominal).learner()
    raise ValueError(f"unknown method {method!r} (known: {', '.join(METHODS)})")


@dataclass(frozen=True)
class ILCResult:
    """The outcome of :func:`run_ilc`.

    Attributes
    ----------
    name : str
        Path name.
    method : str
    plant : RedundantArmPlant
    history : LearningHistory
    rms_error, rms_tangential, rms_normal : ndarray, shape (n_trials,)
        RMS over the trial of the error norm and of its task-frame components, m.
    final_over_initial : float
        RMS error of the last trial over that of the first.
    success : bool
    message : str
    learner : Learner
        The learning law that was run.
    rms_binormal : ndarray, shape (n_trials,), or None
        RMS binormal error of a spatial path, m; None for a planar one.
    """

    name: str
    method: str
    plant: RedundantArmPlant
    history: object
    rms_error: np.ndarray
    rms_tangential: np.ndarray
    rms_normal: np.ndarray
    final_over_initial: float
    success: bool
    message: str
    learner: object = None
    rms_binormal: np.ndarray | None = None

    def convergence(self) -> dict | None:
        """Eqs. 10–11 for a :class:`~repetita.learning.ilc.DeLucaLearner` run, else None.

        Condition (10) on the loop linearised at the start configuration
        (``analysis``), and the limit error of eq. 11 on the loop linearised
        at mid-path of the last trial, against the last trial's RMS error.
        """
        from repetita.learning.ilc import DeLucaLearner

        if not isinstance(self.learner, DeLucaLearner):
            return None
        pl = self.plant
        start = linearised_loop(pl.arm, pl.gains, pl.q0, pl.phi_ref[0])
        names = task_names(pl.task_dim, pl.gains.rotate)
        analysis = convergence_analysis(start, self.learner, pl.dt, names=names)
        mid = (pl.t.size - 1) // 2
        q_mid = self.history.trials[-1].extras["q"][mid]
        e = predicted_limit_error(
            linearised_loop(pl.arm, pl.gains, q_mid, pl.phi_ref[mid]), self.learner, pl.t, pl.p_ref
        )
        return {
            "analysis": analysis,
            "max_contraction": analysis.max_contraction,
            "max_filtered": analysis.max_filtered,
            "condition_10": analysis.success,
            "predicted_limit_rms": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))),
            "last_trial_rms": float(self.rms_error[-1]),
        }

    def trials_to(self, factor: float = 0.01) -> int | None:
        """Trials run until the RMS error first fell to ``factor`` × trial 1 (None if never).

        Parameters
        ----------
        factor : float
            Target RMS error as a fraction of trial 1's (0.01: two orders of
            magnitude, as in seed 002, Fig. 6).

        Returns
        -------
        int or None
            1-based number of the first trial at or below the target.
        """
        hit = np.flatnonzero(self.rms_error <= factor * self.rms_error[0])
        return int(hit[0]) + 1 if hit.size else None

    @property
    def stopped_at(self) -> int | None:
        """Trial (1-based) at which the learning was stopped for diverging, or None."""
        return self.history.stopped_at

    @property
    def min_manipulability(self) -> np.ndarray:
        """Smallest ``H(q)`` of eq. 34 in each trial, shape (n_trials,).

        m² on a planar arm, m³ on a spatial chain (three rows of the tip
        Jacobian): how near each trial came to a singularity.
        """
        return np.array([tr.extras["manipulability"].min() for tr in self.history.trials])

    @property
    def peak_joint_speed(self) -> np.ndarray:
        """Largest ``|q̇_i|`` over the joints and samples of each trial, shape (n_trials,).

        In the model's coordinates ``q``, rad/s (m/s on a prismatic joint).
        """
        return np.array([np.abs(tr.extras["qd"]).max() for tr in self.history.trials])

    def summary(self) -> dict:
        """The JSON summary of the CLI (SI units, named in the keys)."""
        out = {
            "success": self.success,
            "message": self.message,
            "stopped_at": self.stopped_at,
            "rms_error_m": self.rms_error,
            "rms_tangential_m": self.rms_tangential,
            "rms_normal_m": self.rms_normal,
        }
        if self.rms_binormal is not None:
            out["rms_binormal_m"] = self.rms_binormal
        return out | {"final_over_initial": self.final_over_initial}

    def _repr_html_(self) -> str:
        """A short table and the RMS error per trial, for notebooks."""
        from repetita.report.notebook import result_html

        return result_html(
            f"ILC on {self.name} ({self.method})",
            [
                ("trials", len(self.rms_error)),
                ("RMS error, trial 1 (m)", f"{self.rms_error[0]:.4g}"),
                ("RMS error, last trial (m)", f"{self.rms_error[-1]:.4g}"),
                ("last / first", f"{self.final_over_initial:.4g}"),
                ("message", self.message),
            ],
            self.plot(),
        )

    def plot(self, ax=None):
        """RMS tangential and normal error per trial (Fig. 6); returns the figure.

        Delegates to :func:`repetita.plots.ilc.ilc_rms_plot`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.ilc import ilc_rms_plot

        return ilc_rms_plot(self.history, ax=ax)

    def animation(self):
        """The end effector converging trial by trial, the arm at each trial's end.

        Returns
        -------
        matplotlib.animation.FuncAnimation
            From :func:`repetita.report.animate.ilc_animation`.
        """
        from repetita.report.animate import ilc_animation

        return ilc_animation(
            self.history,
            self.plant.arm,
            title=f"{self._arm_label}, {self.name}, {self.method}: trial by trial",
        )

    @property
    def _arm_label(self) -> str:
        """ "3R arm" for the planar arm of the seed, else the arm's name."""
        return "3R arm" if self.plant.task_dim == 2 else self.plant.arm.params.name

    def write_animation(self, path):
        """Write :meth:`animation` as the HTML player a report embeds.

        Parameters
        ----------
        path : path-like
            Usually ``animation.html`` in the run's folder.

        Returns
        -------
        Path
        """
        from repetita.report.animate import write_animation_html

        return write_animation_html(self.animation(), path, alt="the end effector, trial by trial")

    def figures(self) -> dict:
        """All figures of the seed for this run, by file stem."""
        from repetita.plots import ilc as P

        h, arm = self.history, self.plant.arm
        first, last = h.trials[0], h.trials[-1]
        d = self.plant.task_dim
        names = task_names(d, self.plant.gains.rotate)
        figs = {
            "rms": P.ilc_rms_plot(h),
            "paths": P.ilc_paths_plot(h),
            "arm_first": P.arm_motion_plot(arm, first),
            "arm_last": P.arm_motion_plot(arm, last),
            "feedback_tangential": P.force_plot(h, "feedback", 0, names=names),
            "feedback_normal": P.force_plot(h, "feedback", 1, names=names),
            "learned_tangential": P.force_plot(h, "feedforward", 0, names=names),
            "learned_normal": P.force_plot(h, "feedforward", 1, names=names),
            "torques": P.joint_torque_plot(last),
        }
        if d == 3:
            figs["feedback_binormal"] = P.force_plot(h, "feedback", 2, names=names)
            figs["learned_binormal"] = P.force_plot(h, "feedforward", 2, names=names)
        figs |= {"nyquist": conv["analysis"].plot()} if (conv := self.convergence()) else {}
        # Every figure names the example, the law and, where it shows one, the trial.
        what = {
            "rms": "RMS error per trial",
            "paths": "desired and executed paths",
            "arm_first": f"the arm in trial {first.index + 1}",
            "arm_last": f"the arm in trial {last.index + 1}",
            "feedback_tangential": f"feedback force, {names[0]}",
            "feedback_normal": f"feedback force, {names[1]}",
            "learned_tangential": f"learned force, {names[0]}",
            "learned_normal": f"learned force, {names[1]}",
            "feedback_binormal": f"feedback force, {names[-1]}",
            "learned_binormal": f"learned force, {names[-1]}",
            "torques": f"motor torques, trial {last.index + 1}",
            "nyquist": "condition (10) at the start",
        }
        for stem, fig in figs.items():
            fig.axes[0].set_title(f"{self.name}, {self.method}: {what[stem]}", fontsize=10)
        return figs


def _progress_text(trial) -> str:
    """The progress bar's text after an ILC trial: its RMS path error in mm."""
    return f"RMS path error {1e3 * trial.rms_error:.3g} mm"


def run_ilc(
    plant: RedundantArmPlant,
    method: str = "deluca",
    trials: int = 10,
    *,
    learner=None,
    progress: bool = False,
    name: str | None = None,
) -> ILCResult:
    """Run ``trials`` trials of Cartesian ILC on ``plant``.

    Parameters
    ----------
    plant : RedundantArmPlant
    method : {"deluca", "deluca-designed", "p", "pd", "norm-optimal"}
        Learning law (see :func:`make_learner`); ignored when ``learner`` is given.
    trials : int
    learner : Learner, optional
    progress : bool
        Show a progress bar over the trials on stderr.
    name : str, optional
        Label; default the path name.

    Returns
    -------
    ILCResult
    """
    from repetita.learning.api import run_learning

    learner = learner if learner is not None else make_learner(method, plant)
    hist = run_learning(
        plant,
        learner,
        trials,
        progress=_progress_text if progress else False,
        description=f"ilc {name or plant.path.name}, trial",
    )
    comp = np.array([np.sqrt(np.mean(tr.extras["path_error"] ** 2, axis=0)) for tr in hist.trials])
    rms = hist.rms_error
    return ILCResult(
        name=name or plant.path.name,
        method=method,
        plant=plant,
        history=hist,
        rms_error=rms,
        rms_tangential=comp[:, 0],
        rms_normal=comp[:, 1],
        rms_binormal=comp[:, 2] if comp.shape[1] == 3 else None,
        final_over_initial=float(rms[-1] / rms[0]),
        success=hist.success,
        message=hist.message,
        learner=learner,
    )


#: The runs of :func:`run_redundant_demo`, in order.
DEMO_CASES = (
    "straight",
    "parabola",
    "singular_off",
    "singular_on",
    "straight_norm_optimal",
    "parabola_norm_optimal",
)


def run_redundant_demo(outdir, trials: int = 10, progress: bool = False, cases=DEMO_CASES) -> dict:
    """Run the three examples of seed 002 and save their figures under ``outdir``.

    Examples: the straight line (eq. 31, Figs. 5–13), the parabola (eq. 32,
    Figs. 14–16) and the singularity case (§5, Figs. 17–18) without and with
    the avoidance term (33)–(34), all with the seed's learner (eq. 19); then
    the straight line and the parabola again with norm-optimal ILC on the
    lifted linearisation, for comparison. Each run writes ``<example>/*.png``
    and ``<example>/result.json``.

    Parameters
    ----------
    outdir : path-like
    trials : int
    progress : bool
        Progress bars on stderr.
    cases : sequence of str
        Which runs of :data:`DEMO_CASES` to make.

    Returns
    -------
    dict
        Per run (plain JSON types): the CLI JSON summary plus
        ``min_manipulability`` and ``peak_joint_speed`` of the last trial.
    """
    from pathlib import Path

    from repetita.io import save_figure, to_jsonable, write_json
    from repetita.learning.paths import example_path
    from repetita.models import deluca3r

    arm = deluca3r()
    runs = {
        "straight": (example_path("straight"), None, "deluca"),
        "parabola": (example_path("parabola"), None, "deluca"),
        "singular_off": (example_path("singular"), None, "deluca"),
        "singular_on": (example_path("singular"), SingularityAvoidance(), "deluca"),
        "straight_norm_optimal": (example_path("straight"), None, "norm-optimal"),
        "parabola_norm_optimal": (example_path("parabola"), None, "norm-optimal"),
    }
    unknown = set(cases) - set(runs)
    if unknown:
        raise ValueError(f"unknown demo cases: {', '.join(sorted(unknown))}")
    out = {}
    for key in cases:
        path, avoid, method = runs[key]
        res = run_ilc(
            RedundantArmPlant(arm, path, avoidance=avoid),
            method,
            trials=trials,
            progress=progress,
            name=key,
        )
        d = Path(outdir) / key
        for stem, fig in res.figures().items():
            save_figure(fig, d / f"{stem}.png")
        res.write_animation(d / "animation.html")
        summary = res.summary() | {
            "path": path.name,
            "method": method,
            "min_manipulability": float(res.min_manipulability[-1]),
            "peak_joint_speed": float(res.peak_joint_speed[-1]),
        }
        write_json(d / "result.json", summary)
        out[key] = to_jsonable(summary)
    return out
