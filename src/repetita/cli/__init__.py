"""The ``repetita`` command line: a thin layer over the library.

Each sub-command lives in its own module with a ``register(subparsers)``
function; the module sets ``func`` on its parser. :func:`main` turns
:class:`~repetita.errors.InputError` into a one-line message and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

# The analyses work on stacks of small matrices; multi-threaded BLAS only adds
# contention there (measured 100x slower batched expm on a loaded 2-core
# machine). Set before numpy is first imported; the user's setting wins.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from repetita import __version__  # noqa: E402
from repetita.errors import (  # noqa: E402
    EXIT_BAD_INPUT,
    EXIT_DIVERGED,
    DivergenceError,
    InputError,
)

__all__ = ["interrupted_message", "main"]

#: Sub-command modules, in the order ``repetita --help`` lists them.
COMMANDS = (
    "demo",
    "model",
    "floquet",
    "simulate",
    "robustness",
    "optimize",
    "learn",
    "report",
    "sweep",
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2."""

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with every available sub-command registered."""
    parser = _Parser(
        prog="repetita",
        description="Robot motions that are learned once and then run open-loop.",
    )
    parser.add_argument("--version", action="version", version=f"repetita {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"repetita.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"repetita.cli.{name}":
                continue  # that capability is not installed in this build
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The sub-command's status (0 on success, 1 when a design fails, 3 for
        an unsound certificate, 4 for learning that diverged), 2 on bad input
        (one-line message on stderr), 4 for a simulation that blew up, 130
        when interrupted (SIGINT is then left blocked: the process is exiting).
    """
    try:
        status = _main(argv)
    finally:
        if argv is not None:
            # Called from Python, which goes on: its own SIGINT handling is back.
            from repetita import interrupt

            interrupt.unwatch()
    if status == 130 and argv is None:
        # The program itself, interrupted: the user waits for nothing more.
        # Exit hooks of the libraries (Dask closing its cluster gracefully,
        # multiprocessing joining its children) would take seconds; results
        # and manifests are already written, and the workers end with the
        # connection to this process.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    return status


def _main(argv: list[str] | None) -> int:
    from repetita import interrupt

    # The program itself (not main(argv) from Python): a Ctrl-C inside a long
    # C call still ends it within a second.
    interrupt.watch(stuck=_stuck_in_c if argv is None else None)
    try:
        parser = build_parser()
        given = list(sys.argv[1:] if argv is None else argv)
        for i, arg in enumerate(given):
            # An empty path is the current folder to pathlib: `--outdir ''` would
            # write the results beside the user's own files.
            if not arg.strip() or (arg.startswith("--") and arg.endswith("=")):
                option = arg.rstrip("=") if arg.strip() else (given[i - 1] if i else "")
                parser.error(f"{option}: empty value" if option else "empty argument")
        args = parser.parse_args(argv)
        # The command line as given, for the manifest of a results folder.
        args.argv = list(sys.argv[1:] if argv is None else argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return EXIT_BAD_INPUT
        return _run(args)
    except KeyboardInterrupt:
        return _interrupted()
    except BaseException:
        # As in _run: an error raised by a Ctrl-C inside C or Rust code.
        if interrupt.seen():
            return _interrupted()
        raise


def _run(args) -> int:
    """Run the parsed sub-command; every error a user can cause becomes one line."""
    from repetita import interrupt

    try:
        status = int(args.func(args) or 0)
        # A SIGINT whose KeyboardInterrupt was swallowed inside C code (CasADi
        # checks for signals itself) still ends the command as interrupted.
        return _interrupted() if interrupt.seen() else status
    except InputError as exc:
        sys.stderr.write(f"repetita {args.command}: error: {exc}\n")
        return EXIT_BAD_INPUT
    except DivergenceError as exc:
        sys.stderr.write(f"repetita {args.command}: diverged: {exc}\n")
        return EXIT_DIVERGED
    except KeyboardInterrupt:
        return _interrupted()
    except OSError as exc:
        # A write that fails after the up-front checks (disk full, a folder
        # removed meanwhile): still one line, and the atomic writers have
        # replaced nothing.
        if interrupt.seen():
            return _interrupted()
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(f"repetita {args.command}: error: {where}{exc.strerror or exc}\n")
        return EXIT_BAD_INPUT
    except BaseException:
        # A SIGINT that lands inside a CasADi callback surfaces as another
        # exception (NotImplementedError, RuntimeError), and one inside an
        # import of a Rust extension as pyo3's PanicException (a
        # BaseException); after a Ctrl-C it is the interrupt, not a bug.
        if interrupt.seen():
            return _interrupted()
        raise


def _interrupted() -> int:
    import signal

    from repetita import interrupt

    interrupt.taken()

    # From here on the command is only exiting, with status 130. A
    # KeyboardInterrupt that passed through C code (an import, a CasADi call)
    # can leave CPython marked as "interrupted": it then re-sends SIGINT to
    # itself at exit and dies by the signal instead. Blocked, that SIGINT
    # stays pending, and CPython exits with 130 as intended.
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    sys.stderr.write(f"repetita: {interrupted_message()}\n")
    return 130


def _stuck_in_c() -> None:
    """End the program from the watchdog: a Ctrl-C the main thread cannot take in C code.

    The atomic writers replace nothing after the SIGINT, and a results folder's
    manifest still says ``"complete": false`` from its start.
    """
    sys.stderr.write(f"repetita: {interrupted_message()}\n")
    sys.stderr.flush()
    os._exit(130)


def interrupted_message() -> str:
    """What an interrupted command tells the user: what it wrote before the Ctrl-C.

    After a SIGINT the atomic writers replace nothing (:mod:`repetita.interrupt`),
    so the files written are those finished before it, as :data:`repetita.io.WRITTEN`
    lists them; a results folder's manifest marks the run incomplete.

    Returns
    -------
    str
        One line.
    """
    io = sys.modules.get("repetita.io")  # not imported: nothing was written
    written = list(dict.fromkeys(io.WRITTEN)) if io is not None else []
    if not written:
        return "interrupted; no result was overwritten"
    if len(written) <= 3:
        return "interrupted after writing " + ", ".join(str(p) for p in written)
    folders = sorted({str(p.parent) for p in written})
    where = folders[0] if len(folders) == 1 else f"{len(folders)} folders"
    return f"interrupted after writing {len(written)} files in {where}"
