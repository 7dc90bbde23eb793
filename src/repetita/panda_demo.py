"""The Franka Panda end to end: ``repetita demo panda``.

The Panda of example-robot-data with the springs and dampers of the bundled
overlay (``data/robots/panda.toml``, springs chosen so that the home posture
stands still with zero input), torque-driven, 7 joints. The pipeline:

1. the design: the pick and place of ``data/robots/panda-task.toml`` (home
   posture and a second posture, 0.3 s dwells, 0.9 s moves, period 2.4 s)
   optimised by IPOPT for the smallest spectral radius, as the SCARA demo
   does, within the Panda's torque limits and 0.9 of its joint position and
   speed limits (all from the URDF; ``limit_fraction``, the room that learning
   and the perturbed recovery need). The task has two shape coefficients per
   joint and move and stops at ρ ≤ 0.2 (35 IPOPT iterations to ρ 0.1824);
2. the certificate against an extra stiffness on all seven joints and its
   audit, by the ``paper`` and ``lyapunov`` methods on a coarse grid
   (``max_step`` :data:`CERTIFICATE_MAX_STEP` s, :data:`AUDIT_RANDOM` random
   systems). The ``optimized`` certificate is left out: at that grid it had
   not finished in 300 s;
3. repetitive control with the model law on the mismatched simulated Panda
   of ``data/robots/panda-plant.toml`` (the compiled RK4 plant of the same
   chain, the mismatch applied to its parameters), then the learned input
   open-loop from a start 0.1 rad off on every joint
   (:func:`~repetita.rc.run.default_perturbation`).

The compiled plant, not MuJoCo on the URDF, is the simulator: it is the
chain's own Hamiltonian with other numbers (the mismatch is a
``dataclasses.replace`` of the parameters, exactly what the certificate's
uncertainty means), it needs no mesh handling, and the same code serves the
SCARA plant.
"""

from __future__ import annotations

import time
from pathlib import Path

from repetita.errors import EXIT_DESIGN_FAILED, EXIT_DIVERGED, EXIT_UNSOUND

__all__ = [
    "AUDIT_RANDOM",
    "CERTIFICATE_MAX_STEP",
    "STIFFNESS_BOUNDS",
    "TASK",
    "panda_cycle",
    "run_panda_demo",
]

#: The task the demo designs, in ``repetita/data/robots``.
TASK = "panda-task.toml"
#: Stiffness uncertainty bounds per joint, Nm/rad: 10 % of the overlay's springs.
STIFFNESS_BOUNDS = (6.0, 6.0, 6.0, 6.0, 2.0, 2.0, 2.0)
#: Largest step of the certificate's grid and of its audit, s (coarse: ≤ 2 min demo).
CERTIFICATE_MAX_STEP = 0.05
#: Random systems the audit tests.
AUDIT_RANDOM = 4


def panda_cycle(dt: float = 0.002):
    """The task's rest-to-rest cycle, the design's start: 0.3 s dwells, 0.9 s moves.

    Parameters
    ----------
    dt : float
        Sample spacing, s.

    Returns
    -------
    Cycle
        :meth:`~repetita.design.task.Task.quintic_cycle` of :data:`TASK`.
    """
    from repetita.design.task import load_task
    from repetita.models.robot_data import bundled_robot

    return load_task(bundled_robot(TASK)).quintic_cycle(dt)


def run_panda_demo(
    outdir, *, cycles: int = 15, progress: bool = False, stage=None, design_progress=None
) -> dict:
    """Design, Floquet, certificates with audit, model-law RC and the open-loop run.

    Writes ``design/`` (the files of :func:`~repetita.writers.design.write_design`),
    ``robustness/`` (one JSON and figure per method), ``learning/`` (the files
    of :func:`~repetita.writers.rc.write_repetitive`, with the error
    and recovery figures) and ``summary.json`` to ``outdir``.

    Parameters
    ----------
    outdir : str or path-like
        Folder of the results.
    cycles : int
        Learning cycles.
    progress : bool
        Progress bar of the learning on stderr.
    stage : callable, optional
        ``stage(text)`` at the start of each step.
    design_progress : callable, optional
        Receives an :class:`~repetita.design.optimize.IterationReport` per IPOPT iteration.

    Returns
    -------
    dict
        The summary; ``status`` is the exit status (0, 1 if the design failed,
        3 if an audit refutes a certificate, 4 if the learning diverged).
    """
    from repetita.config import load_toml
    from repetita.design.optimize import optimize_cycle
    from repetita.design.task import load_task
    from repetita.floquet import floquet
    from repetita.io import save_figure, write_json
    from repetita.models.robot_data import bundled_robot
    from repetita.plants.rc_params import plant_params_from_mapping
    from repetita.plots.recovery import recovery_plot
    from repetita.plots.repetitive import error_plot
    from repetita.plots.robust import share_eps_scale
    from repetita.rc.run import run_repetitive
    from repetita.robust import certify
    from repetita.robust.uncertainty import UncertainParameter, Uncertainty
    from repetita.writers.design import write_design
    from repetita.writers.rc import write_repetitive

    say = stage or (lambda text: None)
    out = Path(outdir)
    started = time.perf_counter()
    task = load_task(bundled_robot(TASK))

    say(
        "design: minimise the spectral radius within the torque limits and "
        f"{task.design.limit_fraction:g} of the joint and speed limits "
        f"(IPOPT, good enough at rho <= {task.design.stop_spectral_radius:g})"
    )
    design = optimize_cycle(task, progress=design_progress)
    summary = {
        "status": 0,
        "arm": task.arm.params.name,
        "design": {
            "spectral_radius": design.spectral_radius,
            "success": design.success,
            "message": design.message,
            "iterations": design.iterations,
            "max_abs_input_nm": [float(v) for v in design.max_abs_input],
            "elapsed_s": design.elapsed_s,
        },
    }
    if not design.success:
        summary["status"] = EXIT_DESIGN_FAILED
        summary["elapsed_s"] = time.perf_counter() - started
        write_json(out / "summary.json", summary)
        return summary
    write_design(design, out / "design")
    cycle = design.cycle
    quintic = floquet(task.quintic_cycle(dt=cycle.t[1] - cycle.t[0]))
    summary["design"]["quintic_spectral_radius"] = quintic.spectral_radius

    say("certify: paper and lyapunov certificates against stiffness on all joints, with audit")
    unc = Uncertainty(
        tuple(UncertainParameter("stiffness", b, joint=j) for j, b in enumerate(STIFFNESS_BOUNDS))
    )
    robustness = {}
    for method in ("paper", "lyapunov"):
        t0 = time.perf_counter()
        res = certify(cycle, unc, method, max_step=CERTIFICATE_MAX_STEP, n_random=AUDIT_RANDOM)
        robustness[method] = (res, time.perf_counter() - t0)
        write_json(out / "robustness" / f"{method}.json", res.to_dict())
    # One ε axis for both, so that the page compares them by eye.
    figures = {m: res.plot() for m, (res, _) in robustness.items()}
    share_eps_scale(list(figures.values()))
    for method, fig in figures.items():
        save_figure(fig, out / "robustness" / f"{method}.png")

    say("learn: repetitive control, model law, on the mismatched simulated Panda")
    plant_file = bundled_robot("panda-plant.toml")
    params = plant_params_from_mapping(load_toml(plant_file), str(plant_file))
    rc = run_repetitive(cycle, law="model", plant_params=params, cycles=cycles, progress=progress)
    learn = out / "learning"
    write_repetitive(rc, learn, cycle, params, plots=False)
    save_figure(error_plot(rc), learn / "errors.png")
    save_figure(
        recovery_plot(
            rc.predicted,
            measured=rc.deviation,
            title="Panda, model law: open-loop recovery from the perturbed start",
        ),
        learn / "recovery.png",
    )
    sound = all(r.sound is not False for r, _ in robustness.values())
    status = 0 if sound else EXIT_UNSOUND
    if not rc.success:
        status = EXIT_DIVERGED
    summary.update(
        status=status,
        spectral_radius=design.spectral_radius,
        robustness={
            m: {
                "eps_x": r.certificate.eps_x,
                "sound": r.sound,
                "eps_unstable": None if r.audit is None else r.audit.eps_unstable,
                "bracket": r.bracket(),
                "elapsed_s": dt,
                "max_step_s": CERTIFICATE_MAX_STEP,
                "message": r.message,
            }
            for m, (r, dt) in robustness.items()
        },
        learning=rc.summary(),
    )
    summary["elapsed_s"] = time.perf_counter() - started
    write_json(out / "summary.json", summary)
    return summary
