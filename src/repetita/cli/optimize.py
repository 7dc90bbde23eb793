"""``repetita optimize``: design an open-loop stable pick-and-place cycle (seed 000, §3.3).

``-o FILE.csv`` writes the designed cycle, one file. ``--outdir DIR`` writes
the folder of results: the cycle CSV, a JSON summary, the resolved task, four
plots (see :mod:`repetita.design.run`) and ``manifest.json``. With neither,
the folder is :data:`DEFAULT_OUTDIR`. Exit status 0 on success, 1 when the
optimisation did not reach a stable cycle within the bounds (no cycle is
written then; the manifest records the failure), 2 for bad input.
"""

from __future__ import annotations

from pathlib import Path

from repetita.cli._common import console, print_json

__all__ = ["register"]

#: The results folder when neither -o nor --outdir is given.
DEFAULT_OUTDIR = "repetita-out/optimize"


def register(sub) -> None:
    """Add the ``optimize`` sub-command: design a task's cycle (seed 000, §3.3).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    p = sub.add_parser(
        "optimize",
        help="design the cycle that makes the open-loop motion converge fastest",
        description=(
            "Minimise the spectral radius of the cycle's monodromy (or maximise the certified "
            "eps_x with rho <= target) for a pick-and-place task; default: the task of seed 000."
        ),
    )
    p.add_argument(
        "task",
        nargs="?",
        type=Path,
        default=None,
        help="task TOML (default: the built-in seed-000 task)",
    )
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        metavar="FILE.csv",
        help="write the designed cycle to this one CSV file (default: only in the folder)",
    )
    p.add_argument(
        "--outdir",
        type=Path,
        default=None,
        metavar="DIR",
        help="folder for cycle.csv, its summary cycle.json, the resolved task cycle.task.toml, "
        f"the plots and manifest.json (default: {DEFAULT_OUTDIR} when -o is not given; "
        "earlier results there are replaced)",
    )
    p.add_argument(
        "--parametrization",
        choices=("joint", "pwl"),
        default=None,
        help="joint: smooth joint-space moves; pwl: the seed's piecewise-linear input "
        "(default: the task's, joint if unset)",
    )
    p.add_argument(
        "--objective",
        choices=("spectral_radius", "robust"),
        default=None,
        help="minimise rho, or maximise the certified eps_x subject to rho <= target "
        "(default: the task's, spectral_radius if unset)",
    )
    p.add_argument(
        "--starts",
        type=int,
        default=None,
        help="number of starts, the first the quintic one (default: the task's, 1 if unset)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the random starts (default: the task's, 0 if unset)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--animation",
        type=Path,
        default=None,
        metavar="FILE",
        help="also write the arm performing the designed cycle as "
        "FILE.gif or FILE.mp4 (default: none)",
    )
    p.add_argument(
        "--no-plots", action="store_true", help="skip the four figures (CSV, JSON and task only)"
    )
    p.set_defaults(func=run)


def _task(args):
    from dataclasses import replace

    from repetita.design.optimize import check_task
    from repetita.design.task import load_task
    from repetita.errors import InputError
    from repetita.outputs import check_output_file

    if args.output is not None:
        check_output_file(args.output, suffixes=(".csv",))
    task = load_task(args.task)
    if args.starts is not None:
        from repetita import limits

        limits.check("starts", args.starts, "", "--starts")
    if args.seed is not None and args.seed < 0:
        raise InputError(f"--seed must be 0 or more, got {args.seed}")
    changes = {
        k: v
        for k, v in (
            ("parametrization", args.parametrization),
            ("objective", args.objective),
            ("starts", args.starts),
            ("seed", args.seed),
        )
        if v is not None
    }
    if changes:
        task = replace(task, design=replace(task.design, **changes))
    if task.design.objective == "robust":
        if task.uncertainty is None:
            raise InputError("the robust objective needs an [uncertainty] table in the task")
        if task.target_spectral_radius is None:
            raise InputError("the robust objective needs target_spectral_radius in the task")
    check_task(task, "built-in task" if args.task is None else str(args.task))
    return task


def run(args) -> int:
    from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

    from repetita.design.run import design
    from repetita.progress import stderr_progress
    from repetita.writers.design import write_design

    task = _task(args)
    outdir = args.outdir
    if outdir is None and args.output is None:
        outdir = Path(DEFAULT_OUTDIR)
    if outdir is not None:
        from repetita.outputs import check_output_dir

        check_output_dir(outdir)
    if args.animation is not None:
        from repetita.report.animate import check_animation_path

        check_animation_path(args.animation)
    err = console(stderr=True)
    opts = task.design
    err.print(
        f"[bold]repetita optimize[/bold]: {opts.parametrization} parametrisation, "
        f"objective {opts.objective}, period {task.period:g} s"
    )
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("iter {task.completed:>4.0f}"),
        TextColumn("{task.fields[value]}"),
        TimeElapsedColumn(),
    )
    with stderr_progress(*columns) as bar:
        handle = {}

        def progress(report):
            if report.stage not in handle:
                total = float(opts.max_iter)
                handle[report.stage] = bar.add_task(report.stage, total=total, value="")
            value = "" if report.value != report.value else f"objective {report.value:.5f}"
            bar.update(handle[report.stage], completed=report.iteration, value=value)

        if outdir is None:
            result = design(task, progress=progress)
        else:
            from repetita.cli._common import open_results_folder

            with open_results_folder(args, outdir, [args.task]) as folder:
                result = design(task, progress=progress)
                if result.success:
                    paths = write_design(result, outdir, "cycle", plots=not args.no_plots)
                folder.status = 0 if result.success else 1
    if not result.success:
        err.print(f"[red]no cycle written[/red]: {result.message}")
        if args.json:
            print_json(result.to_dict())
        return 1
    if args.output is not None:
        from repetita.formats import write_cycle_csv

        write_cycle_csv(args.output, result.cycle)
    if args.animation is not None:
        from repetita.report.animate import cycle_animation, save_animation

        save_animation(cycle_animation(result.cycle), args.animation)
        err.print(f"wrote the animation to {args.animation}")
    if args.json:
        print_json(result.to_dict())
    else:
        _print_table(result)
    if args.output is not None:
        err.print(f"wrote the cycle to {args.output}")
    if outdir is not None:
        names = ", ".join(p.name for p in paths.values())
        err.print(f"wrote {names} and manifest.json to {outdir}/")
    return 0


def _print_table(result) -> None:
    from rich.table import Table

    out = console()
    unit = "V" if result.task.params.input_kind == "voltage" else "Nm"
    table = Table(title=f"Optimised cycle ({result.parametrization}, {result.objective})")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("spectral radius", f"{result.spectral_radius:.4f}")
    table.add_row(
        "eps_x (optimized certificate)", "-" if result.eps_x is None else f"{result.eps_x:.4g}"
    )
    bound = ", ".join(f"{b:g}" for b in result.task.input_bound)
    table.add_row(
        "max |u|",
        ", ".join(f"{v:.4f}" for v in result.max_abs_input) + f" {unit}" + f" (bound {bound})",
    )
    table.add_row("rest error at the waypoints", f"{result.rest_error:.2g}")
    table.add_row("IPOPT iterations", str(result.iterations))
    table.add_row("optimisation time", f"{result.elapsed_s:.2f} s")
    out.print(table)
    out.print(result.message)
