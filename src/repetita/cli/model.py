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


def run(args) -> int:
    from repetita.models import Arm
    from repetita.models.loader import load_params

    params = load_params(args.model)
    summary = _summary(params)
    report = None
    if not args.no_check:
        from repetita.models.check import check_arm

        report = check_arm(Arm(params))
        summary["check"] = {
            "success": report.success,
            "message": report.message,
            "items": [
                {"name": i.name, "value": i.value, "tolerance": i.tolerance, "passed": i.passed}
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
    for col in ("#", "joint", "kind", "actuated", "mass kg", "stiffness", "damping"):
        table.add_column(col)
    for i, j in enumerate(summary["joints"], start=1):
        act = ("motor" if j["motor"] else "yes") if j["actuated"] else "no"
        table.add_row(
            str(i),
            j["name"],
            j["kind"],
            act,
            f"{j['mass_kg']:.4g}",
            f"{j['stiffness']:g}",
            f"{j['damping']:g}",
        )
    out.print(table)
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
        for col in ("check", "value", "tolerance", ""):
            check.add_column(col)
        for item in report.items:
            check.add_row(
                item.name,
                f"{item.value:.3g}",
                f"{item.tolerance:.3g}",
                "ok" if item.passed else "FAIL",
            )
        out.print(check)
    return status
