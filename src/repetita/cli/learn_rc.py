"""``repetita learn rc``: repetitive control of the open-loop input (seed 000 §2.4),
then the open-loop check with the feedback off.

With ``--log DIR`` nothing is simulated: the trials logged on the hardware are
replayed through the law (:mod:`repetita.hardware`) and the feedforward
of the next cycle is written to ``-o FILE.csv``."""

from __future__ import annotations

import sys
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
        "--plant",
        type=Path,
        default=None,
        help="plant settings TOML: engine (compiled or mujoco), mismatch, friction, payload, "
        "sensors (default: the built-in plant)",
    )
    p.add_argument(
        "--law", choices=("seed", "model"), default="model", help="learning law (default model)"
    )
    # None marks "not given", so that --log can reject the simulation options.
    p.add_argument("--cycles", type=int, default=None, help="learning cycles (default 40)")
    p.add_argument(
        "--open-loop-cycles",
        type=int,
        default=None,
        help="open-loop cycles after learning, at least (default 6); the run goes on past the "
        "predicted recovery and until the arm is back within 1 mm, up to 30 cycles",
    )
    p.add_argument(
        "--gain-scale",
        type=float,
        default=None,
        help="seed law only: factor on the Table 2 gains (default 1)",
    )
    p.add_argument(
        "--outdir",
        type=Path,
        default=None,
        metavar="DIR",
        help="folder for the results: learned_input.csv, history.csv, history.json, "
        "settings.json, the figures and manifest.json (default: none written)",
    )
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        metavar="FILE.csv",
        help="with --log: the CSV of the next feedforward (t,ff1,ff2); required there, no default",
    )
    p.add_argument(
        "--tol",
        type=float,
        default=None,
        metavar="MM",
        help="target: pick and place errors within MM millimetres over the last --window "
        "cycles, else success is false and the exit status 4 (default 1)",
    )
    p.add_argument(
        "--window",
        type=int,
        default=None,
        help="cycles over which convergence is judged: max, median, trend, bursts "
        "(default 10, at most the second half of the run)",
    )
    p.add_argument(
        "--input-bound",
        type=float,
        nargs="+",
        default=None,
        metavar="U",
        help="|u_j| <= U the learning keeps to, V, one value or one per joint (default: the "
        "cycle's design bound, else the plant's voltage_limit)",
    )
    p.add_argument(
        "--soft-joint-limits",
        action="store_true",
        help="note a crossing of the model file's joint limits and go on, for studies "
        "(default: a crossing stops the run, exit 4)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument(
        "--animation",
        type=Path,
        default=None,
        metavar="FILE",
        help="also write the arm running the learned input open-loop as "
        "FILE.gif or FILE.mp4 (default: none)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--log",
        type=Path,
        default=None,
        metavar="DIR",
        help="replay the hardware cycles logged in DIR (plant.toml, trial_000.csv, ...) and "
        "write the next feedforward to -o FILE.csv; nothing is simulated (default: simulate)",
    )
    p.add_argument(
        "--write-logs",
        type=Path,
        default=None,
        metavar="DIR",
        help="also write every simulated learning cycle to DIR in the logged format "
        "(default: none)",
    )
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        help="with --log: sample time, s (default: from trial_000.csv, else 0.002)",
    )
    p.add_argument(
        "--ff-rtol",
        type=float,
        default=None,
        help="with --log: relative tolerance between the logged and the proposed "
        "feedforward (default 1e-6)",
    )
    p.set_defaults(func=_run)


#: Outputs of a repetitive-control log: the measured joint angles and velocities.
RC_OUTPUTS = ("q1", "q2", "qd1", "qd2")
RC_UNITS = ("rad", "rad", "rad/s", "rad/s")


def _gain_scale(args) -> float:
    """The factor on the seed law's gains; an error with the model law, which has none."""
    if args.gain_scale is None:
        return 1.0
    if args.law != "seed":
        raise InputError(f"--gain-scale applies to --law seed; the {args.law} law has no gains")
    if not args.gain_scale >= 0:
        raise InputError(f"--gain-scale must be non-negative, got {args.gain_scale:g}")
    return args.gain_scale


def _check_judgement(args) -> None:
    """Check --tol, --window and --input-bound; set their defaults."""
    if args.tol is None:
        args.tol = 1.0
    if not (args.tol > 0 and args.tol < float("inf")):
        raise InputError(f"--tol must be a positive number of mm, got {args.tol:g}")
    if args.window is None:
        args.window = 10
    if args.window < 1:
        raise InputError(f"--window must be at least 1, got {args.window}")
    if args.input_bound is not None:
        bad = [v for v in args.input_bound if not (v > 0 and v < float("inf"))]
        if bad or len(args.input_bound) not in (1, 2):
            raise InputError(
                f"--input-bound needs 1 or 2 positive finite values (V), got {args.input_bound}"
            )


def _load(args):
    # Check the cheap options before importing the numerics.
    for name in ("dt", "ff_rtol"):
        if getattr(args, name) is not None:
            raise InputError(f"--{name.replace('_', '-')} applies to --log only")
    if args.cycles is None:
        args.cycles = 40
    if args.open_loop_cycles is None:
        args.open_loop_cycles = 6
    from repetita import limits

    limits.check("cycles", args.cycles, "", "--cycles")
    limits.check("open_loop_cycles", args.open_loop_cycles, "", "--open-loop-cycles")
    _check_judgement(args)
    args.gain_scale = _gain_scale(args)
    from repetita.cli._common import check_learning_outputs

    check_learning_outputs(args)
    from repetita.config import load_toml
    from repetita.cycles import samples_per_period
    from repetita.plants.rc_params import ScaraPlantParams, plant_params_from_mapping

    cycle = _load_cycle(args)
    n = cycle.arm.n
    if args.plant is not None:
        params = plant_params_from_mapping(load_toml(args.plant), str(args.plant))
    elif n == 2 and cycle.arm.params.input_kind == "voltage":
        params = ScaraPlantParams()
    else:
        raise InputError(
            f"a {n}-joint {cycle.arm.params.input_kind}-driven arm needs --plant PLANT.toml: "
            "the default plant is the SCARA's (docs/repetitive.md)"
        )
    try:
        params = params.for_joints(n)
    except ValueError as exc:
        raise InputError(f"{args.plant}: {exc}") from None
    samples_per_period(cycle.period, params.dt, InputError)
    from repetita import limits

    where = str(args.plant) if args.plant is not None else "the default plant"
    if params.substeps is not None:
        limits.check("substeps", params.substeps, where, "substeps")
    # Every sample of every cycle is kept, and each takes `substeps` steps (a plant
    # that chooses its own step from the arm is counted at one step a sample here).
    substeps = params.substeps or 1
    limits.check_count(
        "samples",
        (args.cycles + args.open_loop_cycles) * cycle.period / params.dt * substeps,
        f"{where}: {args.cycles} cycles of {cycle.period:g} s at dt {params.dt:g} s "
        f"with {substeps} substeps",
        "steps",
    )
    if params.engine == "mujoco":
        from repetita.plants.mjcf_chain import actuator_note

        note = actuator_note(cycle.arm.params)
        if note:
            print(f"note: {note}", file=sys.stderr)
    return cycle, params


def _load_cycle(args):
    from repetita.cli._common import load_cycle_or_system
    from repetita.cycles import seed_cycle

    if args.cycle is None:
        if args.model not in (None, "scara"):
            raise InputError("--model needs a CYCLE.csv")
        cycle = seed_cycle()
    else:
        cycle, _, _ = load_cycle_or_system(args, allow_system=False)
    if args.cycle is not None:
        from repetita.cli._common import require_stable

        require_stable(cycle, str(args.cycle), "repetitive control")
    return cycle


def _run(args) -> int:
    from repetita.cli._common import console, learning_status, print_json
    from repetita.writers.rc import write_repetitive

    if args.log is not None:
        if args.animation is not None:
            raise InputError("--animation applies to simulation; with --log nothing moves")
        return _run_logged(args)
    if args.output is not None:
        raise InputError("-o/--output applies to --log only (results go to --outdir DIR)")
    if args.animation is not None:
        from repetita.report.animate import check_animation_path

        check_animation_path(args.animation)
    cycle, params = _load(args)
    if args.outdir is None:
        result = _learn(args, cycle, params)
    else:
        from repetita.cli._common import open_results_folder

        with open_results_folder(args, args.outdir, _inputs(args)) as folder:
            result = _learn(args, cycle, params)
            write_repetitive(result, args.outdir, cycle, params, plots=not args.no_plots)
            folder.status = learning_status(result.success)
    if args.animation is not None:
        from repetita.report.animate import repetitive_animation, save_animation

        save_animation(repetitive_animation(result, cycle), args.animation)
    if args.write_logs is not None:
        from repetita.hardware import LogInfo, write_log

        info = LogInfo(False, RC_OUTPUTS, RC_UNITS, params.sensor.delay)
        write_log(args.write_logs, info, result.history.trials)
    if args.json:
        print_json(result.to_dict())
        return learning_status(result.success)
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
    out.print(_window_sentence(result))
    out.print(_input_sentence(result))
    out.print(_recovery_sentence(result))
    out.print(_targets_sentence(result))
    if result.predicted_without_friction is not None:
        wo = result.predicted_without_friction.cycles_to_recover
        out.print(
            "without the identified Coulomb friction the prediction would be "
            + (f"{wo} cycles" if wo is not None else "more than the cycles run")
            + " (friction holds the arm in the dwells)"
        )
    rad = result.radius
    out.print(
        f"{rad.message}, whatever its direction (the {_model_name(result)}'s cycle, "
        f"largest multiplier {rad.spectral_radius:.3f})"
    )
    out.print(result.message)
    if args.outdir is not None:
        console(stderr=True).print(f"wrote the results and manifest.json to {args.outdir}/")
    return learning_status(result.success)


def _window_sentence(result) -> str:
    """The learning's last cycles judged: median, max, trend and the verdict, in words."""
    v = result.verdict
    head = (
        f"cycles {v.first}–{v.first + v.window - 1}: pick/place error median "
        f"{1e3 * v.median:.3g} mm, max {1e3 * v.max:.3g} mm, trend "
        f"{1e3 * v.trend:+.2g} mm per cycle"
    )
    if v.converged:
        return head + f"; converged within {1e3 * v.target:g} mm"
    return head + f"; not converged ({v.reason})"


def _input_sentence(result) -> str:
    """The learned input's largest value per actuator against the bound, and where it is active."""
    unit = result.input_unit
    peak = " / ".join(f"{v:.3g}" for v in result.max_abs_input)
    text = f"learned input: max |u| {peak} {unit}"
    if result.input_bound is None:
        return text + " (no bound)"
    text += " within the bound " + " / ".join(f"{v:g}" for v in result.input_bound) + f" {unit}"
    act = result.active_bound()
    if not act:
        return text + ", never on it"
    parts = []
    for j in sorted({a.actuator for a in act}):
        runs = [a for a in act if a.actuator == j]
        samples = sum(a.last - a.first + 1 for a in runs)
        span = f"{runs[0].first}–{max(a.last for a in runs)}"
        total = 1e3 * sum(a.duration for a in runs)
        parts.append(f"u{j + 1} at {samples} samples in {span} ({total:.0f} ms in all)")
    return text + "; on it: " + ", ".join(parts)


def _targets_sentence(result) -> str:
    """The learned orbit's distance from the targets, and the return to the targets."""
    tol = f"{1e3 * result.recover_tol:g} mm"
    pick, place = 1e3 * result.steady_error
    text = f"the learned orbit passes {pick:.2f} / {place:.2f} mm from the pick / place targets"
    if not result.targets_reachable:
        return text + f"; back within {tol} of the targets: n/a (the orbit itself is farther)"
    k = result.cycles_to_targets
    return text + (
        f"; back within {tol} of the targets in {k} cycles"
        if k is not None
        else f"; not back within {tol} of the targets in the cycles run"
    )


def _recovery_sentence(result) -> str:
    """The measured and predicted open-loop recovery from the perturbed start, in words."""
    tol = f"{1e3 * result.recover_tol:g} mm"
    dq = ", ".join(f"{v:g}" for v in result.perturbation[:2])
    rec, pred = result.cycles_to_recover, result.predicted.cycles_to_recover
    measured = (
        f"not back within {tol} of the learned orbit in the {len(result.open_loop)} cycles run"
        if rec is None
        else f"back within {tol} of the learned orbit in {rec} cycles"
    )
    predicted = "more" if pred is None else str(pred)
    return (
        f"started ({dq}) rad off in the joints, with no feedback, the arm is {measured} "
        f"(the {_model_name(result)} predicts {predicted})"
    )


def _model_name(result) -> str:
    """The model the recovery was predicted on, in words."""
    from repetita.rc.result import model_words

    return model_words(result.prediction_model)


def _inputs(args):
    """The input files of a simulated run, for the manifest."""
    return [args.cycle, args.plant, args.model]


def _learn(args, cycle, params):
    from repetita.rc.run import run_repetitive
    from repetita.rc.seed_law import SeedRCGains

    return run_repetitive(
        cycle,
        law=args.law,
        plant_params=params,
        cycles=args.cycles,
        open_loop_cycles=args.open_loop_cycles,
        gains=SeedRCGains(scale=args.gain_scale),
        progress=not args.json,
        input_bound=args.input_bound,
        tol=1e-3 * args.tol,
        window=args.window,
        joint_limits="soft" if args.soft_joint_limits else "hard",
    )


def _run_logged(args) -> int:
    """Replay the logged cycles of ``args.log`` and write the next feedforward."""
    import numpy as np

    from repetita.cli._common import check_log_mode, console, learning_status, print_json

    out_path = check_log_mode(
        args,
        {
            "--plant": args.plant,
            "--outdir": args.outdir,
            "--write-logs": args.write_logs,
            "--cycles": args.cycles,
            "--open-loop-cycles": args.open_loop_cycles,
            "--tol": args.tol,
            "--window": args.window,
            "--input-bound": args.input_bound,
            "--soft-joint-limits": args.soft_joint_limits or None,
        },
    )
    if args.dt is not None and not args.dt > 0:
        raise InputError(f"--dt must be positive, got {args.dt:g}")
    args.gain_scale = _gain_scale(args)
    from repetita.cycle_samples import cycle_reference, nominal_feedforward, pick_place_indices
    from repetita.hardware import (
        FEEDFORWARD_RTOL,
        LoggedPlant,
        next_feedforward,
        read_log_info,
        read_trial_csv,
        trial_path,
        write_feedforward_csv,
    )
    from repetita.plants.rc_params import ScaraPlantParams
    from repetita.rc.run import learner_for, state_rms_errors
    from repetita.rc.seed_law import SeedRCGains

    info = read_log_info(args.log)
    where = args.log / "plant.toml"
    if info.resets:
        raise InputError(f"{where}: resets = true is an ILC log; use 'repetita learn ilc --log'")
    if info.outputs != RC_OUTPUTS:
        raise InputError(
            f"{where}: repetitive control needs outputs {list(RC_OUTPUTS)}, "
            f"got {list(info.outputs)}"
        )
    cycle = _load_cycle(args)
    dt = args.dt
    first = trial_path(args.log, 0)
    if dt is None:
        if first.exists():
            # The grid is t_k = k T/N: take N from the file, not T/N from a
            # difference of rounded times.
            dt = cycle.period / len(read_trial_csv(first, len(RC_OUTPUTS))[0])
        else:
            dt = ScaraPlantParams().dt
    try:
        t, reference = cycle_reference(cycle, dt)
        plant = LoggedPlant(
            args.log,
            t,
            reference,
            rtol=FEEDFORWARD_RTOL if args.ff_rtol is None else args.ff_rtol,
        )
    except ValueError as exc:
        raise InputError(str(exc)) from None
    n = plant.n_trials
    if n == 0:
        ff, history = nominal_feedforward(cycle, dt), None
        message = "no trial logged yet: wrote the nominal model's input for trial 0"
    else:
        learner = learner_for(
            args.law, cycle, dt, delay=info.delay, gains=SeedRCGains(scale=args.gain_scale)
        )
        ff, history = next_feedforward(plant, learner)
        message = f"replayed {len(history.trials)} of {n} logged cycles" + (
            "" if history.success else f"; {history.message}"
        )
    out = write_feedforward_csv(out_path, t, ff)
    rows = []
    if history is not None:
        idx = list(pick_place_indices(cycle, t))
        ref_ee = cycle.arm.end_effector(reference[idx, :2])
        for tr in history.trials:
            # The gripper error the encoders imply (the measured angles, delay undone).
            q = tr.y[[(i + info.delay) % len(t) for i in idx], :2]
            err = np.linalg.norm(cycle.arm.end_effector(q) - ref_ee, axis=1)
            rows.append((tr.index, err[0], err[1]))
    rms = state_rms_errors([] if history is None else history.trials, cycle.arm.n)
    success = history is None or history.success
    if args.json:
        print_json(
            {
                "law": args.law,
                "cycles": len(rows),
                # The number of the log file the next cycle goes to (trial_NNN.csv).
                "next_cycle": n,
                **rms,
                "pick_error_m": [r[1] for r in rows],
                "place_error_m": [r[2] for r in rows],
                "success": success,
                "message": message,
                "stopped_at": None if history is None else history.stopped_at,
                "output": str(out),
            }
        )
        return learning_status(success)
    from rich.table import Table

    table = Table(title=f"logged cycles in {args.log}, {args.law} law")
    table.add_column("cycle", justify="right")
    table.add_column("RMS angle error (mrad)", justify="right")
    table.add_column("RMS velocity error (mrad/s)", justify="right")
    table.add_column("pick error (mm)", justify="right")
    table.add_column("place error (mm)", justify="right")
    angle, velocity = rms["rms_angle_error_rad"], rms["rms_velocity_error_rad_s"]
    for (k, pick, place), ra, rv in zip(rows, angle, velocity):
        table.add_row(
            str(k + 1),
            f"{1e3 * ra:.3f}",
            f"{1e3 * rv:.3f}",
            f"{1e3 * pick:.2f}",
            f"{1e3 * place:.2f}",
        )
    con = console()
    con.print(table)
    con.print(message)
    con.print(f"wrote the next feedforward to {out}")
    return learning_status(success)
