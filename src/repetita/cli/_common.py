"""Argument handling shared by the sub-commands."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from repetita.errors import InputError

__all__ = [
    "add_cycle_arguments",
    "check_log_mode",
    "console",
    "load_cycle_or_system",
    "open_results_folder",
    "print_json",
]


def console(stderr: bool = False):
    """A rich console on stdout (tables) or stderr (progress and notes).

    Parameters
    ----------
    stderr : bool
        Write to stderr, keeping stdout clean for ``--json``.

    Returns
    -------
    rich.console.Console
    """
    from rich.console import Console

    return Console(stderr=stderr, highlight=False)


def print_json(obj) -> None:
    """Print one strict JSON object on stdout.

    Parameters
    ----------
    obj : object
        Converted with :func:`repetita.io.to_jsonable` (NaN becomes null).
    """
    from repetita.io import to_jsonable

    sys.stdout.write(json.dumps(to_jsonable(obj), allow_nan=False) + "\n")


def add_cycle_arguments(parser, *, system: bool = True) -> None:
    """``CYCLE.csv --model M [--period T]`` and, with ``system``, ``--system SYS.npz``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    system : bool
        Also accept a periodic linear system file.
    """
    parser.add_argument("cycle", nargs="?", type=Path, help="cycle CSV (t,q… or t,u…)")
    parser.add_argument(
        "--model",
        default=None,
        help="preset name, model TOML, .urdf, MJCF .xml or overlay TOML (default: scara)",
    )
    parser.add_argument(
        "--period",
        type=float,
        default=None,
        help="period, s (default: the file's '# period = T' line)",
    )
    if system:
        parser.add_argument(
            "--system",
            type=Path,
            default=None,
            help="periodic linear system .npz, instead of a cycle (default: none)",
        )


def load_cycle_or_system(args, *, allow_system: bool = True):
    """``(cycle, system, extra)`` from the parsed arguments.

    ``cycle`` is None for an ``--system`` file; ``extra`` holds the arrays of
    the .npz (``t``, ``A``, ``period``, ``Delta``, ``bounds``) or is empty.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed with :func:`add_cycle_arguments`.
    allow_system : bool
        Accept ``--system``.

    Returns
    -------
    cycle : Cycle or None
    system : PeriodicSystem
    extra : dict of str to ndarray

    Raises
    ------
    InputError
        With both or neither input, ``--model`` with ``--system``, a
        non-positive ``--period``, or an unreadable file.
    """
    from repetita.floquet import PeriodicSystem
    from repetita.formats import load_system_npz, read_cycle_csv
    from repetita.models.loader import load_arm

    sys_path = getattr(args, "system", None) if allow_system else None
    if sys_path is not None and args.cycle is not None:
        raise InputError("give either a cycle CSV or --system, not both")
    if sys_path is not None:
        if args.model is not None:
            raise InputError("--model applies to a cycle CSV, not to --system")
        system, extra = load_system_npz(sys_path)
        return None, system, extra
    if args.cycle is None:
        raise InputError(
            "no cycle given: pass CYCLE.csv" + (" or --system SYS.npz" if allow_system else "")
        )
    if args.period is not None and not args.period > 0:
        raise InputError(f"--period must be positive, got {args.period:g}")
    arm = load_arm(args.model or "scara")
    cycle = read_cycle_csv(args.cycle, arm, period=args.period)
    return cycle, PeriodicSystem.from_cycle(cycle), {}


def check_log_mode(args, simulation_only: dict[str, object]) -> Path:
    """Validate the options of ``repetita learn … --log DIR``; returns the output path.

    Parameters
    ----------
    args : argparse.Namespace
        With ``output`` (the next feedforward's CSV) and ``ff_rtol``.
    simulation_only : dict
        Option name to its parsed value for the options that only apply when
        simulating; any that is set is an error with a log.

    Raises
    ------
    InputError
        For a simulation option given with ``--log``, a missing or folder
        ``-o``, or a negative ``--ff-rtol``.
    """
    for flag, value in simulation_only.items():
        if value is not None:
            raise InputError(f"{flag} applies to simulation; with --log the plant is the log")
    if args.output is None:
        raise InputError("--log needs -o/--output FILE.csv for the next feedforward")
    out = Path(args.output)
    if out.is_dir():
        raise InputError(f"{out}: is a folder; with --log, -o names the CSV to write")
    if args.ff_rtol is not None and not args.ff_rtol >= 0:
        raise InputError(f"--ff-rtol must be non-negative, got {args.ff_rtol:g}")
    return out


def open_results_folder(args, outdir, inputs=(), *, title=None):
    """The results folder ``outdir`` of this command, with its ``manifest.json`` and report.

    Once the run has ended normally, ``report.html`` (and one per result
    sub-folder) is built from the finished folder and listed in the manifest.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line; ``args.argv`` (set by :func:`repetita.cli.main`)
        is recorded as the command.
    outdir : path-like
        The folder (``--outdir``).
    inputs : iterable of path-like or None
        The input files of the run (None and non-files are skipped).
    title : str, optional
        Title of the folder's report page.

    Returns
    -------
    contextlib.AbstractContextManager of repetita.manifest.ResultsFolder
        See :func:`repetita.manifest.results_folder`.
    """
    from repetita.manifest import results_folder

    def report(path):
        from repetita.report import write_reports

        return write_reports(path, title=title)

    return results_folder(outdir, getattr(args, "argv", []), inputs, after=report)
