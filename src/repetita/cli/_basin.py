"""The ``--basin`` part of ``repetita floquet``: the sampled basin of attraction.

The options, their checks and the run live here so that ``cli/floquet.py``
only registers and calls them.
"""

from __future__ import annotations

__all__ = ["MAX_WORKERS", "add_basin_arguments", "check_basin_arguments", "run_basin"]

from repetita.limits import LIMITS

#: Largest ``--workers``, from the one table of limits: one process per ray at the
#: most; more than the machine's cores only adds start-up cost (each rebuilds the arm).
MAX_WORKERS = int(LIMITS["basin_workers"].largest)


def add_basin_arguments(p) -> None:
    """Add ``--basin``, ``--workers``, ``--basin-max-offset`` and ``--basin-plot`` to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
    """
    p.add_argument(
        "--basin",
        action="store_true",
        help="also estimate the basin of attraction on the nonlinear model: bisection of "
        "the start offset along Floquet and random directions of joint offsets, with the "
        "linear recovery radius beside it (a sampled estimate; cycle input only)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="with --basin: local processes (default: the machine's cores, at most 8)",
    )
    p.add_argument(
        "--basin-max-offset",
        type=float,
        default=None,
        metavar="RAD",
        help="with --basin: largest joint offset tried per direction, rad (default pi)",
    )
    p.add_argument(
        "--basin-plot",
        default=None,
        metavar="FILE",
        help="with --basin: write the basin in the plane of the two slowest Floquet "
        "directions to this file, .png/.pdf/.svg (default: none)",
    )


def check_basin_arguments(args) -> None:
    """Refuse bad ``--basin`` options with one line (exit status 2).

    Parameters
    ----------
    args : argparse.Namespace
    """
    import math

    from repetita import limits
    from repetita.errors import InputError
    from repetita.outputs import check_plot_file

    extra = [
        name
        for name, v in (
            ("--workers", args.workers),
            ("--basin-max-offset", args.basin_max_offset),
            ("--basin-plot", args.basin_plot),
        )
        if v is not None
    ]
    if not args.basin:
        if extra:
            raise InputError(f"{extra[0]} applies to --basin; give --basin too")
        return
    if args.system is not None:
        raise InputError("--basin needs a cycle (it runs the nonlinear arm), not --system")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    if args.workers is not None:
        limits.check("basin_workers", args.workers, "", "--workers")
    off = args.basin_max_offset
    if off is not None and not (0 < off <= 2 * math.pi):
        raise InputError(f"--basin-max-offset must be in (0, 2 pi] rad, got {off:g}")
    if args.basin_plot:
        check_plot_file(args.basin_plot, "--basin-plot")


def _load(path, model, period):
    """Rebuild the cycle in a worker process (picklable: a module function and strings)."""
    from repetita.formats import read_cycle_csv
    from repetita.models.loader import load_arm

    return read_cycle_csv(path, load_arm(model or "scara"), period=period)


def run_basin(args, cycle):
    """Run the basin estimate with a progress bar on stderr; writes ``--basin-plot``.

    Parameters
    ----------
    args : argparse.Namespace
    cycle : Cycle

    Returns
    -------
    BasinResult
    """
    import functools
    import os

    import numpy as np
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    from repetita.basin import basin_of_attraction
    from repetita.progress import stderr_progress

    workers = args.workers or min(os.cpu_count() or 1, 8)
    loader = functools.partial(_load, str(args.cycle), args.model, args.period)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    with stderr_progress(*columns, TimeElapsedColumn(), transient=True) as bar:
        task = bar.add_task("basin: directions bisected", total=None)

        def progress(done, total):
            bar.update(task, completed=done, total=total)

        result = basin_of_attraction(
            cycle,
            max_offset=np.pi if args.basin_max_offset is None else args.basin_max_offset,
            workers=workers,
            loader=loader,
            progress=progress,
        )
    if args.basin_plot:
        from repetita.io import save_figure

        save_figure(result.plot(), args.basin_plot)
    return result
