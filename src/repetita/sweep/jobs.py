"""Running one job of a sweep: one call of the library function its command uses.

=============  ==========================================================  ========================
kind           library call                                                single command
=============  ==========================================================  ========================
design         :func:`repetita.design.run.design`                          ``repetita optimize``
certify        :func:`repetita.robust.certify` (audit on)                   ``repetita robustness``
montecarlo     :func:`repetita.robust.montecarlo.monte_carlo`               —
learn-rc       :func:`repetita.rc.run.run_repetitive`          ``repetita learn rc``
learn-ilc      :func:`repetita.ilc.run.run_ilc`                  ``repetita learn ilc``
=============  ==========================================================  ========================

:func:`run_job` never raises for a job's own failure: an exception becomes a
row with ``status = "error"`` and its one-line message, so the sweep goes on.
The job's files are written to a private temporary folder and returned as
bytes, so a worker on another machine needs no shared file system; the client
writes them into the job's folder.
"""

from __future__ import annotations

import math
import os
import socket
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from repetita.sweep.spec import Job

__all__ = ["JOB_FIGURES", "run_job"]

#: Columns every row has, in the table's order after the inputs.
JOB_FIGURES = (
    "spectral_radius",
    "eps_x",
    "audit_eps_unstable",
    "sound",
    "fraction_recovered",
    "fraction_settled",
    "cycles_to_recover",
    "pick_error_m",
    "place_error_m",
    "rms_error_m",
)


def _uncertainty(job: Job, task):
    from repetita.robust.uncertainty import SEED_UNCERTAINTY, uncertainty_from_mapping

    if task is not None:
        return task.uncertainty
    if job.uncertainty is not None:
        return uncertainty_from_mapping(job.uncertainty, "sweep: uncertainty")
    return SEED_UNCERTAINTY


def _task(job: Job):
    from repetita.design.task import task_from_mapping

    return task_from_mapping(job.task, where=f"task {job.base['name']}")


def _arm(model):
    from repetita.models.loader import load_arm

    if isinstance(model, dict):
        from repetita.config import load_toml
        from repetita.models.loader import params_from_mapping

        with tempfile.TemporaryDirectory() as tmp:
            p = Path(tmp) / "model.toml"
            p.write_text(model["text"], encoding="utf-8")
            from repetita.models.arm import Arm

            return Arm(params_from_mapping(load_toml(p), where="model"))
    return load_arm(model)


def _cycle(job: Job):
    """The job's cycle and its task (None for a cycle base)."""
    from repetita.cycles import rest_to_rest, seed_cycle

    btype = job.base["type"]
    if btype == "seed":
        return seed_cycle(), None
    if btype == "cycle":
        from repetita.formats import read_cycle_csv

        arm = _arm(job.base["model"])
        with tempfile.TemporaryDirectory() as tmp:
            p = Path(tmp) / "cycle.csv"
            p.write_text(job.base["text"], encoding="utf-8")
            return read_cycle_csv(p, arm), None
    task = _task(job)
    if job.cycle == "designed":
        from repetita.design.run import design
        from repetita.errors import ConvergenceError

        result = design(task)
        if not result.success:
            raise ConvergenceError(f"the design failed: {result.message}")
        return result.cycle, task
    w = task.waypoints
    cycle = rest_to_rest(task.arm, [p.q for p in w], [p.dwell for p in w], [p.move for p in w])
    return cycle, task


def _design(job: Job, out: Path) -> dict:
    from repetita.design.run import design
    from repetita.writers.design import write_design

    result = design(_task(job))
    if result.success:
        write_design(result, out, "cycle", plots=job.options.get("plots", True))
    d = result.to_dict()
    return _figures(d, success=result.success, message=result.message)


def _certify(job: Job, out: Path) -> dict:
    from repetita.formats import write_cycle_csv
    from repetita.io import save_figure, write_json
    from repetita.robust.api import certify

    cycle, task = _cycle(job)
    unc = _uncertainty(job, task)
    if unc is None:
        raise ValueError("the task has no [uncertainty] to certify against")
    o = dict(job.options)
    plots = o.pop("plots", True)
    o["run_audit"] = o.pop("audit", True)
    result = certify(cycle, unc, o.pop("method", "optimized"), **o)
    write_cycle_csv(out / "cycle.csv", cycle)
    d = result.to_dict()
    write_json(out / "certificate.json", d)
    if plots:
        save_figure(result.plot(), out / "certificate.png")
    audit = result.audit
    return _figures(
        d,
        success=result.success,
        message=result.message,
        spectral_radius=result.spectral_radius,
        eps_x=result.eps_x,
        audit_eps_unstable=None if audit is None else audit.eps_unstable,
        sound=result.sound,
    )


def _montecarlo(job: Job, out: Path) -> dict:
    import numpy as np

    from repetita.io import save_figure, write_json
    from repetita.robust.montecarlo import monte_carlo

    cycle, task = _cycle(job)
    unc = _uncertainty(job, task)
    o = dict(job.options)
    plots = o.pop("plots", True)
    eps_x = rho = None
    if o.pop("certify", True) and unc is not None:
        from repetita.robust.api import certify

        cert = certify(cycle, unc, "optimized", run_audit=False)
        eps_x, rho = cert.eps_x, cert.spectral_radius
    if "friction" in o:
        o["friction"] = tuple(o["friction"])
    result = monte_carlo(cycle, unc, o.pop("eps", 1.0), eps_x=eps_x, **o)
    d = result.to_dict()
    write_json(out / "montecarlo.json", d)
    np.savez_compressed(
        out / "samples.npz",
        deltas=result.deltas,
        knocks=result.knocks,
        deviation=result.deviation,
        recover_cycles=result.recover_cycles,
        settle_cycles=result.settle_cycles,
    )
    if plots:
        # Not recovery.png: that is repetitive control's figure, with its own caption.
        save_figure(result.plot(), out / "montecarlo_recovery.png")
    rec = result.recover_cycles[result.recovered]
    return _figures(
        d,
        success=result.success,
        message=result.message,
        spectral_radius=rho,
        eps_x=eps_x,
        cycles_to_recover=int(rec.max()) if len(rec) else None,
    )


def _learn_rc(job: Job, out: Path) -> dict:
    from repetita.plants.rc_params import plant_params_from_mapping
    from repetita.rc.run import run_repetitive
    from repetita.rc.seed_law import SeedRCGains
    from repetita.writers.rc import write_repetitive

    cycle, _ = _cycle(job)
    params = plant_params_from_mapping(job.plant, "sweep: plant")
    o = job.options
    result = run_repetitive(
        cycle,
        law=o.get("law", "model"),
        plant_params=params,
        cycles=o.get("cycles", 40),
        open_loop_cycles=o.get("open_loop_cycles", 6),
        gains=SeedRCGains(scale=o.get("gain_scale", 1.0)),
        progress=False,
    )
    write_repetitive(result, out, cycle, params, plots=o.get("plots", True))
    d = result.to_dict()
    ol = d["open_loop"]
    return _figures(
        d,
        success=result.success,
        message=result.message,
        pick_error_m=float(result.pick_error[-1]),
        place_error_m=float(result.place_error[-1]),
        cycles_to_recover=result.cycles_to_recover,
        steady_pick_error_m=ol["steady_pick_error_m"],
        steady_place_error_m=ol["steady_place_error_m"],
        predicted_cycles_to_recover=ol["predicted_cycles_to_recover"],
        recovery_radius_m=result.radius.radius,
        spectral_radius=result.radius.spectral_radius,
        **_input_figures(result),
    )


def _input_figures(result) -> dict:
    """``max_abs_input[j]`` per actuator, its unit and the bound the learning kept to."""
    row = {f"max_abs_input[{j}]": float(v) for j, v in enumerate(result.max_abs_input, 1)}
    bound = result.input_bound
    row |= {f"input_bound[{j}]": float(v) for j, v in enumerate([] if bound is None else bound, 1)}
    return row | {"input_unit": result.input_unit}


def _learn_ilc(job: Job, out: Path) -> dict:
    import numpy as np

    from repetita.ilc.run import run_ilc
    from repetita.io import save_figure, write_json
    from repetita.models import deluca3r
    from repetita.paths import example_path
    from repetita.plants.cartesian import CartesianGains, SingularityAvoidance
    from repetita.plants.model_ilc import RedundantArmPlant

    o = job.options
    path = example_path(o.get("example", "straight"))
    q0 = o.get("q0")
    avoid = o.get("avoidance", "off") == "on"
    plant = RedundantArmPlant(
        deluca3r(),
        path,
        CartesianGains(rotate=o.get("rotation", True)),
        None if q0 is None else np.asarray(q0, float),
        avoidance=SingularityAvoidance(o.get("avoidance_gain", 0.025)) if avoid else None,
    )
    result = run_ilc(plant, o.get("method", "deluca"), o.get("trials", 10), progress=False)
    summary = result.summary()
    write_json(
        out / "result.json", summary | {"success": result.success, "message": result.message}
    )
    if o.get("plots", True):
        for stem, fig in result.figures().items():
            save_figure(fig, out / f"{stem}.png")
    return _figures(
        summary,
        success=result.success,
        message=result.message,
        rms_error_m=float(result.rms_error[-1]),
        final_over_initial=float(result.final_over_initial),
    )


def _noop(job: Job, out: Path) -> dict:
    if job.options.get("sleep"):
        time.sleep(float(job.options["sleep"]))
    return {"success": True, "message": "", "value": job.options.get("value")}


_RUNNERS = {
    "design": _design,
    "certify": _certify,
    "montecarlo": _montecarlo,
    "learn-rc": _learn_rc,
    "learn-ilc": _learn_ilc,
    "noop": _noop,
}


def _plain(v):
    """A table cell: a plain int, float, bool, str or None (NaN and inf become None)."""
    if hasattr(v, "item") and not isinstance(v, list | tuple | dict | str):
        try:
            v = v.item()  # a numpy scalar
        except (TypeError, ValueError):
            return str(v)
    if v is None or isinstance(v, bool | int | str):
        return v
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    return str(v)


def _figures(summary: dict, **named) -> dict:
    """The row figures: the named ones, then the scalars and short lists of the summary."""
    row = {}
    for k, v in summary.items():
        if (
            isinstance(v, list | tuple)
            and 0 < len(v) <= 4
            and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
        ):
            for i, x in enumerate(v, start=1):
                row[f"{k}[{i}]"] = _plain(x)
        elif not isinstance(v, dict | list | tuple):
            row[k] = _plain(v)
    row.update({k: _plain(v) for k, v in named.items()})
    return row


def run_job(job: Job, base: dict | None = None) -> tuple[dict, dict[str, bytes]]:
    """Run one job; returns its row figures and its files.

    Parameters
    ----------
    job : Job
    base : dict, optional
        The job's base with its file content, when the job was sent without it
        (a cycle CSV shared by all jobs goes to each worker once).

    Returns
    -------
    row : dict
        ``status`` (``"ok"``, ``"failed"`` when the library reports no success,
        ``"error"`` for an exception), ``error`` (one line), ``elapsed_s``,
        ``worker`` and the job's figures.
    files : dict of str to bytes
        The job's artefacts by file name.
    """
    started = time.perf_counter()
    if base is not None:
        job = replace(job, base=base)
    with tempfile.TemporaryDirectory(prefix="repetita-job-") as tmp:
        out = Path(tmp)
        try:
            row = _RUNNERS[job.kind](job, out)
            row["status"] = "ok" if row.pop("success", True) else "failed"
            row["error"] = "" if row["status"] == "ok" else str(row.get("message", ""))
        except Exception as exc:  # a job's failure is a row, never the sweep's end
            text = " ".join(str(exc).split()) or type(exc).__name__
            row = {"status": "error", "error": f"{type(exc).__name__}: {text}"}
        row.pop("message", None)
        files = {
            str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()
        }
    row["elapsed_s"] = time.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row, files
