"""Design a task's cycle and write everything a user needs into one folder.

:func:`run_design` is what ``repetita optimize`` and ``repetita demo`` call:
optimise (spectral radius, or robust), certify the result when the task has an
uncertainty, and write

* ``<stem>.csv`` — the cycle (``t, q, q̇, q̈, u``), readable by every command;
* ``<stem>.json`` — the summary (``spectral_radius``, ``eps_x``, ``max_abs_input``,
  ``parametrization``, ``elapsed_s``, ...);
* ``<stem>.task.toml`` — the resolved task, model written out in full;
* ``<stem>.joints.png``, ``<stem>.workspace.png``, ``<stem>.multipliers.png``,
  ``<stem>.input.png`` — seed 000 Figs. 3 and 4, the multipliers and the input.

Every file is written atomically, and only after the design succeeded: a failed
run leaves any earlier result in place.
"""

from __future__ import annotations

import os
from pathlib import Path

from repetita.design.optimize import DesignResult, Progress
from repetita.design.run import design
from repetita.design.task import Task

__all__ = ["run_design", "write_design"]


def write_design(
    result: DesignResult, outdir: str | os.PathLike, stem: str = "cycle", *, plots: bool = True
) -> dict:
    """Write the cycle CSV, JSON summary, resolved task and plots; returns the paths.

    Parameters
    ----------
    result : DesignResult
    outdir : str or path-like
        Folder for the files (created if needed).
    stem : str
        File name stem (module docstring lists the files).
    plots : bool
        Also draw the four figures and the animation. Without them matplotlib
        is not imported, which is most of the time of a short design.

    Returns
    -------
    dict of str to Path
        ``cycle``, ``summary``, ``task`` and, with ``plots``, ``joints``,
        ``workspace``, ``multipliers``, ``input`` and ``animation`` (the arm
        performing the cycle, an HTML player for the folder's report).
    """
    import tomli_w

    from repetita.formats import write_cycle_csv
    from repetita.io import atomic_write_text, write_json

    out = Path(outdir)
    paths = {
        "cycle": out / f"{stem}.csv",
        "summary": out / f"{stem}.json",
        "task": out / f"{stem}.task.toml",
    }
    write_cycle_csv(paths["cycle"], result.cycle)
    summary = result.to_dict()
    if result.certificate is not None:
        summary["robustness"] = result.certificate.to_dict()
    write_json(paths["summary"], summary)
    atomic_write_text(paths["task"], tomli_w.dumps(_toml_safe(result.task.to_mapping())))
    if plots:
        from repetita.io import save_figure
        from repetita.plots.design import (
            design_input_plot,
            design_multipliers_plot,
            design_workspace_plot,
            joint_plot,
        )
        from repetita.report.animate import cycle_animation, write_animation_html

        figures = {
            "joints": joint_plot,
            "workspace": design_workspace_plot,
            "multipliers": design_multipliers_plot,
            "input": design_input_plot,
        }
        for name, draw in figures.items():
            paths[name] = out / f"{stem}.{name}.png"
            save_figure(draw(result), paths[name])
        paths["animation"] = write_animation_html(
            cycle_animation(result.cycle), out / f"{stem}.animation.html", alt="the designed cycle"
        )
    return paths


def _toml_safe(obj):
    """TOML has no null: drop None values (optional settings left unset)."""
    if isinstance(obj, dict):
        return {k: _toml_safe(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list | tuple):
        return [_toml_safe(v) for v in obj]
    return obj


def run_design(
    task: Task,
    outdir: str | os.PathLike,
    progress: Progress | None = None,
    *,
    stem: str = "cycle",
    **overrides,
) -> DesignResult:
    """Design the task's cycle and write all results into ``outdir``.

    Parameters
    ----------
    task : Task
        For example :func:`repetita.design.task.default_task` (seed 000).
    outdir : path-like
        Folder for the files (created if needed).
    progress : callable, optional
        Receives an :class:`~repetita.design.optimize.IterationReport` per IPOPT iteration.
    stem : str
        File name stem: ``<stem>.csv``, ``<stem>.json``, ...
    **overrides
        ``parametrization``, ``starts``, ``seed`` for this run.

    Returns
    -------
    DesignResult
        Files are written only when ``result.success``.
    """
    result = design(task, progress=progress, **overrides)
    if result.success:
        write_design(result, outdir, stem)
    return result
