"""Spatial serial chains: any number of revolute or prismatic joints in 3-D.

A chain is a list of joints from the base outwards. Joint ``i`` has a fixed
placement ``(R0_i, t0_i)`` in the frame of joint ``i−1`` (the world for the
first), an axis ``a_i`` in its own frame and a kind. Its motion by the joint
coordinate ``θ_i`` is a rotation ``Rot(a_i, θ_i)`` (revolute) or a shift
``a_i θ_i`` (prismatic), so the frame of joint ``i`` in the world is

    T_i = T_{i−1} · (R0_i, t0_i) · motion_i(θ_i),

the convention of URDF, MJCF and Pinocchio. Body ``i`` moves with joint
``i``: mass, centre of mass and full 3×3 inertia about it, in the joint frame.

The model's coordinates ``q`` are mapped to the joint coordinates by a
constant matrix, ``θ = S q``. With ``S = I`` (the default) ``q`` are the
file's relative joint coordinates; with the lower bidiagonal ``S`` of
:func:`absolute_map` ``q`` are absolute link angles, as for the SCARA of
seed 000 with its parallelogram drive on joint 2 (§3.1). Springs, dampers and
motors act on ``q``: the kinetic energy is ``½ q̇ᵀ Sᵀ M_θ(θ) S q̇``.

The dynamics are not written here: :func:`chain_terms` gives the mass
matrix, the potential and the kinematics as CasADi expressions, and
:class:`repetita.models.Arm` derives everything else from the one
Hamiltonian, as for the planar presets.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Literal

import casadi as cs
import numpy as np

from repetita.models.params import Motor

__all__ = [
    "Body",
    "ChainJoint",
    "ChainParams",
    "absolute_map",
    "chain_from_planar",
    "chain_terms",
    "ldl_solve",
]

_Vec3 = tuple[float, float, float]
_Mat3 = tuple[_Vec3, _Vec3, _Vec3]
_EYE3: _Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _vec3(v, what: str) -> _Vec3:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be 3 finite numbers")
    return tuple(float(x) for x in a)


def _mat3(m, what: str) -> _Mat3:
    a = np.asarray(m, dtype=float)
    if a.shape != (3, 3) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be a finite 3×3 matrix")
    return tuple(tuple(float(x) for x in row) for row in a)


@dataclass(frozen=True)
class Body:
    """The rigid body that moves with one joint (fixed children merged in).

    Attributes
    ----------
    mass : float
        kg, non-negative.
    com : tuple of 3 floats
        Centre of mass in the joint frame, m.
    inertia : 3×3 tuple
        Inertia about the centre of mass, in the joint frame's axes, kg m²;
        symmetric positive semi-definite.
    """

    mass: float
    com: _Vec3 = (0.0, 0.0, 0.0)
    inertia: _Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    def __post_init__(self):
        # Zero is allowed (a link without inertial); the chain as a whole must
        # still give a positive definite mass matrix, checked where it is read.
        if not (np.isfinite(self.mass) and self.mass >= 0):
            raise ValueError("body mass must be non-negative")
        object.__setattr__(self, "com", _vec3(self.com, "com"))
        inertia = _mat3(self.inertia, "inertia")
        a = np.array(inertia)
        if np.max(np.abs(a - a.T)) > 1e-12 * max(1.0, np.max(np.abs(a))):
            raise ValueError("inertia must be symmetric")
        if np.min(np.linalg.eigvalsh(a)) < -1e-12 * max(1.0, np.max(np.abs(a))):
            raise ValueError("inertia must be positive semi-definite")
        object.__setattr__(self, "inertia", inertia)


@dataclass(frozen=True)
class ChainJoint:
    """One movable joint of a chain and what acts on its coordinate.

    Attributes
    ----------
    name : str
        The joint's name in the file.
    kind : {"revolute", "prismatic"}
        Continuous joints are revolute without limits.
    axis : tuple of 3 floats
        Unit axis in the joint frame.
    rotation, translation
        Fixed placement of the joint frame in its parent joint's frame
        (world for the first joint), 3×3 and m.
    stiffness : float
        Spring on the model coordinate ``q_i``, Nm/rad (N/m for prismatic).
    rest : float
        Spring rest value of ``q_i``, rad or m.
    damping : float
        Viscous damping on ``q̇_i``, Nms/rad, on top of any motor back-EMF.
    motor : Motor, optional
        Voltage-driven motor; None means the input is the generalised force.
    actuated : bool
        False for a passive joint: it has no input.
    lower, upper : float
        Joint limits of ``θ_i`` (rad or m); ±inf when there are none.
    velocity_limit : float
        Largest ``|θ̇_i|`` (rad/s or m/s, the URDF's ``velocity``); inf when there is none.
    armature : float
        Inertia added on the joint coordinate ``θ_i`` (kg m², kg for prismatic):
        MJCF's ``armature``, the reflected inertia of a drive. A motor's
        ``rotor_inertia`` adds ``rotor_inertia · gear²`` on ``q_i`` on top.
    """

    name: str
    kind: Literal["revolute", "prismatic"] = "revolute"
    axis: _Vec3 = (0.0, 0.0, 1.0)
    rotation: _Mat3 = _EYE3
    translation: _Vec3 = (0.0, 0.0, 0.0)
    stiffness: float = 0.0
    rest: float = 0.0
    damping: float = 0.0
    motor: Motor | None = None
    actuated: bool = True
    lower: float = -np.inf
    upper: float = np.inf
    velocity_limit: float = np.inf
    armature: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.armature) and self.armature >= 0):
            raise ValueError(f"joint {self.name!r}: armature must be a non-negative number")
        if self.kind not in ("revolute", "prismatic"):
            raise ValueError(f"joint {self.name!r}: kind must be revolute or prismatic")
        axis = np.array(_vec3(self.axis, f"joint {self.name!r} axis"))
        norm = np.linalg.norm(axis)
        if norm < 1e-12:
            raise ValueError(f"joint {self.name!r}: axis must not be zero")
        object.__setattr__(self, "axis", tuple(float(x) for x in axis / norm))
        R = np.array(_mat3(self.rotation, f"joint {self.name!r} rotation"))
        if np.max(np.abs(R @ R.T - np.eye(3))) > 1e-9 or np.linalg.det(R) < 0:
            raise ValueError(f"joint {self.name!r}: rotation must be a proper rotation")
        object.__setattr__(self, "rotation", _mat3(R, "rotation"))
        object.__setattr__(self, "translation", _vec3(self.translation, "translation"))
        if self.stiffness < 0 or self.damping < 0:
            raise ValueError(f"joint {self.name!r}: stiffness and damping must be non-negative")
        if not self.velocity_limit > 0:
            raise ValueError(f"joint {self.name!r}: velocity_limit must be positive")


def absolute_map(n: int) -> tuple[tuple[float, ...], ...]:
    """``S`` with ``θ_i = q_i − q_{i−1}``: model coordinates are absolute link angles.

    Parameters
    ----------
    n : int
        Number of joints.

    Returns
    -------
    tuple of tuples, shape (n, n)
        Lower bidiagonal, ones on the diagonal and −1 below it (the inverse of
        ``T`` of seed 002, eq. 20).
    """
    S = np.eye(n) - np.eye(n, k=-1)
    return tuple(tuple(float(x) for x in row) for row in S)


@dataclass(frozen=True)
class ChainParams:
    """Constant data of a spatial serial chain (see the module docstring).

    Attributes
    ----------
    joints : tuple of ChainJoint
        Movable joints, base outwards: the joint order of cycle CSVs.
    bodies : tuple of Body
        One per joint.
    gravity : tuple of 3 floats
        Gravity vector in the world frame, m/s².
    tip : str
        Name of the end-effector frame.
    tip_rotation, tip_translation
        Placement of the tip frame in the last joint's frame (any
        ``tip_offset`` already included in the translation).
    coordinates : tuple of tuples, shape (n, n), optional
        ``S`` with ``θ = S q``; None for the identity.
    name : str
        Label used in outputs.
    source : str
        The file it was read from, for display ("" when built in code).
    locked : tuple of (str, float)
        Joints of the file locked out of the model and their values (display
        only: their bodies are already merged).
    ignored : tuple of str
        What of the file the model leaves out, one line each (display only).
    """

    joints: tuple[ChainJoint, ...]
    bodies: tuple[Body, ...]
    gravity: _Vec3 = (0.0, 0.0, 0.0)
    tip: str = "tip"
    tip_rotation: _Mat3 = _EYE3
    tip_translation: _Vec3 = (0.0, 0.0, 0.0)
    coordinates: tuple[tuple[float, ...], ...] | None = None
    name: str = "chain"
    source: str = ""
    locked: tuple[tuple[str, float], ...] = ()
    ignored: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "bodies", tuple(self.bodies))
        if len(self.joints) < 1:
            raise ValueError("a chain needs at least one movable joint")
        if len(self.bodies) != len(self.joints):
            raise ValueError("a chain needs one body per joint")
        object.__setattr__(self, "gravity", _vec3(self.gravity, "gravity"))
        object.__setattr__(self, "tip_rotation", _mat3(self.tip_rotation, "tip rotation"))
        object.__setattr__(self, "tip_translation", _vec3(self.tip_translation, "tip offset"))
        if self.coordinates is not None:
            S = np.asarray(self.coordinates, dtype=float)
            if S.shape != (self.n, self.n) or not np.all(np.isfinite(S)):
                raise ValueError(f"coordinates must be a finite {self.n}×{self.n} matrix")
            if abs(np.linalg.det(S)) < 1e-12:
                raise ValueError("coordinates must be an invertible matrix")
            object.__setattr__(self, "coordinates", tuple(tuple(map(float, r)) for r in S))
        act = [j for j in self.joints if j.actuated]
        if not act:
            raise ValueError("a chain needs at least one actuated joint")
        motors = [j.motor is None for j in act]
        if any(motors) and not all(motors):
            raise ValueError("either every actuated joint has a motor or none has (torque input)")

    @property
    def n(self) -> int:
        """Number of joints (and of model coordinates)."""
        return len(self.joints)

    @property
    def m(self) -> int:
        """Number of inputs: the actuated joints."""
        return sum(j.actuated for j in self.joints)

    @property
    def input_kind(self) -> str:
        """``"voltage"`` when every actuated joint has a motor, else ``"torque"``."""
        first = next(j for j in self.joints if j.actuated)
        return "voltage" if first.motor is not None else "torque"

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints, in model order."""
        return tuple(j.name for j in self.joints)

    @property
    def coordinate_map(self) -> np.ndarray:
        """``S`` of ``θ = S q``, shape (n, n)."""
        return np.eye(self.n) if self.coordinates is None else np.array(self.coordinates)

    def limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The joint limits as rows on the model coordinates.

        Returns
        -------
        S : ndarray, shape (n, n)
            :attr:`coordinate_map`: the file's joint values are ``θ = S q``.
        lower, upper : ndarray, shape (n,)
            ``lower ≤ S q ≤ upper``, rad or m (±inf where there is no limit).
        velocity : ndarray, shape (n,)
            ``|S q̇| ≤ velocity``, rad/s or m/s (inf where there is no limit).
        """
        return (
            self.coordinate_map,
            np.array([j.lower for j in self.joints]),
            np.array([j.upper for j in self.joints]),
            np.array([j.velocity_limit for j in self.joints]),
        )

    @property
    def input_matrix(self) -> np.ndarray:
        """``G`` of ``ṗ = … + G u``, shape (n, m): motor gains on the actuated columns."""
        act = [i for i, j in enumerate(self.joints) if j.actuated]
        G = np.zeros((self.n, len(act)))
        for col, i in enumerate(act):
            mot = self.joints[i].motor
            G[i, col] = mot.voltage_gain if mot is not None else 1.0
        return G

    @property
    def damping_matrix(self) -> np.ndarray:
        """Diagonal ``D`` on ``q̇``: joint damping plus motor back-EMF, shape (n, n)."""
        return np.diag(
            [j.damping + (j.motor.back_emf_damping if j.motor else 0.0) for j in self.joints]
        )

    def index(self, name: str) -> int:
        """Position of the joint called ``name`` (0-based).

        Parameters
        ----------
        name : str
            A joint name of the file.

        Returns
        -------
        int
        """
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise KeyError(name)

    def with_joint(self, j: int, **changes) -> ChainParams:
        """A copy with joint ``j`` (0-based) changed, e.g. ``with_joint(1, stiffness=3.0)``.

        Parameters
        ----------
        j : int
            Index of the joint.
        **changes
            Fields of :class:`ChainJoint` to replace.

        Returns
        -------
        ChainParams
        """
        joints = list(self.joints)
        joints[j] = dataclasses.replace(joints[j], **changes)
        return dataclasses.replace(self, joints=tuple(joints))

    def with_body(self, j: int, **changes) -> ChainParams:
        """A copy with body ``j`` (0-based) changed, e.g. ``with_body(6, mass=2.0)``.

        Parameters
        ----------
        j : int
            Index of the body.
        **changes
            Fields of :class:`Body` to replace.

        Returns
        -------
        ChainParams
        """
        bodies = list(self.bodies)
        bodies[j] = dataclasses.replace(bodies[j], **changes)
        return dataclasses.replace(self, bodies=tuple(bodies))

    def undamped(self) -> ChainParams:
        """A copy without joint damping or motor back-EMF (for energy checks).

        Returns
        -------
        ChainParams
        """
        joints = []
        for j in self.joints:
            motor = None if j.motor is None else dataclasses.replace(j.motor, damping=0.0)
            joints.append(dataclasses.replace(j, damping=0.0, motor=motor))
        return dataclasses.replace(self, joints=tuple(joints))

    def digest(self) -> str:
        """SHA-256 of every number and name that defines the dynamics (cache key).

        Returns
        -------
        str
            Hex digest.
        """
        data = dataclasses.asdict(dataclasses.replace(self, source="", locked=(), ignored=()))
        text = json.dumps(data, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()


def _rot(axis, c, s):
    """Rotation by the angle with cosine ``c`` and sine ``s`` about a unit axis.

    Rodrigues' formula ``I + s K + (1 − c) K²``, written entrywise so that
    the zero entries of an aligned axis vanish from the expression graph.
    """
    x, y, z = axis
    v = 1 - c
    return [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]


def _const_times(A, B):
    """3×3 product with Python-float zeros skipped (A constant or symbolic)."""
    out = []
    for i in range(3):
        row = []
        for k in range(3):
            acc = 0
            for j in range(3):
                a, b = A[i][j], B[j][k]
                if (isinstance(a, float) and a == 0.0) or (isinstance(b, float) and b == 0.0):
                    continue
                acc = acc + (b if isinstance(a, float) and a == 1.0 else a * b)
            row.append(acc)
        out.append(row)
    return out


def _mat_vec(A, v):
    out = []
    for i in range(3):
        acc = 0
        for j in range(3):
            a, b = A[i][j], v[j]
            if (isinstance(a, float) and a == 0.0) or (isinstance(b, float) and b == 0.0):
                continue
            acc = acc + a * b
        out.append(acc)
    return out


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def ldl_solve(M: cs.SX, b: cs.SX) -> cs.SX:
    """Solve ``M X = B`` for a symmetric positive definite symbolic ``M`` by ``LDLᵀ``.

    Written out entry by entry so the expression graph has about ``n³/6``
    products for the factor, fewer than a symbolic QR (``casadi.solve``) or
    an inverse.

    Parameters
    ----------
    M : casadi.SX, shape (n, n)
        Symmetric positive definite (a mass matrix).
    b : casadi.SX or DM, shape (n, k)
        Right-hand sides.

    Returns
    -------
    casadi.SX, shape (n, k)
    """
    n = M.shape[0]
    L = [[None] * n for _ in range(n)]
    d = [None] * n
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s = s - L[j][k] * L[j][k] * d[k]
        d[j] = s
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k] * d[k]
            L[i][j] = s / d[j]
    cols = []
    for c in range(b.shape[1]):
        y = [None] * n
        for i in range(n):
            s = b[i, c]
            for k in range(i):
                s = s - L[i][k] * y[k]
            y[i] = s
        x = [None] * n
        for i in reversed(range(n)):
            s = y[i] / d[i]
            for k in range(i + 1, n):
                s = s - L[k][i] * x[k]
            x[i] = s
        cols.append(cs.vertcat(*x))
    return cs.horzcat(*cols)


def _kinetic_energy(params: ChainParams, theta, thd):
    """``T = Σ ½ m |v_c|² + ½ ωᵀ I ω`` by the velocity recursion in each joint's own frame.

    Each step depends on one joint coordinate only (its rotation relative to
    the parent), so the graph and its second derivatives stay small.
    """
    w = [0.0, 0.0, 0.0]
    vo = [0.0, 0.0, 0.0]
    T = 0
    for i, jt in enumerate(params.joints):
        R0t = [[jt.rotation[c][r] for c in range(3)] for r in range(3)]
        # Twist of the parent moved to this joint's origin, in the parent's axes.
        vp = [vo[k] + c for k, c in enumerate(_cross(w, jt.translation))]
        if jt.kind == "prismatic":
            shift = _mat_vec([list(r) for r in jt.rotation], jt.axis)
            wx = _cross(w, [shift[k] * theta[i] for k in range(3)])
            vp = [vp[k] + wx[k] for k in range(3)]
        # Into the joint's axes: R0ᵀ, then Rot(a, θ)ᵀ for a revolute joint.
        wl, vl = _mat_vec(R0t, w), _mat_vec(R0t, vp)
        if jt.kind == "revolute":
            Rt = _rot(jt.axis, cs.cos(theta[i]), -cs.sin(theta[i]))
            wl, vl = _mat_vec(Rt, wl), _mat_vec(Rt, vl)
            w = [wl[k] + jt.axis[k] * thd[i] for k in range(3)]
            vo = vl
        else:
            w = wl
            vo = [vl[k] + jt.axis[k] * thd[i] for k in range(3)]
        b = params.bodies[i]
        vc = [vo[k] + c for k, c in enumerate(_cross(w, b.com))]
        Iw = _mat_vec([list(r) for r in b.inertia], w)
        T = T + 0.5 * b.mass * _dot(vc, vc) + 0.5 * _dot(w, Iw)
    return T


@dataclass(frozen=True)
class ChainTerms:
    """CasADi expressions of one chain in the coordinates ``q`` (see :func:`chain_terms`)."""

    M: cs.SX
    V: cs.SX
    T: cs.SX
    tip: cs.SX
    tip_rotation: cs.SX
    points: cs.SX
    coms: cs.SX


def chain_terms(params: ChainParams, q: cs.SX, v: cs.SX | None = None) -> ChainTerms:
    """Mass matrix, potential and kinematics of a chain as CasADi expressions.

    The mass matrix is assembled by the composite-rigid-body algorithm in
    world coordinates (Featherstone, *Rigid Body Dynamics Algorithms*, §6.2):
    each joint's column is the spatial momentum of the composite body beyond
    it moved along the joint's motion axis, an ``O(n²)`` graph instead of the
    ``O(n³)`` sum of ``Jᵀ M J`` over links.

    Parameters
    ----------
    params : ChainParams
        The chain.
    q : casadi.SX, shape (n, 1)
        Model coordinates; the joint coordinates are ``θ = S q``.
    v : casadi.SX, shape (n, 1), optional
        Model velocities ``q̇`` for the kinetic energy ``T``.

    Returns
    -------
    ChainTerms
        ``M`` (n, n) in ``q``; ``V`` springs plus gravity, J; ``coms`` (n, 3)
        the bodies' centres of mass in the world, m; ``T`` the kinetic
        energy ``½ vᵀ M v`` by the forward velocity recursion (O(n), zero
        without ``v``); ``tip`` world
        position (3,), m; ``tip_rotation`` (3, 3); ``points`` (n+2, 3): base,
        joint origins and tip.
    """
    n = params.n
    S = params.coordinate_map
    identity = np.array_equal(S, np.eye(n))
    theta = q if identity else cs.mtimes(cs.DM(S), q)

    # Forward kinematics: world rotation and origin of each joint frame.
    R = [list(map(list, _EYE3))]
    o = [[0.0, 0.0, 0.0]]
    axes, origins, rots = [], [], []
    for i, jt in enumerate(params.joints):
        R0 = [list(r) for r in jt.rotation]
        Rp = _const_times(R[-1], R0)
        op = [o[-1][k] + _mat_vec(R[-1], jt.translation)[k] for k in range(3)]
        if jt.kind == "revolute":
            Ri = _const_times(Rp, _rot(jt.axis, cs.cos(theta[i]), cs.sin(theta[i])))
            oi = op
        else:
            Ri = Rp
            d = _mat_vec(Rp, jt.axis)
            oi = [op[k] + d[k] * theta[i] for k in range(3)]
        R.append(Ri)
        o.append(oi)
        rots.append(Ri)
        origins.append(oi)
        # The axis is fixed in the joint frame: its world direction is Rp a = Ri a.
        axes.append(_mat_vec(Rp, jt.axis))

    # Bodies in world coordinates: mass, centre of mass, inertia about the com.
    masses = [b.mass for b in params.bodies]
    coms, inertias = [], []
    for i, b in enumerate(params.bodies):
        c = _mat_vec(rots[i], b.com)
        coms.append([origins[i][k] + c[k] for k in range(3)])
        Ib = [list(r) for r in b.inertia]
        RI = _const_times(rots[i], Ib)
        Rt = [[rots[i][c2][r2] for c2 in range(3)] for r2 in range(3)]
        inertias.append(_const_times(RI, Rt))

    # Composite bodies from the tip inwards: mass, first moment h = m c, and
    # rotational inertia about the world origin J = Σ (I_c + m (|c|² 1 − c cᵀ)).
    comp_m, comp_h, comp_J = [None] * n, [None] * n, [None] * n
    acc_m, acc_h, acc_J = 0.0, [0.0] * 3, [[0.0] * 3 for _ in range(3)]
    for i in reversed(range(n)):
        m, c, Ic = masses[i], coms[i], inertias[i]
        cc = _dot(c, c)
        acc_m = acc_m + m
        acc_h = [acc_h[k] + m * c[k] for k in range(3)]
        acc_J = [
            [acc_J[r][k] + Ic[r][k] + m * ((cc if r == k else 0.0) - c[r] * c[k]) for k in range(3)]
            for r in range(3)
        ]
        comp_m[i], comp_h[i], comp_J[i] = acc_m, acc_h, acc_J

    # Spatial motion of joint j about the world origin: angular w, linear v
    # (velocity of the material point at the origin).
    motion = []
    for j, jt in enumerate(params.joints):
        a = axes[j]
        if jt.kind == "revolute":
            motion.append((a, _cross(origins[j], a)))
        else:
            motion.append(([0.0, 0.0, 0.0], a))

    def momentum(i, w, v):
        """Spatial momentum (linear, angular about origin) of composite i moving with (w, v)."""
        m, h, J = comp_m[i], comp_h[i], comp_J[i]
        lin = [m * v[k] for k in range(3)]
        wxh = _cross(w, h)
        lin = [lin[k] + wxh[k] for k in range(3)]
        ang = [sum(J[k][r] * w[r] for r in range(3)) for k in range(3)]
        hxv = _cross(h, v)
        ang = [ang[k] + hxv[k] for k in range(3)]
        return lin, ang

    Mth = cs.SX.zeros(n, n)
    for i in range(n):
        lin, ang = momentum(i, *motion[i])
        for j in range(i + 1):
            wj, vj = motion[j]
            val = _dot(vj, lin) + _dot(wj, ang)
            Mth[i, j] = val
            Mth[j, i] = val
    # Drive inertias: the armature on the joint coordinates θ, a motor's
    # reflected rotor inertia on the coordinate it turns, q.
    arm_theta = np.array([jt.armature for jt in params.joints])
    arm_q = np.array([jt.motor.reflected_inertia if jt.motor else 0.0 for jt in params.joints])
    if np.any(arm_theta):
        Mth = Mth + cs.DM(np.diag(arm_theta))
    M = Mth if identity else cs.mtimes([cs.DM(S.T), Mth, cs.DM(S)])
    if np.any(arm_q):
        M = M + cs.DM(np.diag(arm_q))

    g = params.gravity
    V = 0
    for i in range(n):
        V = V - masses[i] * _dot(g, coms[i])
    for i, jt in enumerate(params.joints):
        if jt.stiffness:
            V = V + 0.5 * jt.stiffness * (q[i] - jt.rest) ** 2

    T = 0
    if v is not None:
        thd = v if identity else cs.mtimes(cs.DM(S), v)
        T = _kinetic_energy(params, theta, thd)
        # Constant in q: they change no derivative ∂T/∂q, only T itself.
        for i in np.nonzero(arm_theta)[0]:
            T = T + 0.5 * arm_theta[i] * thd[i] ** 2
        for i in np.nonzero(arm_q)[0]:
            T = T + 0.5 * arm_q[i] * v[i] ** 2

    tipR = _const_times(rots[-1], [list(r) for r in params.tip_rotation])
    tp = _mat_vec(rots[-1], params.tip_translation)
    tip = [origins[-1][k] + tp[k] for k in range(3)]
    pts = [[0.0, 0.0, 0.0], *origins, tip]
    return ChainTerms(
        M=M,
        V=cs.SX(V) if isinstance(V, (int, float)) else V,
        T=cs.SX(T) if isinstance(T, (int, float)) else T,
        tip=cs.vertcat(*tip),
        tip_rotation=cs.vertcat(*[cs.horzcat(*row) for row in tipR]),
        points=cs.vertcat(*[cs.horzcat(*p) for p in pts]),
        coms=cs.vertcat(*[cs.horzcat(*c) for c in coms]),
    )


def chain_from_planar(params) -> ChainParams:
    """The planar arm of :class:`repetita.models.ArmParams` as a spatial chain.

    The plane is the world x–y plane, joint axes along z, gravity along −y;
    absolute angles become the coordinate map of :func:`absolute_map`. The
    two arms have the same dynamics (tested to round-off).

    Parameters
    ----------
    params : ArmParams
        A planar arm.

    Returns
    -------
    ChainParams
    """
    joints, bodies = [], []
    prev_length = 0.0
    for i, lk in enumerate(params.links):
        joints.append(
            ChainJoint(
                name=f"joint{i + 1}",
                translation=(prev_length, 0.0, 0.0),
                stiffness=lk.stiffness,
                rest=lk.rest_angle,
                damping=lk.damping,
                motor=lk.motor,
            )
        )
        Izz = lk.inertia
        bodies.append(
            Body(mass=lk.mass, com=(lk.com, 0.0, 0.0), inertia=((0, 0, 0), (0, 0, 0), (0, 0, Izz)))
        )
        prev_length = lk.length
    return ChainParams(
        joints=tuple(joints),
        bodies=tuple(bodies),
        gravity=(0.0, -params.gravity, 0.0),
        tip="tip",
        tip_translation=(prev_length, 0.0, 0.0),
        coordinates=absolute_map(params.n) if params.angles == "absolute" else None,
        name=params.name,
    )
