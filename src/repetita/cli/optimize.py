"""``repetita optimize``: design an open-loop stable pick-and-place cycle (seed 000, §3.3).

Writes the cycle CSV, a JSON summary, the resolved task and four plots next to
``-o CYCLE.csv`` (see :mod:`repetita.design.run`). Exit status 0 on success,
1 when the optimisation did not reach a stable cycle within the bounds
(nothing is written then), 2 for bad input.
"""

from __future__ import annotations

from pathlib import Path

from repetita.cli._common import console, print_json

__all__ = ["register"]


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
        default=Path("cycle.csv"),
        help="cycle CSV to write; summary, task and plots go next to it",
    )
    p.add_argument(
        "--parametrization",
        choices=("joint", "pwl"),
        default=None,
        help="joint: smooth joint-space moves; pwl: the seed's piecewise-linear input",
    )
    p.add_argument(
        "--objective",
        choices=("spectral_radius", "robust"),
        default=None,
        help="minimise rho, or maximise the certified eps_x subject to rho <= target",
    )
    p.add_argument("--starts", type=int, default=None, help="number of starts (first: quintic)")
    p.add_argument("--seed", type=int, default=None, help="seed of the random starts")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--no-plots", action="store_true", help="skip the four figures (CSV, JSON and task only)"
    )
    p.set_defaults(func=run)


def _task(args):
    from dataclasses import replace

    from repetita.design.optimize import check_task
    from repetita.design.task import load_task
    from repetita.errors import InputError

    task = load_task(args.task)
    if args.starts is not None and args.starts < 1:
        raise InputError(f"--starts must be at least 1, got {args.starts}")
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
    if args.output.suffix.lower() != ".csv":
        raise InputError(f"-o {args.output}: the cycle file must end in .csv")
    check_task(task)
    return task


def run(args) -> int:
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from repetita.design.run import design, write_design

    task = _task(args)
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
    with Progress(*columns, console=err, transient=False) as bar:
        handle = {}

        def progress(report):
            if report.stage not in handle:
                total = float(opts.max_iter)
                handle[report.stage] = bar.add_task(report.stage, total=total, value="")
            value = "" if report.value != report.value else f"objective {report.value:.5f}"
            bar.update(handle[report.stage], completed=report.iteration, value=value)

        result = design(task, progress=progress)
    if not result.success:
        err.print(f"[red]no cycle written[/red]: {result.message}")
        if args.json:
            print_json(result.to_dict())
        return 1
    paths = write_design(result, args.output.parent, args.output.stem, plots=not args.no_plots)
    if args.json:
        print_json(result.to_dict())
        return 0
    _print_table(result)
    err.print(f"wrote {', '.join(p.name for p in paths.values())} to {args.output.parent}/")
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
