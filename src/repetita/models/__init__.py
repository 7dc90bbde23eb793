"""Arm models in momentum form: planar presets, spatial chains from URDF/MJCF, the check."""

from repetita.models.arm import Arm, ArmParams, Link, Motor
from repetita.models.chain import Body, ChainJoint, ChainParams, chain_from_planar
from repetita.models.loader import load_arm, load_params
from repetita.models.presets import deluca3r, motor_torques, scara

__all__ = [
    "Arm",
    "ArmParams",
    "Body",
    "ChainJoint",
    "ChainParams",
    "Link",
    "Motor",
    "chain_from_planar",
    "deluca3r",
    "load_arm",
    "load_params",
    "motor_torques",
    "scara",
]
