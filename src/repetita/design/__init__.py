"""Cycle design: tasks, the two parametrisations, and the optimisation (seed 000, §3.2–3.3)."""

from repetita.design.joint_space import JointSpaceMoves
from repetita.design.optimize import DesignResult, IterationReport, optimize_cycle
from repetita.design.piecewise_input import PiecewiseLinearInput
from repetita.design.run import certify_design, design
from repetita.design.task import (
    DesignOptions,
    Task,
    Waypoint,
    default_task,
    inverse_kinematics,
    load_task,
    task_from_mapping,
)

__all__ = [
    "DesignOptions",
    "DesignResult",
    "IterationReport",
    "JointSpaceMoves",
    "PiecewiseLinearInput",
    "Task",
    "Waypoint",
    "certify_design",
    "default_task",
    "design",
    "inverse_kinematics",
    "load_task",
    "optimize_cycle",
    "task_from_mapping",
]
