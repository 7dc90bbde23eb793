"""Plots over a sweep's grid: maps of ρ and ε_x over pick and place points, Monte Carlo recovery.

Every function takes the table's rows (``ResultsTable.rows``), draws on ``ax``
or a new figure, and returns the figure.
"""

from __future__ import annotations

import json

import numpy as np

__all__ = ["cell_format", "figure_map", "montecarlo_plot", "sweep_plots"]


def _inputs(row) -> dict:
    return json.loads(row.get("inputs") or "{}")


def _label(value) -> str:
    if isinstance(value, list):
        return "(" + ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value) + ")"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _waypoint_keys(rows) -> dict[str, list[str]]:
    """Varied keys by waypoint name, in the order they first appear."""
    out: dict[str, list[str]] = {}
    for r in rows:
        for k in _inputs(r):
            parts = k.split(".")
            if len(parts) >= 3 and parts[0] == "waypoints":
                out.setdefault(parts[1], [])
                if k not in out[parts[1]]:
                    out[parts[1]].append(k)
    return out


def cell_format(values) -> str:
    """The fixed-point format whose last digit resolves the spread of ``values``.

    The labels of a map then differ where its colours do: a map spanning
    0.5248–0.5252 is labelled to four decimals, not "0.525" in every cell.

    Parameters
    ----------
    values : array_like
        The finite values shown (NaN ignored).

    Returns
    -------
    str
        A format spec such as ``".4f"``.
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return ".3g"
    spread = float(v.max() - v.min())
    scale = float(np.max(np.abs(v))) or 1.0
    # Two significant digits of the spread, at least three of the values themselves.
    step = spread / 10 if spread > 0 else scale / 100
    decimals = max(0, int(np.ceil(-np.log10(step))), int(np.ceil(-np.log10(scale))) + 2)
    return f".{min(decimals, 10)}f"


def figure_map(rows, figure: str = "spectral_radius", lower_is_better: bool = True, ax=None):
    """A map of one figure over the first two varied waypoints (pick × place).

    A cell holds the best value over the other varied inputs (the lowest ρ, the
    highest ε_x). With one varied waypoint it is a bar per value; with none, the
    figure per job.

    Parameters
    ----------
    rows : list of dict
        Rows of the results table.
    figure : str
        Column to map, e.g. ``"spectral_radius"`` or ``"eps_x"``.
    lower_is_better : bool
        How cells combine several jobs.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from repetita.plots._common import figure_axes

    fig, ax = figure_axes(ax)
    good = [r for r in rows if r.get("status") == "ok" and r.get(figure) is not None]
    pick = min if lower_is_better else max
    wp = _waypoint_keys(good)
    names = list(wp)
    if not good:
        ax.text(0.5, 0.5, f"no finished job has {figure}", ha="center", transform=ax.transAxes)
        return fig

    def value_of(r, name):
        inp = _inputs(r)
        return tuple(json.dumps(inp.get(k)) for k in wp[name])

    def ordered(values):
        try:  # by value (numbers, lists of numbers), not by their text
            return sorted(values, key=lambda t: [json.loads(v) for v in t])
        except TypeError:
            return sorted(values)

    if len(names) >= 2:
        a, b = names[0], names[1]
        ya = ordered({value_of(r, a) for r in good})
        xb = ordered({value_of(r, b) for r in good})
        grid = np.full((len(ya), len(xb)), np.nan)
        for r in good:
            i, j = ya.index(value_of(r, a)), xb.index(value_of(r, b))
            v = r[figure]
            grid[i, j] = v if np.isnan(grid[i, j]) else pick(grid[i, j], v)
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, label=figure)
        ax.set_yticks(range(len(ya)))
        ax.set_yticklabels([" ".join(_label(json.loads(v)) for v in t) for t in ya])
        ax.set_xticks(range(len(xb)))
        ax.set_xticklabels([" ".join(_label(json.loads(v)) for v in t) for t in xb], rotation=30)
        ax.set_ylabel(f"{a}: {', '.join(k.split('.', 2)[2] for k in wp[a])}")
        ax.set_xlabel(f"{b}: {', '.join(k.split('.', 2)[2] for k in wp[b])}")
        fmt = cell_format(grid)
        for i in range(len(ya)):
            for j in range(len(xb)):
                if np.isfinite(grid[i, j]):
                    ax.text(j, i, format(grid[i, j], fmt), ha="center", va="center", color="w")
    elif names:
        a = names[0]
        ya = ordered({value_of(r, a) for r in good})
        best = [pick(r[figure] for r in good if value_of(r, a) == v) for v in ya]
        ax.bar(range(len(ya)), best)
        ax.set_xticks(range(len(ya)))
        ax.set_xticklabels([" ".join(_label(json.loads(v)) for v in t) for t in ya], rotation=30)
        ax.set_xlabel(a)
        ax.set_ylabel(figure)
    else:
        good = sorted(good, key=lambda r: r["index"])
        ax.plot([r["index"] for r in good], [r[figure] for r in good], "o")
        ax.set_xlabel("job")
        ax.set_ylabel(figure)
    ax.set_title(f"{figure} over the sweep ({'lowest' if lower_is_better else 'highest'} per cell)")
    return fig


def montecarlo_plot(rows, ax=None):
    """Fraction of sampled plants that recover, and that settle, per Monte Carlo job.

    Parameters
    ----------
    rows : list of dict
        Rows of a ``montecarlo`` sweep.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from repetita.plots._common import figure_axes

    fig, ax = figure_axes(ax)
    good = sorted(
        (r for r in rows if r.get("status") == "ok" and r.get("fraction_recovered") is not None),
        key=lambda r: (r.get("eps") or 0.0, r["index"]),
    )
    x = np.arange(len(good))
    ax.bar(x - 0.2, [r["fraction_recovered"] for r in good], 0.4, label="back at pick and place")
    ax.bar(x + 0.2, [r.get("fraction_settled") or 0.0 for r in good], 0.4, label="settled")
    # Each bar is labelled by what its job varies: ε, and any other varied key.
    varied = sorted({k for r in good for k in _inputs(r)} - {"eps", "options.eps"})
    labels = []
    for r in good:
        inp = _inputs(r)
        text = f"ε={r.get('eps', inp.get('eps', float('nan'))):.3g}"
        for k in varied:
            text += f"\n{k.removeprefix('options.')}={_label(inp.get(k))}"
        if r.get("eps_x") is not None:
            text += f"\nε_x={r['eps_x']:.3g}"
        labels.append(text)
    ax.set_xticks(x)
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("fraction of sampled plants")
    # Above the axes, so that it covers no bar.
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    ax.set_title(
        "Monte Carlo recovery per job (histograms: jobs/KEY/montecarlo_recovery.png)",
        pad=24,
    )
    return fig


def sweep_plots(kind: str, rows, outdir) -> list:
    """Write the plots a sweep of this kind has; returns their paths.

    Parameters
    ----------
    kind : str
    rows : list of dict
    outdir : path-like

    Returns
    -------
    list of Path
    """
    from pathlib import Path

    from repetita.io import save_figure

    out = Path(outdir)
    paths = []
    for name, lower in (("spectral_radius", True), ("eps_x", False)):
        if any(r.get(name) is not None for r in rows) and kind in ("design", "certify"):
            fig = figure_map(rows, name, lower)
            stem = "rho_map" if name == "spectral_radius" else "eps_x_map"
            paths.append(save_figure(fig, out / f"{stem}.png"))
    if kind == "montecarlo" and rows:
        fig = montecarlo_plot(rows)
        paths.append(save_figure(fig, out / "montecarlo.png"))
    return paths
