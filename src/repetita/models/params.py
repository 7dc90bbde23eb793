"""The parameters of a planar arm: :class:`Motor`, :class:`Link`, :class:`ArmParams` (frozen).

They are plain numbers; :class:`~repetita.models.arm.Arm` builds the dynamics from them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["ArmParams", "Link", "Motor"]


@dataclass(frozen=True)
class Motor:
    """A voltage-driven DC motor with a gearbox.

    Attributes
    ----------
    kt : float
        Torque constant, Nm/A.
    gear : float
        Gear ratio (motor rad per joint rad).
    resistance : float
        Terminal resistance R, Ω.
    damping : float, optional
        Back-EMF damping on the joint, Nms/rad. If None it is ``kt² gear² / R``.
    rotor_inertia : float
        Inertia of the rotor about its own axis, kg m² (0: not modelled). The
        joint feels it through the gear as ``rotor_inertia · gear²``
        (:attr:`reflected_inertia`); chains only.
    """

    kt: float
    gear: float
    resistance: float
    damping: float | None = None
    rotor_inertia: float = 0.0

    def __post_init__(self):
        # "not 0 < x < inf" refuses nan and inf as well.
        if not all(0 < v < np.inf for v in (self.kt, self.gear, self.resistance)):
            raise ValueError("motor kt, gear and resistance must be positive and finite")
        if self.damping is not None and not (
            isinstance(self.damping, int | float)
            and not isinstance(self.damping, bool)
            and 0 <= self.damping < np.inf
        ):
            raise ValueError(f"motor damping must be a non-negative number, got {self.damping!r}")
        if not (
            isinstance(self.rotor_inertia, int | float)
            and not isinstance(self.rotor_inertia, bool)
            and 0 <= self.rotor_inertia < np.inf
        ):
            raise ValueError(
                f"motor rotor_inertia must be a non-negative number, got {self.rotor_inertia!r}"
            )

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia seen at the joint, ``rotor_inertia · gear²``, kg m²."""
        return float(self.rotor_inertia) * self.gear**2

    @property
    def voltage_gain(self) -> float:
        """Joint torque per volt at stall, ``kt gear / R``, Nm/V."""
        return self.kt * self.gear / self.resistance

    @property
    def back_emf_damping(self) -> float:
        """Damping of the joint caused by the back-EMF, Nms/rad."""
        if self.damping is not None:
            return float(self.damping)
        return self.kt**2 * self.gear**2 / self.resistance


@dataclass(frozen=True)
class Link:
    """One rigid link and the joint that drives it.

    Attributes
    ----------
    mass : float
        Link mass, kg.
    length : float
        Joint-to-joint length, m.
    com : float
        Distance of the centre of mass from the link's joint axis, m.
    inertia : float
        Moment of inertia about the centre of mass, kg m².
    stiffness : float
        Joint spring stiffness, Nm/rad (0 for none).
    rest_angle : float
        Spring rest angle, rad.
    damping : float
        Viscous joint damping, Nms/rad, on top of any motor back-EMF.
    motor : Motor, optional
        Voltage-driven motor; None means the input is the joint torque, Nm.
    """

    mass: float
    length: float
    com: float
    inertia: float
    stiffness: float = 0.0
    rest_angle: float = 0.0
    damping: float = 0.0
    motor: Motor | None = None

    def __post_init__(self):
        if self.mass <= 0 or self.length <= 0 or self.inertia < 0:
            raise ValueError("link mass and length must be positive, inertia non-negative")
        if self.stiffness < 0 or self.damping < 0:
            raise ValueError("link stiffness and damping must be non-negative")


@dataclass(frozen=True)
class ArmParams:
    """Constant data of a planar serial arm of revolute joints.

    Attributes
    ----------
    links : tuple of Link
        From the base outwards.
    angles : {"absolute", "relative"}
        ``q_i`` is the angle of link i to the world x-axis, or to link i−1.
    gravity : float
        Gravity along −y of the plane, m/s²; 0 for a horizontal plane.
    name : str
        Label used in outputs.
    """

    links: tuple[Link, ...]
    angles: Literal["absolute", "relative"] = "absolute"
    gravity: float = 0.0
    name: str = "arm"

    def __post_init__(self):
        if len(self.links) < 1:
            raise ValueError("an arm needs at least one link")
        if self.angles not in ("absolute", "relative"):
            raise ValueError(f"angles must be 'absolute' or 'relative', not {self.angles!r}")
        object.__setattr__(self, "links", tuple(self.links))
        motors = [lk.motor is None for lk in self.links]
        if any(motors) and not all(motors):
            raise ValueError("either every joint has a motor or none has (torque input)")
        if any(lk.motor is not None and lk.motor.rotor_inertia for lk in self.links):
            # The planar formulas carry no rotor term; with absolute angles a
            # reflected inertia is exactly an addition to the link's inertia.
            raise ValueError(
                "motor rotor_inertia is modelled on chains (URDF/MJCF overlays); for a "
                "planar arm add rotor_inertia · gear² to the link inertia"
            )

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    @property
    def input_kind(self) -> str:
        """``"voltage"`` when every joint has a motor, else ``"torque"``."""
        return "voltage" if self.links[0].motor is not None else "torque"

    def with_link(self, j: int, **changes) -> ArmParams:
        """A copy with link ``j`` (0-based) changed, e.g. ``with_link(1, stiffness=0.3)``.

        Parameters
        ----------
        j : int
            Index of the link, 0-based from the base.
        **changes
            Fields of :class:`Link` to replace (``stiffness=...``, ``mass=...``);
            an unknown field raises :class:`TypeError`.

        Returns
        -------
        ArmParams
            A new frozen parameter set; ``self`` is unchanged.
        """
        links = list(self.links)
        links[j] = dataclasses.replace(links[j], **changes)
        return dataclasses.replace(self, links=tuple(links))
