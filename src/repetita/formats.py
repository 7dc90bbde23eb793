"""File formats: cycle CSV files and periodic linear systems in .npz files.

Cycle CSV (DESIGN.md): a header row, then one row per sample over one period,
``t`` from 0 up to (not including) the period::

    # period = 3.2
    t,q1,q2,qd1,qd2,qdd1,qdd2,u1,u2
    0.000,0.4,0.1,0,0,0,0,0.18,0

Columns ``t,q1..qn`` are a joint trajectory (``qd…``, ``qdd…`` and ``u…`` are
optional). Columns ``t,u1..um`` alone are a periodic input whose orbit is
found by shooting. The period comes from the ``# period = T`` line or from the
caller (``--period``).

System .npz: ``t`` (N,) from 0, ``A`` (N, n, n), ``period``; optionally
``Delta`` (m, n, n) or (m, N, n, n) and ``bounds`` (m,) for robustness.
"""

from __future__ import annotations

import csv
import io as _io
import os
import re
from pathlib import Path

import numpy as np

from repetita.cycles import (
    Cycle,
    PeriodicInput,
    check_samples,
    find_periodic_orbit,
    joint_trajectory,
)
from repetita.errors import ConvergenceError, InputError
from repetita.floquet import PeriodicSystem
from repetita.io import atomic_write_text, csv_number, read_input_text
from repetita.models.arm import Arm

__all__ = ["load_system_npz", "read_cycle_csv", "read_cycle_table", "write_cycle_csv"]

_PERIOD_RE = re.compile(r"^#\s*period\s*=\s*([^\s#]+)")


def read_cycle_table(path: str | os.PathLike) -> tuple[list[str], np.ndarray, float | None]:
    """Read the header, the numeric rows and the ``# period`` comment of a cycle CSV.

    Parameters
    ----------
    path : str or path-like
        The CSV file (see the module docstring).

    Returns
    -------
    header : list of str
        Column names.
    data : ndarray, shape (N, len(header))
        The numeric rows.
    period : float or None
        From the ``# period = T`` line (s), None without one.
    """
    path = Path(path)
    text = read_input_text(path)
    period = None
    lines = []
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            m = _PERIOD_RE.match(stripped)
            if m:
                try:
                    period = float(m.group(1))
                except ValueError:
                    raise InputError(f"{path}: bad period line '{stripped}'") from None
            continue
        lines.append(line)
    if not lines:
        raise InputError(f"{path}: no header row")
    rows = list(csv.reader(lines))
    header = [h.strip() for h in rows[0]]
    if not rows[1:]:
        raise InputError(f"{path}: no data rows")
    data = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"{path}: row {i} has {len(row)} fields, the header has {len(header)}")
        for j, cell in enumerate(row):
            try:
                data[i - 2, j] = float(cell)
            except ValueError:
                raise InputError(
                    f"{path}: row {i}, column '{header[j]}': not a number: {cell!r}"
                ) from None
    return header, data, period


def _columns(header, prefix, count, path, required):
    names = [f"{prefix}{j}" for j in range(1, count + 1)]
    present = [n in header for n in names]
    if not any(present):
        if required:
            raise InputError(f"{path}: column '{names[0]}' is missing")
        return None
    if not all(present):
        missing = names[present.index(False)]
        raise InputError(f"{path}: column '{missing}' is missing")
    return [header.index(n) for n in names]


def read_cycle_csv(path: str | os.PathLike, arm: Arm, period: float | None = None) -> Cycle:
    """Read a cycle CSV for ``arm`` (see the module docstring).

    A file with only ``t,u…`` columns is a periodic input; its periodic orbit
    is found by shooting. ``period`` overrides the file's ``# period`` line.

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    arm : Arm
        The model the columns refer to (``n`` joints, ``m`` inputs).
    period : float, optional
        Period, s; default the file's ``# period`` line.

    Returns
    -------
    Cycle
        ``kind="trajectory"`` from ``q`` columns (missing ``qd``/``qdd`` are
        differentiated), or ``kind="input"`` from the periodic orbit of ``u``.

    Raises
    ------
    InputError
        A missing column, time that does not increase, a cycle that is not
        periodic, NaN, an unknown column, or no period.
    """
    header, data, file_period = read_cycle_table(path)
    where = str(path)
    if "t" not in header:
        raise InputError(f"{where}: column 't' is missing")
    n, m = arm.n, arm.m
    known = {"t"} | {f"{p}{j}" for p in ("q", "qd", "qdd") for j in range(1, n + 1)}
    known |= {f"u{j}" for j in range(1, m + 1)}
    for name in header:
        if name not in known:
            raise InputError(f"{where}: unknown column '{name}' for a {n}-joint model")
    t = data[:, header.index("t")]
    qi = _columns(header, "q", n, where, required=False)
    ui = _columns(header, "u", m, where, required=qi is None)
    period = file_period if period is None else period
    if period is None:
        raise InputError(f"{where}: no period: add a '# period = T' line or pass --period")
    if qi is None:
        try:
            inp = PeriodicInput(t, data[:, ui], period)
        except InputError as exc:
            raise InputError(f"{where}: {str(exc).removeprefix('input: ')}") from None
        try:
            return find_periodic_orbit(arm, inp)
        except ConvergenceError as exc:
            raise InputError(f"{where}: {exc}") from None
    qdi = _columns(header, "qd", n, where, required=False)
    qddi = _columns(header, "qdd", n, where, required=False)
    if qddi is not None and qdi is None:
        raise InputError(f"{where}: column 'qd1' is missing (qdd columns need qd columns)")
    return joint_trajectory(
        arm,
        t,
        data[:, qi],
        None if qdi is None else data[:, qdi],
        None if qddi is None else data[:, qddi],
        period=period,
        u=None if ui is None else data[:, ui],
        where=where,
    )


def write_cycle_csv(path: str | os.PathLike, cycle: Cycle, *, input_only: bool = False) -> Path:
    """Write a cycle as CSV (``t, q, qd, qdd, u``, or ``t, u`` with ``input_only``), atomically.

    Parameters
    ----------
    path : str or path-like
        Final location.
    cycle : Cycle
        Written with a ``# period = T`` line, full float precision.
    input_only : bool
        Write only ``t`` and ``u``: a periodic input, read back by shooting.

    Returns
    -------
    Path
        The final path.
    """
    n, m = cycle.n, cycle.u.shape[1]
    if input_only:
        header = ["t"] + [f"u{j}" for j in range(1, m + 1)]
        table = np.column_stack([cycle.t, cycle.u])
    else:
        header = ["t"]
        for p in ("q", "qd", "qdd"):
            header += [f"{p}{j}" for j in range(1, n + 1)]
        header += [f"u{j}" for j in range(1, m + 1)]
        table = np.column_stack([cycle.t, cycle.q, cycle.qd, cycle.qdd, cycle.u])
    buf = _io.StringIO()
    buf.write(f"# period = {csv_number(cycle.period)}\n")
    buf.write(",".join(header) + "\n")
    for row in table:
        buf.write(",".join(csv_number(v) for v in row) + "\n")
    return atomic_write_text(path, buf.getvalue())


def load_system_npz(path: str | os.PathLike) -> tuple[PeriodicSystem, dict[str, np.ndarray]]:
    """Read a periodic linear system from .npz.

    Parameters
    ----------
    path : str or path-like
        A file with ``t`` (N,) s, ``A`` (N, n, n) 1/s and ``period`` s, and
        optionally ``Delta`` (m, n, n) and ``bounds`` (m,).

    Returns
    -------
    system : PeriodicSystem
        ``A(t)`` linearly interpolated between samples, wrapping around.
    arrays : dict
        Every array of the file as read (``t``, ``A``, ``period`` and, when
        present, ``Delta`` and ``bounds``), for callers that need the samples.
    """
    where = str(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: np.asarray(npz[k]) for k in npz.files}
    except FileNotFoundError:
        raise InputError(f"{where}: file not found") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"{where}: not a readable .npz file ({exc})") from None
    for key in ("t", "A", "period"):
        if key not in arrays:
            raise InputError(f"{where}: key '{key}' is missing")
    known = {"t", "A", "period", "Delta", "bounds"}
    for key in arrays:
        if key not in known:
            raise InputError(f"{where}: unknown key '{key}' (known: {', '.join(sorted(known))})")
    t = arrays["t"].astype(float)
    A = arrays["A"].astype(float)
    try:
        period = float(arrays["period"])
    except (TypeError, ValueError):
        raise InputError(f"{where}: 'period' must be a number") from None
    if A.ndim != 3 or A.shape[1] != A.shape[2] or A.shape[0] != t.shape[0]:
        raise InputError(
            f"{where}: 'A' must have shape (N, n, n) with N = len(t) = {len(t)}, got {A.shape}"
        )
    check_samples(t, period, {"A": A}, where)
    return PeriodicSystem.from_samples(t, A, period), arrays
