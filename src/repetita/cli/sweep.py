"""``repetita sweep SWEEP.toml --outdir DIR``: many jobs on a local or an existing Dask cluster.

Every job is one call of the library function of its single command; the rows
go to ``DIR/results.parquet`` and ``DIR/results.csv`` as they arrive, each
job's files to ``DIR/jobs/<key>/``, the counts and best rows to
``DIR/summary.json``. Rerunning skips the jobs already in the table. Exit
status 0 when every job is ok, 1 when some failed or raised, 2 for a bad
sweep file or options (nothing started), 130 when interrupted (finished rows
kept). See ``docs/sweeps.md``.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from repetita.errors import InputError, needs_extra

__all__ = ["register"]

#: Modules of the ``sweep`` extra.
EXTRA = ("dask", "distributed", "pyarrow")


def register(sub) -> None:
    """Add the ``sweep`` sub-command: run a sweep file's jobs on Dask.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    p = sub.add_parser(
        "sweep",
        help="run many designs, certificates, Monte Carlo checks or learning runs on Dask",
        description=(
            "Expand SWEEP.toml (a base, a job kind, a grid / cases / random samples) into jobs "
            "and run them on a local Dask cluster or on an existing one (--scheduler)."
        ),
    )
    p.add_argument("sweep", type=Path, help="the sweep file (see docs/sweeps.md)")
    p.add_argument(
        "--outdir",
        type=Path,
        required=True,
        metavar="DIR",
        help="results folder: results.parquet, results.csv, summary.json, one folder per job, "
        "manifest.json and report.html (required; no default)",
    )
    p.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: the cores)"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on this existing Dask scheduler, tcp://HOST:PORT, instead of a local cluster "
        "(default: none, a local cluster)",
    )
    p.add_argument("--yes", action="store_true", help="run even more jobs than max_jobs")
    p.add_argument("--rerun-errors", action="store_true", help="run jobs that raised again")
    p.add_argument("--no-plots", action="store_true", help="skip the plots over the grid")
    p.add_argument("--dry-run", action="store_true", help="check and count the jobs, run none")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def _check_extra() -> None:
    missing = [m for m in EXTRA if importlib.util.find_spec(m) is None]
    if missing:
        raise InputError(needs_extra("the sweep command", ", ".join(missing), "sweep"))


def _check_scheduler(address: str) -> None:
    """``tcp://HOST:PORT`` with a port that can exist, before Dask's 30 s connect timeout."""
    from urllib.parse import urlsplit

    if "://" not in address:
        raise InputError(f"--scheduler {address!r}: expected tcp://HOST:PORT")
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError:  # a port that is not a number, or beyond 65535
        raise InputError(f"--scheduler {address}: the port must be a number 1 to 65535") from None
    if not parts.hostname or port is None or port < 1:
        raise InputError(f"--scheduler {address}: expected tcp://HOST:PORT")


def _check_same_kind(out: Path, kind: str) -> None:
    """A sweep resumes only into a folder of its own kind: rows of two kinds do not mix."""
    if not (out / "results.parquet").is_file():
        return
    from repetita.sweep.table import ResultsTable

    other = sorted({str(r.get("kind")) for r in ResultsTable(out).rows} - {kind})
    if other:
        raise InputError(
            f"--outdir {out}: holds the results of a {', '.join(other)} sweep; "
            f"a {kind} sweep would mix its rows with them (choose another folder)"
        )


def _check_outdir(out: Path) -> None:
    from repetita.outputs import check_output_dir

    check_output_dir(out)  # a file in the way, the right to write
    if (out / "results.parquet").is_dir():
        raise InputError(f"--outdir {out}: results.parquet is a folder")


def _check_jobs(spec, jobs) -> None:
    """Build every job's documents on this machine, so that a typo fails before any work."""
    from repetita import limits
    from repetita.design.task import task_from_mapping
    from repetita.robust.uncertainty import uncertainty_from_mapping

    seen = set()
    for job in jobs:
        # Sizes in [options] (cycles, trials, segments, n_samples ...), from the one table.
        limits.check_options(job.options, f"{spec.where} (job {job.index})")
        # Jobs differ only in their inputs; one per distinct document is enough.
        sig = repr((job.task, job.plant, job.uncertainty))
        if sig in seen:
            continue
        seen.add(sig)
        if job.task is not None:
            task_from_mapping(job.task, where=f"{spec.where} (job {job.index})")
        if job.kind == "learn-rc":
            from repetita.plants.rc_params import plant_params_from_mapping

            plant_params_from_mapping(job.plant, f"{spec.where}: plant (job {job.index})")
        if job.uncertainty is not None:
            uncertainty_from_mapping(job.uncertainty, f"{spec.where}: uncertainty")


def run(args) -> int:
    _check_extra()
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    if args.scheduler is not None and args.workers is not None:
        raise InputError("--workers applies to the local cluster, not to --scheduler")
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    _check_outdir(args.outdir)
    from repetita.sweep.spec import load_sweep

    spec = load_sweep(args.sweep)
    n = spec.n_jobs
    from repetita.cli._common import console, print_json

    err = console(stderr=True)
    if n > spec.max_jobs and not args.yes:
        raise InputError(
            f"{args.sweep}: {n:,} jobs, more than max_jobs = {spec.max_jobs:,}; "
            "pass --yes to run them"
        )
    from repetita import limits

    # Counted without building them: each job is expanded in memory.
    limits.check_count("jobs", n, f"{args.sweep}: the grid", "jobs")
    jobs = spec.jobs()
    _check_jobs(spec, jobs)
    _check_same_kind(args.outdir, spec.kind)
    if args.dry_run:
        distinct = len({j.key for j in jobs})
        if args.json:
            print_json({"kind": spec.kind, "jobs": distinct})
        else:
            err.print(f"{args.sweep}: {distinct} {spec.kind} jobs")
        return 0
    from repetita.sweep.run import connect

    client = None
    if args.scheduler is not None:
        # Reach the scheduler before anything is written or printed.
        client, _ = connect(scheduler=args.scheduler)
    from repetita.cli._common import open_results_folder

    try:
        # The report's title is built from summary.json, as `repetita report` builds it.
        with open_results_folder(args, args.outdir, [args.sweep]) as folder:
            folder.status = _run(args, spec, jobs, client, err)
        return folder.status
    finally:
        if client is not None:
            client.close()


def _run(args, spec, jobs, client, err) -> int:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from repetita.cli._common import print_json
    from repetita.sweep.run import run_sweep

    where = args.scheduler or f"local cluster of {args.workers or 'all'} workers"
    err.print(f"[bold]repetita sweep[/bold]: {len(jobs)} {spec.kind} jobs on {where}")
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[bad]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=err, transient=not err.is_terminal) as bar:
        handle = None
        bad = 0

        def progress(done, total, row):
            nonlocal handle, bad
            if handle is None:
                handle = bar.add_task("jobs", total=total, bad="")
            bad += row["status"] != "ok"
            bar.update(handle, completed=done, bad=f"{bad} not ok" if bad else "")

        result = run_sweep(
            spec,
            args.outdir,
            workers=args.workers,
            client=client,
            rerun_errors=args.rerun_errors,
            progress=progress,
            jobs=jobs,
        )
    if not args.no_plots:
        from repetita.sweep.plots import sweep_plots
        from repetita.sweep.table import ResultsTable

        keys = {j.key for j in jobs}
        rows = [r for r in ResultsTable(args.outdir).rows if r["key"] in keys]
        sweep_plots(spec.kind, rows, args.outdir)
    if args.json:
        print_json(result.summary)
    else:
        _print_summary(result)
        err.print(
            f"wrote results.parquet, results.csv, summary.json, manifest.json and "
            f"report.html to {args.outdir}/"
        )
    return 0 if result.success else 1


def _print_summary(result) -> None:
    from rich.table import Table

    from repetita.cli._common import console

    out = console()
    table = Table(title=f"sweep: {result.summary['kind']}")
    table.add_column("status")
    table.add_column("jobs", justify="right")
    for k, v in result.counts.items():
        table.add_row(k, str(v))
    out.print(table)
    for name, rows in result.summary["best"].items():
        if rows:
            best = rows[0]
            out.print(f"best {name}: {best[name]:.5g} (job {best['index']}, {best['folder']})")
    out.print(result.message)
