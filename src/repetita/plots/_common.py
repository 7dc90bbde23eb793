"""Helpers shared by the plot modules."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["DWELL_COLOR", "draw_arm", "dwell_handle", "figure_axes", "outside_legend"]

#: Colour of the bands that mark the dwells (the arm at rest) on time axes.
DWELL_COLOR = "0.9"


def figure_axes(ax=None, figsize=(6.0, 4.0)):
    """Return ``(fig, ax)``: the given axes and its figure, or a new pair.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; None makes a new figure.
    figsize : (float, float)
        Size of a new figure, inches.

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    if ax is None:
        # Constrained layout keeps every label inside the saved figure.
        fig, ax = plt.subplots(figsize=figsize, layout="constrained")
        return fig, ax
    return ax.figure, ax


def dwell_handle():
    """A legend handle for the grey dwell bands.

    Returns
    -------
    matplotlib.patches.Patch
    """
    from matplotlib.patches import Patch

    return Patch(facecolor=DWELL_COLOR, edgecolor="0.7", label="dwell (arm at rest)")


def outside_legend(ax, extra=(), fontsize=8):
    """A legend to the right of the axes, where it cannot cover a curve.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    extra : sequence of artists
        Further handles (e.g. :func:`dwell_handle`), appended.
    fontsize : float
        Legend font size, points.

    Returns
    -------
    matplotlib.legend.Legend
    """
    handles, _ = ax.get_legend_handles_labels()
    handles = list(handles) + list(extra)
    return ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0,
        fontsize=fontsize,
    )


def draw_arm(ax, points: np.ndarray, color="0.2", alpha=1.0, label=None, lw=2.5):
    """Draw a planar arm from its joint points, shape (n+1, 2), base first, m.

    Links are lines, joints circles and the end effector a square.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    points : ndarray, shape (n+1, 2)
        Base, joints and end effector, m (:meth:`repetita.models.Arm.link_points`).
    color : color
        Matplotlib colour of links and joints.
    alpha : float
        Opacity.
    label : str, optional
        Legend entry of the links.
    lw : float
        Link line width, points.
    """
    points = np.asarray(points)
    ax.plot(points[:, 0], points[:, 1], "-", color=color, lw=lw, alpha=alpha, label=label)
    ax.plot(points[:-1, 0], points[:-1, 1], "o", color=color, ms=5, alpha=alpha)
    ax.plot(points[-1:, 0], points[-1:, 1], "s", color=color, ms=5, alpha=alpha)
