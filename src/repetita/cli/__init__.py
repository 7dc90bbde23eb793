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

__all__ = ["main"]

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
    _watch_sigint()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        # The command line as given, for the manifest of a results folder.
        args.argv = list(sys.argv[1:] if argv is None else argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return EXIT_BAD_INPUT
        return _run(args)
    except KeyboardInterrupt:
        return _interrupted()


def _run(args) -> int:
    """Run the parsed sub-command; every error a user can cause becomes one line."""
    try:
        status = int(args.func(args) or 0)
        # A SIGINT whose KeyboardInterrupt was swallowed inside C code (CasADi
        # checks for signals itself) still ends the command as interrupted.
        return _interrupted() if _SIGINT_SEEN else status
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
        if _SIGINT_SEEN:
            return _interrupted()
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(f"repetita {args.command}: error: {where}{exc.strerror or exc}\n")
        return EXIT_BAD_INPUT
    except Exception:
        # A SIGINT that lands inside a CasADi callback surfaces as another
        # exception (NotImplementedError, RuntimeError); after a Ctrl-C it is
        # the interrupt, not a bug.
        if _SIGINT_SEEN:
            return _interrupted()
        raise


#: SIGINTs received by :func:`main`'s handler (a list, so no ``global`` is needed).
_SIGINT_SEEN: list[int] = []


def _note_sigint(signum, frame):
    _SIGINT_SEEN.append(signum)
    raise KeyboardInterrupt


def _watch_sigint() -> None:
    """Record every SIGINT, then raise KeyboardInterrupt as Python's own handler does."""
    import signal

    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _note_sigint)
    except ValueError:
        pass  # not the main thread (main() called from a worker): keep Python's handler


def _interrupted() -> int:
    import signal

    # From here on the command is only exiting, with status 130. A
    # KeyboardInterrupt that passed through C code (an import, a CasADi call)
    # can leave CPython marked as "interrupted": it then re-sends SIGINT to
    # itself at exit and dies by the signal instead. Blocked, that SIGINT
    # stays pending, and CPython exits with 130 as intended.
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    sys.stderr.write("repetita: interrupted; no result was overwritten\n")
    return 130
