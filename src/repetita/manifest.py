"""``manifest.json``: what a results folder holds and how it was made.

Every command that writes a folder of results (``--outdir DIR``) records in
``DIR/manifest.json`` the command line, the version, the input files with
their SHA-256, and every file the run wrote with its SHA-256 and size. The
manifest is written twice: when the run starts, with ``"complete": false``,
and when it ends. A run that is interrupted, or fails half-way, leaves
``"complete": false``, so a reader can tell a finished folder from a partial
one without trusting the other files.

Schema (version 1)::

    {"schema": 1, "tool": "repetita", "version": "0.1.0",
     "command": ["repetita", "learn", "rc", "--outdir", "out"],
     "cwd": "/home/me", "started": "2026-01-01T12:00:00Z",
     "finished": "2026-01-01T12:00:04Z" or null,
     "complete": true or false, "status": 0 or null,
     "inputs": [{"path": "cycle.csv", "sha256": "…", "bytes": 1234}],
     "files": [{"path": "history.csv", "sha256": "…", "bytes": 567}]}

``inputs`` paths are as given on the command line; ``files`` paths are
relative to the folder, with ``/`` separators. The module uses the standard
library only.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

from repetita.errors import EXIT_BAD_INPUT, InputError

__all__ = ["MANIFEST_NAME", "SCHEMA", "ResultsFolder", "file_entry", "results_folder"]

#: File name of the manifest inside a results folder.
MANIFEST_NAME = "manifest.json"
#: Version of the manifest layout; a reader checks it before reading the rest.
SCHEMA = 1

#: Exit status recorded for an interrupted run (as :func:`repetita.cli.main` returns).
_EXIT_INTERRUPTED = 130


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def file_entry(path: str | os.PathLike, name: str | None = None) -> dict:
    """``{"path", "sha256", "bytes"}`` of one file.

    Parameters
    ----------
    path : str or path-like
        The file to hash.
    name : str, optional
        The path to record; default ``str(path)``.

    Returns
    -------
    dict
        ``path`` (str), ``sha256`` (64 hex digits) and ``bytes`` (int).
    """
    digest = hashlib.sha256()
    size = 0
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            digest.update(chunk)
            size += len(chunk)
    return {
        "path": str(path) if name is None else name,
        "sha256": digest.hexdigest(),
        "bytes": size,
    }


class ResultsFolder:
    """A results folder being written, and its manifest.

    Use :func:`results_folder`, which writes the manifest at the start and
    at the end of the run. The files of the run are those registered with
    :meth:`add` and, found by a scan at the end, every file in the folder
    (sub-folders included) written since the run started; files of an
    earlier run that this one did not rewrite are not listed.

    Parameters
    ----------
    path : str or path-like
        The folder; created with its parents if needed.
    command : sequence of str
        The command line after the program name (``sys.argv[1:]``).
    inputs : iterable of path-like
        Input files of the run; those that are files are hashed (a preset
        name or a folder is left out).

    Attributes
    ----------
    path : Path
    status : int
        The exit status to record; the command sets it before the run ends
        (default 0).
    """

    def __init__(self, path, command: Iterable[str], inputs: Iterable = ()):
        self.path = Path(path)
        self.status = 0
        self._command = ["repetita", *(str(a) for a in command)]
        self._inputs = [Path(p) for p in inputs if p is not None and Path(p).is_file()]
        self._added: set[Path] = set()
        self._started = _now()
        self._started_ns = time.time_ns()
        self._input_entries: list[dict] = []
        self._finished: str | None = None
        self._status: int | None = None  # recorded by finish(), reused by extend()

    def add(self, path: str | os.PathLike) -> Path:
        """Register a file of the run (also found by the final scan if inside the folder).

        Parameters
        ----------
        path : str or path-like
            A file inside the folder.

        Returns
        -------
        Path
            ``path``, so that ``folder.add(write_json(...))`` reads naturally.
        """
        self._added.add(Path(path))
        return Path(path)

    def start(self) -> None:
        """Create the folder and write the manifest with ``"complete": false``.

        Raises
        ------
        InputError
            When an input cannot be read, or the folder cannot be created or
            written (a file in the way, no permission).
        """
        try:
            self._input_entries = [file_entry(p) for p in self._inputs]
        except OSError as exc:
            raise InputError(f"{exc.filename}: cannot read ({exc.strerror})") from None
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._write(finished=None, complete=False, status=None, files=[])
        except OSError as exc:
            where = exc.filename or self.path
            raise InputError(f"{where}: cannot write the results folder ({exc.strerror})") from None

    def finish(self, status: int | None, complete: bool) -> None:
        """Write the final manifest.

        Parameters
        ----------
        status : int or None
            The exit status, None when unknown (an unexpected error).
        complete : bool
            True when the run ended normally and every file is written.
        """
        self._finished = _now()
        self._status = status
        self._write(finished=self._finished, complete=complete, status=status, files=self._files())

    def extend(self, paths: Iterable) -> None:
        """Add files written after the run ended normally, and rewrite the manifest.

        For files derived from the finished folder, such as ``report.html``,
        which is built from the complete manifest and then listed in it.

        Parameters
        ----------
        paths : iterable of path-like
            Files inside the folder.
        """
        for p in paths:
            self.add(p)
        self._write(
            finished=self._finished, complete=True, status=self._status, files=self._files()
        )

    def _files(self) -> list[dict]:
        root = self.path.resolve()
        found = set()
        for p in self.path.rglob("*"):
            rel = p.relative_to(self.path)
            # Hidden names are the atomic writer's temporary files.
            if rel.as_posix() == MANIFEST_NAME or any(s.startswith(".") for s in rel.parts):
                continue
            if p.is_file() and p.stat().st_mtime_ns >= self._started_ns:
                found.add(rel)
        for p in self._added:
            try:
                found.add(p.resolve().relative_to(root))
            except ValueError:
                continue  # outside the folder: not part of it
        return [
            file_entry(self.path / rel, rel.as_posix())
            for rel in sorted(found, key=lambda r: r.as_posix())
            if (self.path / rel).is_file()
        ]

    def _write(self, *, finished, complete, status, files) -> None:
        from repetita import __version__
        from repetita.io import atomic_write_text

        manifest = {
            "schema": SCHEMA,
            "tool": "repetita",
            "version": __version__,
            "command": self._command,
            "cwd": os.getcwd(),
            "started": self._started,
            "finished": finished,
            "complete": complete,
            "status": status,
            "inputs": self._input_entries,
            "files": files,
        }
        # Bookkeeping: rewritten after a Ctrl-C too, to record the run as interrupted.
        atomic_write_text(
            self.path / MANIFEST_NAME, json.dumps(manifest, indent=2) + "\n", bookkeeping=True
        )


@contextmanager
def results_folder(
    path, command: Iterable[str], inputs: Iterable = (), *, after=None
) -> Iterator[ResultsFolder]:
    """Run the body as the run that fills the results folder ``path``.

    The manifest is written with ``"complete": false`` on entry. On a normal
    exit it is rewritten with ``"complete": true``, the finish time, the
    status the body set on the folder and the files written. On an exception
    it is rewritten with ``"complete": false`` and the status the command will
    exit with (130 for an interrupt, 2 for bad input, None otherwise), and
    the exception propagates.

    Parameters
    ----------
    path : str or path-like
        The folder (``--outdir``).
    command : sequence of str
        The command line after the program name.
    inputs : iterable of path-like
        Input files to hash (non-files are skipped).
    after : callable, optional
        ``after(path) -> iterable of path`` runs once the run has ended
        normally and the complete manifest is written; the files it writes
        (for example the report pages, built from the finished folder) are
        then added to the manifest.

    Yields
    ------
    ResultsFolder
        Set its ``status`` to the command's exit status; :meth:`ResultsFolder.add`
        registers a file explicitly.

    Examples
    --------
    >>> with results_folder("out", ["learn", "rc", "--outdir", "out"]) as folder:  # doctest: +SKIP
    ...     write_json(folder.path / "result.json", summary)
    ...     folder.status = 0
    """
    folder = ResultsFolder(path, command, inputs)
    folder.start()
    try:
        yield folder
    except KeyboardInterrupt:
        from repetita import interrupt

        interrupt.taken()  # the manifest's last write is not interrupted itself
        folder.finish(_EXIT_INTERRUPTED, complete=False)
        raise
    except InputError:
        folder.finish(EXIT_BAD_INPUT, complete=False)
        raise
    except SystemExit as exc:
        folder.finish(exc.code if isinstance(exc.code, int) else None, complete=False)
        raise
    except BaseException:
        folder.finish(None, complete=False)
        raise
    folder.finish(folder.status, complete=True)
    if after is not None:
        folder.extend(after(folder.path) or ())
