"""The results folder of a repetitive-control run: CSV, JSON, figures, animation."""

from __future__ import annotations

from repetita.cycles import Cycle
from repetita.rc.result import RepetitiveResult, model_words
from repetita.rc.run import run_repetitive, state_rms_errors

__all__ = ["run_repetitive_demo", "write_repetitive"]


def write_repetitive(
    result: RepetitiveResult, outdir, cycle: Cycle, plant_params=None, *, plots=True
):
    """Write the learned input, the history and the figures to ``outdir``, atomically.

    Files: ``learned_input.csv`` (a cycle CSV with the learned input, zero-order
    hold at the sample rate), ``history.json`` and ``history.csv`` (pick and
    place error per cycle, learning and open loop), ``settings.json`` (the
    resolved plant settings), and with ``plots`` ``tracking.png`` (Fig. 3),
    ``workspace.png`` (Fig. 4), ``errors.png`` (Fig. 5), ``input.png``,
    ``recovery.png`` (measured against predicted open-loop recovery) and
    ``animation.html`` (the arm after the knock, for the folder's report).

    Parameters
    ----------
    result : RepetitiveResult
    outdir : str or path-like
        Folder for the files (created if needed).
    cycle : Cycle
        The desired cycle; its joints are written with the learned input.
    plant_params : ScaraPlantParams, optional
        The plant that was run, for ``settings.json``; default the default plant.
    plots : bool
        Also write the figures.

    Returns
    -------
    list of Path
    """
    import dataclasses
    import io as _io
    from pathlib import Path

    from repetita.formats import write_cycle_csv
    from repetita.io import atomic_write_text, csv_cell, save_figure, write_json
    from repetita.plants.rc_params import ScaraPlantParams

    out = Path(outdir)
    params = ScaraPlantParams() if plant_params is None else plant_params
    q, qd, qdd = cycle.joint_at(result.t)
    learned = Cycle(
        cycle.arm,
        cycle.period,
        result.t,
        q,
        qd,
        qdd,
        result.feedforward,
        cycle.rest,
        "input",
        "zoh",
    )
    files = [write_cycle_csv(out / "learned_input.csv", learned, input_only=True)]
    summary = result.to_dict()
    summary.update(state_rms_errors(result.history.trials, cycle.arm.n))
    # The arm by name, so that a folder of its own is reported as this arm's; and the
    # payload the plant carried, which makes the task another than the seed's.
    summary.setdefault("arm", cycle.arm.params.name)
    if getattr(params, "payload", None) is not None:
        summary.setdefault("payload", {"mass_kg": float(params.payload.mass)})
    files.append(write_json(out / "history.json", summary))
    buf = _io.StringIO()
    buf.write("cycle,phase,pick_error_m,place_error_m\n")
    n = len(result.pick_error)
    for k in range(n):
        pick, place = csv_cell(result.pick_error[k]), csv_cell(result.place_error[k])
        buf.write(f"{k + 1},learning,{pick},{place}\n")
    for k in range(len(result.open_loop_pick_error)):
        pick = csv_cell(result.open_loop_pick_error[k])
        place = csv_cell(result.open_loop_place_error[k])
        buf.write(f"{n + k + 1},open_loop,{pick},{place}\n")
    files.append(atomic_write_text(out / "history.csv", buf.getvalue()))
    files.append(
        write_json(out / "settings.json", {"law": result.law, "plant": dataclasses.asdict(params)})
    )
    if plots:
        from repetita.plots.recovery import recovery_plot
        from repetita.plots.repetitive import error_plot, input_plot, tracking_plot, workspace_plot

        files.append(save_figure(tracking_plot(result), out / "tracking.png"))
        files.append(save_figure(workspace_plot(result), out / "workspace.png"))
        files.append(save_figure(error_plot(result), out / "errors.png"))
        files.append(save_figure(input_plot(result), out / "input.png"))
        files.append(
            save_figure(
                recovery_plot(
                    result.predicted,
                    measured=result.deviation,
                    title=f"SCARA, {result.law} law: open-loop recovery after the knock "
                    f"(prediction on the {model_words(result.prediction_model)})",
                ),
                out / "recovery.png",
            )
        )
        from repetita.report.animate import repetitive_animation, write_animation_html

        files.append(
            write_animation_html(
                repetitive_animation(result, cycle),
                out / "animation.html",
                alt="the learned input run open-loop after the knock",
            )
        )
    return files


def run_repetitive_demo(
    cycle: Cycle, outdir, progress: bool = False, *, cycles: int = 40, open_loop_cycles: int = 10
):
    """The learning part of ``repetita demo``: both laws on the default plant.

    Runs :func:`run_repetitive` with the seed law and with the model law (same
    plant, same sensor noise) for ``cycles`` cycles each, then ``open_loop_cycles``
    with the feedback off, writes each one's
    files with :func:`write_repetitive` to ``outdir/rc-seed`` and
    ``outdir/rc-model``, and returns ``{"seed": result, "model": result}``.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the nominal model.
    outdir : str or path-like
        Parent folder of ``rc-seed`` and ``rc-model``.
    progress : bool
        Progress bars on stderr.
    cycles : int
        Learning cycles per law.
    open_loop_cycles : int
        Open-loop cycles after learning.

    Returns
    -------
    dict of str to RepetitiveResult
    """
    from pathlib import Path

    out = Path(outdir)
    results = {}
    for law in ("seed", "model"):
        res = run_repetitive(
            cycle, law=law, cycles=cycles, open_loop_cycles=open_loop_cycles, progress=progress
        )
        write_repetitive(res, out / f"rc-{law}", cycle)
        results[law] = res
    return results
