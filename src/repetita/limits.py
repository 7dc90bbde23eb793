"""The one table of limits on every size a user can set.

A size typed by a user (cycles, trials, segments, samples, starts, jobs ...)
turns into memory and time. Past some value the run cannot finish on any
machine this toolkit targets, and it used to find out after minutes, or
when the kernel killed it. Each size is checked against :data:`LIMITS`
before any work starts, by the command line and by a sweep file alike, with
a one-line message that names the option, the limit and its measured cost.

``docs/cli.md`` and the README print this table; a test checks that they
agree with it. Standard library only, so that the command line can check
its options before importing any numerics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from repetita.errors import InputError

__all__ = ["LIMITS", "Limit", "check", "check_count", "check_options", "limits_table"]


@dataclass(frozen=True)
class Limit:
    """The accepted range of one user-settable size.

    Attributes
    ----------
    name : str
        The size, as spelled in a sweep's ``[options]`` or a file's key
        (the command line's ``--name`` with ``-`` for ``_``).
    largest : float
        The largest accepted value.
    smallest : float
        The smallest accepted value.
    cost : str
        What the largest value costs, measured, or why it is the limit.
    integer : bool
        The size is a count.
    """

    name: str
    largest: float
    smallest: float
    cost: str
    integer: bool = True


#: Every limit, by name. The costs were measured on a 2-core machine.
LIMITS: dict[str, Limit] = {
    lim.name: lim
    for lim in (
        Limit("cycles", 10_000, 1, "learning cycles, each kept in memory, about 130 kB"),
        Limit("open_loop_cycles", 10_000, 1, "as cycles"),
        Limit("trials", 10_000, 1, "ILC trials, each kept in memory"),
        Limit("segments", 100, 1, "LMI segments: 96 took 34 s and 1 GB, growing as n^2"),
        Limit("n_random", 100_000, 0, "random robustness checks, about 1 ms each"),
        Limit("random", 100_000, 0, "as n_random"),
        Limit("montecarlo", 100_000, 0, "Monte Carlo plants, about 14 ms each: 25 min"),
        Limit("n_samples", 100_000, 1, "as montecarlo"),
        Limit(
            "samples",
            10_000_000,
            1,
            "time steps of one run, period / step x substeps x cycles: "
            "1.9 million took 27 s and 0.4 GB",
        ),
        Limit(
            "recovery",
            400,
            0,
            "open-loop cycles of the recovery search: the 400th power of a monodromy "
            "with rho = 0.17 is below the smallest normal float, and the radius would print as inf",
        ),
        Limit("grid_steps", 20_000, 1, "steps per period of an analysis, a matrix each"),
        Limit("substeps", 1_000, 1, "integration substeps per sample of a plant"),
        Limit("coefficients", 50, 1, "shape coefficients per joint and move of a design"),
        Limit("pieces", 2_000, 1, "linear input pieces of a design (seed: 20)"),
        Limit(
            "steps_per_move",
            1_000,
            1,
            "integration steps per move of a design: the NLP's graph and each IPOPT "
            "iteration grow linearly with it",
        ),
        Limit("starts", 1_000, 1, "design starts, one IPOPT run each, about 2 s"),
        Limit("max_iter", 100_000, 1, "IPOPT iterations of one run"),
        Limit("jobs", 1_000_000, 1, "sweep jobs, each expanded in memory, about 2 kB"),
        Limit(
            "basin_workers",
            64,
            1,
            "local processes of a basin search, one per direction at most; each rebuilds the arm",
        ),
    )
}


def check(name: str, value, where: str, option: str | None = None) -> None:
    """Refuse ``value`` of the size ``name`` outside :data:`LIMITS`.

    Parameters
    ----------
    name : str
        A key of :data:`LIMITS`.
    value : int or float
        The value given, or the size it implies (samples for a period).
    where : str
        The file or command named in the message (may be empty).
    option : str, optional
        The spelling the user typed (``"--cycles"``); default ``name``.

    Raises
    ------
    InputError
        For a value that is not a finite number, below the smallest or above
        the largest accepted value.
    """
    lim = LIMITS[name]
    label = f"{where}: {option or name}" if where else (option or name)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{label}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(f"{label}: expected a finite number, got {value!r}")
    if lim.integer and isinstance(value, float) and not value.is_integer():
        raise InputError(f"{label}: expected a whole number, got {value!r}")
    if value < lim.smallest:
        raise InputError(f"{label}: {value:g} is below the smallest accepted {lim.smallest:g}")
    if value > lim.largest:
        raise InputError(f"{label}: {value:g} is over the limit of {lim.largest:g} ({lim.cost})")


def check_count(name: str, value: float, where: str, what: str) -> None:
    """Refuse an implied size (samples of a period, jobs of a grid) over its limit.

    Parameters
    ----------
    name : str
        A key of :data:`LIMITS`.
    value : float
        The implied size, for example ``period / dt``.
    where : str
        What implies it, for the message (``"cycle.csv: period 1e+06 s at dt 0.001 s"``).
    what : str
        The unit of ``value`` (``"samples"``).

    Raises
    ------
    InputError
        When ``value`` is over the limit, or not finite.
    """
    lim = LIMITS[name]
    if not math.isfinite(value) or value > lim.largest:
        raise InputError(
            f"{where}: {value:.3g} {what} is over the limit of {lim.largest:g} ({lim.cost})"
        )


def check_options(options, where: str) -> None:
    """Check each size among a job's ``options`` (a sweep's ``[options]``) against the table.

    Parameters
    ----------
    options : mapping
        Option name -> value; names not in :data:`LIMITS` are left alone.
    where : str
        The file and job, for the message.

    Raises
    ------
    InputError
        For the first size out of its range.
    """
    for name, value in options.items():
        if name in LIMITS:
            check(name, value, where, f"options.{name}")


def limits_table() -> str:
    """The table as Markdown rows, as ``docs/cli.md`` prints it.

    Returns
    -------
    str
        ``| name | smallest | largest | cost |`` lines, one per limit.
    """
    rows = ["| size | smallest | largest | why |", "|---|---|---|---|"]
    rows += [
        f"| `{lim.name}` | {lim.smallest:,g} | {lim.largest:,g} | {lim.cost} |"
        for lim in LIMITS.values()
    ]
    return "\n".join(rows)
