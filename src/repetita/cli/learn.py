"""``repetita learn rc|ilc``: repetitive control (seed 000) and iterative
learning control (seed 002). Each law has its own module with ``register``."""

from __future__ import annotations

import importlib

__all__ = ["register"]

LAWS = ("learn_rc", "learn_ilc")


def register(sub) -> None:
    """Add ``repetita learn`` with one sub-parser per installed law (``LAWS``).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    parser = sub.add_parser("learn", help="learn a feedforward by RC or ILC")
    laws = parser.add_subparsers(dest="law", metavar="LAW", parser_class=type(parser))
    for name in LAWS:
        try:
            module = importlib.import_module(f"repetita.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"repetita.cli.{name}":
                continue
            raise
        module.register(laws)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)
