"""``repetita model``: the parsed model of a preset, TOML, URDF or MJCF file, and its check."""

from __future__ import annotations

from repetita.cli._common import console, print_json

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``model`` sub-command: print a parsed model and its conformance check.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    p = sub.add_parser(
        "model",
        help="show a parsed arm model (preset, TOML, URDF or MJCF) and check it",
        description="Joints in order, actuation, masses and tip of an arm model, and the "
        "result of its conformance check (check_arm). Exit status 1 if the check fails.",
    )
    p.add_argument("model", help="preset name, model or overlay .toml, .urdf, or MJCF .xml")
    p.add_argument("--no-check", action="store_true", help="skip the conformance check")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--suggest-springs",
        default=None,
        metavar="OUT.toml",
        help="write an overlay with joint springs that hold the rest posture against "
        "gravity with every mode decaying (docs/models.md; chains only; default: none)",
    )
    p.add_argument(
        "--rest",
        default=None,
        metavar="Q1,...,QN",
        help="with --suggest-springs: the rest posture, rad or m (default: all zero)",
    )
    p.add_argument(
        "--spring-margin",
        type=float,
        default=2.0,
        help="with --suggest-springs: factor over the Gershgorin bound of gravity, > 1 (default 2)",
    )
    p.add_argument(
        "--min-frequency",
        type=float,
        default=1.0,
        metavar="HZ",
        help="with --suggest-springs: the softest spring's natural frequency, Hz (default 1)",
    )
    p.set_defaults(func=run)


def _summary(params) -> dict:
    """Plain description of the parsed parameters (SI units)."""
    from repetita.models.chain import ChainParams

    if isinstance(params, ChainParams):
        joints = []
        for j, b in zip(params.joints, params.bodies):
            joints.append(
                {
                    "name": j.name,
                    "kind": j.kind,
                    "axis": list(j.axis),
                    "actuated": j.actuated,
                    "motor": j.motor is not None,
                    "stiffness": j.stiffness,
                    "rest": j.rest,
                    "damping": j.damping,
                    "lower": j.lower if abs(j.lower) != float("inf") else None,
                    "upper": j.upper if abs(j.upper) != float("inf") else None,
                    "velocity_limit": (
                        j.velocity_limit if j.velocity_limit != float("inf") else None
                    ),
                    "armature": j.armature
                    + (j.motor.reflected_inertia if j.motor is not None else 0.0),
                    "mass_kg": b.mass,
                    "com_m": list(b.com),
                }
            )
        return {
            "name": params.name,
            "kind": "chain",
            "source": params.source,
            "n": params.n,
            "inputs": params.m,
            "input_kind": params.input_kind,
            "tip": params.tip,
            "gravity_m_s2": list(params.gravity),
            "coordinates": "relative" if params.coordinates is None else "mapped",
            "total_mass_kg": sum(b.mass for b in params.bodies),
            "joints": joints,
            "locked": [{"name": name, "value": value} for name, value in params.locked],
            "ignored": list(params.ignored),
        }
    joints = [
        {
            "name": f"joint{i}",
            "kind": "revolute",
            "actuated": True,
            "motor": lk.motor is not None,
            "stiffness": lk.stiffness,
            "rest": lk.rest_angle,
            "damping": lk.damping,
            "mass_kg": lk.mass,
            "length_m": lk.length,
        }
        for i, lk in enumerate(params.links, start=1)
    ]
    return {
        "name": params.name,
        "kind": "planar",
        "n": params.n,
        "inputs": params.n,
        "input_kind": params.input_kind,
        "tip": "end of the last link",
        "angles": params.angles,
        "total_mass_kg": sum(lk.mass for lk in params.links),
        "joints": joints,
    }


def _checked(params):
    """:func:`~repetita.models.check.check_arm` with one progress line per check on stderr."""
    from repetita.models import Arm
    from repetita.models.check import CHECKS, check_arm
    from repetita.progress import stderr_progress

    with stderr_progress(transient=True) as progress:
        task = progress.add_task("building the model", total=len(CHECKS) + 1)
        arm = Arm(params)

        def advance(name):
            progress.update(task, advance=1, description=f"checking {name.replace('_', ' ')}")

        return check_arm(arm, progress=advance)


def _check_spring_options(args) -> None:
    """Refuse spring options without ``--suggest-springs``, and bad values, before any work."""
    from repetita.errors import InputError

    given = [
        name
        for name, value, default in (
            ("--rest", args.rest, None),
            ("--spring-margin", args.spring_margin, 2.0),
            ("--min-frequency", args.min_frequency, 1.0),
        )
        if value != default
    ]
    if args.suggest_springs is None:
        if given:
            raise InputError(f"{given[0]} applies to --suggest-springs; give both or neither")
        return
    from repetita.outputs import check_output_file

    check_output_file(args.suggest_springs, "--suggest-springs", suffixes=(".toml",))
    if not (args.spring_margin > 1.0 and args.spring_margin < float("inf")):
        raise InputError(f"--spring-margin must be a number above 1, got {args.spring_margin:g}")
    if not (args.min_frequency > 0.0 and args.min_frequency < float("inf")):
        raise InputError(f"--min-frequency must be a positive number, got {args.min_frequency:g}")


def _write_springs(args, params, out) -> None:
    """Suggest springs (:func:`repetita.models.springs.suggest_springs`) and write the overlay."""
    import numpy as np

    from repetita.errors import InputError
    from repetita.models.chain import ChainParams
    from repetita.models.springs import SpringOptions, suggest_springs, write_spring_overlay

    if not isinstance(params, ChainParams):
        raise InputError("--suggest-springs needs a chain (a URDF, MJCF or overlay model)")
    if args.rest is None:
        posture = np.zeros(params.n)
    else:
        try:
            posture = np.array([float(v) for v in args.rest.split(",")])
        except ValueError:
            raise InputError(f"--rest must be {params.n} numbers separated by commas") from None
        if posture.shape != (params.n,) or not np.all(np.isfinite(posture)):
            raise InputError(f"--rest needs {params.n} finite numbers, one per joint")
    options = SpringOptions(args.spring_margin, 2.0 * np.pi * args.min_frequency)
    suggestion = suggest_springs(params, posture, options)
    if not suggestion.success:
        raise InputError(f"no springs written: {suggestion.message}")
    write_spring_overlay(args.suggest_springs, args.model, suggestion)
    out.print(f"wrote the springs to {args.suggest_springs}: {suggestion.message}")
    for name in suggestion.added_damping:
        out.print(f"joint {name} had no damping: given 2·ζ·√(k M) with ζ = 0.1")


def run(args) -> int:
    from repetita.models.loader import load_params

    _check_spring_options(args)
    params = load_params(args.model)
    if args.suggest_springs is not None:
        _write_springs(args, params, console(stderr=args.json))
    summary = _summary(params)
    report = None
    if not args.no_check:
        report = _checked(params)
        summary["check"] = {
            "success": report.success,
            "message": report.message,
            "items": [
                {
                    "name": i.name,
                    "value": i.value,
                    "bound": i.bound,
                    "relation": "at_least" if i.at_least else "at_most",
                    "holds": i.passed,
                }
                for i in report.items
            ],
        }
    status = 0 if report is None or report.success else 1
    if args.json:
        print_json(summary)
        return status
    from rich.table import Table

    out = console()
    where = f" from {summary['source']}" if summary.get("source") else ""
    out.print(
        f"[bold]{summary['name']}[/]{where}: {summary['n']} joints, {summary['inputs']} inputs "
        f"({summary['input_kind']}), {summary['total_mass_kg']:.4g} kg moving, tip "
        f"'{summary['tip']}'"
    )
    table = Table(title="joints, base outwards (the order of cycle CSV columns)")
    chain = summary["kind"] == "chain"
    cols = ["#", "joint", "kind", "actuated", "mass kg", "stiffness", "damping"]
    for col in cols + (["armature"] if chain else []):
        table.add_column(col)
    for i, j in enumerate(summary["joints"], start=1):
        act = ("motor" if j["motor"] else "yes") if j["actuated"] else "no"
        row = [
            str(i),
            j["name"],
            j["kind"],
            act,
            f"{j['mass_kg']:.4g}",
            f"{j['stiffness']:g}",
            f"{j['damping']:g}",
        ]
        table.add_row(*row, *([f"{j['armature']:g}"] if chain else []))
    out.print(table)
    if summary.get("locked"):
        locked = ", ".join(f"{lk['name']} = {lk['value']:g}" for lk in summary["locked"])
        out.print(f"locked out of the model: {locked}")
    for line in summary.get("ignored", []):
        out.print(f"ignored: {line}")
    limited = [
        j for j in summary["joints"] if j.get("lower") is not None or j.get("velocity_limit")
    ]
    if limited:
        # The file's limits, which inverse kinematics and the design keep to.
        lim = Table(title="joint limits from the file (kept by IK and the design)")
        for col in ("joint", "lower", "upper", "max speed"):
            lim.add_column(col, justify="left" if col == "joint" else "right")
        unit = {"revolute": ("rad", "rad/s"), "prismatic": ("m", "m/s")}
        for j in limited:
            pos, vel = unit[j["kind"]]
            lo, hi, v = j["lower"], j["upper"], j["velocity_limit"]
            lim.add_row(
                j["name"],
                "none" if lo is None else f"{lo:.4g} {pos}",
                "none" if hi is None else f"{hi:.4g} {pos}",
                "none" if v is None else f"{v:.4g} {vel}",
            )
        out.print(lim)
    if report is not None:
        check = Table(title=f"conformance check: {report.message}")
        for col in ("check", "value", "bound", "holds"):
            check.add_column(col, justify="left" if col == "check" else "right")
        for item in report.items:
            check.add_row(
                item.name,
                f"{item.value:.3g}",
                f"{item.relation} {item.bound:.3g}",
                "yes" if item.passed else "NO",
            )
        out.print(check)
    return status
