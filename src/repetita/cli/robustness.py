"""``repetita robustness``: certify a cycle or a periodic system against model error, and audit it.

Exit status 0 for a sound result, 3 when the audit refutes the certificate
(an unstable system inside the certified box), 2 for bad input.
"""

from __future__ import annotations

from repetita.cli._common import (
    add_cycle_arguments,
    check_max_step,
    console,
    load_cycle_or_system,
    print_json,
    require_stable,
)

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``robustness`` sub-command: certificate and audit (seed 000, §2.3).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    p = sub.add_parser(
        "robustness",
        help="certify robust open-loop stability (seed 000, Algorithm 1) and audit it",
        description=(
            "Certified margin eps_x against uncertain stiffness, damping, payload mass or "
            "matrix entries, "
            "checked by the Floquet multipliers of vertex and random systems."
        ),
    )
    add_cycle_arguments(p)
    p.add_argument(
        "--uncertainty",
        default=None,
        help="uncertainty TOML ([[parameters]] tables; default: the seed's joint stiffness "
        "bounds on the SCARA)",
    )
    p.add_argument(
        "--stiffness",
        action="append",
        default=[],
        metavar="J=B",
        help="uncertain stiffness on joint J (1-based), bound B in Nm/rad; repeatable "
        "(default: none)",
    )
    p.add_argument(
        "--damping",
        action="append",
        default=[],
        metavar="J=B",
        help="uncertain damping on joint J (1-based), bound B in Nms/rad; repeatable "
        "(default: none)",
    )
    p.add_argument(
        "--mass",
        action="append",
        default=[],
        metavar="J=B",
        help="uncertain payload at the centre of mass of body J (1-based, URDF/MJCF models), "
        "bound B in kg; repeatable (default: none)",
    )
    p.add_argument(
        "--method",
        choices=("paper", "lyapunov", "optimized"),
        default="optimized",
        help="certificate (default: optimized)",
    )
    p.add_argument(
        "--tol",
        type=float,
        default=1e-8,
        help="paper method: singular values of Φ(T) below TOL count as zero (default 1e-8). "
        "Keep it small: on the cycle of 'repetita optimize', 1e-8 certifies eps_x = 0.235, "
        "which the audit confirms; 0.1 claims 2.58, which the audit refutes (exit 3)",
    )
    p.add_argument(
        "--segments",
        type=int,
        default=6,
        help="optimized method: time segments of the certificate's Q(t) (default 6)",
    )
    p.add_argument("--no-audit", action="store_true", help="skip the Floquet audit")
    p.add_argument(
        "--eps-max",
        type=float,
        default=10.0,
        help="largest eps the audit tries, as a fraction of the bounds (default 10)",
    )
    p.add_argument(
        "--random",
        type=int,
        default=16,
        help="random systems drawn in the audit, besides the vertices (default 16)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the random systems (default 0)")
    p.add_argument(
        "--max-step",
        type=float,
        default=None,
        help="largest integration step, s (default: period / 500)",
    )
    p.add_argument(
        "--montecarlo",
        type=int,
        default=0,
        metavar="N",
        help="also simulate N plants drawn from the certified box open-loop on the nonlinear "
        "arm with Coulomb friction and 10 mrad knocks, and report the fraction back within "
        "1 mm in 10 cycles (seeded by --seed; default 0: none)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--plot",
        default=None,
        help="write the plot of eps_bar(t) to this file, .png/.pdf/.svg (default: none)",
    )
    p.set_defaults(func=run)


def _uncertainty(args, n_joints):
    from repetita.robust.uncertainty import (
        SEED_UNCERTAINTY,
        Uncertainty,
        load_uncertainty,
        parse_joint_bound,
    )

    given = [parse_joint_bound(s, "stiffness") for s in args.stiffness]
    given += [parse_joint_bound(s, "damping") for s in args.damping]
    given += [parse_joint_bound(s, "mass") for s in args.mass]
    if args.uncertainty is not None and given:
        from repetita.errors import InputError

        raise InputError("give either --uncertainty or --stiffness/--damping/--mass, not both")
    if args.uncertainty is not None:
        return load_uncertainty(args.uncertainty)
    if given:
        return Uncertainty(tuple(given))
    if n_joints == 2 and (args.model in (None, "scara")):
        return SEED_UNCERTAINTY  # the seed's own case, §3.3
    return None


def _check_args(args):
    from repetita.errors import InputError
    from repetita.outputs import check_plot_file

    if args.plot:
        check_plot_file(args.plot)
    for name in ("tol", "eps_max"):
        value = getattr(args, name)
        if not 0 < value < float("inf"):
            raise InputError(f"--{name.replace('_', '-')} must be a positive number, got {value:g}")
    check_max_step(args.max_step)  # the sign now; the grid once the period is known
    if args.seed < 0:
        raise InputError(f"--seed must be 0 or more, got {args.seed}")
    from repetita import limits
    from repetita.cli._common import refuse_ignored

    refuse_ignored(
        args,
        [
            ("--tol", args.method == "paper", "to --method paper only"),
            ("--segments", args.method == "optimized", "to --method optimized only"),
            ("--eps-max", not args.no_audit, "to the audit, which --no-audit skips"),
            ("--random", not args.no_audit, "to the audit, which --no-audit skips"),
        ],
    )

    limits.check("segments", args.segments, "", "--segments")
    limits.check("random", args.random, "", "--random")
    limits.check("montecarlo", args.montecarlo, "", "--montecarlo")


def run(args) -> int:
    from repetita.errors import EXIT_UNSOUND, InputError
    from repetita.robust.api import certify
    from repetita.robust.system import UncertainSystem, load_uncertain_system

    _check_args(args)
    _check_montecarlo(args)
    if args.system is not None:
        if args.stiffness or args.damping or args.mass:
            raise InputError(
                "--stiffness/--damping/--mass need an arm; a --system takes 'matrix' entries"
            )
        if args.cycle is not None:
            raise InputError("give either a cycle CSV or --system, not both")
        if args.model is not None:
            raise InputError("--model applies to a cycle CSV, not to --system")
        unc = _uncertainty(args, None) if args.uncertainty else None
        usys = load_uncertain_system(args.system, unc)
    else:
        cycle, _, _ = load_cycle_or_system(args, allow_system=False)
        unc = _uncertainty(args, cycle.arm.n)
        if unc is None:
            raise InputError("no uncertainty given: pass --uncertainty U.toml or --stiffness J=B")
        unc.check(cycle.arm.nx, cycle.arm.n, args.uncertainty or "--stiffness/--damping/--mass")
        _check_montecarlo(args, unc)
        usys = UncertainSystem.from_cycle(cycle, unc)
    where = str(args.system if args.system is not None else args.cycle)
    check_max_step(args.max_step, usys.system.period)
    require_stable(usys.system, where, "a robustness certificate", args.max_step)
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    from repetita.progress import stderr_progress

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    with stderr_progress(*columns, transient=True) as bar:
        # The certificate first (no count to show), then the audit's random systems.
        task = bar.add_task(f"certifying ({args.method})", total=None)

        def progress(done, total):
            bar.update(task, description="audit: random systems", completed=done, total=total)

        result = certify(
            usys,
            method=args.method,
            run_audit=not args.no_audit,
            tol=args.tol,
            segments=args.segments,
            eps_max=args.eps_max,
            n_random=args.random,
            seed=args.seed,
            max_step=args.max_step,
            progress=progress,
        )
    if args.montecarlo:
        from repetita.robust.api import monte_carlo_audit

        with stderr_progress(TextColumn("{task.description}"), transient=True) as bar:
            bar.add_task(f"Monte Carlo: {args.montecarlo} plants", total=None)
            result = monte_carlo_audit(result, cycle, unc, args.montecarlo, seed=args.seed)
    if args.plot:
        from repetita.io import save_figure

        save_figure(result.plot(), args.plot)
    status = EXIT_UNSOUND if result.sound is False else 0
    if args.json:
        print_json(result.to_dict())
        return status
    _print_table(result)
    return status


def _print_table(result) -> None:
    from rich.table import Table

    out = console()
    table = Table(title=f"Robustness certificate ({result.method})")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("eps_x (fraction of the bounds)", f"{result.eps_x:.5g}")
    table.add_row("smallest at t (s)", f"{result.certificate.t_min:.4g}")
    for name, b in zip(result.labels, result.bounds):
        table.add_row(f"  certified |{name}|", f"{b * result.eps_x:.4g} (bound {b:g})")
    table.add_row("spectral radius (nominal)", f"{result.spectral_radius:.5g}")
    info = result.certificate.info
    if "eps_refined" in info:
        table.add_row(
            "  sampled / on the grid halved",
            f"{info['eps_sampled']:.5g} / {info['eps_refined']:.5g}",
        )
    if result.audit is not None:
        a = result.audit
        eu = a.eps_unstable
        table.add_row("audit: eps_unstable", "none found" if eu is None else f"{eu:.5g}")
        if eu is not None:
            table.add_row("  found by", a.found_by)
            if a.eps_unstable_sampled is not None and a.eps_unstable_sampled != eu:
                table.add_row("  sampling alone", f"{a.eps_unstable_sampled:.5g}")
        table.add_row("audit: systems checked", str(a.systems_checked))
        br = result.bracket()
        upper = "(none found)" if br["upper"] is None else f"{br['upper']:.7g}"
        share = "" if br["ratio"] is None else f"  ({100 * br['ratio']:.1f} %)"
        table.add_row("bracket", f"{br['lower']:.7g} <= true margin <= {upper}{share}")
        table.add_row("sound", "yes" if result.sound else "NO")
    out.print(table)
    out.print(result.message)
    if result.monte_carlo is not None:
        _print_monte_carlo(result.monte_carlo, out)


def _check_montecarlo(args, unc=None) -> None:
    from repetita.errors import InputError

    if args.montecarlo < 0:
        raise InputError(f"--montecarlo must be non-negative, got {args.montecarlo}")
    if args.montecarlo and args.system is not None:
        raise InputError("--montecarlo needs a cycle CSV: a --system has no nonlinear plant")
    if args.montecarlo:
        from repetita.robust.api import monte_carlo_problem

        problem = monte_carlo_problem(unc)
        if problem:
            raise InputError(f"--montecarlo: {problem}")


def _print_monte_carlo(mc, out) -> None:
    from rich.table import Table

    d = mc.to_dict()
    table = Table(title="Monte Carlo of the nonlinear plant, open loop")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("eps (certified eps_x)", f"{d['eps']:.5g}")
    table.add_row("plants", str(d["n_samples"]))
    table.add_row("Coulomb friction (Nm)", ", ".join(f"{c:g}" for c in d["friction_nm"]))
    table.add_row("knock (mrad)", f"±{1e3 * d['knock_q_rad']:g}")
    table.add_row(
        f"recovered within {1e3 * d['tol_m']:g} mm in {d['cycles']} cycles",
        f"{100 * d['fraction_recovered']:.1f} %",
    )
    table.add_row("settled (periodic)", f"{100 * d['fraction_settled']:.1f} %")
    med = d["median_cycles_to_recover"]
    table.add_row("median cycles to recover", "-" if med is None else f"{med:g}")
    table.add_row("worst final error (mm)", f"{1e3 * d['worst_final_error_m']:.3g}")
    table.add_row("blown up", str(d["blown_up"]))
    out.print(table)
    out.print(mc.message)
