"""The sweep file: a base, a job kind, and the parameters to vary.

A SWEEP.toml looks like::

    kind = "design"                  # design | certify | montecarlo | learn-rc | learn-ilc
    base = "seed"                    # "seed", a task .toml or a cycle .csv (relative to this file)
    model = "scara"                  # the model of a cycle CSV (default scara)
    cycle = "quintic"                # with a task base and a kind that takes a cycle:
                                     # "quintic" rest-to-rest moves or the "designed" cycle
    max_jobs = 10000                 # more jobs than this need --yes

    [options]                        # fixed keyword arguments of the job kind
    segments = 6

    [vary]                           # a grid: every combination of the lists
    "waypoints.pick.q" = [[0.4, 0.1], [0.5, 0.0]]
    "input_bound" = [4.0, 5.0]
    "design.seed" = { from = 0, to = 3, step = 1 }     # a range, ends included
    "options.eps" = { from = 0.0, to = 0.2, num = 5 }  # or num evenly spaced values

    [[cases]]                        # explicit cases, each a table of keys (times the grid)
    "waypoints.place.q" = [-0.2, -1.2]

    [random]                         # random samples (times the grid and the cases)
    n = 8
    seed = 0
    [random.vary]
    "plant.extra_stiffness" = { uniform = [[0.0, 0.0], [0.3, 1.0]] }
    "options.law" = { choice = ["seed", "model"] }

A key is a dotted path into the base: ``waypoints.<name>.<field>`` finds the
waypoint by its name, ``plant.<field>`` goes into the plant settings of
``learn-rc`` (the ``[plant]`` table of the sweep file is its start),
``uncertainty.parameters`` replaces the uncertainty of a cycle base (its
``[uncertainty]`` table). An option of the job kind is ``options.<name>`` or
just ``<name>``. Unknown keys, empty lists and grids larger than ``max_jobs``
are errors before any job starts.

This module is numpy-free: a sweep file is checked before anything heavy loads.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import random
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from repetita.errors import InputError

__all__ = [
    "KINDS",
    "KIND_OPTIONS",
    "Job",
    "SweepSpec",
    "apply_path",
    "expand_values",
    "load_sweep",
    "sweep_from_mapping",
]

#: Job kinds and the options each accepts (keyword arguments of its library call).
KIND_OPTIONS: dict[str, frozenset[str]] = {
    "design": frozenset({"plots"}),
    "certify": frozenset(
        {"method", "tol", "segments", "eps_max", "n_random", "seed", "max_step", "audit", "plots"}
    ),
    "montecarlo": frozenset(
        {
            "eps",
            "n_samples",
            "seed",
            "cycles",
            "tol",
            "friction",
            "friction_velocity",
            "knock_q",
            "knock_qd",
            "sampling",
            "dt",
            "substeps",
            "certify",
            "plots",
        }
    ),
    "learn-rc": frozenset({"law", "cycles", "open_loop_cycles", "gain_scale", "plots"}),
    "learn-ilc": frozenset(
        {"example", "method", "trials", "q0", "avoidance", "avoidance_gain", "rotation", "plots"}
    ),
    # Jobs that do nothing but return their inputs: the scheduling overhead.
    "noop": frozenset({"value", "sleep"}),
}
KINDS = tuple(KIND_OPTIONS)
CYCLE_SOURCES = ("quintic", "designed")
_TOP_KEYS = {
    "kind",
    "base",
    "model",
    "cycle",
    "max_jobs",
    "options",
    "vary",
    "cases",
    "random",
    "plant",
    "uncertainty",
}
#: Default limit on the number of jobs without ``--yes``.
MAX_JOBS = 10_000


@dataclass(frozen=True)
class Job:
    """One job of a sweep: everything a worker needs, with no file to read.

    Attributes
    ----------
    kind : str
    index : int
        Position in the sweep's expansion (0-based).
    key : str
        Content hash of the inputs (16 hex digits): equal inputs, equal key.
    inputs : dict
        The varied keys and their values for this job.
    base : dict
        ``{"type": "seed" | "task" | "cycle", "text": file content, "name": ..., "model": ...}``.
    task : dict or None
        The task mapping with the overrides applied (task bases).
    plant : dict
        Plant settings (``learn-rc``).
    uncertainty : dict or None
        Uncertainty mapping of a cycle base.
    options : dict
        Keyword arguments of the job kind.
    cycle : str
        ``"quintic"`` or ``"designed"``: the cycle of a task base.
    """

    kind: str
    index: int
    key: str
    inputs: dict
    base: dict
    task: dict | None
    plant: dict = field(default_factory=dict)
    uncertainty: dict | None = None
    options: dict = field(default_factory=dict)
    cycle: str = "quintic"


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file (see the module docstring).

    Attributes
    ----------
    kind : str
    base : dict
        As in :attr:`Job.base`.
    task : dict or None
        The base task mapping (task bases).
    plant, uncertainty, options : dict
        The sweep file's tables.
    cycle : str
    grid : dict of str to list
        Every combination of these values.
    cases : list of dict
    random : dict
        ``{"n", "seed", "vary"}`` or empty.
    max_jobs : int
    where : str
        The file, for messages.
    """

    kind: str
    base: dict
    task: dict | None
    plant: dict
    uncertainty: dict | None
    options: dict
    cycle: str
    grid: dict
    cases: list
    random: dict
    max_jobs: int = MAX_JOBS
    where: str = "sweep"

    @property
    def key(self) -> str:
        """Content hash of the specification (16 hex digits): what every row of it carries.

        Two sweep files that expand to the same jobs from the same base have the
        same key, whatever their layout or file name; changing any value changes it.
        """
        content = {
            "kind": self.kind,
            "base": {k: v for k, v in self.base.items() if k != "name"},
            "task": self.task,
            "plant": self.plant,
            "uncertainty": self.uncertainty,
            "options": self.options,
            "cycle": self.cycle,
            "grid": {k: list(v) for k, v in self.grid.items()},
            "cases": self.cases,
            "random": self.random,
        }
        text = json.dumps(content, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def n_jobs(self) -> int:
        """Number of jobs, without expanding them."""
        n = math.prod(len(v) for v in self.grid.values()) if self.grid else 1
        n *= len(self.cases) or 1
        n *= self.random.get("n", 1) if self.random else 1
        return n

    def settings(self) -> list[dict]:
        """The varied keys of every job, in order (grid fastest, then cases, then draws)."""
        names = list(self.grid)
        grid = [dict(zip(names, combo)) for combo in itertools.product(*self.grid.values())]
        draws = [{}]
        if self.random:
            rng = random.Random(self.random["seed"])
            draws = [
                {k: _draw(rng, rule) for k, rule in self.random["vary"].items()}
                for _ in range(self.random["n"])
            ]
        return [
            {**case, **draw, **g} for draw in draws for case in (self.cases or [{}]) for g in grid
        ]

    def jobs(self) -> list[Job]:
        """Every job with its resolved inputs and content key.

        Raises
        ------
        InputError
            For a key that does not name anything in the base or the options.
        """
        return [self._job(i, s) for i, s in enumerate(self.settings())]

    def _job(self, index: int, setting: dict) -> Job:
        task = copy.deepcopy(self.task)
        plant = copy.deepcopy(self.plant)
        unc = copy.deepcopy(self.uncertainty)
        options = dict(self.options)
        allowed = KIND_OPTIONS[self.kind]
        for key, value in setting.items():
            name = key.removeprefix("options.")
            head = key.split(".", 1)[0]
            if key.startswith("options.") or (name in allowed and "." not in key):
                if name not in allowed:
                    raise InputError(
                        f"{self.where}: '{key}': {self.kind} has no option '{name}' "
                        f"(known: {', '.join(sorted(allowed))})"
                    )
                options[name] = value
            elif head == "plant" and self.kind == "learn-rc":
                apply_path(plant, key.split(".")[1:], value, f"{self.where}: '{key}'")
            elif head == "uncertainty" and task is None and self.kind in ("certify", "montecarlo"):
                unc = {} if unc is None else unc
                apply_path(unc, key.split(".")[1:], value, f"{self.where}: '{key}'")
            elif task is not None and self.kind != "learn-ilc":
                apply_path(task, key.split("."), value, f"{self.where}: '{key}'")
            else:
                raise InputError(
                    f"{self.where}: '{key}' is neither an option of {self.kind} nor a key of "
                    f"its base ({self.base['type']})"
                )
        content = {
            "kind": self.kind,
            "base": {k: v for k, v in self.base.items() if k != "name"},
            "task": task,
            "plant": plant,
            "uncertainty": unc,
            "options": options,
            "cycle": self.cycle,
        }
        text = json.dumps(content, sort_keys=True, separators=(",", ":"), default=str)
        key = hashlib.sha256(text.encode()).hexdigest()[:16]
        return Job(self.kind, index, key, setting, self.base, task, plant, unc, options, self.cycle)


def _draw(rng: random.Random, rule: dict):
    ((how, arg),) = rule.items()
    if how == "choice":
        return copy.deepcopy(rng.choice(arg))
    if how == "integers":
        return rng.randint(int(arg[0]), int(arg[1]))
    lo, hi = arg
    if isinstance(lo, list):
        return [rng.uniform(a, b) for a, b in zip(lo, hi)]
    return rng.uniform(lo, hi)


def expand_values(value, where: str) -> list:
    """The list of values of one grid key: a list, or a range table.

    Parameters
    ----------
    value : list or dict
        ``[v1, v2, ...]``, ``{from, to, step}`` (ends included) or ``{from, to, num}``.
    where : str
        The key, for messages.

    Returns
    -------
    sequence
        The list itself, or a lazy sequence for a range.

    Raises
    ------
    InputError
        For an empty list, a bad range or another type.
    """
    if isinstance(value, list):
        if not value:
            raise InputError(f"{where}: empty list, the grid would have no jobs")
        return value
    if not isinstance(value, Mapping):
        raise InputError(f"{where}: expected a list of values or a range table, got {value!r}")
    keys = set(value)
    if keys not in ({"from", "to", "step"}, {"from", "to", "num"}):
        raise InputError(f"{where}: a range is {{from, to, step}} or {{from, to, num}}")
    a, b = value["from"], value["to"]
    for v in (a, b, value.get("step", 1), value.get("num", 1)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise InputError(f"{where}: range bounds must be finite numbers")
    if "num" in value:
        num = value["num"]
        if not isinstance(num, int) or num < 1:
            raise InputError(f"{where}: num must be a positive integer, got {num!r}")
        return _Linear(a, 0 if num == 1 else (b - a) / (num - 1), num)
    step = value["step"]
    if step == 0 or (b - a) / step < 0:
        raise InputError(f"{where}: step {step!r} does not lead from {a!r} to {b!r}")
    # 1e-9: an end reached up to round-off (0.3 / 0.1 = 2.9999999999999996) is included.
    return _Linear(a, step, math.floor((b - a) / step + 1e-9) + 1)


class _Linear(Sequence):
    """``a + i·step`` for ``i < count``, without building the list: a grid is
    counted, and refused when too large, before any of it is expanded."""

    def __init__(self, a, step, count: int):
        self.a, self.step, self.count = a, step, count

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self.count))]
        if not -self.count <= i < self.count:
            raise IndexError(i)
        return self.a + (i % self.count) * self.step


def apply_path(doc: dict, path: list[str], value, where: str) -> None:
    """Set ``value`` at a dotted path in a TOML mapping, in place.

    A list of tables is entered by the ``name`` of an item or by a 1-based
    index; a missing table on the way is created, and the builder of the
    document (task, plant, uncertainty) rejects a name it does not know.

    Parameters
    ----------
    doc : dict
    path : list of str
    value : object
    where : str
        The key, for messages.
    """
    if not path or any(not p for p in path):
        raise InputError(f"{where}: not a dotted key")
    node = doc
    for i, part in enumerate(path[:-1]):
        if isinstance(node, list):
            node = _list_item(node, part, where)
            continue
        if not isinstance(node, dict):
            raise InputError(f"{where}: '{'.'.join(path[:i])}' is not a table")
        if part not in node:
            node[part] = {}
        node = node[part]
    last = path[-1]
    if isinstance(node, list):
        items = node
        idx = items.index(_list_item(items, last, where))
        items[idx] = copy.deepcopy(value)
    elif isinstance(node, dict):
        node[last] = copy.deepcopy(value)
    else:
        raise InputError(f"{where}: '{'.'.join(path[:-1])}' is not a table")


def _list_item(items: list, part: str, where: str):
    named = [it for it in items if isinstance(it, dict) and it.get("name") == part]
    if named:
        return named[0]
    if part.isdigit() and 1 <= int(part) <= len(items):
        return items[int(part) - 1]
    names = [str(it.get("name")) for it in items if isinstance(it, dict) and "name" in it]
    raise InputError(
        f"{where}: no item named '{part}'" + (f" (names: {', '.join(names)})" if names else "")
    )


def _base(data, where: str, folder: Path, kind: str):
    from importlib import resources

    spec = data.get("base", "seed")
    if not isinstance(spec, str):
        raise InputError(f"{where}: base must be 'seed' or a file name")
    model = data.get("model", "scara")
    if not isinstance(model, str):
        raise InputError(f"{where}: model must be a preset name or a model .toml")
    if kind == "learn-ilc":
        if spec != "seed":
            raise InputError(f"{where}: learn-ilc runs on the seed-002 arm; base must be 'seed'")
        return {"type": "seed", "name": "seed"}, None
    if spec == "seed":
        text = resources.files("repetita").joinpath("data", "seed_task.toml").read_text("utf-8")
        if kind == "learn-rc":
            # The single command's default cycle is the seed's quintic cycle.
            return {"type": "seed", "name": "seed"}, None
        return {"type": "task", "name": "seed", "text": text}, tomllib.loads(text)
    path = Path(spec)
    if not path.is_absolute():
        path = folder / path
    from repetita.io import read_input_text

    text = read_input_text(path)
    if path.suffix.lower() == ".csv":
        if model.endswith(".toml"):
            mpath = Path(model) if Path(model).is_absolute() else folder / model
            model = {"text": read_input_text(mpath)}
        return {"type": "cycle", "name": str(path), "text": text, "model": model}, None
    if path.suffix.lower() != ".toml":
        raise InputError(f"{where}: base {spec!r} must be 'seed', a task .toml or a cycle .csv")
    if kind == "learn-rc":
        raise InputError(f"{where}: learn-rc takes a cycle base ('seed' or a .csv)")
    try:
        task = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    m = task.get("model")
    if isinstance(m, str) and m.endswith(".toml"):
        # Inline a model file, so that a worker needs no file of the user's.
        mpath = Path(m) if Path(m).is_absolute() else path.parent / m
        task["model"] = tomllib.loads(read_input_text(mpath))
    return {"type": "task", "name": str(path), "text": text}, task


def _table(data, name: str, where: str) -> dict:
    value = data.get(name, {})
    if not isinstance(value, Mapping):
        raise InputError(f"{where}: [{name}] must be a table")
    return dict(value)


def _random(data, where: str) -> dict:
    if "random" not in data:
        return {}
    r = _table(data, "random", where)
    unknown = set(r) - {"n", "seed", "vary"}
    if unknown:
        raise InputError(
            f"{where}: random: unknown key '{sorted(unknown)[0]}' (known: n, seed, vary)"
        )
    n, seed = r.get("n"), r.get("seed", 0)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"{where}: random.n must be a positive integer, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise InputError(f"{where}: random.seed must be an integer, got {seed!r}")
    vary = r.get("vary")
    if not isinstance(vary, Mapping) or not vary:
        raise InputError(f"{where}: random.vary must be a table of at least one key")
    for key, rule in vary.items():
        w = f"{where}: random.vary '{key}'"
        if not isinstance(rule, Mapping) or len(rule) != 1:
            raise InputError(
                f"{w}: expected {{uniform = [lo, hi]}}, {{integers = [lo, hi]}} "
                "or {choice = [...]}"
            )
        ((how, arg),) = rule.items()
        if how not in ("uniform", "integers", "choice"):
            raise InputError(f"{w}: unknown rule '{how}' (known: uniform, integers, choice)")
        if not isinstance(arg, list) or not arg or (how != "choice" and len(arg) != 2):
            raise InputError(
                f"{w}: {how} needs " + ("a non-empty list" if how == "choice" else "[lo, hi]")
            )
    return {"n": n, "seed": seed, "vary": dict(vary)}


def sweep_from_mapping(
    data: Mapping[str, Any], where: str = "sweep", folder: str | os.PathLike = "."
) -> SweepSpec:
    """Parse a sweep mapping (module docstring); relative files are read from ``folder``.

    Parameters
    ----------
    data : mapping
    where : str
        Name for messages (the file).
    folder : path-like
        Folder that ``base`` and ``model`` files are relative to.

    Returns
    -------
    SweepSpec

    Raises
    ------
    InputError
        For an unknown key, an unknown kind, an empty grid or an unreadable base.
    """
    from repetita.config import check_keys

    check_keys(data, _TOP_KEYS, where)
    kind = data.get("kind")
    if kind not in KINDS:
        raise InputError(f"{where}: kind must be one of {', '.join(KINDS)}, got {kind!r}")
    cycle = data.get("cycle", "quintic")
    if cycle not in CYCLE_SOURCES:
        raise InputError(f"{where}: cycle must be one of {', '.join(CYCLE_SOURCES)}, got {cycle!r}")
    max_jobs = data.get("max_jobs", MAX_JOBS)
    if isinstance(max_jobs, bool) or not isinstance(max_jobs, int) or max_jobs < 1:
        raise InputError(f"{where}: max_jobs must be a positive integer, got {max_jobs!r}")
    base, task = (
        ({"type": "none", "name": "none"}, None)
        if kind == "noop"
        else _base(data, where, Path(folder), kind)
    )
    options = _table(data, "options", where)
    allowed = KIND_OPTIONS[kind]
    for name in options:
        if name not in allowed:
            raise InputError(
                f"{where}: options: {kind} has no option '{name}' "
                f"(known: {', '.join(sorted(allowed))})"
            )
    if "plant" in data and kind != "learn-rc":
        raise InputError(f"{where}: [plant] applies to learn-rc only")
    if "uncertainty" in data and (task is not None or kind not in ("certify", "montecarlo")):
        raise InputError(
            f"{where}: [uncertainty] applies to certify or montecarlo on a cycle base; "
            "a task has its own"
        )
    grid = {}
    if "vary" in data:
        vary = _table(data, "vary", where)
        if not vary:
            raise InputError(f"{where}: [vary] is empty, the grid would have no jobs")
        grid = {k: expand_values(v, f"{where}: vary '{k}'") for k, v in vary.items()}
    cases = data.get("cases", [])
    if not isinstance(cases, list) or not all(isinstance(c, Mapping) for c in cases):
        raise InputError(f"{where}: cases must be an array of tables ([[cases]])")
    if "cases" in data and not cases:
        raise InputError(f"{where}: cases is empty, the sweep would have no jobs")
    uncertainty = _table(data, "uncertainty", where) if "uncertainty" in data else None
    return SweepSpec(
        kind=kind,
        base=base,
        task=task,
        plant=_table(data, "plant", where),
        uncertainty=uncertainty,
        options=options,
        cycle=cycle,
        grid=grid,
        cases=[dict(c) for c in cases],
        random=_random(data, where),
        max_jobs=max_jobs,
        where=where,
    )


def load_sweep(path: str | os.PathLike) -> SweepSpec:
    """Read and check a SWEEP.toml (module docstring).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    SweepSpec

    Raises
    ------
    InputError
        For a missing or invalid file.
    """
    from repetita.config import load_toml

    path = Path(path)
    return sweep_from_mapping(load_toml(path), where=str(path), folder=path.parent)
