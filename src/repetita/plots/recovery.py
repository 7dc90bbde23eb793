"""Plot of the open-loop recovery from a perturbed start (seed 000 Fig. 4, as numbers)."""

from __future__ import annotations

import numpy as np

from repetita.plots._common import figure_axes, outside_legend

__all__ = ["recovery_plot"]


def recovery_plot(prediction, ax=None, measured=None, labels=("pick", "place"), title=None):
    """Gripper distance from the cycle against open-loop cycle, log scale.

    Lines are the linear prediction at each checked point, the dotted line the
    decay of the largest multiplier ``ρᵏ`` scaled to the first cycle, the
    horizontal line the tolerance; markers, when given, are a measured run.

    Parameters
    ----------
    prediction : RecoveryPrediction
        From :func:`repetita.recovery.predict_recovery`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.
    measured : ndarray, shape (K, P), optional
        Measured distance at the same points, m (for example
        ``RepetitiveResult.deviation`` from the simulated plant).
    labels : sequence of str
        Names of the checked points.
    title : str, optional
        Axes title (e.g. naming the example and the law).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(8.5, 4.0))
    dev = np.asarray(prediction.deviation)
    k = np.arange(len(dev))
    colors = ("tab:blue", "tab:red", "tab:green", "tab:purple")
    for j in range(dev.shape[1]):
        name = labels[j] if j < len(labels) else f"point {j + 1}"
        col = colors[j % len(colors)]
        ax.semilogy(k, dev[:, j], "-", color=col, label=f"{name}, predicted")
        if measured is not None:
            m = np.asarray(measured)
            km = np.arange(len(m))
            ax.semilogy(km, m[:, j], "o", color=col, mfc="none", label=f"{name}, measured")
    rho = prediction.spectral_radius
    ax.semilogy(k, dev.max() * rho**k, ":", color="0.4", label=f"ρᵏ, ρ = {rho:.3f}")
    ax.axhline(prediction.tol, color="k", lw=0.8, label=f"tolerance {prediction.tol * 1e3:g} mm")
    if prediction.cycles_to_recover is not None:
        ax.axvline(
            prediction.cycles_to_recover,
            color="0.5",
            lw=0.8,
            ls="--",
            label=f"predicted: back within it at cycle {prediction.cycles_to_recover}",
        )
    ax.set_xlabel("open-loop cycle")
    ax.set_ylabel("gripper distance from the cycle (m)")
    ax.grid(True, which="both", alpha=0.3)
    outside_legend(ax)
    if title:
        ax.set_title(title, fontsize=10)
    return fig
