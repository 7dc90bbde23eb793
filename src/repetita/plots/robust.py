"""Plots of robustness certificates."""

from __future__ import annotations

import numpy as np

from repetita.plots._common import figure_axes, outside_legend

__all__ = ["eps_bar_plot", "share_eps_scale"]


def eps_bar_plot(result, ax=None, color="C0"):
    """``ε̄(t)`` over the cycle, the certified ``ε_x`` and the time where it is reached.

    Parameters
    ----------
    result : Certificate or RobustnessResult
        A :class:`~repetita.robust.api.RobustnessResult` also draws the audit's
        ``eps_unstable``.
    ax : matplotlib Axes, optional
        Axes to draw on; default a new figure.
    color : color
        Matplotlib colour of ``ε̄(t)`` and ``ε_x``.

    Returns
    -------
    Figure
    """
    cert = getattr(result, "certificate", result)
    audit = getattr(result, "audit", None)
    fig, ax = figure_axes(ax, figsize=(9.0, 3.8))
    eps = np.asarray(cert.eps_bar, float)
    shown = np.where(np.isfinite(eps) & (eps > 0), eps, np.nan)
    ax.plot(cert.t, shown, "-", color=color, lw=1.2, label=f"ε̄(t), {cert.method}")
    finite = shown[np.isfinite(shown)]
    # ε̄(t) of the paper's method spans decades; an optimised one hugs ε_x.
    if finite.size and finite.max() > 10 * finite.min():
        ax.set_yscale("log")
    if cert.eps_x > 0 and np.isfinite(cert.eps_x):
        ax.axhline(cert.eps_x, color=color, ls="--", lw=0.8, label=f"ε_x = {cert.eps_x:.4g}")
        ax.plot([cert.t_min], [cert.eps_x], "o", color=color, ms=6)
        ax.annotate(
            f"t = {cert.t_min:.3g} s",
            (cert.t_min, cert.eps_x),
            textcoords="offset points",
            xytext=(6, -12),
            fontsize=8,
        )
    if audit is not None and audit.eps_unstable is not None:
        ax.axhline(
            audit.eps_unstable,
            color="C3",
            ls=":",
            lw=1.2,
            label=f"audit: unstable at ε = {audit.eps_unstable:.4g}",
        )
    ax.set_xlim(cert.t[0], cert.t[-1])
    if ax.get_yscale() == "linear":
        # From zero: a zoom onto the top would exaggerate the ripple of ε̄(t).
        ax.set_ylim(
            0.0,
            1.15
            * max(
                np.nanmax(shown) if finite.size else 0.0,
                audit.eps_unstable if audit is not None and audit.eps_unstable is not None else 0.0,
                1e-12,
            ),
        )
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tolerated model error ε\n(1 = the whole uncertainty box)")
    title = f"Robustness certificate ({cert.method})"
    if getattr(result, "sound", None) is False:
        title += " (UNSOUND)"
    ax.set_title(title, fontsize=10)
    outside_legend(ax)
    return fig


def share_eps_scale(figures) -> None:
    """Give certificate plots (:func:`eps_bar_plot`) one ε axis, so that they compare by eye.

    The axis is logarithmic if any of them is, and spans all of their ranges.

    Parameters
    ----------
    figures : sequence of matplotlib.figure.Figure
        Each with the certificate's axes first.
    """
    axes = [fig.axes[0] for fig in figures]
    if any(ax.get_yscale() == "log" for ax in axes):
        for ax in axes:
            if ax.get_yscale() != "log":
                ax.set_yscale("log")
                ax.relim()
                ax.autoscale_view(scalex=False)
    lows, highs = zip(*(ax.get_ylim() for ax in axes))
    for ax in axes:
        ax.set_ylim(min(lows), max(highs))
