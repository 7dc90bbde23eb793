"""The integration step of a plant, from the arm's fastest mode.

A fixed number of physics steps per control sample is stable on one arm and
unstable on the next: a light wrist on a stiff spring, or a large armature
left out, moves the fastest mode by orders of magnitude. So unless the plant
file states ``substeps``, a plant takes

    substeps = max(⌈dt / MAX_STEP⌉, ⌈dt · |λ|max / STEP_FACTOR⌉),

with ``|λ|max`` the largest magnitude of the eigenvalues of ``∂f/∂x`` of the
plant's arm (its springs, dampers, gravity and mass matrix, seed 000 eq. 4) at
the start of the cycle, so that every step has ``h |λ|max ≤ STEP_FACTOR`` and is
no longer than :data:`MAX_STEP`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "MAX_STEP",
    "STEP_FACTOR",
    "fastest_mode",
    "loop_substeps",
    "mode_substeps",
]

#: ``h |λ|max`` allowed per physics step. 0.5 is a quarter of the stability
#: limit of the semi-implicit Euler of MuJoCo's ``implicitfast`` on an undamped
#: oscillator (ωh < 2) and a fifth of RK4's (2.8), and keeps the phase error of
#: the fastest mode below 1 % per period for both.
STEP_FACTOR = 0.5

#: Longest physics step, s, whatever the arm's modes: the seed plant's step, two RK4
#: steps per 2 ms sample (docs/repetitive.md), at which its figures were validated. A
#: step length rather than a count of steps: at 1 kHz control one step per sample is
#: that step already, where a fixed two steps per sample would halve it for nothing.
MAX_STEP = 1e-3


def fastest_mode(arm, q, qd) -> float:
    """``|λ|max`` of ``∂f/∂x`` at ``(q, q̇)``, 1/s.

    Parameters
    ----------
    arm : Arm
        The plant's arm (its mismatch applied).
    q, qd : array_like, shape (n,)
        Joint coordinates (rad or m) and their rates.

    Returns
    -------
    float
    """
    x = np.asarray(arm.state(np.asarray(q, float), np.asarray(qd, float)), float).ravel()
    # One evaluation in CasADi's virtual machine: Arm.jacobian would compile a chain's
    # ∂f/∂x to C for this plant's numbers first, seconds for one matrix.
    A = np.asarray(arm.cs_A(x), float).reshape(arm.nx, arm.nx)
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def mode_substeps(arm, x0, dt: float) -> int:
    """Physics steps per control sample of ``dt`` s (module docstring).

    Parameters
    ----------
    arm : Arm
        The plant's arm.
    x0 : array_like, shape (2n,)
        ``(q, q̇)`` where the plant starts.
    dt : float
        Control sample time, s.

    Returns
    -------
    int
    """
    n = arm.n
    x0 = np.asarray(x0, float)
    lam = fastest_mode(arm, x0[:n], x0[n:])
    # 1e-9: a sample that is a whole number of MAX_STEP (2 ms / 1 ms) is not rounded up.
    return max(1, math.ceil(dt / MAX_STEP - 1e-9), math.ceil(dt * lam / STEP_FACTOR))


def loop_substeps(plant_arm, loop, dt: float) -> int:
    """Feedback and physics steps per learning sample of an ILC plant's closed loop.

    The fastest mode is that of the arm under its Cartesian feedback (eq. 18 of
    seed 002): ``(q, q̇) ↦ (q̇, q̈)`` with the law of ``loop`` (the model's
    kinematics and gains) driving ``plant_arm``, linearised at rest at the
    start of the path. Returns ``⌈dt |λ|max / STEP_FACTOR⌉`` (at least 1).

    Parameters
    ----------
    plant_arm : Arm
        The plant's arm (its mismatch applied).
    loop : RedundantArmPlant
        Gives the law (``_law``), the model arm, ``q0`` and the path's start.
    dt : float
        Learning sample time, s.

    Returns
    -------
    int
    """
    import casadi as cs

    n, d = plant_arm.n, loop.task_dim
    q, qd = cs.SX.sym("q", n), cs.SX.sym("qd", n)
    x_model = cs.vertcat(q, loop.arm.cs_momentum(q, qd))
    frame = np.asarray(loop.phi_ref[0], float).ravel()
    u = loop._law(x_model, loop.p_ref[0], loop.v_ref[0], frame, np.zeros(d))[0]
    qdd = plant_arm.cs_acceleration(cs.vertcat(q, plant_arm.cs_momentum(q, qd)), u)
    z = cs.vertcat(q, qd)
    A = cs.Function("loop_A", [z], [cs.jacobian(cs.vertcat(qd, qdd), z)])
    z0 = np.concatenate([loop.q0, np.zeros(n)])
    lam = float(np.max(np.abs(np.linalg.eigvals(np.asarray(A(z0), float)))))
    return max(1, math.ceil(dt * lam / STEP_FACTOR))
