"""HTML pieces of a report: the page template, tables, figures, the run header.

Templates are :class:`string.Template`; every value from a file is passed
through :func:`html.escape`. Figures are embedded (inline SVG, or PNG as a
base64 data URI), styles are inline, and nothing refers to the network.
"""

from __future__ import annotations

import base64
import html
import re
import shlex
from string import Template

__all__ = [
    "PAGE",
    "figure_html",
    "manifest_html",
    "page_html",
    "table_html",
]

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 0 auto;
       max-width: 1100px; padding: 1em 2em; color: #222; line-height: 1.45;
       overflow-wrap: break-word; }
@media (max-width: 600px) { body { padding: 0.5em 0.6em; } }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; }
.scroll { max-width: 100%; overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; vertical-align: top; }
th { background: #f2f2f2; text-align: left; } td.num { text-align: right; }
caption { text-align: left; font-weight: bold; padding: 0.3em 0; }
figure { margin: 1.2em 0; } figure img, figure svg { max-width: 100%; height: auto; }
figcaption { font-size: 0.92em; color: #333; max-width: 60em; }
figcaption b { display: block; }
code, .mono { font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size: 0.9em; }
.note { background: #fff8e0; border-left: 4px solid #e0b000; padding: 0.4em 0.8em; }
.diff { border-left: 4px solid #4a7ab0; padding: 0.2em 0.9em; margin: 0.8em 0; }
.stages li { margin: 0.3em 0; } details { margin: 0.5em 0; }
.anim img { border: 1px solid #ddd; max-width: 100%; height: auto; }
.anim-controls { font-size: 0.9em; }
.anim-slider { width: 240px; max-width: 60%; vertical-align: middle; }
.mono, td code { overflow-wrap: anywhere; } details.docs { border-left: 3px solid #ccc;
  padding: 0 0.8em; } details.docs summary { cursor: pointer; }
nav.up { font-size: 0.92em; margin-bottom: 0.4em; }
"""

#: The page template; ``$title``, ``$style`` and ``$body`` (already HTML).
PAGE = Template(
    """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy"
 content="default-src 'none'; img-src data:; style-src 'unsafe-inline'; \
script-src 'unsafe-inline'">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>$title</title>
<style>$style</style>
</head>
<body>
$body
</body>
</html>
"""
)


def page_html(title: str, body: str) -> str:
    """A whole page.

    Parameters
    ----------
    title : str
        Plain text (escaped here).
    body : str
        HTML.

    Returns
    -------
    str
    """
    return PAGE.substitute(title=html.escape(title), style=_STYLE, body=body)


def table_html(table) -> str:
    """A :class:`~repetita.report.tables.Table` as HTML.

    Numeric cells carry ``data-source`` (``file:key.path``) and
    ``data-scale`` so that the page can be checked against the JSON.

    Parameters
    ----------
    table : Table

    Returns
    -------
    str
    """
    e = html.escape
    head = "".join(f"<th>{e(c)}</th>" for c in table.columns)
    rows = []
    for row in table.rows:
        cells = []
        for cell in row:
            if cell.source:
                cells.append(
                    f'<td class="num" data-source="{e(cell.source)}" '
                    f'data-scale="{cell.scale:g}">{e(cell.text)}</td>'
                )
            else:
                cells.append(f"<td>{e(cell.text)}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return (
        f'<div class="scroll"><table class="summary"><caption>{e(table.title)}</caption>'
        f"<thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"
    )


_XML_HEAD = re.compile(r"^\s*(<\?xml[^>]*\?>)?\s*(<!DOCTYPE[^>]*>)?\s*", re.S)


def figure_html(fig, caption, anchor: str) -> str:
    """One embedded figure with its title and caption.

    Parameters
    ----------
    fig : FigureFile
        ``.svg`` is inlined, ``.png`` embedded as a base64 data URI.
    caption : Caption
    anchor : str
        The ``id`` of the figure, for links from the comparisons.

    Returns
    -------
    str
    """
    e = html.escape
    alt = e(caption.title)
    if fig.path.suffix == ".svg":
        body = _XML_HEAD.sub("", fig.path.read_text(encoding="utf-8"), count=1)
    else:
        data = base64.b64encode(fig.path.read_bytes()).decode("ascii")
        body = f'<img alt="{alt}" src="data:image/png;base64,{data}">'
    return (
        f'<figure id="{e(anchor)}">{body}<figcaption><b>{e(caption.title)}</b>'
        f'{e(caption.text)} <span class="mono">({e(fig.path.name)})</span>'
        "</figcaption></figure>"
    )


def _size(n) -> str:
    if not isinstance(n, int):
        return "?"
    return f"{n / 1e6:.2f} MB" if n >= 1e6 else f"{n / 1e3:.1f} kB"


def manifest_html(manifest: dict | None, fallback: list[tuple[str, str]], stage: str = "") -> str:
    """The "what was run" header: command line, version, times, inputs with hashes.

    Parameters
    ----------
    manifest : dict or None
        ``manifest.json`` (schema 1), or None.
    fallback : list of (str, str)
        What the folder's own files say, shown when there is no manifest
        (and after the manifest's fields when there is one).
    stage : str
        The folder's path inside the run, when the manifest is the run's
        (a stage's folder has none of its own): only its files are listed.

    Returns
    -------
    str
    """
    e = html.escape
    rows = []
    if manifest:
        cmd = manifest.get("command")
        if isinstance(cmd, list):
            rows.append(("command", f"<code>{e(shlex.join(map(str, cmd)))}</code>"))
        if stage:
            rows.append(("this folder", f"the stage {e(stage)}/ of that run"))
        for key, label in (
            ("version", "repetita version"),
            ("cwd", "working folder"),
            ("started", "started (UTC)"),
            ("finished", "finished (UTC)"),
            ("status", "exit status"),
        ):
            if manifest.get(key) is not None:
                rows.append((label, e(str(manifest[key]))))
        if manifest.get("complete") is False:
            rows.append(
                ("complete", "<b>no: the run had not finished when this page was written</b>")
            )
    else:
        rows.append(
            (
                "command",
                "<i>not recorded: this folder has no manifest.json; what follows is read from "
                "its result files</i>",
            )
        )
    rows += [(e(k), e(v)) for k, v in fallback]
    out = ['<div class="scroll"><table class="run"><tbody>']
    out += [f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows]
    out.append("</tbody></table></div>")
    inputs = (manifest or {}).get("inputs") or []
    if inputs:
        out.append(
            '<div class="scroll"><table><caption>inputs</caption><thead><tr><th>file</th>'
            "<th>size</th>"
            "<th>sha256</th></tr></thead><tbody>"
        )
        for item in inputs:
            out.append(
                f'<tr><td class="mono">{e(str(item.get("path")))}</td>'
                f"<td>{_size(item.get('bytes'))}</td>"
                f'<td class="mono">{e(str(item.get("sha256")))}</td></tr>'
            )
        out.append("</tbody></table></div>")
    elif manifest:
        out.append("<p>Inputs: none (built-in defaults).</p>")
    # The report pages are listed in the manifest once written; a page does
    # not list itself, so that rebuilding it gives the same page.
    prefix = f"{stage}/" if stage else ""
    files = [
        dict(f, path=str(f.get("path", ""))[len(prefix) :])
        for f in (manifest or {}).get("files") or []
        if str(f.get("path", "")).rsplit("/", 1)[-1] != "report.html"
        and str(f.get("path", "")).startswith(prefix)
    ]
    if files:
        out.append(
            f'<details><summary>{len(files)} files written</summary><div class="scroll">'
            "<table><tbody>"
        )
        for item in files:
            out.append(
                f'<tr><td class="mono">{e(str(item.get("path")))}</td>'
                f"<td>{_size(item.get('bytes'))}</td>"
                f'<td class="mono">{e(str(item.get("sha256")))}</td></tr>'
            )
        out.append("</tbody></table></div></details>")
    return "\n".join(out)
