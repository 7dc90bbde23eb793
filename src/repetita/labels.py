"""How the numbers of a result read as text, shared by the plots, the tables and the report.

Standard library only, so that a command that draws nothing (``optimize --no-plots``)
loads no matplotlib to label its multipliers, and so that the plots, which sit below
the report in the layers, need not import it.
"""

from __future__ import annotations

__all__ = ["multiplier_labels"]


def multiplier_labels(mu, limit: int = 8) -> list[str]:
    """Floquet multipliers as text, largest modulus first: ``"0.5249"``, ``"-0.0233+0.01j"``.

    The plot of the multipliers and the design's table list them with this, so that
    multipliers that overlap at the origin of the plot can still be read.

    Parameters
    ----------
    mu : sequence of complex
    limit : int
        At most this many; the rest are counted in a last line.

    Returns
    -------
    list of str
    """
    mu = sorted((complex(z) for z in mu), key=lambda z: -abs(z))
    lines = [
        f"{z.real:.4g}" if abs(z.imag) < 1e-12 else f"{z.real:.4g}{z.imag:+.3g}j"
        for z in mu[:limit]
    ]
    if len(mu) > limit:
        lines.append(f"(+{len(mu) - limit} more, |μ| ≤ {abs(mu[limit]):.2g})")
    return lines
