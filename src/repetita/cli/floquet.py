"""``repetita floquet``: multipliers of a cycle or of a periodic linear system."""

from __future__ import annotations

from repetita.cli._common import (
    add_cycle_arguments,
    check_max_step,
    console,
    load_cycle_or_system,
    print_json,
)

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
    p.add_argument(
        "--max-step",
        type=float,
        default=None,
        help="largest integration step, s: one fixed grid (default: refined from "
        "period / 500 until ρ is accurate to 1e-7 relative, by a Richardson estimate)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--plot",
        default=None,
        help="write the multiplier plot to this file, .png/.pdf/.svg (default: none)",
    )
    p.add_argument(
        "--recovery",
        type=int,
        default=None,
        metavar="N",
        help="also report the largest start offset the cycle brings back within "
        "--recover-tol at the pick and place in N open-loop cycles (cycle input only; "
        "default: not reported)",
    )
    p.add_argument(
        "--recover-tol",
        type=float,
        default=None,
        metavar="M",
        help="with --recovery: distance counted as recovered, m (default 0.001)",
    )
    from repetita.cli._basin import add_basin_arguments

    add_basin_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from repetita.errors import InputError
    from repetita.floquet import floquet
    from repetita.outputs import check_plot_file

    if args.plot:
        check_plot_file(args.plot)
    check_max_step(args.max_step)  # the sign now; the grid once the period is known
    if args.recovery is None and args.recover_tol is not None:
        raise InputError("--recover-tol applies to --recovery N; give both or neither")
    if args.recover_tol is None:
        args.recover_tol = 1e-3
    if args.recovery is not None:
        if args.system is not None:
            raise InputError(
                "--recovery needs a cycle (it uses the arm's kinematics), not --system"
            )
        from repetita import limits

        limits.check("recovery", args.recovery, "", "--recovery")
        if not args.recover_tol > 0:
            raise InputError(f"--recover-tol must be a positive distance, got {args.recover_tol:g}")
    from repetita.cli._basin import check_basin_arguments, run_basin

    check_basin_arguments(args)
    cycle, system, _ = load_cycle_or_system(args)
    check_max_step(args.max_step, system.period)
    result = floquet(system, max_step=args.max_step)
    if args.basin and not result.stable:
        raise InputError(f"--basin needs an open-loop stable cycle: {result.message}")
    basin = run_basin(args, cycle) if args.basin else None
    radius = None
    if args.recovery is not None:
        from repetita.recovery import recovery_radius

        radius = recovery_radius(cycle, args.recovery, tol=args.recover_tol)
    if args.plot:
        from repetita.io import save_figure

        save_figure(result.plot(), args.plot)
    if args.json:
        summary = result.to_dict()
        if result.error_estimate is not None:
            summary["rho_error_estimate"] = float(result.error_estimate)
        if radius is not None:
            summary["recovery"] = radius.to_dict()
        if basin is not None:
            summary["basin"] = basin.to_dict()
        print_json(summary)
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
    if result.error_estimate is not None:
        out.print(
            f"grid of {len(result.t) - 1} steps; ρ accurate to about {result.error_estimate:.2g}"
            " (Richardson estimate, at least the round-off of the products)"
        )
    if radius is not None and radius.within_linear_range:
        out.print(
            f"{radius.message} at the pick and place, with no feedback, whatever its direction "
            f"({radius.joint_radius:.3g} rad in the joints)"
        )
    elif radius is not None:
        out.print(f"{radius.message}; checked at the pick and place, with no feedback")
    if basin is not None:
        out.print(basin.message)
    return 0
