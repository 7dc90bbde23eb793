"""Reading input files, atomic file output and JSON helpers.

Every result file is written to a temporary file in the same folder and then
renamed over the target, so an interrupted run never leaves a half-written
file and never replaces a good result with a truncated one.
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from repetita.errors import InputError

__all__ = [
    "VALUE_BOUND",
    "WRITTEN",
    "atomic_write",
    "atomic_write_text",
    "csv_cell",
    "csv_lines",
    "csv_number",
    "input_file",
    "read_input_text",
    "save_figure",
    "staged",
    "to_jsonable",
    "write_json",
]


def input_file(path: str | os.PathLike) -> Path:
    """``path`` as a :class:`~pathlib.Path` when it is a file one can open for reading.

    For the readers that hand the path to a library (Pinocchio, MuJoCo) rather
    than read it with :func:`read_input_text`: their own messages would say
    "no such file" of a folder.

    Parameters
    ----------
    path : str or path-like
        The file a user named.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        When nothing is there, or a folder or another non-file is.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a file")
    if not path.exists():
        raise InputError(f"{path}: file not found")
    if not path.is_file():
        raise InputError(f"{path}: not a regular file")
    return path


def read_input_text(path: str | os.PathLike) -> str:
    """The text of an input file, or an :class:`~repetita.errors.InputError` naming the problem.

    One place for the ways reading a user's file fails (missing, a folder, no
    permission, not UTF-8 text), so every reader reports them in one line.

    Parameters
    ----------
    path : str or path-like
        The file.

    Returns
    -------
    str
        Its content, UTF-8 decoded (a leading byte-order mark dropped), with
        universal newlines.

    Raises
    ------
    InputError
        When the file cannot be read as text.
    """
    path = Path(path)
    try:
        # utf-8-sig: a byte-order mark (spreadsheets write one) is not part of the
        # first column's name.
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder, not a file") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc})") from None


#: Largest magnitude of a number in a user's CSV (s, m, rad, rad/s, rad/s², V or
#: Nm). No arm of this toolkit comes near it; beyond it a value is a typo or a
#: unit error, and squaring it in an interpolation would overflow.
VALUE_BOUND = 1e6


def csv_number(cell: str, where: str, lineno: int, column: str) -> float:
    """One cell of a numeric CSV as a float, or an :class:`InputError` naming line and column.

    Parameters
    ----------
    cell : str
        The text of the cell.
    where : str
        The file named in messages.
    lineno : int
        The file's line number (1-based).
    column : str
        The column's name.

    Returns
    -------
    float
        A finite number within ±:data:`VALUE_BOUND`.
    """
    try:
        value = float(cell)
    except ValueError:
        raise InputError(
            f"{where}: line {lineno}, column '{column}': not a number: {cell!r}"
        ) from None
    if not math.isfinite(value):
        raise InputError(f"{where}: line {lineno}, column '{column}': NaN or infinite value")
    if abs(value) > VALUE_BOUND:
        raise InputError(
            f"{where}: line {lineno}, column '{column}': {value:g} is beyond the largest "
            f"accepted magnitude {VALUE_BOUND:g}"
        )
    return value


def csv_lines(text: str, where: str) -> tuple[list[tuple[int, list[str]]], list[tuple[int, str]]]:
    """Split the text of a numeric CSV file into rows and ``#`` comments, by line number.

    Each line is one row (numeric files need no quoted line breaks), so every
    message can name the file's own line number, the one an editor shows.
    Blank lines are skipped.

    Parameters
    ----------
    text : str
        The file's content (:func:`read_input_text`).
    where : str
        The file named in messages.

    Returns
    -------
    rows : list of (int, list of str)
        1-based line number and the cells, whitespace around them stripped.
    comments : list of (int, str)
        1-based line number and the comment line, stripped.

    Raises
    ------
    InputError
        For a line the CSV parser rejects (a NUL character, an unclosed quote).
    """
    rows, comments = [], []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            comments.append((lineno, stripped))
            continue
        try:
            cells = next(csv.reader([line], strict=True))
        except csv.Error as exc:
            raise InputError(f"{where}: line {lineno}: not CSV ({exc})") from None
        rows.append((lineno, [c.strip() for c in cells]))
    return rows, comments


def _umask() -> int:
    """The process umask, read without changing it where the system allows."""
    try:
        # Linux reports it in /proc; setting and restoring it would race with
        # other threads creating files.
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: The files :func:`atomic_write` created or replaced in this process, in order
#: (bookkeeping files left out); the command line names them after a Ctrl-C.
WRITTEN: list[Path] = []
#: The open :func:`staged` blocks, innermost last: final path -> its written temporary file.
_STAGES: list[dict[Path, Path]] = []


@contextmanager
def staged() -> Iterator[None]:
    """Hold back the renames of every result file written in the block until it ends.

    A results folder is several files. Written one by one, a Ctrl-C between
    two of them would leave the folder half old, half new. Inside this block
    :func:`atomic_write` writes each file's temporary copy only; when the block
    ends normally they are all renamed into place, with SIGINT blocked for
    those few renames, so the folder gets all of them or none. On an exception
    (an interrupt included) the temporary copies are removed and every earlier
    file stays as it was. Bookkeeping files (the manifest) are written at once.

    Raises
    ------
    KeyboardInterrupt
        When a SIGINT was seen before the renames: none is made.
    """
    from repetita import interrupt

    stage: dict[Path, Path] = {}
    _STAGES.append(stage)
    try:
        yield
        interrupt.raise_if_seen()
    except BaseException:
        for tmp in stage.values():
            tmp.unlink(missing_ok=True)
        raise
    finally:
        _STAGES.remove(stage)
    with _sigint_blocked():
        for path, tmp in stage.items():
            os.replace(tmp, path)
            WRITTEN.append(path)


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT held pending (delivered when the block ends), where the system allows."""
    import signal
    import threading

    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not (
        threading.main_thread()
    ):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def atomic_write(
    path: str | os.PathLike, write: Callable[[Path], None], *, bookkeeping: bool = False
) -> Path:
    """Write ``path`` atomically; never after a Ctrl-C.

    Parameters
    ----------
    path : path-like
        Final location of the file. Its folder is created if needed.
    write : callable
        ``write(tmp_path)`` writes the whole content to ``tmp_path``.
    bookkeeping : bool
        For a results folder's manifest: written also after a SIGINT (to
        record the run as interrupted) and not listed in :data:`WRITTEN`.

    Returns
    -------
    Path
        The final path.

    Raises
    ------
    KeyboardInterrupt
        When a SIGINT was seen (:func:`repetita.interrupt.seen`) and the file
        is a result: the target is left as it was.
    OSError
        When the file cannot be written; its ``filename`` is ``path``, not
        the hidden temporary file.
    """
    from repetita import interrupt

    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        try:
            write(tmp_path)
            # mkstemp makes the file private (0600); a result file gets the mode
            # any other tool would give it, 0666 less the umask.
            os.chmod(tmp_path, 0o666 & ~_umask())
        except OSError as exc:
            # The temporary name means nothing to the user (disk full, quota).
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        if not bookkeeping:
            # A SIGINT swallowed by C code must not let the run write as if done.
            interrupt.raise_if_seen()
            if _STAGES:
                earlier = _STAGES[-1].pop(path, None)
                if earlier is not None:
                    earlier.unlink(missing_ok=True)  # written twice: the later one wins
                _STAGES[-1][path] = tmp_path
                tmp_path = None  # renamed when the staged() block ends
                return path
        os.replace(tmp_path, path)
        if not bookkeeping:
            WRITTEN.append(path)
    finally:
        if tmp_path is not None and tmp_path.exists():
            tmp_path.unlink()
    return path


def atomic_write_text(path: str | os.PathLike, text: str, *, bookkeeping: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8).

    Parameters
    ----------
    path : path-like
        Final location; its folder is created if needed.
    text : str
        The whole content.
    bookkeeping : bool
        As for :func:`atomic_write`.

    Returns
    -------
    Path
        The final path.
    """
    return atomic_write(
        path, lambda p: p.write_text(text, encoding="utf-8"), bookkeeping=bookkeeping
    )


def csv_cell(value) -> str:
    """A number as a CSV cell: the shortest text that reads back to the same float.

    The writer's side; :func:`csv_number` reads a cell back.

    ``repr`` of a numpy scalar is ``np.float64(0.25)`` since numpy 2; a CSV
    needs the plain ``0.25`` any tool can read.

    Parameters
    ----------
    value : float, int or numpy scalar

    Returns
    -------
    str
        For example ``"3.2"``, ``"0.000319"``, ``"nan"``.
    """
    return repr(float(value))


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars and arrays, tuples and non-finite floats for JSON.

    NaN and infinities become ``None`` (JSON ``null``) so that the output is
    strict JSON that any tool can read.

    Parameters
    ----------
    obj : object
        Nested dicts, lists and tuples of numbers, arrays, strings and paths;
        other objects are returned unchanged.

    Returns
    -------
    object
        The same structure in plain Python types (dict keys become str).
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_ | bool):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating | float):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented strict JSON, atomically.

    Parameters
    ----------
    path : path-like
        Final location.
    obj : object
        Anything :func:`to_jsonable` turns into JSON types.

    Returns
    -------
    Path
        The final path.
    """
    text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n"
    return atomic_write_text(path, text)


def save_figure(fig, path: str | os.PathLike, dpi: int = 120) -> Path:
    """Save a matplotlib figure atomically and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Closed afterwards, also when saving fails.
    path : path-like
        Final location; the suffix picks the format (default png).
    dpi : int
        Resolution, dots per inch.

    Returns
    -------
    Path
        The final path.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    try:
        return atomic_write(
            path, lambda p: fig.savefig(p, dpi=dpi, format=fmt, bbox_inches="tight")
        )
    finally:
        plt.close(fig)
