"""Plots of repetitive control (seed 000, Figs. 3, 4, 5) and of the input
against cycle. Each takes a :class:`~repetita.rc.result.RepetitiveResult`
and ``ax=None`` and returns the figure."""

from __future__ import annotations

import numpy as np

from repetita.plots._common import figure_axes, outside_legend

__all__ = ["error_plot", "input_plot", "tracking_plot", "workspace_plot"]


def _axes_grid(ax, rows, cols, figsize):
    import matplotlib.pyplot as plt

    if ax is None:
        fig, axes = plt.subplots(rows, cols, figsize=figsize, squeeze=False, layout="constrained")
        return fig, axes.ravel()
    axes = np.atleast_1d(ax).ravel()
    if len(axes) != rows * cols:
        raise ValueError(f"need {rows * cols} axes, got {len(axes)}")
    return axes[0].figure, axes


def tracking_plot(result, ax=None):
    """Desired (red dashed) against learned (blue) joint positions and velocities (Fig. 3).

    Parameters
    ----------
    result : RepetitiveResult
    ax : sequence of 4 matplotlib.axes.Axes, optional
        Axes for q1, q2 (rad), q̇1, q̇2 (rad/s); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = _axes_grid(ax, 2, 2, (9.0, 6.0))
    t = result.t
    last = result.history.trials[-1]
    q = last.extras["q"]
    ref = result.reference
    # Learned velocities: central differences of the true positions.
    dt = t[1] - t[0]
    qd = np.gradient(q, dt, axis=0)
    series = [q[:, 0], q[:, 1], qd[:, 0], qd[:, 1]]
    labels = ["q1 (rad)", "q2 (rad)", "q̇1 (rad/s)", "q̇2 (rad/s)"]
    for k, a in enumerate(axes):
        a.plot(t, ref[:, k], "r--", label="desired")
        a.plot(t, series[k], "b-", lw=1.2, label=f"learned (cycle {last.index + 1})")
        a.set_ylabel(labels[k])
        a.set_xlabel("t (s)")
        a.grid(alpha=0.3)
    handles, _ = axes[0].get_legend_handles_labels()
    # Below the panels, where it covers no curve.
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    fig.suptitle(f"SCARA, {result.law} law: desired and learned cycle", fontsize=10)
    return fig


def workspace_plot(result, ax=None, cycles: int = 3):
    """The gripper path from the perturbed start converging to the cycle (Fig. 4).

    Parameters
    ----------
    result : RepetitiveResult
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.
    cycles : int
        Open-loop cycles drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 5.0))
    ref = result.reference_end_effector
    path = np.vstack([tr.extras["end_effector"] for tr in result.open_loop[:cycles]])
    ax.plot(path[:, 0], path[:, 1], "b-", lw=1.0, label=f"open loop, first {cycles} cycles")
    ax.plot(path[0, 0], path[0, 1], "bo", label="perturbed start")
    ax.plot(ref[:, 0], ref[:, 1], "r--", lw=1.5, label="desired")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    outside_legend(ax)
    ax.grid(alpha=0.3)
    ax.set_title(f"SCARA, {result.law} law: open loop after the knock", fontsize=10)
    return fig


def error_plot(result, ax=None):
    """Pick and place error against cycle, learning and open-loop phases marked (Fig. 5).

    Parameters
    ----------
    result : RepetitiveResult
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(8.5, 4.0))
    n_learn = len(result.pick_error)
    n_open = len(result.open_loop_pick_error)
    c_learn = np.arange(1, n_learn + 1)
    c_open = np.arange(n_learn + 1, n_learn + n_open + 1)
    ax.semilogy(c_learn, result.pick_error, "b-o", ms=3, label="pick")
    ax.semilogy(c_learn, result.place_error, "r--s", ms=3, label="place")
    ax.semilogy(c_open, result.open_loop_pick_error, "b-o", ms=3, mfc="none")
    ax.semilogy(c_open, result.open_loop_place_error, "r--s", ms=3, mfc="none")
    from matplotlib.patches import Patch

    ax.axvspan(0.5, n_learn + 0.5, color="0.92", zorder=0)
    ax.axvline(n_learn + 0.5, color="k", lw=0.8, label="learning off, knock")
    v = getattr(result, "verdict", None)
    if v is not None:
        # The window convergence is judged over, and the target its max must keep within.
        ax.axvspan(v.first - 0.5, v.first + v.window - 0.5, color="tab:green", alpha=0.12)
        ax.hlines(v.target, v.first - 0.5, v.first + v.window - 0.5, colors="tab:green")
        ax.plot(
            [],
            [],
            color="tab:green",
            label="window: " + ("converged" if v.converged else "not converged"),
        )
    ax.set_xlabel("cycle")
    ax.set_ylabel("gripper error (m)")
    ax.grid(True, which="both", alpha=0.3)
    outside_legend(
        ax,
        extra=[
            Patch(facecolor="0.92", edgecolor="0.7", label="learning"),
            Patch(facecolor="white", edgecolor="0.7", label="open loop (hollow markers)"),
        ],
    )
    ax.set_title(f"SCARA, {result.law} law: gripper error per cycle", fontsize=10)
    return fig


def input_plot(result, ax=None):
    """The input of every learning cycle, one colour per cycle (two panels, one per motor).

    The bound the learning kept to is drawn dashed, and the samples where the learned input
    sits on it are shaded.

    Parameters
    ----------
    result : RepetitiveResult
    ax : sequence of 2 matplotlib.axes.Axes, optional
        One per motor (V); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib as mpl

    fig, axes = _axes_grid(ax, 1, 2, (10.0, 3.8))
    trials = result.history.trials
    cmap = mpl.colormaps["viridis"]
    for j, a in enumerate(axes):
        for k, tr in enumerate(trials):
            a.plot(tr.t, tr.feedforward[:, j], color=cmap(k / max(1, len(trials) - 1)), lw=0.7)
        a.plot(result.t, result.feedforward[:, j], "k-", lw=1.4, label="learned")
        bound = getattr(result, "input_bound", None)
        unit = getattr(result, "input_unit", "V")
        if bound is not None:
            # The bound the learning kept to, and the samples where the learned input sits on it.
            for sign in (1, -1):
                a.axhline(sign * bound[j], color="r", ls="--", lw=0.9)
            a.plot([], [], "r--", lw=0.9, label=f"bound ±{bound[j]:g} {unit}")
            for act in result.active_bound():
                if act.actuator == j:
                    a.axvspan(result.t[act.first], result.t[act.last], color="r", alpha=0.15)
        a.set_xlabel("t (s)")
        a.set_ylabel(f"u{j + 1} ({unit})")
        a.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left")
    fig.suptitle(f"SCARA, {result.law} law: input of every learning cycle", fontsize=10)
    sm = mpl.cm.ScalarMappable(cmap=cmap, norm=mpl.colors.Normalize(1, len(trials)))
    fig.colorbar(sm, ax=list(axes), label="cycle")
    return fig
