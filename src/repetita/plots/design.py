"""Plots of an optimised cycle (:class:`~repetita.design.optimize.DesignResult`).

They reuse the cycle plots of :mod:`repetita.plots.cycles` and the multiplier
plot of :mod:`repetita.plots.floquet`, adding what the design knows: the
quintic rest-to-rest cycle it started from, the dwell times and the bound.
"""

from __future__ import annotations

import numpy as np

from repetita.plots._common import DWELL_COLOR, dwell_handle, outside_legend
from repetita.plots.cycles import cycle_plot, input_plot, workspace_plot
from repetita.plots.floquet import multipliers_plot

__all__ = [
    "design_input_plot",
    "design_multipliers_plot",
    "design_workspace_plot",
    "joint_plot",
]


def joint_plot(result, ax=None):
    """Joint positions and velocities over the cycle, as seed 000, Fig. 3.

    The optimised cycle is drawn solid, the quintic start dashed.

    Parameters
    ----------
    result : DesignResult
    ax : array of Axes, shape (2, n), optional
    """
    ref = result.task.quintic_cycle()
    fig = cycle_plot(
        result.cycle,
        axes=ax,
        label=f"optimised ({result.parametrization}), ρ = {result.spectral_radius:.3f}",
        style="-",
        others=((ref, "quintic start", "--"),),
    )
    fig.suptitle(f"designed cycle ({result.parametrization}): joint motion", fontsize=10)
    return fig


def design_workspace_plot(result, ax=None):
    """End-effector path with the arm drawn at pick and place, as seed 000, Fig. 4.

    The arm is drawn in the middle of each dwell of the task.

    Parameters
    ----------
    result : DesignResult
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    task = result.task
    poses = [0.5 * (a + b) for a, b in task.rest_intervals()] or [0.0]
    fig = workspace_plot(result.cycle, ax=ax, poses=poses, label="optimised cycle")
    ax = fig.axes[0] if ax is None else ax
    ref = task.quintic_cycle().end_effector()
    ax.plot(ref[:, 0], ref[:, 1], "--", color="0.5", lw=1.0, label="quintic start")
    for w, xy in zip(task.waypoints, task.arm.end_effector(task.q)):
        # A spatial chain's tip (x, y, z) is drawn projected on the world x–y plane.
        ax.annotate(w.name, xy[:2], textcoords="offset points", xytext=(6, 6), fontsize=8)
    outside_legend(ax)
    view = " (top view, x–y)" if len(ref[0]) == 3 else ""
    ax.set_title(f"designed cycle ({result.parametrization}): gripper path{view}", fontsize=10)
    return fig


def design_input_plot(result, ax=None):
    """The designed input over one period with the bound ±ū.

    Parameters
    ----------
    result : DesignResult
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    bound = np.asarray(result.task.input_bound, float)
    same = bool(np.all(bound == bound[0]))
    fig = input_plot(result.cycle, ax=ax, bound=float(bound[0]) if same else None)
    ax = fig.axes[0] if ax is None else ax
    if not same:
        for j, b in enumerate(bound):
            for s in (-1, 1):
                ax.axhline(
                    s * b,
                    color=f"C{j}",
                    ls="--",
                    lw=0.8,
                    label=f"bound u{j + 1}" if s > 0 else None,
                )
    for t0, t1 in result.task.rest_intervals():
        ax.axvspan(t0, t1, color=DWELL_COLOR, zorder=0)
    outside_legend(ax, extra=[dwell_handle()])
    ax.set_title(
        f"designed cycle ({result.parametrization}): input, max |u| = "
        + ", ".join(f"{v:.3f}" for v in result.max_abs_input),
        fontsize=10,
    )
    return fig


def design_multipliers_plot(result, ax=None):
    """The Floquet multipliers of the design in the unit circle.

    Parameters
    ----------
    result : DesignResult
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = multipliers_plot(result.floquet, ax=ax, label=f"{result.parametrization} design")
    (fig.axes[0] if ax is None else ax).set_title(
        f"designed cycle ({result.parametrization}): Floquet multipliers", fontsize=10
    )
    return fig
