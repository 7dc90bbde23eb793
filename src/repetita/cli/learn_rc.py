"""``repetita learn rc``: repetitive control of the open-loop input (seed 000 §2.4),
then the open-loop check with the feedback off."""

from __future__ import annotations

from pathlib import Path

from repetita.errors import InputError

__all__ = ["register"]


def register(laws) -> None:
    """Add the ``rc`` parser to ``repetita learn``.

    Parameters
    ----------
    laws : argparse._SubParsersAction
        The sub-parsers of ``repetita learn``; the new parser's ``func`` runs
        the law and returns the exit status.
    """
    from repetita.cli._common import add_cycle_arguments

    p = laws.add_parser(
        "rc",
        help="repetitive control on the simulated SCARA (seed 000)",
        description=(
            "Learn the motor voltages that make the simulated SCARA (with model mismatch and "
            "encoder sensors) follow a cycle, by repetitive control; then run the learned input "
            "open-loop from a perturbed start. Without CYCLE.csv the seed-000 cycle is used."
        ),
    )
    add_cycle_arguments(p, system=False)
    p.add_argument(
        "--plant", type=Path, default=None, help="plant settings TOML (mismatch, sensors)"
    )
    p.add_argument(
        "--law", choices=("seed", "model"), default="model", help="learning law (default model)"
    )
    p.add_argument("--cycles", type=int, default=40, help="learning cycles (default 40)")
    p.add_argument(
        "--open-loop-cycles",
        type=int,
        default=6,
        help="open-loop cycles after learning (default 6)",
    )
    p.add_argument(
        "--gain-scale", type=float, default=1.0, help="factor on the seed law's Table 2 gains"
    )
    p.add_argument("-o", "--output", type=Path, default=None, help="write CSV, JSON and plots here")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=_run)


def _load(args):
    # Check the cheap options before importing the numerics.
    if args.cycles < 1:
        raise InputError(f"--cycles must be at least 1, got {args.cycles}")
    if args.open_loop_cycles < 1:
        raise InputError(f"--open-loop-cycles must be at least 1, got {args.open_loop_cycles}")
    if not args.gain_scale >= 0:
        raise InputError(f"--gain-scale must be non-negative, got {args.gain_scale:g}")
    from repetita.cli._common import load_cycle_or_system
    from repetita.config import load_toml
    from repetita.cycles import seed_cycle
    from repetita.learning.scara_plant import ScaraPlantParams, plant_params_from_mapping

    if args.cycle is None:
        if args.model not in (None, "scara"):
            raise InputError("--model needs a CYCLE.csv")
        cycle = seed_cycle()
    else:
        cycle, _, _ = load_cycle_or_system(args, allow_system=False)
    if cycle.arm.n != 2 or cycle.arm.params.input_kind != "voltage":
        raise InputError("repetitive control runs on the SCARA: a 2-joint voltage-driven model")
    if args.plant is not None:
        params = plant_params_from_mapping(load_toml(args.plant), str(args.plant))
    else:
        params = ScaraPlantParams()
    n = round(cycle.period / params.dt)
    if abs(n * params.dt - cycle.period) > 1e-9 * max(1.0, cycle.period):
        raise InputError(
            f"the period {cycle.period:g} s is not a whole number of {params.dt:g} s samples"
        )
    return cycle, params


def _run(args) -> int:
    from repetita.cli._common import console, print_json
    from repetita.learning.repetitive import SeedRCGains, run_repetitive, write_repetitive

    cycle, params = _load(args)
    gains = SeedRCGains(scale=args.gain_scale)
    result = run_repetitive(
        cycle,
        law=args.law,
        plant_params=params,
        cycles=args.cycles,
        open_loop_cycles=args.open_loop_cycles,
        gains=gains,
        progress=not args.json,
    )
    if args.output is not None:
        write_repetitive(result, args.output, cycle, params, plots=not args.no_plots)
    if args.json:
        print_json(result.to_dict())
        return 0
    from rich.table import Table

    table = Table(title=f"repetitive control, {args.law} law")
    table.add_column("phase")
    table.add_column("cycle", justify="right")
    table.add_column("pick error (mm)", justify="right")
    table.add_column("place error (mm)", justify="right")
    n = len(result.pick_error)
    shown = sorted({0, 4, 9, 19, 39, n - 1} & set(range(n)))
    for k in shown:
        table.add_row(
            "learning",
            str(k + 1),
            f"{1e3 * result.pick_error[k]:.2f}",
            f"{1e3 * result.place_error[k]:.2f}",
        )
    for k in range(len(result.open_loop_pick_error)):
        table.add_row(
            "open loop, perturbed" if k == 0 else "open loop",
            str(n + k + 1),
            f"{1e3 * result.open_loop_pick_error[k]:.2f}",
            f"{1e3 * result.open_loop_place_error[k]:.2f}",
        )
    table.add_row(
        "open loop, settled",
        "",
        f"{1e3 * result.steady_error[0]:.2f}",
        f"{1e3 * result.steady_error[1]:.2f}",
    )
    out = console()
    out.print(table)
    rec = result.cycles_to_recover
    out.print(
        f"back within {1e3 * result.recover_tol:g} mm of the learned motion after "
        + (f"{rec} open-loop cycles" if rec is not None else "more than the cycles run")
    )
    out.print(result.message)
    if args.output is not None:
        console(stderr=True).print(f"wrote results to {args.output}/")
    return 0
