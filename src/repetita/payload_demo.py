"""The seed task with a payload, end to end: ``repetita demo payload``.

The SCARA of seed 000 picks a part at the first dwell and places it at the
second (seed 000 §5.3 names the hybrid model as the next step). The pipeline:

1. design the seed task's cycle (§3.3; the cycle is the arm's own, the
   payload changes the input, not the joint motion) within
   :data:`DESIGN_INPUT_FRACTION` of the 5 V bound, the room the learning needs
   for the part;
2. the hybrid Floquet analysis across the pick and the place
   (:func:`~repetita.hybrid.hybrid_floquet`), at the nominal payload and at
   both mass bounds (exact in the mass, unlike the certificate's first-order Δ);
3. the certificate against joint stiffness and the payload mass, and its
   audit (:func:`~repetita.robust.system.payload_uncertain_system`);
4. repetitive control, model law with the payload in its model, on the
   MuJoCo plant carrying it, then the learned input open-loop from the
   perturbed start of Fig. 4.

The payload, :data:`DEMO_PAYLOAD`, is 0.5 kg at the gripper, and the model
law knows it (:attr:`~repetita.rc.model_law.ModelRCSettings.payload`:
the hybrid cycle's lifted map). It is a real part for this arm:
0.5 kg × (0.45 m)² ≈ 0.10 kg m², 40 % of link 2's 0.26 kg m² about joint 2.
The model law without the payload in its model cannot learn it (on the seed
cycle it diverges at cycle 5; it already diverges from 0.3 kg, at cycle 11),
so the demo shows what the hybrid model adds. It raises the peak joint-2
voltage of the seed cycle from 1.97 V to 2.51 V, half the task's 5 V (1 kg:
3.07 V). :data:`DEMO_MASS_BOUNDS` (0 to 1 kg) asks the certificate for
anything from no part to twice the nominal one.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from repetita.errors import EXIT_DIVERGED, EXIT_UNSOUND
from repetita.models.mjcf_export import Payload

__all__ = ["DEMO_MASS_BOUNDS", "DEMO_PAYLOAD", "DESIGN_INPUT_FRACTION", "run_payload_demo"]

#: The demo's payload: 0.5 kg point mass at the gripper (module docstring).
DEMO_PAYLOAD = Payload(0.5)
#: Payload masses the demo certifies, kg.
DEMO_MASS_BOUNDS = (0.0, 1.0)
#: Fraction of the 5 V bound the demo's design uses (``[design] input_fraction``). With
#: the whole bound the model law, learning within it, ends 1.80 / 1.60 mm from pick and
#: place after 15 cycles; with 0.9, 1.26 mm and still falling; with 0.8 it is within
#: 1 mm from cycle 8 (measured on the MuJoCo plant with the 0.5 kg part).
DESIGN_INPUT_FRACTION = 0.8


def run_payload_demo(
    outdir,
    *,
    payload: Payload = DEMO_PAYLOAD,
    mass_bounds=DEMO_MASS_BOUNDS,
    cycles: int = 15,
    open_loop_cycles: int = 10,
    progress: bool = False,
    design_progress=None,
    stage=None,
) -> dict:
    """Design, hybrid Floquet, certificate with payload, RC on MuJoCo with payload.

    Writes ``design/``, ``hybrid/floquet.json`` and ``hybrid/multipliers.png``,
    ``robustness/optimized.json`` and ``.png``, ``learning/rc-model/`` and
    ``summary.json`` into ``outdir``.

    Parameters
    ----------
    outdir : path-like
        The results folder.
    payload : Payload
        Carried from the pick to the place; its mass is the nominal one, kg.
    mass_bounds : (float, float)
        Payload masses to certify, kg.
    cycles : int
        Learning cycles of the model law.
    open_loop_cycles : int
        Least number of open-loop cycles after learning.
    progress : bool
        Progress bar of the learning on stderr.
    design_progress : callable, optional
        Receives the design's IPOPT iterations.
    stage : callable, optional
        ``stage(text)`` when a stage starts.

    Returns
    -------
    dict
        The summary (also written to ``summary.json``), SI units in the keys;
        ``robustness`` and ``learning`` are keyed by method and law as in
        ``repetita demo``; ``status`` is 0, 1 (design failed), 3 (certificate refuted) or 4
        (learning diverged).
    """
    from repetita.design import default_task
    from repetita.hybrid import hybrid_floquet
    from repetita.io import save_figure, write_json
    from repetita.plants.rc_params import ScaraPlantParams
    from repetita.rc.model_law import ModelRCSettings
    from repetita.rc.run import run_repetitive
    from repetita.robust import PayloadUncertainty, certify
    from repetita.writers.design import run_design
    from repetita.writers.rc import write_repetitive

    out = Path(outdir)
    say = stage or (lambda text: None)
    started = time.perf_counter()
    # The design keeps to 0.8 of the 5 V bound and leaves the rest to the learning: the
    # part's mass needs more voltage in the moves than the design's model asks for, and
    # learning within the bound cannot get it past the bound (docs/repetitive.md).
    task = default_task()
    task = dataclasses.replace(
        task, design=dataclasses.replace(task.design, input_fraction=DESIGN_INPUT_FRACTION)
    )
    pu = PayloadUncertainty(payload, mass_bounds)
    task = dataclasses.replace(task, uncertainty=dataclasses.replace(task.uncertainty, payload=pu))

    say("design: minimise the spectral radius of the seed task's cycle (IPOPT)")
    design = run_design(task, out / "design", progress=design_progress)
    summary: dict = {"design": design.to_dict(), "payload": _payload_dict(pu)}
    if not design.success:
        summary["status"] = 1
        write_json(out / "summary.json", summary)
        return summary
    cycle = design.cycle

    say(f"hybrid Floquet: {payload.mass:g} kg picked and placed at rest, and at the mass bounds")
    hyb = hybrid_floquet(cycle, payload)
    rho_at = {
        f"{m:g}": hybrid_floquet(cycle, dataclasses.replace(payload, mass=m)).spectral_radius
        # No part and the bounds; the lower bound is often no part: analyse it once.
        for m in dict.fromkeys((0.0, *pu.mass_bounds))
    }
    hybrid = {
        "spectral_radius": hyb.spectral_radius,
        "multipliers_abs": [float(v) for v in np.abs(hyb.multipliers)],
        "spectral_radius_at_mass_kg": rho_at,
        "message": hyb.message,
    }
    write_json(out / "hybrid" / "floquet.json", hybrid)
    save_figure(hyb.plot(), out / "hybrid" / "multipliers.png")

    say("certify: joint stiffness and payload mass, optimised certificate with audit")
    rob = certify(cycle, task.uncertainty, "optimized")
    write_json(out / "robustness" / "optimized.json", rob.to_dict())
    save_figure(rob.plot(), out / "robustness" / "optimized.png")
    half = rob.eps_x * pu.bound
    certified = [max(0.0, payload.mass - half), payload.mass + half]

    say(f"learn: repetitive control, model law, on the MuJoCo plant with {payload.mass:g} kg")
    plant = ScaraPlantParams(engine="mujoco", payload=payload)
    rc = run_repetitive(
        cycle,
        law="model",
        plant_params=plant,
        cycles=cycles,
        open_loop_cycles=open_loop_cycles,
        settings=ModelRCSettings(payload=payload),
        progress=progress,
    )
    write_repetitive(rc, out / "learning" / "rc-model", cycle, plant)
    summary.update(
        hybrid=hybrid,
        robustness={"optimized": rob.to_dict()},
        certified_payload_mass_kg=certified,
        learning={
            "model": {
                **rc.summary(),
                "plant": "mujoco",
                "model_payload_kg": payload.mass,
                "diverged": bool(rc.history.diverged),
            }
        },
        elapsed_s=time.perf_counter() - started,
    )
    status = 0
    if rob.sound is False:
        status = EXIT_UNSOUND
    elif rc.history.diverged:
        status = EXIT_DIVERGED
    summary["status"] = status
    write_json(out / "summary.json", summary)
    return summary


def _payload_dict(pu) -> dict:
    pl = pu.payload
    return {
        "mass_kg": pl.mass,
        "inertia_kg_m2": pl.inertia,
        "com_m": list(pl.com),
        "mass_bounds_kg": list(pu.mass_bounds),
    }
