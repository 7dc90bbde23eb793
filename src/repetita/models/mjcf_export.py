"""MJCF (MuJoCo's model format) for repetita's planar arms.

A planar serial arm becomes a chain of bodies in the x–y plane, each on a
hinge about z. MuJoCo's generalised coordinates are the hinge angles ``θ``
(each link relative to the one before); repetita's are ``q = T θ`` with ``T``
the identity for ``angles="relative"`` and the lower-triangular ones of seed
002, eq. 20 for ``angles="absolute"``.

Springs, dampers, motors, friction and armature act on the coordinate
``q_j`` the arm uses (docs/architecture.md). For an absolute angle
``q_j = θ_1 + … + θ_j`` with ``j > 1`` that coordinate is a *fixed tendon*
with coefficients ``(1, …, 1)``; its spring (``stiffness``,
``springlength``), damping (the joint's viscous damping plus the motor's
back-EMF damping μ), ``frictionloss`` and ``armature`` are the tendon's, and
the motor is an actuator on the tendon. Its force ``f`` then enters the hinge
equations as ``Jᵀ f = (f, …, f, 0, …)``, which is exactly a torque on the
absolute angle: seed 000's parallelogram drive of joint 2 (§3.1).
Coordinate 1 and every relative coordinate is the hinge itself.

With the motors the actuator input is the voltage and its ``gear`` the stall
gain ``kt g / R`` (Nm/V); for a torque-driven arm the input is the
generalised force on ``q_j`` (gear 1).

The map between the two descriptions (:func:`coordinate_matrix`):

    q = T θ,   q̇ = T θ̇,   M_q = T⁻ᵀ M_θ T⁻¹,   f_q = T⁻ᵀ f_θ.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from repetita.models.arm import Arm, ArmParams

__all__ = ["Payload", "coordinate_matrix", "coordinate_names", "to_mjcf"]


@dataclass(frozen=True)
class Payload:
    """A rigid payload carried at the tip of the last link.

    Attributes
    ----------
    mass : float
        kg.
    inertia : float
        Moment of inertia about its centre of mass, about the plane's normal,
        kg m² (default 0: a point mass).
    com : tuple of float
        Centre of mass in the tip frame (x along the last link), m
        (default at the tip).
    """

    mass: float
    inertia: float = 0.0
    com: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "com", tuple(float(c) for c in self.com))
        if not (np.isfinite(self.mass) and self.mass >= 0):
            raise ValueError("payload mass must be finite and non-negative")
        if not (np.isfinite(self.inertia) and self.inertia >= 0):
            raise ValueError("payload inertia must be finite and non-negative")
        if len(self.com) != 2 or not np.all(np.isfinite(self.com)):
            raise ValueError("payload com needs two finite coordinates (x, y), m")


def coordinate_matrix(params: ArmParams) -> np.ndarray:
    """``T`` of ``q = T θ``: repetita's coordinates from MuJoCo's hinge angles.

    Parameters
    ----------
    params : ArmParams

    Returns
    -------
    ndarray, shape (n, n)
        The identity for relative angles, lower-triangular ones for absolute
        angles (seed 002, eq. 20).
    """
    n = params.n
    return np.tril(np.ones((n, n))) if params.angles == "absolute" else np.eye(n)


def coordinate_names(params: ArmParams) -> list[tuple[str, str]]:
    """``(kind, name)`` of the MJCF element that carries each coordinate ``q_j``.

    ``kind`` is ``"joint"`` or ``"tendon"``; the names are those written by
    :func:`to_mjcf`.

    Parameters
    ----------
    params : ArmParams

    Returns
    -------
    list of (str, str), length n
    """
    absolute = params.angles == "absolute"
    return [
        ("tendon", f"q{j + 1}") if absolute and j > 0 else ("joint", f"theta{j + 1}")
        for j in range(params.n)
    ]


def _num(value) -> str:
    # Shortest round-trip decimal; the repr of a numpy scalar is not a number.
    return repr(float(value))


def _fmt(*values) -> str:
    return " ".join(_num(v) for v in values)


def _per_joint(values, n: int, name: str) -> np.ndarray:
    if values is None:
        return np.zeros(n)
    arr = np.broadcast_to(np.asarray(values, float), (n,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be finite and non-negative, one per joint")
    return arr


def to_mjcf(
    arm_or_params: Arm | ArmParams,
    *,
    timestep: float = 0.001,
    integrator: str = "RK4",
    frictionloss: Sequence[float] | float | None = None,
    armature: Sequence[float] | float | None = None,
    voltage_limit: float | None = None,
    payload: Payload | None = None,
    name: str | None = None,
) -> str:
    """The MJCF text of a planar arm (module docstring for the coordinates).

    Parameters
    ----------
    arm_or_params : Arm or ArmParams
        The arm. Springs, viscous damping plus back-EMF damping, and motor
        gains are taken from it as they are; a mismatched plant is an
        ``ArmParams`` with changed links.
    timestep : float
        Physics step, s.
    integrator : {"RK4", "implicitfast", "implicit", "Euler"}
        MuJoCo's integrator.
    frictionloss : float or sequence of float, shape (n,), optional
        Coulomb friction on each coordinate ``q_j``, Nm (MuJoCo's
        ``frictionloss``: a soft dry-friction constraint). Default none.
    armature : float or sequence of float, shape (n,), optional
        Rotor inertia reflected to each coordinate ``q_j``, kg m². Default none.
    voltage_limit : float, optional
        Saturation of the actuator input (V for motors), symmetric. Default
        none.
    payload : Payload, optional
        A body welded at the tip (site ``tip``), named ``payload``; its mass
        can be switched at run time through ``model.body_mass``.
    name : str, optional
        Model name; default the arm's name.

    Returns
    -------
    str
        MJCF XML. The tip of the last link is the site ``tip``; actuators are
        named ``u1 … un``.

    Raises
    ------
    ValueError
        For an unknown integrator, a non-positive step or negative friction
        or armature.
    """
    params = arm_or_params.params if isinstance(arm_or_params, Arm) else arm_or_params
    if integrator not in ("RK4", "implicitfast", "implicit", "Euler"):
        raise ValueError(f"unknown MuJoCo integrator {integrator!r}")
    if not (np.isfinite(timestep) and timestep > 0):
        raise ValueError("timestep must be positive")
    n = params.n
    fl = _per_joint(frictionloss, n, "frictionloss")
    arma = _per_joint(armature, n, "armature")
    root = ET.Element("mujoco", model=name or params.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(
        root,
        "option",
        timestep=_num(timestep),
        integrator=integrator,
        gravity=_fmt(0.0, -params.gravity, 0.0),
    )
    # No contacts: the arm moves in its plane and its links never touch.
    ET.SubElement(ET.SubElement(root, "option"), "flag", contact="disable")
    world = ET.SubElement(root, "worldbody")
    parent = world
    coords = coordinate_names(params)
    for j, lk in enumerate(params.links):
        pos = 0.0 if j == 0 else params.links[j - 1].length
        body = ET.SubElement(parent, "body", name=f"link{j + 1}", pos=_fmt(pos, 0, 0))
        # The in-plane moments do not enter planar motion; equal to izz they
        # satisfy MuJoCo's triangle inequality for any izz ≥ 0.
        izz = max(lk.inertia, 1e-12)
        ET.SubElement(
            body,
            "inertial",
            pos=_fmt(lk.com, 0, 0),
            mass=_num(lk.mass),
            diaginertia=_fmt(izz, izz, izz),
        )
        joint = {"name": f"theta{j + 1}", "type": "hinge", "axis": "0 0 1"}
        if coords[j][0] == "joint":
            mot = lk.motor
            joint["damping"] = _num(lk.damping + (mot.back_emf_damping if mot else 0.0))
            if lk.stiffness:
                joint["stiffness"] = _num(lk.stiffness)
                joint["springref"] = _num(lk.rest_angle)
            if fl[j]:
                joint["frictionloss"] = _num(fl[j])
            if arma[j]:
                joint["armature"] = _num(arma[j])
        ET.SubElement(body, "joint", joint)
        ET.SubElement(
            body,
            "geom",
            type="capsule",
            fromto=_fmt(0, 0, 0, lk.length, 0, 0),
            size="0.01",
            contype="0",
            conaffinity="0",
            mass="0",
        )
        parent = body
    ET.SubElement(parent, "site", name="tip", pos=_fmt(params.links[-1].length, 0, 0))
    if payload is not None:
        pb = ET.SubElement(parent, "body", name="payload", pos=_fmt(params.links[-1].length, 0, 0))
        ip = max(payload.inertia, 1e-12)
        ET.SubElement(
            pb,
            "inertial",
            pos=_fmt(payload.com[0], payload.com[1], 0),
            mass=_num(payload.mass),
            diaginertia=_fmt(ip, ip, ip),
        )
    tendons = [(j, nm) for j, (kind, nm) in enumerate(coords) if kind == "tendon"]
    if tendons:
        tendon_el = ET.SubElement(root, "tendon")
        for j, nm in tendons:
            lk = params.links[j]
            mot = lk.motor
            attrs = {
                "name": nm,
                "damping": _num(lk.damping + (mot.back_emf_damping if mot else 0.0)),
            }
            if lk.stiffness:
                attrs["stiffness"] = _num(lk.stiffness)
                attrs["springlength"] = _num(lk.rest_angle)
            if fl[j]:
                attrs["frictionloss"] = _num(fl[j])
            if arma[j]:
                attrs["armature"] = _num(arma[j])
            fixed = ET.SubElement(tendon_el, "fixed", attrs)
            for i in range(j + 1):
                ET.SubElement(fixed, "joint", joint=f"theta{i + 1}", coef="1")
    act = ET.SubElement(root, "actuator")
    for j, (kind, nm) in enumerate(coords):
        mot = params.links[j].motor
        attrs = {"name": f"u{j + 1}", kind: nm, "gear": _num(mot.voltage_gain if mot else 1.0)}
        if voltage_limit is not None:
            attrs["ctrlrange"] = _fmt(-voltage_limit, voltage_limit)
        ET.SubElement(act, "motor", attrs)
    sensor = ET.SubElement(root, "sensor")
    ET.SubElement(sensor, "framepos", name="tip_pos", objtype="site", objname="tip")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"
