"""Joint springs that hold an arm at a rest posture against gravity, with every mode decaying.

An open-loop cycle needs an arm that comes back by itself (seed 000 §5.3
asks for springs on higher-DOF arms). At a rest posture ``r`` with zero
input the linearisation is ``M δq̈ + D δq̇ + (K + H) δq = 0``, with
``H = ∂²V_g/∂q²`` the gravity Hessian. Every mode decays when ``K + H`` and
``D`` are positive definite (``M`` always is). The rule of
:func:`suggest_springs`:

1. **Stiffness.** ``k_j = max(margin · (r_j − H_jj), ω_min² M_jj)`` with
   ``r_j = Σ_{i≠j} |H_ij|``. By Gershgorin's theorem every eigenvalue of
   ``K + H`` lies in a disc centred at ``k_j + H_jj`` of radius ``r_j``, whose
   left end is then at least ``(margin − 1)(r_j − H_jj)`` or ``k_j``, both
   positive: ``K + H ≻ 0``. The floor gives a joint that gravity does not load (a
   vertical first axis, a wrist roll) a natural frequency of at least
   ``ω_min``.
2. **Rest angles.** ``rest_j = q_j + g_j(q)/k_j`` with ``g = ∂V_g/∂q``: the
   spring torque ``k (rest − q)`` equals the gravity load at ``q``, so ``q``
   is an equilibrium with zero input.
3. **Damping.** The arm's own (file, overlay, motor back-EMF) is kept. A
   joint with none gets ``d_j = 2 ζ √(k_j M_jj)``, ``ζ`` the damping ratio.

The result states the slowest decay rate of the rest posture,
``−max Re λ(A)``, which must be positive.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path

import casadi as cs
import numpy as np

from repetita.models.chain import ChainParams, chain_terms

__all__ = [
    "SpringOptions",
    "SpringSuggestion",
    "spring_overlay",
    "suggest_springs",
    "write_spring_overlay",
]


@dataclass(frozen=True)
class SpringOptions:
    """Settings of the rule in the module docstring.

    Attributes
    ----------
    margin : float
        Factor over the Gershgorin bound, > 1 (default 2: half of each spring
        is left once gravity is balanced).
    min_frequency : float
        ``ω_min``, rad/s: the softest spring a joint gets (default 2π, 1 Hz).
    damping_ratio : float
        ``ζ`` for joints without damping (default 0.1).
    """

    margin: float = 2.0
    min_frequency: float = 2.0 * np.pi
    damping_ratio: float = 0.1

    def __post_init__(self):
        if not (np.isfinite(self.margin) and self.margin > 1.0):
            raise ValueError(f"the spring margin must be a number above 1, got {self.margin!r}")
        if not (np.isfinite(self.min_frequency) and self.min_frequency > 0.0):
            raise ValueError(f"min_frequency must be positive, got {self.min_frequency!r}")
        if not (np.isfinite(self.damping_ratio) and self.damping_ratio > 0.0):
            raise ValueError(f"damping_ratio must be positive, got {self.damping_ratio!r}")


@dataclass(frozen=True)
class SpringSuggestion:
    """Springs from :func:`suggest_springs`.

    Attributes
    ----------
    posture : ndarray, shape (n,)
        The rest posture ``q``, rad or m.
    stiffness, rest : ndarray, shape (n,)
        Per joint, Nm/rad (N/m) and rad (m).
    damping : ndarray, shape (n,)
        The joint damping to set, Nms/rad; the arm's own where it had some.
    added_damping : tuple of str
        Joints that had no damping and got ``2 ζ √(k M_jj)``.
    params : ChainParams
        The chain with these springs and dampers.
    decay_rate : float
        ``−max Re λ`` of ``∂f/∂x`` at rest, 1/s: every disturbance of the rest
        posture decays at least as ``e^{−rate t}``.
    """

    posture: np.ndarray
    stiffness: np.ndarray
    rest: np.ndarray
    damping: np.ndarray
    added_damping: tuple[str, ...]
    params: ChainParams
    decay_rate: float

    @property
    def success(self) -> bool:
        """The rest posture is asymptotically stable (``decay_rate > 0``)."""
        return bool(self.decay_rate > 0.0)

    @property
    def message(self) -> str:
        """One line on the slowest mode of the rest posture."""
        if self.success:
            return (
                f"every mode of the rest posture decays, the slowest at {self.decay_rate:.3g} 1/s"
            )
        return f"the rest posture does not decay (rate {self.decay_rate:.3g} 1/s)"


def _gravity_terms(params: ChainParams, q: np.ndarray):
    """``g = ∂V_g/∂q``, ``H = ∂²V_g/∂q²`` and ``M`` at ``q`` (gravity alone, no springs)."""
    free = dataclasses.replace(
        params, joints=tuple(dataclasses.replace(j, stiffness=0.0) for j in params.joints)
    )
    qs = cs.SX.sym("q", params.n)
    terms = chain_terms(free, qs)
    g = cs.gradient(terms.V, qs)
    fn = cs.Function("grav", [qs], [g, cs.jacobian(g, qs), terms.M])
    g_num, H, M = (np.array(v) for v in fn(q))
    return g_num.ravel(), 0.5 * (H + H.T), M


def suggest_springs(
    params: ChainParams, posture, options: SpringOptions | None = None
) -> SpringSuggestion:
    """Springs and rest angles that hold ``posture`` against gravity with every mode decaying.

    Parameters
    ----------
    params : ChainParams
        The chain; its springs are replaced, its damping kept.
    posture : array_like, shape (n,)
        The rest posture in model coordinates ``q``, rad or m.
    options : SpringOptions, optional
        The rule's settings (see the module docstring).

    Returns
    -------
    SpringSuggestion
    """
    from repetita.models.arm import Arm

    options = options or SpringOptions()
    q = np.asarray(posture, float).reshape(params.n)
    g, H, M = _gravity_terms(params, q)
    diag = np.diag(H)
    off = np.sum(np.abs(H), axis=1) - np.abs(diag)
    need = np.maximum(off - diag, 0.0)
    k = np.maximum(options.margin * need, options.min_frequency**2 * np.diag(M))
    rest = q + g / k
    own = np.diag(params.damping_matrix)
    damping = np.array([j.damping for j in params.joints])
    added = []
    for j, joint in enumerate(params.joints):
        if own[j] <= 0.0:
            damping[j] = 2.0 * options.damping_ratio * np.sqrt(k[j] * M[j, j])
            added.append(joint.name)
    joints = tuple(
        dataclasses.replace(
            jt, stiffness=float(k[j]), rest=float(rest[j]), damping=float(damping[j])
        )
        for j, jt in enumerate(params.joints)
    )
    sprung = dataclasses.replace(params, joints=joints)
    arm = Arm(sprung)
    x = np.concatenate([q, np.zeros(params.n)])
    rate = -float(np.max(np.linalg.eigvals(arm.jacobian(x)).real))
    return SpringSuggestion(q, k, rest, damping, tuple(added), sprung, rate)


def spring_overlay(model: str, suggestion: SpringSuggestion, folder: Path) -> dict:
    """The overlay mapping of ``model`` with the suggested springs and dampers.

    Parameters
    ----------
    model : str
        What the springs were suggested for: an overlay TOML (its keys are
        kept, its robot file re-pointed from ``folder``), a robot file or
        ``example-robot-data:NAME``.
    suggestion : SpringSuggestion
    folder : Path
        Where the overlay will be written (robot file paths are relative to it).

    Returns
    -------
    dict
        TOML-ready.
    """
    from repetita.config import load_toml
    from repetita.models.robot_data import EXAMPLE_PREFIX
    from repetita.models.robot_files import ROBOT_SUFFIXES

    params = suggestion.params
    if model.endswith(".toml"):
        data = load_toml(model)
        fmt = "urdf" if "urdf" in data else "mjcf"
        robot = data[fmt]
        if not robot.startswith(EXAMPLE_PREFIX):
            robot = os.path.relpath(Path(model).resolve().parent / robot, folder.resolve())
        data[fmt] = robot
    elif model.startswith(EXAMPLE_PREFIX):
        data = {"urdf": model}
    else:
        fmt = ROBOT_SUFFIXES.get(Path(model).suffix.lower(), "urdf")
        data = {fmt: os.path.relpath(Path(model).resolve(), folder.resolve())}
    data.setdefault("tip", params.tip)
    joints = data.setdefault("joints", {})
    for j, joint in enumerate(params.joints):
        tab = joints.setdefault(joint.name, {})
        tab["stiffness"] = float(np.format_float_positional(suggestion.stiffness[j], 6, False))
        # Rounded to 9 digits: the equilibrium holds to about 1e-9 rad.
        tab["rest"] = round(float(suggestion.rest[j]), 9)
        if joint.name in suggestion.added_damping:
            tab["damping"] = float(np.format_float_positional(suggestion.damping[j], 6, False))
    return data


def write_spring_overlay(path, model: str, suggestion: SpringSuggestion) -> Path:
    """Write :func:`spring_overlay` atomically, with a header that states the rule.

    Parameters
    ----------
    path : str or path-like
        The ``.toml`` to write.
    model : str
        As for :func:`spring_overlay`.
    suggestion : SpringSuggestion

    Returns
    -------
    Path
    """
    import tomli_w

    from repetita.io import atomic_write_text

    path = Path(path)
    data = spring_overlay(str(model), suggestion, path.parent)
    posture = ", ".join(f"{v:.6g}" for v in suggestion.posture)
    head = (
        f"# Springs from `repetita model {model} --suggest-springs` (docs/models.md):\n"
        f"# the arm stands still at q = ({posture}) with zero input;\n"
        f"# {suggestion.message}.\n"
    )
    return atomic_write_text(path, head + tomli_w.dumps(data))
