"""The repetitive-control runner: a law by name, and :func:`run_repetitive` over a run-on plant."""

from __future__ import annotations

import dataclasses

import numpy as np

from repetita.cycles import Cycle
from repetita.floquet import floquet
from repetita.plants.joint_limits import JointLimitCrossed, plant_limits, trial_crossing
from repetita.rc.model_law import ModelRC, ModelRCSettings
from repetita.rc.result import RepetitiveResult
from repetita.rc.seed_law import SeedRC, SeedRCGains
from repetita.recovery import (
    cycles_to_recover,
    predict_recovery,
    recovery_radius,
)
from repetita.settled import DEFAULT_WINDOW, judge_window
from repetita.signals.bounded import input_bound_vector, project

__all__ = [
    "DEFAULT_PERTURBATION",
    "OPEN_LOOP_MARGIN",
    "OPEN_LOOP_MAX_CYCLES",
    "OPEN_LOOP_SETTLE_CYCLES",
    "RECOVERY_RADIUS_CYCLES",
    "default_perturbation",
    "learner_for",
    "make_learner",
    "run_repetitive",
    "state_rms_errors",
]


# -- the whole experiment: learn, then run open-loop ------------------------------------------
#: Default perturbation of the open-loop check (seed 000 Fig. 4): the arm starts
#: at rest 0.1 rad off on both joints (1.75 cm at the gripper on the seed cycle).
DEFAULT_PERTURBATION = (0.1, -0.1, 0.0, 0.0)


def default_perturbation(n: int) -> tuple[float, ...]:
    """The open-loop check's start offset for ``n`` joints: ±0.1 rad in turn, at rest.

    The rule of :data:`DEFAULT_PERTURBATION` (seed 000 Fig. 4) for any number
    of joints: joint ``j`` starts ``0.1 (−1)^j`` rad off, every velocity zero.

    Parameters
    ----------
    n : int
        Number of joints.

    Returns
    -------
    tuple of 2n floats
        ``(Δq, Δq̇)``, rad and rad/s.
    """
    return tuple(0.1 * (-1.0) ** j for j in range(n)) + (0.0,) * n


#: Open-loop cycles for which :func:`run_repetitive` reports the recovery radius
#: (the two cycles of seed 000 §4.2).
RECOVERY_RADIUS_CYCLES = 2


#: Unperturbed open-loop cycles run before the settled motion is recorded.
OPEN_LOOP_SETTLE_CYCLES = 8


#: Cycles the perturbed open-loop run goes on past the predicted recovery.
OPEN_LOOP_MARGIN = 2


#: Longest perturbed open-loop run, cycles, unless more are asked for.
OPEN_LOOP_MAX_CYCLES = 30


def make_learner(
    law: str,
    plant,
    cycle: Cycle,
    *,
    gains: SeedRCGains | None = None,
    settings=None,
    input_bound=None,
):
    """The learner for ``law`` (``"seed"`` or ``"model"``) on ``plant``.

    Parameters
    ----------
    law : {"seed", "model"}
        :class:`SeedRC` (seed 000, eqs. 13–20) or :class:`ModelRC`.
    plant : ScaraPlant
        Gives the sample time and, for ``"model"``, the sensor delay.
    cycle : Cycle
        The desired cycle (``"model"`` lifts it).
    gains : SeedRCGains, optional
        For ``"seed"``.
    settings : ModelRCSettings, optional
        For ``"model"``; default with the plant's sensor delay.
    input_bound : float or sequence of float, optional
        ``|u_j| ≤ ū_j`` the law keeps to, V or Nm (None: none).

    Returns
    -------
    SeedRC or ModelRC
    """
    return learner_for(
        law,
        cycle,
        plant.dt,
        delay=plant.params.sensor.delay,
        gains=gains,
        settings=settings,
        input_bound=input_bound,
    )


def learner_for(
    law: str,
    cycle: Cycle,
    dt: float,
    *,
    delay: int = 0,
    gains: SeedRCGains | None = None,
    settings: ModelRCSettings | None = None,
    input_bound=None,
):
    """The learner for ``law`` from the sample time and sensor delay alone.

    :func:`make_learner` reads ``dt`` and ``delay`` from a simulated plant;
    this builds the same learner without one, for instance for logged
    hardware trials (:mod:`repetita.hardware`).

    Parameters
    ----------
    law : {"seed", "model"}
        :class:`SeedRC` (seed 000, eqs. 13–20) or :class:`ModelRC`.
    cycle : Cycle
        The desired cycle (``"model"`` lifts it).
    dt : float
        Sample time, s.
    delay : int
        Measurement delay of the sensor chain, samples; used by ``"model"``
        when ``settings`` is None.
    gains : SeedRCGains, optional
        For ``"seed"``.
    settings : ModelRCSettings, optional
        For ``"model"``; default with ``delay``.
    input_bound : float or sequence of float, optional
        ``|u_j| ≤ ū_j`` the law keeps to, V or Nm (None: none).

    Returns
    -------
    SeedRC or ModelRC
    """
    if law == "seed":
        return SeedRC(dt, gains, input_bound=input_bound)
    if law == "model":
        if settings is None:
            settings = ModelRCSettings(delay=int(delay))
        return ModelRC(cycle, dt, settings, input_bound=input_bound)
    raise ValueError(f"unknown law {law!r} (known: seed, model)")


def run_repetitive(
    cycle,
    learner=None,
    cycles: int = 40,
    *,
    law: str = "model",
    plant_params=None,
    open_loop_cycles: int = 6,
    perturbation=None,
    recover_tol: float = 1e-3,
    gains: SeedRCGains | None = None,
    settings: ModelRCSettings | None = None,
    progress: bool = False,
    input_bound=None,
    tol: float = 1e-3,
    window: int = DEFAULT_WINDOW,
    joint_limits: str = "hard",
) -> RepetitiveResult:
    """Learn the open-loop input of ``cycle`` on a simulated plant, then run it open-loop.

    1. Learning: ``cycles`` cycles of repetitive control with ``law`` through
       :func:`~repetita.trials.run_learning` (stops on divergence and
       keeps the best input).
    2. Open loop, the feedback off: the learned input alone, once continuing
       on the learned motion for :data:`OPEN_LOOP_SETTLE_CYCLES` cycles (the
       last is the reference) and once from the start state offset by
       ``perturbation`` (seed 000 Fig. 4). The perturbed run lasts at least
       ``open_loop_cycles``, at least the predicted recovery plus
       :data:`OPEN_LOOP_MARGIN` cycles, and goes on until the arm is back
       within ``recover_tol``, up to :data:`OPEN_LOOP_MAX_CYCLES` (or
       ``open_loop_cycles`` if larger). The recovery it reports then does not
       depend on ``open_loop_cycles``.

    Parameters
    ----------
    cycle : Cycle or Plant
        Desired cycle on the nominal model; or a run-on plant built by the
        caller (``resets = False``, with its ``cycle``, e.g. from
        :func:`~repetita.plants.factory.make_scara_plant`):
        ``run_repetitive(plant, learner, cycles)``.
    learner : Learner, optional
        The law itself (``update(trial) -> feedforward``); default the law named
        by ``law``, built for the plant.
    cycles : int
        Learning cycles.
    law : {"seed", "model"}
        The law by name, when no ``learner`` is given.
    plant_params : ScaraPlantParams, optional
        Default: the documented default mismatch and sensors. Its ``engine``
        picks the simulator (:func:`~repetita.plants.factory.make_scara_plant`).
        Not with a plant.
    open_loop_cycles : int
        Least number of cycles of the perturbed open-loop run.
    perturbation : sequence of 2n floats, optional
        ``(Δq, Δq̇)`` in rad and rad/s; default :func:`default_perturbation`
        (:data:`DEFAULT_PERTURBATION` on the SCARA).
    recover_tol : float
        Distance from the unperturbed motion counted as recovered, m.
    gains, settings
        Learner settings (see :class:`SeedRCGains`, :class:`ModelRCSettings`).
        With ``law="model"``, no ``settings`` and a plant that carries a
        payload, the model law is told that payload as its nominal one
        (``ModelRCSettings(delay=sensor delay, payload=plant payload)``).
    progress : bool
        Show a progress bar on stderr.
    input_bound : float or sequence of float, optional
        ``|u_j| ≤ ū_j`` (V or Nm) that learning keeps to; default the bound the cycle
        was designed within (``cycle.input_bound``), else the plant's actuator limit
        (``voltage_limit``). The first input is projected onto it, and each law
        updates within it (:mod:`repetita.signals.bounded`).
    tol : float
        The learning's target, m: the pick and place errors must keep within it over
        the last ``window`` cycles (default 1 mm).
    window : int
        Cycles over which convergence is judged (:func:`repetita.settled.judge_window`):
        the window's max within ``tol``, no burst, no growth, else ``success`` is False.
    joint_limits : {"hard", "soft"}
        A crossing of the model file's joint limits stops the run (``"hard"``) or is
        only noted (``"soft"``); see :func:`~repetita.trials.run_learning`.
    """
    from repetita.plants.factory import make_scara_plant
    from repetita.trials import run_learning

    if open_loop_cycles < 1:
        raise ValueError("open_loop_cycles must be at least 1")
    if hasattr(cycle, "run") and hasattr(cycle, "resets"):
        # run_repetitive(plant, learner, cycles): any run-on plant built by the caller.
        if plant_params is not None:
            raise ValueError("give a plant or plant_params, not both")
        plant, cycle = cycle, cycle.cycle
    else:
        plant = make_scara_plant(cycle, plant_params)
    carried = plant.params.payload
    if law == "model" and settings is None and carried is not None:
        # The model law is told the payload the plant file declares, as its
        # nominal one (the task's [payload] mass is the same statement).
        settings = ModelRCSettings(delay=int(plant.params.sensor.delay), payload=carried)
    m = cycle.arm.m
    if input_bound is None:
        input_bound = cycle.input_bound
    if input_bound is None:
        input_bound = plant.params.voltage_limit
    bound = input_bound_vector(input_bound, m)
    if learner is None:
        learner = make_learner(law, plant, cycle, gains=gains, settings=settings, input_bound=bound)
    else:
        law = {"SeedRC": "seed", "ModelRC": "model"}.get(
            type(learner).__name__, type(learner).__name__
        )
    history = run_learning(
        plant,
        learner,
        cycles,
        # The first input within the bound too: the nominal one, projected.
        feedforward=project(plant.initial_feedforward(), bound),
        progress=_progress_text if progress else False,
        description=f"rc {law}, cycle",
        pass_name="cycle",
        joint_limits=joint_limits,
    )
    if not history.trials:
        raise JointLimitCrossed(history.message)
    errors = np.array([tr.extras["pick_place_error"] for tr in history.trials])
    verdict = judge_window(
        errors.max(axis=1),
        window=window,
        target=tol,
        what="pick/place error",
        scale=1e3,
        unit="mm",
    )
    ff = history.feedforward
    # Open loop, unperturbed: continue from where learning left the arm; the
    # first cycles settle any transient left by the last update. A fixed
    # number, so that the reference the recovery is measured against does not
    # depend on how long the perturbed run is.
    settle = [plant.run(ff, i) for i in range(OPEN_LOOP_SETTLE_CYCLES)]
    limits = plant_limits(plant)
    for tr in settle:
        hit = trial_crossing(limits, tr)
        if hit is not None and joint_limits == "hard":
            # The learned input itself crosses a limit, run on: no result is valid.
            raise JointLimitCrossed(
                "the learned input, open loop, " + hit.words("cycle", tr.index + 1)
            )
    steady = settle[-1]
    n = cycle.arm.n
    pert = np.asarray(default_perturbation(n) if perturbation is None else perturbation, float)
    if pert.shape != (2 * n,):
        raise ValueError(f"perturbation needs {2 * n} numbers (Δq, Δq̇) of the {n} joints")
    # What the cycle's linearisation predicts for the same start, and how large
    # a start offset it takes back within the tolerance in two cycles: the
    # bound the cycle, not the learning, puts on the recovery. The model law
    # has identified the plant's stiffness, damping and gain, so its corrected
    # model predicts the plant better than the nominal one.
    model_cycle = getattr(learner, "model_cycle", cycle)
    # With the identified Coulomb friction, linearised: at the dwells it holds
    # the arm (module repetita.rc.friction).
    system = getattr(learner, "model_system", None)
    known = getattr(getattr(learner, "settings", None), "payload", None)
    frictionless = None
    if known is not None and system is not None:
        # A payload the model knows: the recovery is the hybrid cycle's, in
        # velocity coordinates (the switches are no jumps there), with the
        # identified friction and without it.
        from repetita.robust.payload import payload_system

        system = payload_system(
            model_cycle,
            known,
            coulomb=learner.estimate.coulomb,
            friction_velocity=learner.settings.friction_velocity,
        )
        frictionless = payload_system(model_cycle, known)
    fl = floquet(model_cycle if system is None else system)
    velocity = None if frictionless is None else system
    cap = max(open_loop_cycles, OPEN_LOOP_MAX_CYCLES)
    predicted = predict_recovery(
        model_cycle, pert, tol=recover_tol, cycles=cap, floquet_result=fl, velocity_system=velocity
    )
    radius = recovery_radius(
        model_cycle,
        RECOVERY_RADIUS_CYCLES,
        tol=recover_tol,
        floquet_result=fl,
        velocity_system=velocity,
    )
    without = None
    if system is not None:
        without = predict_recovery(
            model_cycle, pert, tol=recover_tol, cycles=cap, velocity_system=frictionless
        )
    ref_ee = plant.reference_end_effector
    idx = [plant.pick_index, plant.place_index]
    steady_ee = steady.extras["end_effector"][idx]
    # The perturbed run lasts at least the requested cycles and the predicted
    # recovery plus a margin, and goes on until the arm is back within the
    # tolerance (up to the cap): its figure then does not depend on how many
    # cycles were asked for.
    pred_k = predicted.cycles_to_recover
    n_open = min(
        cap, max(open_loop_cycles, (cap if pred_k is None else pred_k) + 1 + OPEN_LOOP_MARGIN)
    )
    plant.reset(plant.reference[0] + pert)
    runs, deviation, open_crossing = [], [], None
    while len(runs) < n_open or (
        cycles_to_recover(deviation, recover_tol) is None and len(runs) < cap
    ):
        tr = plant.run(ff, len(runs))
        hit = trial_crossing(limits, tr)
        if hit is not None and open_crossing is None:
            # The perturbation is the toolkit's probe of the recovery, not the task: a
            # designed cycle that uses a speed limit crosses it from almost any offset
            # start. The first crossing is reported with the recovery, and the probe
            # runs on so that the recovery figure stays measured.
            open_crossing = (hit, hit.words("open-loop cycle", len(runs) + 1))
        runs.append(tr)
        deviation.append(np.linalg.norm(tr.extras["end_effector"][idx] - steady_ee, axis=1))
    runs, deviation = tuple(runs), np.array(deviation)
    ol = np.array([tr.extras["pick_place_error"] for tr in runs])
    recovered = cycles_to_recover(deviation, recover_tol)
    predicted = dataclasses.replace(predicted, deviation=predicted.deviation[: len(runs)])
    if without is not None:
        without = dataclasses.replace(without, deviation=without.deviation[: len(runs)])
    message = history.message
    success = history.success and verdict.converged
    if history.success and not verdict.converged:
        message += "; not converged: " + verdict.reason
    if open_crossing is not None:
        message += "; from the perturbed start, " + open_crossing[1]
    if recovered is None:
        message += f"; open loop not back within {1e3 * recover_tol:g} mm in {len(runs)} cycles"
    else:
        message += f"; open loop back within {1e3 * recover_tol:g} mm after {recovered} cycles"
    return RepetitiveResult(
        law=law,
        history=history,
        feedforward=ff,
        t=plant.t,
        reference=plant.reference,
        reference_end_effector=ref_ee,
        pick_error=errors[:, 0],
        place_error=errors[:, 1],
        open_loop=runs,
        open_loop_pick_error=ol[:, 0],
        open_loop_place_error=ol[:, 1],
        cycles_to_recover=recovered,
        recover_tol=float(recover_tol),
        deviation=deviation,
        steady_error=np.asarray(steady.extras["pick_place_error"]),
        perturbation=pert,
        predicted=predicted,
        radius=radius,
        prediction_model=(
            "nominal"
            if model_cycle is cycle
            else (
                "identified"
                if system is None
                else "identified with friction" + ("" if frictionless is None else " and payload")
            )
        ),
        success=success,
        message=message,
        predicted_without_friction=without,
        verdict=verdict,
        open_loop_crossing=None if open_crossing is None else open_crossing[0],
        input_bound=bound,
        input_unit="V" if cycle.arm.params.input_kind == "voltage" else "Nm",
        cycles_to_targets=(
            cycles_to_recover(np.column_stack([ol[:, 0], ol[:, 1]]), recover_tol)
            if float(np.max(steady.extras["pick_place_error"])) <= recover_tol
            else None
        ),
    )


def _progress_text(trial) -> str:
    """The progress bar's text after a learning cycle: the gripper errors in mm."""
    pick, place = trial.extras["pick_place_error"]
    return f"pick error {1e3 * pick:.2f} mm, place error {1e3 * place:.2f} mm"


def state_rms_errors(trials, n: int) -> dict[str, list[float]]:
    """RMS over each cycle of the measured joint-angle and joint-velocity errors.

    The measured output of a repetitive-control cycle is ``(q, q̇)``; the two
    are reported apart, each in its own unit (the JSON convention: SI, the
    unit in the key).

    Parameters
    ----------
    trials : sequence of Trial
        The cycles, outputs ``(q1..qn, q̇1..q̇n)``.
    n : int
        Joints.

    Returns
    -------
    dict
        ``rms_angle_error_rad`` and ``rms_velocity_error_rad_s``, one value per cycle.
    """
    return {
        "rms_angle_error_rad": [tr.rms_of(slice(0, n)) for tr in trials],
        "rms_velocity_error_rad_s": [tr.rms_of(slice(n, 2 * n)) for tr in trials],
    }
