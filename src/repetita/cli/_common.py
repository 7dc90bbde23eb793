"""Argument handling shared by the sub-commands."""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from pathlib import Path

from repetita.errors import EXIT_DIVERGED, InputError

__all__ = [
    "add_cycle_arguments",
    "check_learning_outputs",
    "check_log_mode",
    "check_max_step",
    "console",
    "learning_status",
    "load_cycle_or_system",
    "open_results_folder",
    "print_json",
    "require_stable",
]


def check_max_step(max_step: float | None, period: float | None = None) -> None:
    """Refuse a ``--max-step`` that is not positive or that makes the time grid explode.

    Parameters
    ----------
    max_step : float or None
        The option's value, s (None: the default grid).
    period : float, optional
        The period of the cycle or system, s; without it only the sign is
        checked (before the input is read).

    Raises
    ------
    InputError
        For a step that is not a positive number, or more than
        the ``grid_steps`` limit of :data:`repetita.limits.LIMITS` per period.
    """
    if max_step is None:
        return
    if not max_step > 0:
        raise InputError(f"--max-step must be positive, got {max_step:g}")
    if period is None:
        return
    from repetita import limits

    limits.check_count(
        "grid_steps",
        period / max_step,
        f"--max-step {max_step:g} over the {period:g} s period",
        "steps",
    )


def refuse_ignored(args, rules) -> None:
    """Refuse an option the user typed that the run would ignore.

    An accepted option that changes nothing (``--tol`` with the optimized
    certificate) lets the user believe it was used.

    Parameters
    ----------
    args : argparse.Namespace
        With ``args.argv``, the command line as typed (set by
        :func:`repetita.cli.main`); only options typed there count, not defaults.
    rules : iterable of (str, bool, str)
        ``(option, applies, when)``: ``option`` is refused when it was typed and
        ``applies`` is false; ``when`` completes "applies ...".

    Raises
    ------
    InputError
        For the first typed option that does not apply.
    """
    typed = [a.split("=", 1)[0] for a in getattr(args, "argv", []) if a.startswith("--")]
    for option, applies, when in rules:
        # The option as typed in full (an abbreviation such as --seg is not matched:
        # a prefix can be another option's whole name, --avoidance of --avoidance-gain).
        if not applies and option in typed:
            raise InputError(f"{option} applies {when}")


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
    from repetita.io import to_jsonable  # numpy: imported only when a command runs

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
    from repetita.outputs import check_output_file

    if args.output is None:
        raise InputError("--log needs -o/--output FILE.csv for the next feedforward")
    out = check_output_file(args.output)
    if args.ff_rtol is not None and not args.ff_rtol >= 0:
        raise InputError(f"--ff-rtol must be non-negative, got {args.ff_rtol:g}")
    return out


def require_stable(system, where: str, needs: str, max_step: float | None = None) -> float:
    """Raise :class:`InputError` unless the cycle is open-loop stable (ρ < 1).

    A certificate, or learning that runs on from cycle to cycle, is about a
    motion that brings a knock back by itself; on a cycle with a multiplier on
    or outside the unit circle it has nothing to work with (and the linear
    algebra behind it is singular at ρ = 1).

    Parameters
    ----------
    system : PeriodicSystem or Cycle
        What :func:`repetita.floquet.floquet` analyses.
    where : str
        The input named in the message (file name).
    needs : str
        What needs the stability, e.g. ``"a robustness certificate"``.
    max_step : float, optional
        Largest step of the Floquet analysis, s.

    Returns
    -------
    float
        The spectral radius.
    """
    from repetita.floquet import floquet

    rho = float(floquet(system, max_step=max_step).spectral_radius)
    if not rho < 1.0:
        raise InputError(
            f"{where}: the cycle is not open-loop stable (spectral radius {rho:.6g} >= 1); "
            f"{needs} needs a stable cycle"
        )
    return rho


def check_learning_outputs(args) -> None:
    """Check ``--outdir`` and ``--write-logs`` of a simulated learning run before any work.

    Parameters
    ----------
    args : argparse.Namespace
        With ``outdir`` and ``write_logs`` (each a path or None).

    Raises
    ------
    InputError
        When a folder cannot be written, or ``--write-logs`` already holds a log.
    """
    from repetita.outputs import check_output_dir

    if args.outdir is not None:
        check_output_dir(args.outdir)
    if args.write_logs is not None:
        from repetita.hardware import check_empty_log

        check_output_dir(args.write_logs, "--write-logs")
        check_empty_log(args.write_logs)


def learning_status(success: bool) -> int:
    """Exit status of a learning command: 0, or :data:`~repetita.errors.EXIT_DIVERGED`.

    A learning that diverged was stopped and its last good feedforward was
    written; the status says so to a script that only looks at it.

    Parameters
    ----------
    success : bool
        The learning result's ``success``.

    Returns
    -------
    int
    """
    return 0 if success else EXIT_DIVERGED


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

    return _interrupt_aware(results_folder(outdir, getattr(args, "argv", []), inputs, after=report))


@contextmanager
def _interrupt_aware(folder_context):
    """``folder_context``, where an error after a Ctrl-C is recorded as the interrupt.

    A SIGINT that lands inside CasADi surfaces as another exception, or is
    swallowed by the C code altogether; either way, once a SIGINT was seen the
    run is recorded as interrupted (130, ``"complete": false``), never as a
    finished one, and :func:`repetita.cli.main` exits 130.
    """
    from repetita import interrupt
    from repetita.io import staged

    with folder_context as folder:
        try:
            # The folder's files replace the earlier ones all together, or not at all.
            with staged():
                yield folder
        except Exception as exc:
            if interrupt.seen():
                raise KeyboardInterrupt from exc
            raise
