"""Plots shared by every learning law."""

from __future__ import annotations

import numpy as np

from repetita.plots._common import figure_axes

__all__ = ["learning_curve_plot"]


def learning_curve_plot(history, ax=None):
    """RMS tracking error per trial, log scale.

    Parameters
    ----------
    history : LearningHistory
        Its ``rms_error`` per trial (unit of the plant's error signal).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax)
    rms = history.rms_error
    ax.semilogy(np.arange(1, len(rms) + 1), rms, "o-", label="RMS error")
    ax.set_xlabel("trial")
    ax.set_ylabel("RMS error")
    ax.grid(True, which="both", alpha=0.3)
    if not history.success:
        ax.set_title(history.message, fontsize=8)
    return fig
