"""Arm models in momentum form, presets and the conformance check."""

from repetita.models.arm import Arm, ArmParams, Link, Motor
from repetita.models.loader import load_arm, load_params
from repetita.models.presets import deluca3r, motor_torques, scara

__all__ = [
    "Arm",
    "ArmParams",
    "Link",
    "Motor",
    "deluca3r",
    "load_arm",
    "load_params",
    "motor_torques",
    "scara",
]
