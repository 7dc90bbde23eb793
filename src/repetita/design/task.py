"""The task of a cycle design: where to stand still, for how long, and within which bounds.

A task TOML file looks like (the built-in default is seed 000, §3.2–3.3)::

    model = "scara"                  # preset name, or a model .toml (relative to this file)
    input_bound = 5.0                # |u_j| <= bound (V or Nm); a list gives one per joint
    target_spectral_radius = 0.70    # optional: the robust design keeps rho at or below it

    [[waypoints]]                    # two or more, visited in order, then back to the first
    name = "pick"
    q = [0.4, 0.1]                   # joint space, rad ...
    dwell = 0.2                      # s at rest
    move = 1.4                       # s to the next waypoint

    [[waypoints]]
    name = "place"
    xy = [0.45, -0.35]               # ... or Cartesian, m (2-link arms), through inverse
    elbow = "negative"               # kinematics with the elbow angle's sign chosen
    dwell = 0.2
    move = 1.4

    [uncertainty]                    # optional, the form of repetita.robust.uncertainty
    parameters = [{ kind = "stiffness", joint = 1, bound = 0.3 }]

    [payload]                        # optional: carried from the first waypoint's dwell
    mass = 0.2                       # to the second's, kg; its certificate covers
    mass_bounds = [0.0, 0.4]         # these masses (repetita.robust.payload)

    [design]                         # optional, see DesignOptions
    parametrization = "joint"
    steps_per_move = 30              # Magnus steps per move inside the optimisation

Unknown keys are errors.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from decimal import Decimal
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np

from repetita.config import check_keys, load_toml, require_finite
from repetita.errors import InputError
from repetita.limits import LIMITS
from repetita.models.arm import Arm, ArmParams
from repetita.models.loader import load_params, params_to_mapping

__all__ = [
    "DesignOptions",
    "Task",
    "Waypoint",
    "decimal_sum",
    "default_task",
    "inverse_kinematics",
    "load_task",
    "task_from_mapping",
]

PARAMETRIZATIONS = ("joint", "pwl")
OBJECTIVES = ("spectral_radius", "robust")
ELBOWS = ("positive", "negative")
#: Largest ``[design] steps_per_move``, from the one table of limits: the NLP's
#: graph and each IPOPT iteration grow linearly with it, and 1000 steps resolve a
#: move to far below the Magnus error of the analysis' own grid.
MAX_STEPS_PER_MOVE = int(LIMITS["steps_per_move"].largest)


@dataclass(frozen=True)
class Waypoint:
    """A place where the arm stands still.

    Attributes
    ----------
    name : str
    q : tuple of float
        Joint positions, rad (the arm's own coordinates, absolute or relative angles).
    dwell : float
        Time at rest, s (0 allowed).
    move : float
        Duration of the move to the next waypoint, s (> 0).
    """

    name: str
    q: tuple[float, ...]
    dwell: float
    move: float


@dataclass(frozen=True)
class DesignOptions:
    """How the cycle is optimised.

    Attributes
    ----------
    parametrization : {"joint", "pwl"}
        ``"joint"``: smooth joint-space moves with free shape coefficients, input from
        inverse dynamics (rest exact). ``"pwl"``: seed 000's piecewise-linear input,
        its orbit constrained to the waypoints.
    objective : {"spectral_radius", "robust"}
        Minimise the spectral radius, or maximise the certified ε_x subject to
        ρ ≤ ``Task.target_spectral_radius``.
    coefficients : int
        Shape coefficients per joint and move (``"joint"``).
    pieces : int
        Linear pieces of the input, shared evenly by the moves (``"pwl"``, seed: 20).
    starts : int
        Number of starts: the first is the quintic rest-to-rest cycle, the others random.
    seed : int
        Seed of the random starts.
    max_iter : int
        Iteration limit of each IPOPT run.
    steps_per_move : int
        Magnus steps per move of the monodromy inside the optimisation
        (``"joint"``; at most :data:`MAX_STEPS_PER_MOVE`). The default 30 gives
        the seed task's ρ to 1e-6 of the fine-grid analysis; the optimised
        cycle's ρ is always recomputed on the analysis' own grid
        (:func:`repetita.floquet.floquet`), so fewer steps trade the optimum's
        accuracy for speed, and more steps the reverse. Each step costs one
        ``∂f/∂x`` pair and one matrix exponential per IPOPT iteration.
    stop_spectral_radius : float, optional
        Good enough: the ``spectral_radius`` objective stops at the first IPOPT
        iterate that meets the constraints with the stand-in ``exp(J)`` (an upper
        bound of the discretised ρ) at or below this value, and counts as solved.
        For stiff, damped arms whose ρ keeps falling below 0.01 while the stand-in
        crawls; ``None`` runs IPOPT to convergence.
    input_fraction : float
        Fraction of ``Task.input_bound`` that the designed input may use: the design
        keeps ``|u| ≤ input_fraction · ū`` and the cycle carries the whole ``ū``, the
        actuator's bound that learning keeps to. Below 1 it leaves the learning room for
        what the model lacks (a payload, friction), which it cannot get past the bound.
    limit_fraction : float
        Fraction of each joint's limits of the model file that the designed motion may
        use (``"joint"``): the speed limit times this, and the position range narrowed
        about its middle to this fraction. 1 uses the whole limits; below 1 leaves room
        for what runs on the cycle later (a learning transient, a recovery from a
        perturbed start), which :mod:`repetita.plants.joint_limits` checks against the
        file's full limits.
    """

    parametrization: Literal["joint", "pwl"] = "joint"
    objective: Literal["spectral_radius", "robust"] = "spectral_radius"
    coefficients: int = 6
    pieces: int = 20
    starts: int = 1
    seed: int = 0
    max_iter: int = 300
    steps_per_move: int = 30
    stop_spectral_radius: float | None = None
    input_fraction: float = 1.0
    limit_fraction: float = 1.0

    def __post_init__(self):
        if self.parametrization not in PARAMETRIZATIONS:
            raise ValueError(
                f"parametrization must be one of {', '.join(PARAMETRIZATIONS)}, "
                f"not {self.parametrization!r}"
            )
        if self.objective not in OBJECTIVES:
            raise ValueError(
                f"objective must be one of {', '.join(OBJECTIVES)}, not {self.objective!r}"
            )
        from repetita import limits

        for name in ("coefficients", "pieces", "starts", "max_iter", "steps_per_move"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
            # The table of limits: a size past it cannot finish (InputError is a ValueError).
            limits.check(name, value, "")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ValueError(f"seed must be an integer, got {self.seed!r}")
        stop = self.stop_spectral_radius
        if stop is not None and (
            isinstance(stop, bool) or not isinstance(stop, (int, float)) or not 0.0 < stop < 1.0
        ):
            raise ValueError(f"stop_spectral_radius must be a number in (0, 1), got {stop!r}")
        for name in ("input_fraction", "limit_fraction"):
            frac = getattr(self, name)
            if isinstance(frac, bool) or not isinstance(frac, (int, float)) or not 0 < frac <= 1:
                raise ValueError(f"{name} must be a number in (0, 1], got {frac!r}")


def decimal_sum(values) -> float:
    """The sum of ``values`` as the decimals they were written as, rounded once.

    Each float is read as its shortest round-trip decimal (``repr``), which is
    the number a user typed in a task file; the decimals are added exactly and
    the sum rounded to the nearest float. 0.4 + 0.8 + 2.0 is then 3.2, where a
    binary sum gives 3.1999999999999997. It differs from :func:`math.fsum` by
    a few units in the last place at most.

    Parameters
    ----------
    values : iterable of float
        Durations, s.

    Returns
    -------
    float
        s.
    """
    return float(sum((Decimal(repr(float(v))) for v in values), Decimal(0)))


@lru_cache(maxsize=8)
def _arm(params: ArmParams) -> Arm:
    # Building an Arm derives its CasADi graph; tasks with the same model share one.
    return Arm(params)


@dataclass(frozen=True)
class Task:
    """A cyclic pick-and-place task (seed 000, §3.2).

    Attributes
    ----------
    params : ArmParams
        The model.
    waypoints : tuple of Waypoint
        Visited in order; the cycle starts with the dwell at the first one.
    input_bound : tuple of float
        ``|u_j| ≤ input_bound[j]``, V or Nm.
    target_spectral_radius : float or None
        Upper bound on ρ in the robust design.
    uncertainty : Uncertainty or None
        The model error the robust design certifies against (``repetita.robust``).
    design : DesignOptions
    model : str
        How the model was given (preset name or file), for the resolved settings.
    """

    params: ArmParams
    waypoints: tuple[Waypoint, ...]
    input_bound: tuple[float, ...]
    target_spectral_radius: float | None = None
    uncertainty: Any = None
    design: DesignOptions = field(default_factory=DesignOptions)
    model: str = ""

    def __post_init__(self):
        n = self.params.n
        if len(self.waypoints) < 2:
            raise ValueError("a task needs at least two waypoints")
        for w in self.waypoints:
            if len(w.q) != n:
                raise ValueError(f"waypoint {w.name!r} has {len(w.q)} joint angles, the arm {n}")
            if w.dwell < 0 or w.move <= 0:
                raise ValueError(f"waypoint {w.name!r}: dwell must be >= 0 and move > 0")
        if len(self.input_bound) != n or min(self.input_bound) <= 0:
            raise ValueError(f"input_bound needs {n} positive values")

    @property
    def arm(self) -> Arm:
        """The arm model (shared between tasks with equal parameters)."""
        return _arm(self.params)

    def quintic_cycle(self, dt: float = 1e-3):
        """The quintic rest-to-rest cycle through the waypoints: the design's first start.

        Parameters
        ----------
        dt : float
            Sample spacing, s.

        Returns
        -------
        Cycle
            :func:`repetita.cycles.rest_to_rest` with the task's dwells and moves.
        """
        from repetita.cycles import rest_to_rest

        return rest_to_rest(
            self.arm,
            self.q,
            [w.dwell for w in self.waypoints],
            [w.move for w in self.waypoints],
            dt=dt,
        )

    @property
    def period(self) -> float:
        """Cycle time, s: all dwells and moves.

        Summed as the decimals the task gives (:func:`decimal_sum`), so that
        dwells and moves of 0.4 s and 0.8 s make a period of 3.2 s, not the
        binary sum 3.1999999999999997.
        """
        return decimal_sum([w.dwell for w in self.waypoints] + [w.move for w in self.waypoints])

    @property
    def q(self) -> np.ndarray:
        """Waypoint joint positions, shape (K, n), rad."""
        return np.array([w.q for w in self.waypoints], float)

    def segments(self) -> list[tuple[str, float, float, int, int]]:
        """The cycle in order: ``(kind, t0, duration, from_index, to_index)``.

        ``kind`` is ``"dwell"`` or ``"move"``; dwells of zero length are left out.
        """
        out, t0 = [], 0.0
        K = len(self.waypoints)
        for k, w in enumerate(self.waypoints):
            if w.dwell > 0:
                out.append(("dwell", t0, w.dwell, k, k))
            t0 = decimal_sum([t0, w.dwell])
            out.append(("move", t0, w.move, k, (k + 1) % K))
            t0 = decimal_sum([t0, w.move])
        return out

    def within_input_fraction(self) -> Task:
        """This task with the input bound the design keeps to: ``input_fraction · ū``.

        The returned task has ``input_fraction`` 1, so that it is not narrowed twice.
        """
        frac = float(self.design.input_fraction)
        if frac == 1.0:
            return self
        return dataclasses.replace(
            self,
            input_bound=tuple(frac * float(b) for b in self.input_bound),
            design=dataclasses.replace(self.design, input_fraction=1.0),
        )

    def design_limits(self):
        """The joint limits the designed motion keeps to, or None when the model has none.

        The model file's limits (:meth:`ChainParams.limits`) narrowed by
        ``design.limit_fraction``: speeds to that fraction of their limit, a two-sided
        position range about its middle to that fraction of its width (a one-sided
        limit stays).

        Returns
        -------
        tuple or None
            ``(S, lower, upper, speed)``: ``S`` shape (r, n), the others shape (r,),
            rad, rad/s (m, m/s on a prismatic joint), ±inf where there is none.
        """
        params = self.params
        if not hasattr(params, "limits"):
            return None
        S, lower, upper, speed = params.limits()
        frac = float(self.design.limit_fraction)
        with np.errstate(invalid="ignore"):
            cut = np.where(np.isfinite(upper - lower), 0.5 * (1.0 - frac) * (upper - lower), 0.0)
        return S, lower + cut, upper - cut, speed * frac

    def rest_intervals(self) -> tuple[tuple[float, float], ...]:
        """The dwell intervals ``(t0, t1)``, s."""
        return tuple((t0, t0 + d) for kind, t0, d, _, _ in self.segments() if kind == "dwell")

    def to_mapping(self) -> dict[str, Any]:
        """The resolved task in its TOML form (model written out in full)."""
        out: dict[str, Any] = {
            "model": params_to_mapping(self.params)
            if hasattr(self.params, "links")
            else self.model,
            "input_bound": list(self.input_bound),
            "waypoints": [
                {"name": w.name, "q": list(w.q), "dwell": w.dwell, "move": w.move}
                for w in self.waypoints
            ],
            "design": {
                "parametrization": self.design.parametrization,
                "objective": self.design.objective,
                "coefficients": self.design.coefficients,
                "pieces": self.design.pieces,
                "starts": self.design.starts,
                "seed": self.design.seed,
                "max_iter": self.design.max_iter,
                "steps_per_move": self.design.steps_per_move,
            },
        }
        if self.design.stop_spectral_radius is not None:
            out["design"]["stop_spectral_radius"] = self.design.stop_spectral_radius
        for name in ("input_fraction", "limit_fraction"):
            if getattr(self.design, name) != 1.0:
                out["design"][name] = getattr(self.design, name)
        if self.target_spectral_radius is not None:
            out["target_spectral_radius"] = self.target_spectral_radius
        if self.uncertainty is not None:
            out["uncertainty"] = self.uncertainty.to_mapping()
        return out


def inverse_kinematics(params: ArmParams, xy, elbow: str) -> np.ndarray:
    """Joint positions of a 2-link arm that put the end effector at ``xy``.

    Parameters
    ----------
    params : ArmParams
        A 2-link arm; its ``angles`` convention decides whether ``q2`` is absolute.
    xy : array_like, shape (2,)
        End-effector position, m, in the base frame.
    elbow : {"positive", "negative"}
        Sign of the angle of link 2 relative to link 1 (the two solutions).

    Returns
    -------
    ndarray, shape (2,)
        ``q``, rad.

    Raises
    ------
    InputError
        For an arm that is not 2-link, an unknown elbow, or an unreachable point.
    """
    if params.n != 2:
        raise InputError(f"Cartesian waypoints need a 2-link arm; this one has {params.n} links")
    if elbow not in ELBOWS:
        raise InputError(f"elbow must be one of {', '.join(ELBOWS)}, not {elbow!r}")
    x, y = (float(v) for v in xy)
    l1, l2 = params.links[0].length, params.links[1].length
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        reach = f"{abs(l1 - l2):.3g} m to {l1 + l2:.3g} m"
        raise InputError(f"point ({x:g}, {y:g}) m is out of reach (distance from the base {reach})")
    rel = math.acos(c2) * (1.0 if elbow == "positive" else -1.0)
    q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(rel), l1 + l2 * math.cos(rel))
    q2 = q1 + rel if params.angles == "absolute" else rel
    return np.array([q1, q2])


def _vector(value, n: int, where: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != n:
        raise InputError(f"{where}: expected a list of {n} numbers, got {value!r}")
    return tuple(require_finite(v, f"{where}[{i + 1}]") for i, v in enumerate(value))


def _waypoint(item, k: int, params: ArmParams, where: str, previous=None) -> Waypoint:
    w = f"{where}: waypoints[{k}]"
    if not isinstance(item, Mapping):
        raise InputError(f"{w}: must be a table")
    check_keys(item, {"name", "q", "xy", "xyz", "near", "elbow", "dwell", "move"}, w)
    name = str(item.get("name", f"waypoint {k}"))
    if sum(key in item for key in ("q", "xy", "xyz")) != 1:
        raise InputError(f"{w}: give exactly one of 'q' (rad), 'xy' or 'xyz' (m)")
    if "elbow" in item and "xy" not in item:
        raise InputError(f"{w}: 'elbow' only applies to Cartesian 'xy' waypoints")
    if "near" in item and "xyz" not in item:
        raise InputError(f"{w}: 'near' only applies to Cartesian 'xyz' waypoints")
    if "q" in item:
        q = _vector(item["q"], params.n, f"{w}.q")
    elif "xyz" in item:
        q = _spatial_waypoint(item, params, w, name, previous)
    else:
        if hasattr(params, "joints"):
            raise InputError(
                f"{w}: 'xy' is for planar 2-link models; give a chain's tip as 'xyz' (m)"
            )
        if "elbow" not in item:
            raise InputError(f"{w}: a Cartesian waypoint needs 'elbow' ({' or '.join(ELBOWS)})")
        xy = _vector(item["xy"], 2, f"{w}.xy")
        q = tuple(float(v) for v in inverse_kinematics(params, xy, item["elbow"]))
    for key in ("dwell", "move"):
        if key not in item:
            raise InputError(f"{w}: key '{key}' is missing")
    dwell = require_finite(item["dwell"], f"{w}.dwell")
    move = require_finite(item["move"], f"{w}.move")
    if dwell < 0:
        raise InputError(f"{w}.dwell: must be >= 0 s, got {dwell:g}")
    if move <= 0:
        raise InputError(f"{w}.move: must be > 0 s, got {move:g}")
    return Waypoint(name, q, dwell, move)


def _spatial_waypoint(item, params, w: str, name: str, previous) -> tuple[float, ...]:
    """Joint values of an ``xyz`` tip point of a chain, within its joint limits.

    The posture nearest ``near`` (rad), else the previous waypoint's, else the
    middle of the limits (:func:`repetita.models.ik.inverse_kinematics`).
    """
    from repetita.models.ik import inverse_kinematics as chain_ik

    if not hasattr(params, "joints"):
        raise InputError(
            f"{w}: 'xyz' waypoints need a spatial chain (a URDF, MJCF or overlay model)"
        )
    point = _vector(item["xyz"], 3, f"{w}.xyz")
    ref = _vector(item["near"], params.n, f"{w}.near") if "near" in item else previous
    q = chain_ik(_arm(params), point, ref, where=f"{w} ({name!r}): point")
    return tuple(float(v) for v in q)


def _design_options(data, where: str) -> DesignOptions:
    if not isinstance(data, Mapping):
        raise InputError(f"{where}: [design] must be a table")
    names = {
        "parametrization",
        "objective",
        "coefficients",
        "pieces",
        "starts",
        "seed",
        "max_iter",
        "steps_per_move",
        "stop_spectral_radius",
        "input_fraction",
        "limit_fraction",
    }
    check_keys(data, names, f"{where}: design")
    try:
        return DesignOptions(**dict(data))
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise InputError(f"{where}: design: {exc}") from None


def task_from_mapping(
    data: Mapping[str, Any], where: str = "task", base_dir: str | os.PathLike | None = None
) -> Task:
    """Build a :class:`Task` from its TOML form (see the module docstring).

    Parameters
    ----------
    data : mapping
    where : str
        Name for error messages (the file).
    base_dir : path-like, optional
        Folder that a relative model path is resolved against.
    """
    from repetita.models.loader import params_from_mapping

    allowed = {
        "model",
        "input_bound",
        "target_spectral_radius",
        "waypoints",
        "uncertainty",
        "payload",
    }
    check_keys(data, allowed | {"design"}, where)
    model = data.get("model", "scara")
    if isinstance(model, Mapping):
        params = params_from_mapping(model, where=f"{where}: model")
        model_label = str(model.get("name", "inline"))
    elif isinstance(model, str):
        spec = model
        is_file = model.lower().endswith((".toml", ".urdf", ".xml", ".mjcf"))
        if base_dir is not None and is_file and not Path(model).is_absolute():
            spec = str(Path(base_dir) / model)
        params = load_params(spec)
        model_label = model
        if not hasattr(params, "links"):
            # A spatial chain is written back as the file it came from (an
            # overlay or robot file), by absolute path: it has no inline form.
            model_label = str(Path(spec).resolve())
    else:
        raise InputError(f"{where}: model must be a preset name or a .toml path")
    n = params.n
    if "input_bound" not in data:
        raise InputError(f"{where}: key 'input_bound' is missing")
    bound = data["input_bound"]
    if isinstance(bound, list):
        bounds = _vector(bound, n, f"{where}.input_bound")
    else:
        bounds = (require_finite(bound, f"{where}.input_bound"),) * n
    if min(bounds) <= 0:
        raise InputError(f"{where}.input_bound: must be positive")
    items = data.get("waypoints")
    if not isinstance(items, list) or len(items) < 2:
        raise InputError(f"{where}: 'waypoints' must be an array of at least 2 tables")
    waypoints: list[Waypoint] = []
    for k, it in enumerate(items, start=1):
        prev = waypoints[-1].q if waypoints else None
        waypoints.append(_waypoint(it, k, params, where, prev))
    waypoints = tuple(waypoints)
    target = data.get("target_spectral_radius")
    if target is not None:
        target = require_finite(target, f"{where}.target_spectral_radius")
        if not 0 < target < 1:
            raise InputError(f"{where}.target_spectral_radius: must lie in (0, 1), got {target:g}")
    uncertainty = None
    if "uncertainty" in data:
        from repetita.robust.uncertainty import uncertainty_from_mapping

        uncertainty = uncertainty_from_mapping(data["uncertainty"], where=f"{where}: uncertainty")
        uncertainty.check(2 * n, n, where=f"{where}: uncertainty")
    if "payload" in data:
        uncertainty = _with_payload(uncertainty, data["payload"], f"{where} [payload]")
    design = _design_options(data.get("design", {}), where)
    if (
        design.objective == "robust"
        and uncertainty is not None
        and uncertainty.payload
        and not uncertainty.parameters
    ):
        raise InputError(
            f"{where}: the robust design needs stiffness parameters next to the "
            "[payload] (its stand-in starts from them)"
        )
    try:
        return Task(params, waypoints, bounds, target, uncertainty, design, model_label)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None


def _with_payload(uncertainty, table, where):
    """The task's uncertainty with the ``[payload]`` table's mass bounds added."""
    import dataclasses

    from repetita.robust.uncertainty import Uncertainty, payload_uncertainty_from_mapping

    if uncertainty is not None and uncertainty.payload is not None:
        raise InputError(f"{where}: give the payload once, not also under [uncertainty]")
    payload = payload_uncertainty_from_mapping(table, where)
    if uncertainty is None:
        return Uncertainty((), payload)
    return dataclasses.replace(uncertainty, payload=payload)


def load_task(path: str | os.PathLike | None = None) -> Task:
    """Read a task TOML file; ``None`` gives the built-in seed task (:func:`default_task`).

    Parameters
    ----------
    path : str or path-like, optional
        The task file (module docstring); a relative model path in it is
        read relative to the file's folder.

    Returns
    -------
    Task

    Raises
    ------
    InputError
        On a missing file, an unknown key or invalid values.
    """
    if path is None:
        return default_task()
    path = Path(path)
    return task_from_mapping(load_toml(path), where=str(path), base_dir=path.parent)


def default_task() -> Task:
    """The pick-and-place task of seed 000, §3.2–3.3 (``repetita/data/seed_task.toml``)."""
    import tomllib

    text = resources.files("repetita").joinpath("data", "seed_task.toml").read_text("utf-8")
    return task_from_mapping(tomllib.loads(text), where="seed_task.toml")
