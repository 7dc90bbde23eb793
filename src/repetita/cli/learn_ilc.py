"""``repetita learn ilc``: Cartesian iterative learning control of a redundant arm (seed 002).

With ``--log DIR`` nothing is simulated: the trials logged on the hardware are
replayed through the law (:mod:`repetita.hardware`) and the feedforward
of the next trial is written to ``-o FILE.csv``."""

from __future__ import annotations

import sys
from pathlib import Path

from repetita.errors import InputError

__all__ = ["ilc_outputs", "register"]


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
        choices=("straight", "parabola", "singular", "circle", "circle3d"),
        help="a path of the seed (eq. 31, eq. 32, §5), a 1 s circle, or a 2 s circle in a "
        "tilted plane for a spatial arm (circle3d)",
    )
    src.add_argument(
        "--path",
        metavar="PATH.csv",
        help="a path from a CSV file with t,x,y (planar arm) or t,x,y,z (spatial arm)",
    )
    p.add_argument(
        "--model",
        metavar="MODEL",
        help="the arm: preset name, model TOML, .urdf, MJCF .xml or overlay TOML "
        "(default: deluca3r, the 3R arm of seed 002)",
    )
    p.add_argument(
        "--q0",
        metavar="Q1,Q2,...",
        help="start configuration at rest, one angle per joint in rad (default: the seed's, or "
        "at the path's first point the most manipulable configuration (planar) or, from the "
        "one nearest the middle of the joint limits, the one it rests in with the tip held "
        "there (spatial))",
    )
    # None marks "not given", so that --log can reject it.
    p.add_argument("--trials", type=int, default=None, help="number of trials (default 10)")
    p.add_argument(
        "--method",
        # = repetita.ilc.run.METHODS, kept literal so that building the
        # parser does not import CasADi; a unit test checks that the two agree.
        choices=("deluca", "deluca-designed", "p", "pd", "norm-optimal"),
        default="deluca",
        help="learning law (default deluca, eq. 19 with eq. 30; deluca-designed: α̂ designed "
        "from W(s))",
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
        "--gains",
        choices=("published", "arm"),
        default=None,
        help="feedback gains: published (eq. 29; on a spatial chain 200 N/m, 40 N s/m and "
        "3 N m s/rad per joint) or arm (from the arm's task inertia, joint inertias and "
        "springs at the start posture) (default: the plant file's gains, else published)",
    )
    p.add_argument(
        "--bandwidth",
        type=float,
        default=None,
        metavar="RAD_S",
        help="with --gains arm: the loop's bandwidth, rad/s (default 10)",
    )
    p.add_argument(
        "--damping-ratio",
        type=float,
        default=None,
        metavar="Z",
        help="with --gains arm: the damping ratio of the task and joint modes (default 1)",
    )
    p.add_argument(
        "--no-rotation",
        action="store_true",
        help="learn in x/y instead of tangential/normal components",
    )
    p.add_argument(
        "--plant",
        metavar="PLANT.toml",
        help="plant settings: engine (compiled or mujoco, any arm), per-joint (or one for "
        "all) mass_scale, inertia_scale, extra_stiffness and damping_scale, coulomb, "
        "armature and [sensor] (mujoco) (default: the model itself)",
    )
    p.add_argument(
        "--outdir",
        metavar="DIR",
        help="folder for the results: result.json, the figures, report.html and manifest.json "
        "(default: none written)",
    )
    p.add_argument(
        "--animation",
        metavar="FILE",
        help="also write the end effector converging trial by trial as "
        "FILE.gif or FILE.mp4 (default: none)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--target-reduction",
        type=float,
        default=None,
        metavar="R",
        help="target: RMS error at most R times trial 1's over the last --window trials, "
        "else success is false and the exit status 4 (default 0.1)",
    )
    p.add_argument(
        "--window",
        type=int,
        default=None,
        help="trials over which convergence is judged: max, median, trend, bursts "
        "(default 10, at most the second half of the run)",
    )
    p.add_argument(
        "--soft-joint-limits",
        action="store_true",
        help="note a crossing of the model file's joint limits and go on, for studies "
        "(default: a crossing stops the run, exit 4)",
    )
    p.add_argument(
        "--log",
        metavar="DIR",
        help="replay the hardware trials logged in DIR (plant.toml with outputs x,y for a "
        "planar arm or x,y,z for a spatial one, trial_000.csv, ...) and write the next "
        "feedforward to -o FILE.csv; nothing is simulated (default: simulate)",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE.csv",
        help="with --log: the CSV of the next feedforward (t,ff1,ff2 planar; t,ff1,ff2,ff3 "
        "spatial); required there, no default",
    )
    p.add_argument(
        "--write-logs",
        metavar="DIR",
        help="also write every simulated trial to DIR in the logged format (default: none)",
    )
    p.add_argument(
        "--ff-rtol",
        type=float,
        default=None,
        help="with --log: relative tolerance between the logged and the proposed "
        "feedforward (default 1e-6)",
    )
    p.set_defaults(func=_run)


def ilc_outputs(d: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Names and units of the outputs of an ILC log for a tip with ``d`` coordinates.

    The measured end-effector position in world axes.

    Parameters
    ----------
    d : int
        2 (planar arm) or 3 (spatial chain).

    Returns
    -------
    (tuple of str, tuple of str)
        ``("x", "y")`` or ``("x", "y", "z")``, and metres for each.
    """
    names = ("x", "y", "z")[:d]
    return names, ("m",) * d


def _parse_q0(text: str | None, n: int = 3):
    import numpy as np

    if text is None:
        return None
    try:
        q = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--q0: expected {n} numbers Q1,...,Q{n}, got {text!r}") from None
    if len(q) != n or not all(np.isfinite(q)):
        raise InputError(f"--q0: expected {n} finite numbers Q1,...,Q{n}, got {text!r}")
    return np.array(q)


def _plant(args):
    """The simulated arm of the options (with --log: the model of the arm) and the path."""
    import numpy as np

    from repetita.cli._common import refuse_ignored
    from repetita.config import load_toml
    from repetita.models.loader import load_arm
    from repetita.paths import csv_path, example_path
    from repetita.plants.cartesian import SingularityAvoidance, task_dimension
    from repetita.plants.factory import make_ilc_plant
    from repetita.plants.ilc_params import ilc_plant_params_from_mapping

    refuse_ignored(args, [("--avoidance-gain", args.avoidance == "on", "with --avoidance on only")])
    if not (np.isfinite(args.avoidance_gain) and args.avoidance_gain >= 0):
        raise InputError(f"--avoidance-gain must be finite and >= 0, got {args.avoidance_gain}")
    arm = load_arm(getattr(args, "model", None) or "deluca3r")
    q0 = _parse_q0(args.q0, arm.n)
    params = None
    if getattr(args, "plant", None) is not None:
        params = ilc_plant_params_from_mapping(load_toml(args.plant), str(args.plant))
        if params.substeps is not None:
            from repetita import limits

            limits.check("substeps", params.substeps, str(args.plant), "substeps")
    path = example_path(args.example) if args.example else csv_path(args.path)
    d = task_dimension(arm)
    if path.dim != d:
        kind = "t,x,y,z" if d == 3 else "t,x,y"
        raise InputError(
            f"path '{path.name}' has {path.dim} coordinates but the arm's tip has {d}: "
            f"give a {kind} path"
        )
    if q0 is None and path.q0 is not None and len(path.q0) != arm.n:
        # The example's own start posture is the seed's arm's, not this one's.
        raise InputError(
            f"--example {args.example} starts from the {len(path.q0)}-joint posture of seed 002; "
            f"for this {arm.n}-joint arm give --q0 Q1,...,Q{arm.n}"
        )
    if q0 is not None:
        gap = np.linalg.norm(arm.end_effector(q0) - path.position(np.array([0.0]))[0])
        if gap > 1e-3:
            raise InputError(f"--q0 puts the end effector {gap:.3g} m from the path's first point")
    _check_memory(args, arm, path, params)
    try:
        gains, q0 = _gains(args, arm, path, params, q0)
        plant = make_ilc_plant(
            arm,
            path,
            gains,
            q0,
            params,
            avoidance=SingularityAvoidance(args.avoidance_gain) if args.avoidance == "on" else None,
        )
    except ValueError as exc:
        where = f"{args.plant}: " if params is not None else ""
        raise InputError(f"{where}{exc}") from None
    for note in getattr(plant, "notes", ()):
        print(f"note: {note}", file=sys.stderr)
    return plant, path


def _gains(args, arm, path, params, q0):
    """The feedback gains of ``--gains`` (else the plant file's), and the start posture."""

    from repetita.paths import start_configuration
    from repetita.plants.cartesian import select_gains

    rule = args.gains or (params.gains if params is not None else None) or "published"
    if rule != "arm":
        for flag, value in (
            ("--bandwidth", args.bandwidth),
            ("--damping-ratio", args.damping_ratio),
        ):
            if value is not None:
                raise InputError(f"{flag} applies to --gains arm only")
    from repetita.plants.ilc_params import loop_setting_problem

    for flag, value in (("--bandwidth", args.bandwidth), ("--damping-ratio", args.damping_ratio)):
        problem = None if value is None else loop_setting_problem(flag[2:].replace("-", "_"), value)
        if problem is not None:
            raise InputError(f"{flag} {problem}")
    from_file = params is not None and params.gains == "arm" and args.gains in (None, "arm")
    bandwidth = (
        args.bandwidth if args.bandwidth is not None else (params.bandwidth if from_file else None)
    )
    ratio = (
        args.damping_ratio
        if args.damping_ratio is not None
        else (params.damping_ratio if from_file else None)
    )
    if rule == "arm" and q0 is None:
        # The posture the plant would start from (RedundantArmPlant's default).
        q0 = start_configuration(arm, path)
    gains = select_gains(
        arm, q0, rule, bandwidth=bandwidth, damping_ratio=ratio, rotate=not args.no_rotation
    )
    return gains, q0


def _check_memory(args, arm, path, params) -> None:
    """Refuse, before the plant is built, a run whose arrays cannot fit (issue 23)."""
    from repetita.ilc.memory import check_ilc_memory, estimate_ilc_memory

    # The factory's sample time and the compiled engine's default substeps.
    samples = round(path.duration / 0.025) + 1
    substeps = (params.substeps if params is not None else None) or 8
    est = estimate_ilc_memory(
        arm.n,
        arm.task_dim,
        samples,
        substeps,
        args.trials or 1,
        args.method,
        plants=1 if params is None else 2,
    )
    try:
        check_ilc_memory(est)
    except ValueError as exc:
        raise InputError(f"path '{path.name}': {exc}") from None


def _run(args) -> int:
    from repetita.cli._common import learning_status
    from repetita.ilc.run import run_ilc

    if args.log is not None:
        if args.animation is not None:
            raise InputError("--animation applies to simulation; with --log nothing moves")
        return _run_logged(args)
    if args.animation is not None:
        from repetita.report.animate import check_animation_path

        check_animation_path(args.animation)
    for flag, value in (("-o/--output", args.output), ("--ff-rtol", args.ff_rtol)):
        if value is not None:
            raise InputError(f"{flag} applies to --log only (results go to --outdir)")
    if args.trials is None:
        args.trials = 10
    from repetita import limits

    limits.check("trials", args.trials, "", "--trials")
    judged = _judgement(args)
    from repetita.cli._common import check_learning_outputs

    check_learning_outputs(args)
    plant, path = _plant(args)
    if not args.outdir:
        result = run_ilc(plant, args.method, args.trials, progress=True, **judged)
    else:
        from repetita.cli._common import open_results_folder

        model_file = args.model if args.model and Path(args.model).is_file() else None
        with open_results_folder(args, args.outdir, [args.path, args.plant, model_file]) as folder:
            result = run_ilc(plant, args.method, args.trials, progress=True, **judged)
            _write_outdir(args, result, plant, path)
            from repetita.writers.ilc import write_ilc_animation

            write_ilc_animation(result, Path(args.outdir) / "animation.html")
            folder.status = learning_status(result.success)
    if args.animation is not None:
        from repetita.report.animate import save_animation
        from repetita.writers.ilc import ilc_animation

        save_animation(ilc_animation(result), args.animation)
    if args.write_logs is not None:
        from repetita.hardware import LogInfo, write_log

        outputs, units = ilc_outputs(plant.task_dim)
        write_log(args.write_logs, LogInfo(True, outputs, units), result.history.trials)
    summary = result.summary()
    conv = result.convergence()
    if args.json:
        from repetita.cli._common import print_json

        print_json(summary)
    else:
        _table(result, conv)
    return learning_status(result.success)


def _write_outdir(args, result, plant, path) -> None:
    """``result.json`` and the figures of a simulated run in ``--outdir``."""
    from repetita.io import save_figure, write_json

    summary = result.summary()
    conv = result.convergence()
    out = Path(args.outdir)
    write_json(
        out / "result.json",
        summary
        | {
            "path": path.name,
            "model": plant.arm.params.name,
            "method": args.method,
            "trials": args.trials,
            "q0": plant.q0,
            "avoidance": args.avoidance,
            "avoidance_gain": args.avoidance_gain,
            "rotation": not args.no_rotation,
            "plant": None if args.plant is None else str(args.plant),
            "success": result.success,
            "message": result.message,
            # How near each trial came to a singularity (H of eq. 34, m² planar, m³
            # spatial) and how fast the joints moved: the figures of docs/ilc.md.
            "min_manipulability_per_trial": result.min_manipulability,
            "peak_joint_speed_rad_s": result.peak_joint_speed,
        }
        | ({"convergence": {k: v for k, v in conv.items() if k != "analysis"}} if conv else {}),
    )
    from repetita.hardware import write_feedforward_csv

    # The feedforward to keep: after a divergence, the last good one.
    write_feedforward_csv(out / "feedforward.csv", plant.t, result.history.feedforward)
    for stem, fig in result.figures().items():
        save_figure(fig, out / f"{stem}.png")


def _mm(*values_m) -> list[str]:
    """Table cells in mm, four significant digits (errors span 1e-5 to 1e-1 m)."""
    return [f"{1e3 * v:.4g}" for v in values_m]


def _table(result, conv) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"ILC on '{result.name}' ({result.method})")
    cols = [result.rms_error, result.rms_tangential, result.rms_normal]
    names = ["trial", "RMS error (mm)", "tangential (mm)", "normal (mm)"]
    if result.rms_binormal is not None:
        cols.append(result.rms_binormal)
        names.append("binormal (mm)")
    for col in names:
        table.add_column(col, justify="right")
    for k, row in enumerate(zip(*cols), start=1):
        table.add_row(str(k), *_mm(*row))
    con = Console()
    con.print(table)
    con.print(f"final / initial RMS error: {result.final_over_initial:.3g}. {result.message}")
    v = result.verdict
    if v is not None:
        con.print(
            f"trials {v.first}–{v.first + v.window - 1}: RMS error over trial 1's median "
            f"{v.median:.3g}, max {v.max:.3g}, trend {v.trend:+.2g} per trial; "
            + (f"converged within {v.target:g}" if v.converged else f"not converged ({v.reason})")
        )
    if conv:
        con.print(f"eq. 10 at q0: {conv['analysis'].message}")
        con.print(
            "eq. 11 limit RMS error (loop at mid-path): "
            f"{1e3 * conv['predicted_limit_rms']:.3g} mm; "
            f"last trial {1e3 * conv['last_trial_rms']:.3g} mm"
        )


def _judgement(args) -> dict:
    """``run_ilc``'s target, window and joint-limit mode from the options, checked."""
    from repetita.ilc.run import DEFAULT_REDUCTION
    from repetita.settled import DEFAULT_WINDOW

    r = DEFAULT_REDUCTION if args.target_reduction is None else args.target_reduction
    if not 0 < r < float("inf"):
        raise InputError(f"--target-reduction must be a positive ratio, got {r:g}")
    w = DEFAULT_WINDOW if args.window is None else args.window
    if w < 1:
        raise InputError(f"--window must be at least 1, got {w}")
    limits = "soft" if args.soft_joint_limits else "hard"
    return {"reduction": r, "window": w, "joint_limits": limits}


def _run_logged(args) -> int:
    """Replay the logged trials of ``args.log`` and write the next feedforward."""
    import numpy as np

    from repetita.cli._common import check_log_mode, learning_status
    from repetita.hardware import (
        FEEDFORWARD_RTOL,
        LoggedPlant,
        next_feedforward,
        read_log_info,
        write_feedforward_csv,
    )
    from repetita.ilc.run import make_learner

    out_path = check_log_mode(
        args,
        {
            "--trials": args.trials,
            "--outdir": args.outdir,
            "--write-logs": args.write_logs,
            "--plant": args.plant,
            "--target-reduction": args.target_reduction,
            "--window": args.window,
            "--soft-joint-limits": args.soft_joint_limits or None,
        },
    )
    if args.method == "pd":
        # PD-type ILC uses the error rate R ė, which a log of positions does not hold.
        raise InputError("--method pd needs the error rate, which the log does not hold")
    info = read_log_info(args.log)
    where = Path(args.log) / "plant.toml"
    if not info.resets:
        raise InputError(f"{where}: resets = false is a repetitive-control log; use 'learn rc'")
    # The simulated arm here is only the model: it gives the reference, the task
    # frame and, for norm-optimal ILC, the lifted linearisation. Nothing is run on it
    # except that linearisation.
    model, path = _plant(args)
    d = model.task_dim
    outputs = ilc_outputs(d)[0]
    if info.outputs != outputs:
        kind = "planar" if d == 2 else "spatial"
        raise InputError(
            f"{where}: ILC on this {kind} arm needs outputs {list(outputs)} (end effector, "
            f"world axes), got {list(info.outputs)}"
        )
    plant = LoggedPlant(
        args.log,
        model.t,
        model.p_ref,
        frame=model.rotation(),
        rtol=FEEDFORWARD_RTOL if args.ff_rtol is None else args.ff_rtol,
    )
    n = plant.n_trials
    if n == 0:
        ff, history = model.initial_feedforward(), None
        message = "no trial logged yet: wrote the zero feedforward of trial 0 (seed 002, §5)"
    else:
        ff, history = next_feedforward(plant, make_learner(args.method, model))
        message = f"replayed {len(history.trials)} of {n} logged trials" + (
            "" if history.success else f"; {history.message}"
        )
    out = write_feedforward_csv(out_path, model.t, ff)
    success = history is None or history.success
    trials = () if history is None else history.trials
    # Tangential, normal (and binormal) components in the path's frame, as in simulation.
    R = model.path.frame_rotation(model.t)
    comp = np.array(
        [np.sqrt(np.mean(np.einsum("kij,kj->ki", R, tr.error) ** 2, axis=0)) for tr in trials]
    ).reshape(-1, d)
    rms = [tr.rms_error for tr in trials]
    if args.json:
        from repetita.cli._common import print_json

        obj = {
            "method": args.method,
            "trials": len(trials),
            "next_trial": n,
            "rms_error_m": rms,
            "rms_tangential_m": comp[:, 0],
            "rms_normal_m": comp[:, 1],
            **({"rms_binormal_m": comp[:, 2]} if d == 3 else {}),
            "success": success,
            "message": message,
            "stopped_at": None if history is None else history.stopped_at,
            "output": str(out),
        }
        print_json(obj)
        return learning_status(success)
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"logged trials in {args.log} on '{path.name}' ({args.method})")
    cols = ["trial", "RMS error (mm)", "tangential (mm)", "normal (mm)"]
    for col in cols + (["binormal (mm)"] if d == 3 else []):
        table.add_column(col, justify="right")
    for k, (a, c) in enumerate(zip(rms, comp), start=1):
        table.add_row(str(k), *_mm(a, *c))
    con = Console()
    con.print(table)
    con.print(message)
    con.print(f"wrote the next feedforward to {out}")
    return learning_status(success)
