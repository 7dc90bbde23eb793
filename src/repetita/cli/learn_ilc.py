"""``repetita learn ilc``: Cartesian iterative learning control of a redundant arm (seed 002)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from repetita.errors import InputError

__all__ = ["register"]


def register(laws) -> None:
    """Add the ``ilc`` parser to ``repetita learn``.

    Parameters
    ----------
    laws : argparse._SubParsersAction
        The sub-parsers of ``repetita learn``; the new parser's ``func`` runs
        the learning and returns the exit status.
    """
    p = laws.add_parser(
        "ilc",
        help="iterative learning control of a redundant arm (seed 002)",
        description=(
            "Learn the Cartesian feedforward of a repeated end-effector path on the 3R arm of "
            "seed 002 (eqs. 18-19, data 28-30)."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--example",
        choices=("straight", "parabola", "singular", "circle"),
        help="a path of the seed (eq. 31, eq. 32, §5) or a 1 s circle",
    )
    src.add_argument("--path", metavar="PATH.csv", help="a path from a CSV file with t,x,y")
    p.add_argument(
        "--q0",
        metavar="Q1,Q2,Q3",
        help="start configuration at rest, absolute angles in rad (default: the seed's, or the "
        "most manipulable configuration at the path's first point)",
    )
    p.add_argument("--trials", type=int, default=10, help="number of trials (default 10)")
    p.add_argument(
        "--method",
        choices=("deluca", "p", "pd", "norm-optimal"),
        default="deluca",
        help="learning law (default deluca, eq. 19)",
    )
    p.add_argument(
        "--avoidance",
        choices=("on", "off"),
        default="off",
        help="singularity avoidance of eqs. 33-34 (default off)",
    )
    p.add_argument(
        "--avoidance-gain",
        type=float,
        default=0.025,
        metavar="G",
        help="numerator of K_S = G / H(q) in eq. 34, N m (default 0.025 as in the seed)",
    )
    p.add_argument(
        "--no-rotation",
        action="store_true",
        help="learn in x/y instead of tangential/normal components",
    )
    p.add_argument("--outdir", metavar="DIR", help="write result.json and the figures here")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=_run)


def _parse_q0(text: str | None):
    if text is None:
        return None
    try:
        q = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--q0: expected three numbers Q1,Q2,Q3, got {text!r}") from None
    if len(q) != 3 or not all(np.isfinite(q)):
        raise InputError(f"--q0: expected three finite numbers Q1,Q2,Q3, got {text!r}")
    return np.array(q)


def _run(args) -> int:
    from repetita.learning.cartesian import CartesianGains, SingularityAvoidance
    from repetita.learning.paths import csv_path, example_path
    from repetita.learning.redundant import RedundantArmPlant, run_ilc
    from repetita.models import deluca3r

    if args.trials < 1:
        raise InputError(f"--trials must be at least 1, got {args.trials}")
    if not (np.isfinite(args.avoidance_gain) and args.avoidance_gain >= 0):
        raise InputError(f"--avoidance-gain must be finite and >= 0, got {args.avoidance_gain}")
    q0 = _parse_q0(args.q0)
    path = example_path(args.example) if args.example else csv_path(args.path)
    arm = deluca3r()
    if q0 is not None:
        gap = np.linalg.norm(arm.end_effector(q0) - path.position(np.array([0.0]))[0])
        if gap > 1e-3:
            raise InputError(f"--q0 puts the end effector {gap:.3g} m from the path's first point")
    try:
        plant = RedundantArmPlant(
            arm,
            path,
            CartesianGains(rotate=not args.no_rotation),
            q0,
            avoidance=SingularityAvoidance(args.avoidance_gain) if args.avoidance == "on" else None,
        )
    except ValueError as exc:
        raise InputError(str(exc)) from None
    result = run_ilc(plant, args.method, args.trials, progress=True)
    summary = result.summary()
    conv = result.convergence()
    if args.outdir:
        from repetita.io import save_figure, write_json

        out = Path(args.outdir)
        write_json(
            out / "result.json",
            summary
            | {
                "path": path.name,
                "method": args.method,
                "trials": args.trials,
                "q0": plant.q0,
                "avoidance": args.avoidance,
                "avoidance_gain": args.avoidance_gain,
                "rotation": not args.no_rotation,
                "success": result.success,
                "message": result.message,
            }
            | ({"convergence": {k: v for k, v in conv.items() if k != "analysis"}} if conv else {}),
        )
        for stem, fig in result.figures().items():
            save_figure(fig, out / f"{stem}.png")
    if args.json:
        from repetita.io import to_jsonable

        sys.stdout.write(json.dumps(to_jsonable(summary), allow_nan=False) + "\n")
    else:
        _table(result, conv)
    return 0


def _table(result, conv) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"ILC on '{result.name}' ({result.method})")
    for col in ("trial", "RMS error, m", "tangential, m", "normal, m"):
        table.add_column(col, justify="right")
    for k, (a, b, c) in enumerate(
        zip(result.rms_error, result.rms_tangential, result.rms_normal), start=1
    ):
        table.add_row(str(k), f"{a:.3e}", f"{b:.3e}", f"{c:.3e}")
    con = Console()
    con.print(table)
    con.print(f"final / initial RMS error: {result.final_over_initial:.3g}. {result.message}")
    if conv:
        con.print(f"eq. 10 at q0: {conv['analysis'].message}")
        con.print(
            f"eq. 11 limit RMS error (loop at mid-path): {conv['predicted_limit_rms']:.3g} m; "
            f"last trial {conv['last_trial_rms']:.3g} m"
        )
