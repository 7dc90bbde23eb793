"""``repetita simulate``: run a cycle's input (or a periodic input) from a state."""

from __future__ import annotations

from pathlib import Path

from repetita.cli._common import add_cycle_arguments, console

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``simulate`` sub-command: run a cycle's input from an initial state.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    p = sub.add_parser(
        "simulate",
        help="simulate a cycle's input from an initial state and write the trajectory CSV",
        description=(
            "Run the cycle's input open-loop on the arm model from a start state, for a number of "
            "periods, and write the trajectory t,q…,qd…,u… to one CSV file. By default RK4 steps "
            "of at most 1 ms ending on every input sample; with --rate the input is held over "
            "each sample (zero-order hold), as a digital controller applies it."
        ),
    )
    add_cycle_arguments(p, system=False)
    p.add_argument("--cycles", type=int, default=3, help="number of periods to run (default 3)")
    p.add_argument(
        "--x0",
        default=None,
        help="initial joint angles and velocities 'q1,..,qn,qd1,..,qdn', rad and rad/s "
        "(default: the cycle's first sample)",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        help="sampled mode: input held at this rate, Hz (default: continuous input)",
    )
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        default=Path("simulation.csv"),
        metavar="FILE.csv",
        help="the trajectory CSV to write (default simulation.csv)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from repetita.cli._common import load_cycle_or_system
    from repetita.errors import DivergenceError, InputError
    from repetita.io import atomic_write
    from repetita.outputs import check_output_file
    from repetita.simulate import run_cycle_input

    check_output_file(args.output)
    if args.cycles < 1:
        raise InputError(f"--cycles must be at least 1, got {args.cycles}")
    if args.rate is not None and not args.rate > 0:
        raise InputError(f"--rate must be positive, got {args.rate:g}")
    cycle, _, _ = load_cycle_or_system(args, allow_system=False)
    arm = cycle.arm
    if args.x0 is None:
        x0 = cycle.x[0]
    else:
        try:
            vals = np.array([float(v) for v in args.x0.split(",")])
        except ValueError:
            raise InputError(f"--x0: not a list of numbers: {args.x0!r}") from None
        if vals.size != 2 * arm.n or not np.all(np.isfinite(vals)):
            raise InputError(f"--x0 needs {2 * arm.n} finite values (q1..q{arm.n}, qd1..qd{arm.n})")
        x0 = arm.state(vals[: arm.n], vals[arm.n :])
    # RK4 steps of at most 1 ms ending on every input sample, or one sample
    # per 1/rate (see repetita.simulate.run_cycle_input).
    if args.rate is None:
        per_cycle = max(cycle.period / 1e-3, len(cycle.t)) + 1
    else:
        per_cycle = cycle.period * args.rate
        if round(args.cycles * per_cycle) < 1:
            raise InputError(
                f"--rate {args.rate:g} Hz gives no sample in {args.cycles * cycle.period:g} s"
            )
    from repetita import limits

    limits.check_count(
        "samples",
        args.cycles * per_cycle,
        f"--cycles {args.cycles}" + ("" if args.rate is None else f" at --rate {args.rate:g}"),
        "samples",
    )
    n, m = arm.n, arm.m
    header = ["t", *[f"q{j}" for j in range(1, n + 1)], *[f"qd{j}" for j in range(1, n + 1)]]
    header += [f"u{j}" for j in range(1, m + 1)]
    written = [0]

    def rows_of(res):
        q, qd = arm.split(res.x)
        return np.column_stack([res.t, q, qd, res.u])

    def write(tmp, bar, task):
        # Streamed piece by piece; atomic_write renames the file into place only
        # when the whole run succeeded, so a blow-up or an interrupt writes nothing.
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(",".join(header) + "\n")
            last = None
            for res in run_cycle_input(cycle, x0, args.cycles, rate=args.rate):
                if not res.success:
                    raise DivergenceError(f"{res.message}; nothing written to {args.output}")
                rows = rows_of(res)
                # Each piece ends on the next one's first sample: write it once.
                f.writelines(",".join(f"{v:.10g}" for v in r) + "\n" for r in rows[:-1])
                written[0] += len(rows) - 1
                last = rows[-1]
                # With --rate a piece is a period's worth of samples, not
                # exactly a period: count the periods the run has covered.
                done = min(args.cycles, round(float(res.t[-1]) / cycle.period))
                bar.update(task, completed=done)
            f.write(",".join(f"{v:.10g}" for v in last) + "\n")
            written[0] += 1

    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    from repetita.progress import stderr_progress

    columns = (TextColumn("simulating periods"), BarColumn(), MofNCompleteColumn())
    with stderr_progress(*columns, TimeElapsedColumn(), transient=True) as bar:
        task = bar.add_task("simulate", total=args.cycles)
        atomic_write(args.output, lambda tmp: write(tmp, bar, task))
    periods = f"{args.cycles} period" + ("" if args.cycles == 1 else "s")
    console().print(f"wrote {args.output} ({written[0]} samples, {periods})")
    return 0
