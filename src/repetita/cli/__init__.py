"""The ``repetita`` command line: a thin layer over the library.

Each sub-command lives in its own module with a ``register(subparsers)``
function; the module sets ``func`` on its parser. :func:`main` turns
:class:`~repetita.errors.InputError` into a one-line message and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from repetita import __version__
from repetita.errors import EXIT_BAD_INPUT, InputError

__all__ = ["main"]

#: Sub-command modules, in the order ``repetita --help`` lists them.
COMMANDS = (
    "demo",
    "floquet",
    "simulate",
    "robustness",
    "optimize",
    "learn",
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2."""

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with every available sub-command registered."""
    parser = _Parser(prog="repetita", description=__doc__.splitlines()[0])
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
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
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
