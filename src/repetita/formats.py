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

import io as _io
import math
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
from repetita.io import (
    VALUE_BOUND,
    atomic_write_text,
    csv_cell,
    csv_lines,
    csv_number,
    read_input_text,
)
from repetita.models.arm import Arm

__all__ = ["load_system_npz", "read_cycle_csv", "read_cycle_table", "write_cycle_csv"]

#: Largest RK4 step of the orbit of an input-only cycle, s (find_periodic_orbit's default).
ORBIT_STEP = 1e-3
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
    header, data, period, _ = _read_table(path)
    return header, data, period


def _read_table(path) -> tuple[list[str], np.ndarray, float | None, np.ndarray]:
    """:func:`read_cycle_table`, plus the file's line number of every data row."""
    path = Path(path)
    rows, comments = csv_lines(read_input_text(path), str(path))
    period = None
    first = None
    for lineno, comment in comments:
        m = _PERIOD_RE.match(comment)
        if m:
            if first is not None:
                # Which one would count is a guess; the user should say.
                raise InputError(
                    f"{path}: line {lineno}: a second '# period' line (the first is line {first})"
                )
            first = lineno
            try:
                period = float(m.group(1))
            except ValueError:
                raise InputError(f"{path}: line {lineno}: bad period line '{comment}'") from None
            if not math.isfinite(period) or abs(period) > VALUE_BOUND:
                raise InputError(
                    f"{path}: line {lineno}: the period must be a number within ±{VALUE_BOUND:g} s"
                )
    if not rows:
        raise InputError(f"{path}: no header row")
    header = rows[0][1]
    if not rows[1:]:
        raise InputError(f"{path}: no data rows")
    data = np.empty((len(rows) - 1, len(header)))
    for i, (lineno, row) in enumerate(rows[1:]):
        if len(row) != len(header):
            raise InputError(
                f"{path}: line {lineno} has {len(row)} fields, the header has {len(header)}"
            )
        for j, cell in enumerate(row):
            data[i, j] = csv_number(cell, str(path), lineno, header[j])
    return header, data, period, np.array([ln for ln, _ in rows[1:]])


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
    header, data, file_period, line_of = _read_table(path)
    where = str(path)
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise InputError(f"{where}: column '{dup}' appears twice")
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
    if not period > 0:
        raise InputError(f"{where}: period must be positive, got {period:g}")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        k = back[0] + 1
        raise InputError(
            f"{where}: line {line_of[k]}: time does not increase "
            f"({float(t[k]):g} s after {float(t[k - 1]):g} s)"
        )
    if qi is None:
        from repetita import limits

        # The orbit is sampled on RK4 steps of at most 1 ms (find_periodic_orbit's
        # max_step): the period sets the memory, before any of it is taken.
        step = min(ORBIT_STEP, period)
        limits.check_count(
            "samples",
            max(period / step, len(t)),
            f"{where}: an input-only cycle of period {period:g} s at {step:g} s steps",
            "samples",
        )
        try:
            inp = PeriodicInput(t, data[:, ui], period)
        except InputError as exc:
            raise InputError(f"{where}: {str(exc).removeprefix('input: ')}") from None
        try:
            return find_periodic_orbit(arm, inp, max_step=ORBIT_STEP)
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
    buf.write(f"# period = {csv_cell(cycle.period)}\n")
    buf.write(",".join(header) + "\n")
    for row in table:
        buf.write(",".join(csv_cell(v) for v in row) + "\n")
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
    arrays = _read_npz(path, where)
    for key in ("t", "A", "period"):
        if key not in arrays:
            raise InputError(f"{where}: key '{key}' is missing")
    known = {"t", "A", "period", "Delta", "bounds"}
    for key in arrays:
        if key not in known:
            raise InputError(f"{where}: unknown key '{key}' (known: {', '.join(sorted(known))})")
    t = _real_array(arrays["t"], "t", where)
    A = _real_array(arrays["A"], "A", where)
    if arrays["period"].size != 1:
        raise InputError(f"{where}: 'period' must be one number")
    period = float(_real_array(arrays["period"], "period", where).ravel()[0])
    if not period > 0:
        raise InputError(f"{where}: period must be positive, got {period:g}")
    if t.ndim != 1:
        raise InputError(f"{where}: 't' must be one row of times, got shape {t.shape}")
    if A.ndim != 3 or A.shape[1] != A.shape[2] or A.shape[0] != t.shape[0]:
        raise InputError(
            f"{where}: 'A' must have shape (N, n, n) with N = len(t) = {len(t)}, got {A.shape}"
        )
    if A.shape[1] == 0:
        raise InputError(f"{where}: 'A' has no states")
    check_samples(t, period, {"A": A}, where)
    return PeriodicSystem.from_samples(t, A, period), arrays


def _read_npz(path, where: str) -> dict[str, np.ndarray]:
    """Every array of an .npz file, or an :class:`InputError` naming what the file is."""
    import zipfile

    try:
        with open(path, "rb") as f:
            magic = f.read(6)
    except OSError:
        magic = b""  # np.load below names the problem
    if magic and not magic.startswith((b"PK\x03\x04", b"\x93NUMPY")):
        raise InputError(f"{where}: not an .npz archive (write one with numpy.savez)")
    try:
        loaded = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise InputError(f"{where}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{where}: is a folder, not a file") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, NotImplementedError) as exc:
        # NotImplementedError: zipfile's answer to a damaged version field.
        raise InputError(f"{where}: not a readable .npz file ({exc})") from None
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        # np.load reads a single array (.npy) too: a system needs named arrays.
        raise InputError(
            f"{where}: a single array (.npy), not an .npz archive with t, A and period "
            "(write it with numpy.savez)"
        )
    try:
        with loaded as npz:
            return {k: np.asarray(npz[k]) for k in npz.files}
    except Exception as exc:  # a damaged member: zlib, zipfile, format errors alike
        raise InputError(f"{where}: damaged .npz file ({type(exc).__name__})") from None


def _real_array(a: np.ndarray, key: str, where: str) -> np.ndarray:
    """``a`` as floats; complex, text or other non-numeric arrays are an :class:`InputError`."""
    if a.dtype.kind not in "biuf":
        raise InputError(f"{where}: '{key}' must hold real numbers, got dtype {a.dtype}")
    return a.astype(float)
