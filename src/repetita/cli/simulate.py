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
    from repetita.cycles import step_grid
    from repetita.errors import InputError
    from repetita.io import atomic_write_text
    from repetita.simulate import SimulationResult, simulate_fixed_step, simulate_sampled

    cycle, _, _ = load_cycle_or_system(args, allow_system=False)
    arm = cycle.arm
    if args.cycles < 1:
        raise InputError(f"--cycles must be at least 1, got {args.cycles}")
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
    T = cycle.period * args.cycles
    if args.rate is not None and not args.rate > 0:
        raise InputError(f"--rate must be positive, got {args.rate:g}")
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    from repetita.progress import stderr_progress

    columns = (TextColumn("simulating periods"), BarColumn(), MofNCompleteColumn())
    # One period at a time, from where the last one ended: RK4 is a one-step
    # method, so the result is the same as one sweep, and a bar can follow it.
    with stderr_progress(*columns, TimeElapsedColumn(), transient=True) as bar:
        task = bar.add_task("simulate", total=args.cycles)
        if args.rate is not None:
            dt = 1.0 / args.rate
            k = round(T / dt)
            u = cycle.input_at(np.arange(k) * dt)
            edges = np.linspace(0, k, args.cycles + 1).round().astype(int)
            pieces = []
            for j in range(args.cycles):
                if edges[j + 1] > edges[j]:
                    part = simulate_sampled(arm, x0, u[edges[j] : edges[j + 1]], dt)
                    pieces.append((part.t + edges[j] * dt, part.x, part.u))
                    x0 = part.x[-1]
                bar.advance(task)
        else:
            # RK4 steps of at most 1 ms ending on every input sample: the input is
            # linear inside each step, so its kinks cost no accuracy.
            one = np.append(step_grid(np.append(cycle.t, cycle.period), 1e-3)[:-1], cycle.period)
            pieces = []
            for j in range(args.cycles):
                t = one + j * cycle.period
                if j == args.cycles - 1:
                    t[-1] = T  # the grid ends exactly on the requested span
                part = simulate_fixed_step(arm, x0, cycle.input_at, t)
                pieces.append((part.t, part.x, part.u))
                x0 = part.x[-1]
                bar.advance(task)
    # Each piece ends where the next starts: keep that sample once, from the
    # next piece, whose input is the one applied from then on.
    last = len(pieces) - 1
    t_all, x_all, u_all = (
        np.concatenate([p[c] if i == last else p[c][:-1] for i, p in enumerate(pieces)])
        for c in range(3)
    )
    res = SimulationResult(arm, t_all, x_all, u_all)
    q, qd = arm.split(res.x)
    n, m = arm.n, arm.m
    header = ["t", *[f"q{j}" for j in range(1, n + 1)], *[f"qd{j}" for j in range(1, n + 1)]]
    header += [f"u{j}" for j in range(1, m + 1)]
    rows = np.column_stack([res.t, q, qd, res.u])
    text = (
        ",".join(header) + "\n" + "\n".join(",".join(f"{v:.10g}" for v in r) for r in rows) + "\n"
    )
    atomic_write_text(args.output, text)
    console().print(f"wrote {args.output} ({len(rows)} samples, {args.cycles} periods)")
    return 0
