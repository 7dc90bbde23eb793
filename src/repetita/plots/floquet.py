"""Plots of Floquet analyses."""

from __future__ import annotations

import numpy as np

from repetita.labels import multiplier_labels
from repetita.plots._common import figure_axes

__all__ = ["multipliers_plot"]


def multipliers_plot(result, ax=None, label="multipliers", color="C0"):
    """Floquet multipliers in the complex plane, with the unit circle.

    Parameters
    ----------
    result : FloquetResult
    ax : matplotlib Axes, optional
        Axes to draw on; default a new figure.
    label : str
        Legend entry of the multipliers.
    color : color
        Matplotlib colour of the multipliers.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(4.5, 4.5))
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), "k-", lw=0.8, label="unit circle")
    rho = result.spectral_radius
    if np.isfinite(rho):  # an overflowed monodromy has no circle to draw
        ax.plot(
            rho * np.cos(th), rho * np.sin(th), ":", color="0.5", lw=0.8, label=f"ρ = {rho:.3f}"
        )
    mu = result.multipliers
    ax.plot(mu.real, mu.imag, "x", color=color, ms=9, mew=2, label=label)
    ax.axhline(0, color="0.8", lw=0.5)
    ax.axvline(0, color="0.8", lw=0.5)
    ax.set_aspect("equal")
    ax.set_xlim(-1.15, 1.15)
    ax.set_ylim(-1.15, 1.15)
    ax.set_xlabel("Re μ")
    ax.set_ylabel("Im μ")
    ax.set_title("Floquet multipliers" + ("" if result.stable else " (unstable)"))
    ax.legend(loc="lower left", fontsize=8)
    # Multipliers near the origin overlap at this scale: every one is listed by value.
    ax.text(
        0.98,
        0.98,
        "\n".join(multiplier_labels(list(mu))),
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=7,
        family="monospace",
        bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.8"},
    )
    return fig
