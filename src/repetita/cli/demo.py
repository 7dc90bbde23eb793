"""``repetita demo``: the seed-000 story on built-in defaults, written to one folder."""

from __future__ import annotations

from pathlib import Path

from repetita.cli._common import console

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the built-in demonstration and write its results to a folder",
        description="Analyse the built-in SCARA pick-and-place cycle of seed 000.",
    )
    p.add_argument(
        "which",
        nargs="?",
        default="scara",
        choices=["scara", "redundant"],
        help="scara: the seed-000 pipeline (default); redundant: the seed-002 examples",
    )
    p.add_argument("-o", "--output", type=Path, default=Path("repetita-out"), help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.which == "redundant":
        return _redundant(args)
    return _scara(args)


def _scara(args) -> int:
    from rich.table import Table

    from repetita.cycles import seed_cycle
    from repetita.floquet import floquet
    from repetita.formats import write_cycle_csv
    from repetita.io import save_figure, write_json
    from repetita.models.loader import params_to_mapping
    from repetita.plots.cycles import cycle_plot, input_plot, workspace_plot

    out = Path(args.output)
    err = console(stderr=True)
    err.print(f"[bold]repetita demo[/bold]: seed-000 SCARA pick-and-place cycle -> {out}/")
    cycle = seed_cycle()
    result = floquet(cycle)
    write_cycle_csv(out / "cycle.csv", cycle)
    summary = {
        "model": params_to_mapping(cycle.arm.params),
        "cycle": {"kind": "quintic rest-to-rest", "period_s": cycle.period, "rest": cycle.rest},
        "floquet": result.to_dict(),
        "max_abs_input": abs(cycle.u).max(axis=0),
    }
    write_json(out / "summary.json", summary)
    save_figure(result.plot(), out / "multipliers.png")
    save_figure(cycle_plot(cycle), out / "cycle.png")
    save_figure(workspace_plot(cycle), out / "workspace.png")
    save_figure(input_plot(cycle, bound=5.0), out / "input.png")

    table = Table(title="seed-000 SCARA cycle")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("period", f"{cycle.period:g} s")
    table.add_row("spectral radius", f"{result.spectral_radius:.4f}")
    table.add_row("open-loop stable", "yes" if result.stable else "no")
    table.add_row("max |u|", ", ".join(f"{v:.3f} V" for v in abs(cycle.u).max(axis=0)))
    console().print(table)
    err.print(f"wrote cycle.csv, summary.json and plots to {out}/")
    return 0


def _redundant(args) -> int:
    from repetita.errors import InputError

    raise InputError("the redundant-arm demo is not available in this build")
