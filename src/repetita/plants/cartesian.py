"""Cartesian feedback for redundant arms (seed 002, De Luca & Mataloni).

The on-line law is eq. 18 with the task rotation of Fig. 3 and eq. 25,

    u = Jᵀ(q) Rᵀ [K_P R e + K_V R ė + v_{k−1}] − K_D q̇  (+ K_S(q) ∇H(q), eq. 33),

with ``e = p_d − p`` and ``R = R(p_d)`` the rotation into the tangential and
normal directions of the desired path (``R = I`` without rotation). ``v`` is
the learned feedforward force in the same task frame, and
``u' = K_P R e + K_V R ė`` is the feedback force that the learning moves into
the feedforward. ``u`` is the generalised force in absolute angles; the motor
torques are ``u_θ = Tᵀ u`` (eq. 20, :func:`repetita.models.motor_torques`).

The same law serves a planar arm (2-D tip, tangent and normal) and a spatial
chain (3-D tip, the position rows of the tip Jacobian; ``R`` has the rows
tangent, normal and binormal of the path's frame, see
:meth:`repetita.paths.CartesianPath.frame_rotation`). The joint
damping acts on the joint angles θ = S q of the arm (:func:`arm_joint_damping`).

The law is built once as a CasADi function, so the same expression serves the
compiled trial simulation and the per-sample evaluation of the recorded
signals.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as cs
import numpy as np

from repetita.models import Arm
from repetita.paths import task_rotation

__all__ = [
    "GAIN_RULES",
    "CartesianGains",
    "SingularityAvoidance",
    "arm_gains",
    "arm_joint_damping",
    "default_gains",
    "feedback_function",
    "frame_size",
    "joint_coordinates",
    "joint_damping_matrix",
    "manipulability",
    "manipulability_function",
    "select_gains",
    "task_dimension",
]


def task_dimension(arm: Arm) -> int:
    """Number of task coordinates of ``arm``: 2 for a planar arm, 3 for a spatial chain.

    Parameters
    ----------
    arm : Arm

    Returns
    -------
    int
        The length of the tip position ``arm.end_effector(q)``.
    """
    return arm.task_dim


def frame_size(d: int) -> int:
    """Length of the path-frame input of the law: 1 (tangent angle) for d = 2, 9 for d = 3.

    Parameters
    ----------
    d : int
        Task dimension, 2 or 3.

    Returns
    -------
    int
        1: the tangent angle φ of :func:`~repetita.paths.task_rotation`; 9: the rows of the
        3×3 rotation (tangent, normal, binormal), row-major.
    """
    if d not in (2, 3):
        raise ValueError(f"the task has 2 or 3 coordinates, not {d}")
    return 1 if d == 2 else 9


def joint_damping_matrix(damping, coordinates=None) -> np.ndarray:
    """``K_D`` in model coordinates for diagonal dampings ``D_i`` on the joint angles θ (eq. 24).

    A damping torque ``u_θ = −diag(D) θ̇`` with ``θ = S q`` gives
    ``u = Sᵀ u_θ = −Sᵀ diag(D) S q̇``. The default ``S = T⁻¹`` is the map from
    absolute to relative angles of a planar arm; for three joints this is
    the tridiagonal matrix of eq. 24.

    Parameters
    ----------
    damping : sequence of float, length n
        Joint dampings ``D_i``, N m s/rad.
    coordinates : array_like, shape (n, n), optional
        ``S`` of ``θ = S q``; default ``T⁻¹`` (absolute angles of a planar arm).

    Returns
    -------
    ndarray, shape (n, n)
    """
    D = np.asarray(damping, float)
    if D.ndim != 1 or np.any(D <= 0) or not np.all(np.isfinite(D)):
        raise ValueError("joint dampings must be a 1-D sequence of positive numbers")
    if coordinates is None:
        S = np.linalg.inv(np.tril(np.ones((D.size, D.size))))
    else:
        S = np.asarray(coordinates, float)
        if S.shape != (D.size, D.size):
            raise ValueError(f"{S.shape[0]} joint dampings needed, got {D.size}")
    return S.T @ np.diag(D) @ S


def arm_joint_damping(arm: Arm, damping) -> np.ndarray:
    """``K_D = Sᵀ diag(D) S`` for ``arm``'s own joint angles ``θ = S q`` (eq. 24).

    Planar arms in absolute angles have ``S = T⁻¹`` (eq. 24 as printed), in
    relative angles ``S = I``; a spatial chain has its ``coordinate_map``.

    Parameters
    ----------
    arm : Arm
    damping : sequence of float, length n
        Joint dampings ``D_i``, N m s/rad (N s/m on a prismatic joint).

    Returns
    -------
    ndarray, shape (n, n)
    """
    return joint_damping_matrix(damping, joint_coordinates(arm))


def joint_coordinates(arm: Arm) -> np.ndarray:
    """``S`` of the joint angles ``θ = S q`` on which the law's damping acts, shape (n, n).

    A spatial chain's ``coordinate_map``; ``I`` for a planar arm in relative
    angles; ``T⁻¹`` (absolute to relative angles, eq. 24) for one in absolute angles.

    Parameters
    ----------
    arm : Arm

    Returns
    -------
    ndarray, shape (n, n)
    """
    P = arm.params
    if hasattr(P, "coordinate_map"):
        return np.asarray(P.coordinate_map, float)
    if P.angles == "relative":
        return np.eye(P.n)
    return np.linalg.inv(np.tril(np.ones((P.n, P.n))))


@dataclass(frozen=True)
class CartesianGains:
    """Gains of the stabilising feedback, eqs. 18, 24 and 29.

    Attributes
    ----------
    kp : tuple of float
        Diagonal of K_P in the task frame, N/m (eq. 29: 200, 200); three
        entries for a spatial task.
    kv : tuple of float
        Diagonal of K_V, N s/m (eq. 29: 40, 40); as many entries as ``kp``.
    damping : tuple of float
        Joint dampings D_i giving K_D by eq. 24, N m s/rad (eq. 29: 30, 30, 20);
        one per joint.
    rotate : bool
        Use the task rotation R(p_d) into tangential/normal(/binormal)
        components (Fig. 3). The feedforward and feedback forces are then in
        that frame.
    """

    kp: tuple[float, ...] = (200.0, 200.0)
    kv: tuple[float, ...] = (40.0, 40.0)
    damping: tuple[float, ...] = (30.0, 30.0, 20.0)
    rotate: bool = True

    def __post_init__(self):
        for name in ("kp", "kv", "damping"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        if len(self.kp) not in (2, 3) or len(self.kv) != len(self.kp):
            raise ValueError("kp and kv need two entries (planar task) or three (spatial task)")
        if min(self.kp) <= 0 or min(self.kv) < 0:
            raise ValueError("the Theorem of seed 002 needs K_P > 0 and K_V >= 0")
        joint_damping_matrix(self.damping)  # validates D > 0

    @property
    def KD(self) -> np.ndarray:
        """Joint damping matrix in absolute angles of a planar arm (eq. 24), shape (n, n).

        For any arm, :func:`arm_joint_damping` (``arm, gains.damping``).
        """
        return joint_damping_matrix(self.damping)


#: Joint damping of :func:`default_gains` on a spatial chain, N m s/rad per joint.
SPATIAL_DAMPING = 3.0


def default_gains(arm: Arm, rotate: bool = True) -> CartesianGains:
    """The feedback gains documented for ``arm``.

    A planar arm gets eq. 29 (:class:`CartesianGains` defaults). A spatial
    chain gets eq. 29's task gains on each of its three task coordinates
    (K_P = 200 N/m, K_V = 40 N s/m) and ``SPATIAL_DAMPING`` = 3 N m s/rad
    on every joint: the Panda's own joint damping of
    ``data/robots/panda.toml`` on joints 1–4, with which the Panda circle of
    docs/ilc.md learns (eq. 29's 30/30/20 N m s/rad are for the 3R arm's
    0.5 m, 10 kg links).

    Parameters
    ----------
    arm : Arm
    rotate : bool
        Learn in the path's frame (tangential, normal, binormal) or world axes.

    Returns
    -------
    CartesianGains
    """
    d = task_dimension(arm)
    if d == 2:
        return CartesianGains(rotate=rotate)
    return CartesianGains(
        kp=(200.0,) * d, kv=(40.0,) * d, damping=(SPATIAL_DAMPING,) * arm.n, rotate=rotate
    )


#: Closed-loop bandwidth of :func:`arm_gains`, rad/s: a tenth of the Nyquist frequency
#: π/T_c of the 25 ms learning sample (12.6 rad/s), rounded down, so that the
#: loop's fastest task mode is sampled some 30 times per period. Eq. 29's
#: K_V/K_P = 0.2 s is 2ζ/ω at ζ = 1 and ω = 10 rad/s as well.
ARM_BANDWIDTH = 10.0

#: Damping ratio of :func:`arm_gains`' task and joint modes (critical).
ARM_DAMPING_RATIO = 1.0


def arm_gains(
    arm: Arm,
    q0,
    *,
    bandwidth: float = ARM_BANDWIDTH,
    damping_ratio: float = ARM_DAMPING_RATIO,
    rotate: bool = True,
) -> CartesianGains:
    """Feedback gains of eq. 18 taken from the arm at its start posture.

    The task-space inertia ``Λ = (J M⁻¹ Jᵀ)⁻¹`` at ``q0`` (d × d, kg) sets the
    task gains: with its largest eigenvalue λ, ``K_P = ω² λ`` and
    ``K_V = 2 ζ ω λ`` in every task direction, so that the heaviest direction
    is critically damped at ω and the lighter ones are faster, by
    ``√(λ/λ_i)``. (With the smallest eigenvalue instead, the UR10 of
    ``benchmarks/bench_ilc_arms.py``, λ_i = 0.50, 0.92 and 10.2 kg, got
    50 N/m: 2.2 rad/s in its heavy direction against joint dampings set for
    10 rad/s, 100 mm of error in trial 1, and norm-optimal ILC stalled at
    0.4 of it; with the largest, 1/100 in 6 trials.) Each joint's damping
    ``D_i = 2 ζ ω_i / (S M⁻¹ Sᵀ)_ii``, less the arm's own damping on that
    joint (at least 1e-3 of it), gives the joint, moving alone against
    its effective inertia, the decay rate ``2 ζ ω_i`` with
    ``ω_i = max(ω, √(k_i (S M⁻¹ Sᵀ)_ii))``: the bandwidth,
    or the frequency of the joint's own spring ``k_i`` (the arm's
    ``∂²V/∂q²`` at ``q0``, gravity included, when it is positive) if that is
    faster, so that a stiff spring on a light joint is damped too. A light
    wrist gets a light damping, which keeps the loop's fastest mode near ω
    instead of ``D/M`` (3 Nms/rad on a 0.01 kg m² wrist is a pole at
    −300 rad/s).

    Parameters
    ----------
    arm : Arm
        Gives ``M(q0)``, the task Jacobian ``J(q0)`` (d × n) and ``∂²V/∂q²``.
    q0 : array_like, shape (n,)
        Start posture, the arm's coordinates, rad.
    bandwidth : float
        ω, rad/s (default :data:`ARM_BANDWIDTH`).
    damping_ratio : float
        ζ (default :data:`ARM_DAMPING_RATIO`).
    rotate : bool
        Learn in the path's frame (tangential, normal(, binormal)) or world axes.

    Returns
    -------
    CartesianGains

    Raises
    ------
    ValueError
        For a bandwidth or damping ratio that is not positive and finite or
        over its limit (:data:`~repetita.plants.ilc_params.LOOP_SETTINGS`), or a
        posture where the task Jacobian loses rank.
    """
    from repetita.plants.ilc_params import loop_setting_problem

    for name, value in (("bandwidth", bandwidth), ("damping_ratio", damping_ratio)):
        problem = loop_setting_problem(name, float(value))
        if problem is not None:
            raise ValueError(f"the {name.replace('_', ' ')} {problem}")
    q = np.asarray(q0, float)
    n = arm.n
    Minv = np.linalg.inv(arm.mass_matrix(q))
    J = arm.task_jacobian(q)
    inverse_inertia = np.linalg.eigvalsh(J @ Minv @ J.T)
    if inverse_inertia.max() > 0 and inverse_inertia.min() < 1e-9 * inverse_inertia.max():
        raise ValueError("the start posture is singular: the task inertia is unbounded")
    lam = 1.0 / inverse_inertia.min()  # the largest eigenvalue of Λ
    w, z = float(bandwidth), float(damping_ratio)
    # K_D acts on the joint angles θ = S q: inertia and stiffness in θ.
    S = joint_coordinates(arm)
    Si = np.linalg.inv(S)
    # At rest ∂ṗ/∂q = −∂²V/∂q² (springs and gravity).
    K = Si.T @ -arm.jacobian(np.concatenate([q, np.zeros(n)]))[n:, :n] @ Si
    m_eff = 1.0 / np.diag(S @ Minv @ S.T)  # each joint's inertia with the others free
    w_joint = np.maximum(w, np.sqrt(np.clip(np.diag(K), 0.0, None) / m_eff))
    # The law adds what the arm's own damping (on θ) lacks; a joint already damped
    # faster keeps a token 1e-3 of the target (K_D > 0 for eq. 24), so that a light
    # wrist with a realistic damper is not made faster still (the xArm7's last
    # joint, 1.4e-4 kg m² with 0.1 N m s/rad, is a pole at −714 rad/s by itself).
    target = 2 * z * w_joint * m_eff
    own = np.diag(Si.T @ np.asarray(arm.D, float) @ Si)
    damping = np.maximum(target - own, 1e-3 * target)
    d = task_dimension(arm)
    return CartesianGains(
        kp=(w * w * lam,) * d, kv=(2 * z * w * lam,) * d, damping=tuple(damping), rotate=rotate
    )


#: The rules of :func:`select_gains`: eq. 29 and its spatial extension, or from the arm.
GAIN_RULES = ("published", "arm")


def select_gains(
    arm: Arm,
    q0,
    rule: str = "published",
    *,
    bandwidth: float | None = None,
    damping_ratio: float | None = None,
    rotate: bool = True,
) -> CartesianGains:
    """The feedback gains of ``rule``: :func:`default_gains` or :func:`arm_gains`.

    Parameters
    ----------
    arm : Arm
    q0 : array_like, shape (n,)
        Start posture (used by ``"arm"``), rad.
    rule : {"published", "arm"}
        ``"published"``: eq. 29 (and 200 N/m, 40 N s/m, 3 N m s/rad on a chain);
        ``"arm"``: from the arm's inertia and springs at ``q0``.
    bandwidth, damping_ratio : float, optional
        ω (rad/s) and ζ of ``"arm"``; default :data:`ARM_BANDWIDTH`,
        :data:`ARM_DAMPING_RATIO`. Given with ``"published"``: an error.
    rotate : bool
        Learn in the path's frame or world axes.

    Returns
    -------
    CartesianGains

    Raises
    ------
    ValueError
        For an unknown rule, or ω or ζ given with ``"published"``.
    """
    if rule not in GAIN_RULES:
        raise ValueError(f"gains must be one of {', '.join(GAIN_RULES)}, not {rule!r}")
    if rule == "published":
        if bandwidth is not None or damping_ratio is not None:
            raise ValueError('bandwidth and damping_ratio apply to gains = "arm" only')
        return default_gains(arm, rotate=rotate)
    return arm_gains(
        arm,
        q0,
        bandwidth=ARM_BANDWIDTH if bandwidth is None else bandwidth,
        damping_ratio=ARM_DAMPING_RATIO if damping_ratio is None else damping_ratio,
        rotate=rotate,
    )


@dataclass(frozen=True)
class SingularityAvoidance:
    """The avoidance term ``K_S(q) ∇H(q)`` of eqs. 33–34.

    ``H(q) = sqrt(det J Jᵀ)`` and ``K_S = gain / H(q) · I``, so the term is
    ``gain · ∇ ln H``: a push away from configurations where the task
    Jacobian loses rank.

    Attributes
    ----------
    gain : float
        The numerator of K_S, N m (eq. 34: 0.025).
    """

    gain: float = 0.025

    def __post_init__(self):
        if not np.isfinite(self.gain) or self.gain < 0:
            raise ValueError("avoidance gain must be finite and non-negative")


def manipulability_function(arm: Arm) -> cs.Function:
    """CasADi function ``q -> (H, ∇H)`` with ``H = sqrt(det J Jᵀ)`` (eq. 34).

    Parameters
    ----------
    arm : Arm
        The arm; ``J`` is its task Jacobian ``arm.cs_task_jacobian``.

    Returns
    -------
    casadi.Function
        Input ``q`` (n,), rad; outputs ``H`` (1,), m² (planar) or m³
        (spatial, 3 rows of the tip Jacobian), and ``grad`` = ∇_q H (n,),
        per rad: CasADi's exact derivative. ``grad`` is computed as
        ``∇(H²)/(2H)``, so it is not finite at a singular ``q`` (H = 0).
    """
    q = cs.SX.sym("q", arm.n)
    J = arm.cs_task_jacobian(q)
    H = cs.sqrt(cs.det(J @ J.T))
    # ∇H from ∇(H²) / (2H): the square root itself has no derivative at H = 0.
    grad = cs.gradient(cs.det(J @ J.T), q) / (2 * H)
    return cs.Function("manipulability", [q], [H, grad], ["q"], ["H", "grad"])


def manipulability(arm: Arm, q) -> np.ndarray | float:
    """``H(q) = sqrt(det J Jᵀ)`` (eq. 34) for ``q`` of shape (n,) or (N, n), m².

    Parameters
    ----------
    arm : Arm
        The arm; ``J`` is its task Jacobian.
    q : array_like, shape (n,) or (N, n)
        Configuration(s), absolute angles, rad.

    Returns
    -------
    float or ndarray, shape (N,)
        Manipulability, m² (a float for one configuration). A determinant
        that rounding makes slightly negative gives 0.
    """
    J = arm.task_jacobian(q)
    det = np.linalg.det(J @ np.swapaxes(J, -1, -2))
    H = np.sqrt(np.maximum(det, 0.0))
    return float(H) if np.ndim(H) == 0 else H


def feedback_function(
    arm: Arm, gains: CartesianGains, avoidance: SingularityAvoidance | None = None
) -> cs.Function:
    """The law of eq. 18 (+ eq. 33) as a CasADi function.

    ``u = Jᵀ Rᵀ [K_P R e + K_V R ė + v] − K_D q̇ + (g/H) ∇H``, with
    ``e = p_d − p(q)``, ``ė = ṗ_d − J q̇``, ``R = R(φ)`` of
    :func:`~repetita.paths.task_rotation` (``I`` when ``gains.rotate`` is False) and the last
    term (eqs. 33–34, ``K_S = g/H · I``) only with ``avoidance``. The joint
    velocity comes from the momentum, ``q̇ = M(q)⁻¹ p``.

    With ``d`` task coordinates (2 planar, 3 spatial: :func:`task_dimension`),
    inputs ``(x, pd, pd_dot, phi, v)``: state ``x = (q, p)`` (2n,), desired
    position (d,), m, and velocity (d,), m/s, path frame (ignored without
    rotation; :func:`frame_size`: the tangent angle, rad, for d = 2, the
    rows tangent, normal, binormal of R for d = 3) and feedforward force in
    the task frame (d,), N.

    Outputs ``(u, uprime, e, edot, H)``: generalised force in the arm's
    coordinates (n,), N m; feedback force ``u' = K_P R e + K_V R ė`` (d,), N;
    task-frame error ``R e`` (d,), m, and error rate ``R ė`` (d,), m/s;
    manipulability (1,), m² (planar) or m³ (spatial).

    Parameters
    ----------
    arm : Arm
        The arm, in absolute angles (its input is the generalised force).
    gains : CartesianGains
        K_P, K_V, the joint dampings giving K_D (eq. 24) and the rotation
        switch.
    avoidance : SingularityAvoidance, optional
        Adds the term of eqs. 33–34; None (or gain 0) leaves it out.

    Returns
    -------
    casadi.Function

    Raises
    ------
    ValueError
        When ``gains.damping`` does not have one entry per joint or the gains
        not one per task coordinate.
    """
    n, d = arm.n, task_dimension(arm)
    if len(gains.damping) != n:
        raise ValueError(f"{n} joint dampings needed, got {len(gains.damping)}")
    if len(gains.kp) != d:
        raise ValueError(f"the task has {d} coordinates: kp and kv need {d} entries")
    x = cs.SX.sym("x", 2 * n)
    pd = cs.SX.sym("pd", d)
    pd_dot = cs.SX.sym("pd_dot", d)
    phi = cs.SX.sym("phi", frame_size(d))
    v = cs.SX.sym("v", d)
    q, p = x[:n], x[n:]
    qd = arm.cs_velocity(q, p)
    J = arm.cs_task_jacobian(q)
    if not gains.rotate:
        R = cs.SX.eye(d)
    elif d == 2:
        R = task_rotation(phi)
    else:
        R = cs.reshape(phi, 3, 3).T  # the input holds the rows of R, row-major
    e = R @ (pd - arm.cs_end_effector(q))
    edot = R @ (pd_dot - J @ qd)
    uprime = cs.diag(cs.DM(gains.kp)) @ e + cs.diag(cs.DM(gains.kv)) @ edot
    u = J.T @ (R.T @ (uprime + v)) - cs.DM(arm_joint_damping(arm, gains.damping)) @ qd
    H, gradH = manipulability_function(arm)(q)
    if avoidance is not None and avoidance.gain > 0:
        u = u + (avoidance.gain / H) * gradH
    return cs.Function(
        "cartesian_feedback",
        [x, pd, pd_dot, phi, v],
        [u, uprime, e, edot, H],
        ["x", "pd", "pd_dot", "phi", "v"],
        ["u", "uprime", "e", "edot", "H"],
    )
