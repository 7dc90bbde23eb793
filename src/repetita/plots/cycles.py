"""Plots of cycles: joint motion over the period and the path in the workspace."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from repetita.plots._common import (
    DWELL_COLOR,
    draw_arm,
    dwell_handle,
    figure_axes,
    outside_legend,
)

__all__ = ["cycle_plot", "input_plot", "workspace_plot"]


def cycle_plot(cycle, axes=None, *, label="cycle", style="-", others=()):
    """Joint positions and velocities over one period (as in seed 000, Fig. 3).

    Parameters
    ----------
    cycle : Cycle
    axes : array of Axes, shape (2, n), optional
        Positions on the first row, velocities on the second; default a new figure.
    label : str
        Legend entry of ``cycle``.
    style : str
        Matplotlib line style of ``cycle``.
    others : sequence of (Cycle, label, style)
        Further cycles drawn on the same axes, e.g. a learned one.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = cycle.n
    if axes is None:
        fig, axes = plt.subplots(
            2, n, figsize=(4.0 * n, 5.4), sharex=True, squeeze=False, layout="constrained"
        )
    else:
        axes = np.asarray(axes).reshape(2, n)
        fig = axes[0, 0].figure
    for cyc, lab, sty in ((cycle, label, style), *others):
        for j in range(n):
            axes[0, j].plot(cyc.t, cyc.q[:, j], sty, label=lab)
            axes[1, j].plot(cyc.t, cyc.qd[:, j], sty, label=lab)
    for j in range(n):
        axes[0, j].set_ylabel(f"q{j + 1} (rad)")
        axes[1, j].set_ylabel(f"q̇{j + 1} (rad/s)")
        axes[1, j].set_xlabel("t (s)")
        for a in (axes[0, j], axes[1, j]):
            for t0, t1 in cycle.rest:
                a.axvspan(t0, t1, color=DWELL_COLOR, zorder=0)
            a.grid(True, alpha=0.3)
    handles, _ = axes[0, 0].get_legend_handles_labels()
    handles.append(dwell_handle())
    # Below the panels, where it covers no curve.
    if fig.get_layout_engine() is not None:
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8)
    else:
        axes[0, 0].legend(handles=handles, fontsize=8)
    return fig


def workspace_plot(cycle, ax=None, *, poses=None, label="end effector", others=()):
    """End-effector path in the plane, with the arm drawn at given times (seed 000, Fig. 4).

    Parameters
    ----------
    cycle : Cycle
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.
    poses : sequence of float, optional
        Times at which to draw the arm, s; default: the middle of each rest interval.
    label : str
        Legend entry of the path.
    others : sequence of (xy (K, 2), label, style)
        Further paths, e.g. a measured one, m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 5.5))
    ee = cycle.end_effector()
    closed = np.vstack([ee, ee[:1]])
    ax.plot(closed[:, 0], closed[:, 1], "-", color="C3", label=label)
    for xy, lab, sty in others:
        ax.plot(xy[:, 0], xy[:, 1], sty, label=lab)
    if poses is None:
        poses = [0.5 * (a + b) for a, b in cycle.rest] or [0.0]
    shades = np.linspace(0.15, 0.55, max(len(poses), 1))
    for t, g in zip(poses, shades):
        q, _, _ = cycle.joint_at([t])
        draw_arm(ax, cycle.arm.link_points(q[0]), color=str(g), label=f"arm at t = {t:.2f} s")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    outside_legend(ax)
    return fig


def input_plot(cycle, ax=None, *, bound=None):
    """The input over one period, with an optional symmetric bound drawn.

    Parameters
    ----------
    cycle : Cycle
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.
    bound : float, optional
        Draw ``±bound`` (V or Nm) as dashed lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 4.0))
    unit = "V" if cycle.arm.params.input_kind == "voltage" else "Nm"
    for j in range(cycle.u.shape[1]):
        ax.plot(cycle.t, cycle.u[:, j], label=f"u{j + 1}")
    if bound is not None:
        for s in (-1, 1):
            ax.axhline(
                s * bound, color="k", ls="--", lw=0.8, label=f"bound ±{bound:g}" if s > 0 else None
            )
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"u ({unit})")
    ax.grid(True, alpha=0.3)
    outside_legend(ax)
    return fig
