"""Plot of the sampled basin of attraction against the linear recovery radius."""

from __future__ import annotations

import numpy as np

from repetita.plots._common import figure_axes, outside_legend

__all__ = ["basin_plot"]

_MARK = {"other": ("s", "tab:orange"), "diverged": ("x", "tab:red"), "unsettled": ("^", "0.4")}


def basin_plot(result, ax=None):
    """The basin in the plane of the two slowest Floquet directions.

    Each ray is drawn at its projection on the plane: a line to the largest
    offset that came back (``radius``), a marker at the first that did not,
    shaped by how it ended; rays not in the plane are drawn fainter. The
    dashed circle is the linear recovery radius.

    Parameters
    ----------
    result : BasinResult
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(6.0, 5.5))
    P = np.asarray(result.plane)
    seen = set()
    for ray in result.rays:
        xy = P @ ray.direction
        inplane = float(np.linalg.norm(xy))
        alpha = 1.0 if inplane > 0.99 else 0.35
        end = ray.radius * xy
        label = "came back (sampled)" if "line" not in seen else None
        seen.add("line")
        ax.plot([0, end[0]], [0, end[1]], color="tab:blue", alpha=alpha, label=label)
        if ray.beyond is None:
            ax.plot(*end, "o", color="tab:blue", mfc="none", alpha=alpha)
            continue
        marker, color = _MARK.get(ray.outcome, ("x", "tab:red"))
        b = ray.beyond * xy
        label = f"first start lost: {ray.outcome}" if ray.outcome not in seen else None
        seen.add(ray.outcome)
        ax.plot(*b, marker, color=color, alpha=alpha, label=label)
    a = np.linspace(0, 2 * np.pi, 200)
    r = result.linear_radius
    if np.isfinite(r):
        ax.plot(
            r * np.cos(a), r * np.sin(a), "--", color="k",
            label=f"linear recovery radius ({1e3 * result.recover_tol:g} mm, "
            f"{result.recover_cycles} cycles)",
        )  # fmt: skip
    m1, m2 = (float(v) for v in result.multipliers)
    ax.set_xlabel(f"offset along the slowest Floquet direction (|μ| = {m1:.3g}), rad")
    ax.set_ylabel(
        "second slowest, rad" if np.isnan(m2) else f"second slowest (|μ| = {m2:.3g}), rad"
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Basin of attraction, sampled (open loop, nonlinear model)")
    outside_legend(ax)
    return fig
