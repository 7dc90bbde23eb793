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
from repetita.errors import EXIT_BAD_INPUT, InputError  # noqa: E402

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
        an unsound certificate), 2 on bad input (one-line message on stderr),
        130 when interrupted.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    # The command line as given, for the manifest of a results folder.
    args.argv = list(sys.argv[1:] if argv is None else argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        sys.stderr.write(f"repetita {args.command}: error: {exc}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("repetita: interrupted; no result was overwritten\n")
        return 130
