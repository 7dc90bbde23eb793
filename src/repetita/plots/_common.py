"""Helpers shared by the plot modules."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["draw_arm", "figure_axes"]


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
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax
    return ax.figure, ax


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
