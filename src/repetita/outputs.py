"""Checks of output paths, made before any work starts.

A command that computes for a minute and then fails to write its result has
wasted the minute, and a traceback from ``os.replace`` says little. Every
command therefore checks each place it will write to first, with these
functions, whatever the option is called. They use the standard library only,
so the command line can call them before importing any numerics.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from repetita.errors import InputError

__all__ = ["PLOT_SUFFIXES", "check_output_dir", "check_output_file", "check_plot_file"]

#: Figure formats matplotlib writes without extra software (``savefig`` picks
#: the format from the suffix; no suffix means PNG). A unit test checks this
#: list against matplotlib's own. ``.pgf`` is left out: it needs LaTeX.
PLOT_SUFFIXES = (
    ".eps",
    ".jpeg",
    ".jpg",
    ".pdf",
    ".png",
    ".ps",
    ".raw",
    ".rgba",
    ".svg",
    ".svgz",
    ".tif",
    ".tiff",
    ".webp",
)


def _check_place(path: Path, option: str, creates: bool) -> None:
    """The nearest existing folder above ``path`` is a folder we may write into.

    With ``creates`` (a results folder) the missing folders in between are
    created by the writers (:func:`repetita.io.atomic_write`); without it
    (one file) the file's own folder must exist.
    """
    parent = path.parent
    while not parent.exists():
        if parent == parent.parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{option} {path}: {parent} is a file, not a folder")
    if not creates and parent != path.parent:
        # One file goes into an existing folder; a typo in its name is not a new folder.
        raise InputError(f"{option} {path}: folder {path.parent} does not exist")
    _probe(parent, f"{option} {path}")


def _probe(folder: Path, label: str) -> None:
    """Create and remove a file in ``folder``: the one test that holds for every cause.

    ``os.access`` says yes to root on a read-only mount, to a full quota, to
    ``/proc``; the write that follows the computation then fails. A hidden
    temporary file, as the atomic writers use, is the true check.
    """
    import tempfile

    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".repetita-probe-")
    except OSError as exc:
        raise InputError(f"{label}: cannot write in {folder} ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(name)


def _not_empty(path, option: str) -> Path:
    # Path("") is the current folder: an empty option would write there.
    if not str(path).strip():
        raise InputError(f"{option}: empty path")
    return Path(path)


def check_output_file(
    path: str | os.PathLike, option: str = "-o", suffixes: Iterable[str] | None = None
) -> Path:
    """Check that one result file can be written at ``path``.

    Parameters
    ----------
    path : str or path-like
        The file to be written (replaced atomically if it exists).
    option : str
        The option that named it, for the message (e.g. ``"-o"``, ``"--plot"``).
    suffixes : iterable of str, optional
        Allowed suffixes, lower case with the dot (e.g. ``(".csv",)``).

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        When ``path`` is empty or a folder, its folder does not exist or cannot
        be written, or the suffix is not one of ``suffixes``.
    """
    path = _not_empty(path, option)
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder; {option} names a file")
    if suffixes is not None:
        allowed = tuple(suffixes)
        if path.suffix.lower() not in allowed:
            raise InputError(
                f"{option} {path}: the file must end in {' or '.join(allowed)}"
                if len(allowed) <= 2
                else f"{option} {path}: unsupported suffix '{path.suffix}' "
                f"(use one of {', '.join(allowed)})"
            )
    _check_place(path, option, creates=False)
    return path


def check_plot_file(path: str | os.PathLike, option: str = "--plot") -> Path:
    """Check that a figure can be written at ``path`` in the format its suffix names.

    Parameters
    ----------
    path : str or path-like
        The figure file; no suffix means PNG, as :func:`repetita.io.save_figure` does.
    option : str
        The option that named it, for the message.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        As :func:`check_output_file`, or for a format matplotlib cannot write.
    """
    path = Path(path)
    if path.suffix and path.suffix.lower() not in PLOT_SUFFIXES:
        raise InputError(
            f"{option} {path}: figure format '{path.suffix.lstrip('.')}' is not supported "
            f"(use {', '.join(s.lstrip('.') for s in PLOT_SUFFIXES)})"
        )
    return check_output_file(path, option)


def check_output_dir(path: str | os.PathLike, option: str = "--outdir") -> Path:
    """Check that a results folder can be created or written at ``path``.

    Parameters
    ----------
    path : str or path-like
        The folder (created by the writers if missing).
    option : str
        The option that named it, for the message.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        When ``path`` or a folder above it is a file, or the place is not writable.
    """
    path = _not_empty(path, option)
    if path.exists():
        if not path.is_dir():
            raise InputError(f"{option} {path}: is a file; {option} names a folder")
        _probe(path, f"{option} {path}")
        return path
    _check_place(path, option, creates=True)
    return path
