"""``_repr_html_`` of the result objects: a short table and the main figure.

A Jupyter user who evaluates a result sees its key numbers and its
``plot()``, embedded (inline SVG or base64 PNG, whichever is smaller), not a
dataclass repr.
"""

from __future__ import annotations

import base64
import html
import io

__all__ = ["figure_data", "notebook_html", "result_html"]


def figure_data(fig) -> str:
    """A figure as embeddable HTML: inline SVG or a base64 PNG, the smaller; closes it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    str
    """
    import matplotlib.pyplot as plt

    try:
        svg, png = io.StringIO(), io.BytesIO()
        fig.savefig(svg, format="svg", bbox_inches="tight")
        fig.savefig(png, format="png", dpi=90, bbox_inches="tight")
    finally:
        plt.close(fig)
    svg_text = svg.getvalue()
    svg_text = svg_text[svg_text.find("<svg") :]
    png_text = base64.b64encode(png.getvalue()).decode("ascii")
    if len(svg_text) <= len(png_text):
        return svg_text
    return f'<img alt="figure" src="data:image/png;base64,{png_text}">'


def result_html(title: str, rows, fig=None) -> str:
    """The HTML of a result: title, a two-column table and an optional figure.

    Parameters
    ----------
    title : str
        Plain text.
    rows : sequence of (str, object)
        Quantity and value (``str(value)`` is shown, escaped).
    fig : matplotlib.figure.Figure, optional
        Embedded under the table and closed.

    Returns
    -------
    str
    """
    e = html.escape
    body = "".join(
        f'<tr><th style="text-align:left">{e(str(k))}</th><td>{e(str(v))}</td></tr>'
        for k, v in rows
    )
    out = f"<div><b>{e(title)}</b><table>{body}</table>"
    if fig is not None:
        out += f'<div style="max-width:720px">{figure_data(fig)}</div>'
    return out + "</div>"


def notebook_html(result, title: str, rows) -> str:
    """The ``_repr_html_`` of a result object: its key numbers, its message and its plot.

    One place for what every result shows in a notebook: the rows it names,
    then its ``message`` and the figure of its ``plot()``.

    Parameters
    ----------
    result : object
        Has ``message`` (str) and ``plot()`` (returns a matplotlib figure).
    title : str
        Plain text.
    rows : sequence of (str, object)
        Quantity and value, shown above the message.

    Returns
    -------
    str
    """
    return result_html(title, [*rows, ("message", result.message)], result.plot())
