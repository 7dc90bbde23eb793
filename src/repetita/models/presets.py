"""Built-in arms: the SCARA of seed 000 and the 3R arm of seed 002."""

from __future__ import annotations

import numpy as np

from repetita.models.arm import Arm, ArmParams, Link, Motor

__all__ = ["PRESETS", "deluca3r", "deluca3r_params", "scara", "scara_params"]

#: Terminal resistance of the Maxon RE30 60 W 24 V motor, Ω. With it,
#: ``kt² g² / R`` reproduces Table 1's damping of seed 000 (7.47 and 0.556).
SCARA_RESISTANCE = 0.611


def scara_params() -> ArmParams:
    """Seed 000, Table 1: the 2-DOF SCARA with a spring on joint 1.

    Angle q2 is absolute (parallelogram drive, §3.1); the spring on joint 1
    rests at q1 = 0 (DESIGN.md); the input is the motor voltage. Table 1's
    damping values (7.48, 0.56 Nms/rad) are used as given; they match the
    back-EMF ``kt² g² / R`` with R = 0.611 Ω to 0.2 %.
    """
    kt = 25.9e-3
    return ArmParams(
        links=(
            Link(
                mass=0.809,
                length=0.410,
                com=0.070,
                inertia=0.0233,
                stiffness=1.6,
                motor=Motor(kt=kt, gear=82.5, resistance=SCARA_RESISTANCE, damping=7.48),
            ),
            Link(
                mass=1.599,
                length=0.450,
                com=0.325,
                inertia=0.0871,
                motor=Motor(kt=kt, gear=22.5, resistance=SCARA_RESISTANCE, damping=0.56),
            ),
        ),
        angles="absolute",
        gravity=0.0,
        name="scara",
    )


def deluca3r_params() -> ArmParams:
    """Seed 002, eqs. 20–23 with data (28): a 3R arm in a horizontal plane.

    Absolute angles, no friction, joint torques as input. The input of the
    model is the generalised force ``u`` in absolute coordinates; motor
    torques are ``u_θ = Tᵀ u`` (eq. 20), see :func:`motor_torques`.
    """
    link = Link(mass=10.0, length=0.5, com=0.25, inertia=0.2083)
    return ArmParams(links=(link, link, link), angles="absolute", gravity=0.0, name="deluca3r")


def scara() -> Arm:
    """The SCARA arm of seed 000 (see :func:`scara_params`)."""
    return Arm(scara_params())


def deluca3r() -> Arm:
    """The 3R arm of seed 002 (see :func:`deluca3r_params`)."""
    return Arm(deluca3r_params())


def absolute_to_relative(n: int) -> np.ndarray:
    """The matrix ``T`` of seed 002, eq. 20: ``q = T θ`` (lower-triangular ones)."""
    return np.tril(np.ones((n, n)))


def motor_torques(u: np.ndarray) -> np.ndarray:
    """Motor torques ``u_θ = Tᵀ u`` from generalised forces ``u`` in absolute angles (eq. 20).

    ``u`` has shape (n,) or (N, n).
    """
    u = np.asarray(u, float)
    T = absolute_to_relative(u.shape[-1])
    return u @ T  # row-vector form of Tᵀ u


PRESETS = {"scara": scara_params, "deluca3r": deluca3r_params}
