"""``repetita floquet``: multipliers of a cycle or of a periodic linear system."""

from __future__ import annotations

from repetita.cli._common import add_cycle_arguments, console, load_cycle_or_system, print_json

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``floquet`` sub-command: multipliers of a cycle or an .npz system.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    p = sub.add_parser(
        "floquet",
        help="Floquet multipliers of a cycle or a periodic linear system",
        description="Floquet multipliers, spectral radius and characteristic exponents.",
    )
    add_cycle_arguments(p)
    p.add_argument("--max-step", type=float, default=None, help="largest integration step, s")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", default=None, help="write the multiplier plot to this file")
    p.set_defaults(func=run)


def run(args) -> int:
    from repetita.errors import InputError
    from repetita.floquet import floquet

    _, system, _ = load_cycle_or_system(args)
    if args.max_step is not None and not args.max_step > 0:
        raise InputError(f"--max-step must be positive, got {args.max_step:g}")
    result = floquet(system, max_step=args.max_step)
    if args.plot:
        from repetita.io import save_figure

        save_figure(result.plot(), args.plot)
    if args.json:
        print_json(result.to_dict())
        return 0
    from rich.table import Table

    table = Table(title=f"Floquet multipliers (period {result.period:g} s)")
    for col in ("#", "Re μ", "Im μ", "|μ|", "exponent [1/s]"):
        table.add_column(col, justify="right")
    for k, (mu, ex) in enumerate(zip(result.multipliers, result.exponents), start=1):
        table.add_row(
            str(k), f"{mu.real:.6g}", f"{mu.imag:.6g}", f"{abs(mu):.6g}", f"{ex.real:.4g}"
        )
    out = console()
    out.print(table)
    out.print(result.message)
    return 0
