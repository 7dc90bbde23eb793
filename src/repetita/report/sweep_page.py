"""The index page of a sweep's folder: counts, best rows, failures and every row, sortable.

A sweep may hold 10,000 jobs. Its page reads ``results.csv`` (no dependency
beyond the standard library) and holds every row as data, drawn
:data:`PAGE_ROWS` at a time into one table that sorts all rows by a click on a
column's heading, with a link to each job's folder: a table of 10,000 rows in
the page itself took Chromium seconds to lay out. The figures it embeds are
the sweep's own (the maps over the grid), never one per job, so its size grows
by a row's text per job (about 0.1 kB), not by a figure's.
"""

from __future__ import annotations

import csv
import html
import json
from pathlib import Path

__all__ = ["is_sweep", "sweep_body"]

#: Failed and raised jobs listed with their reasons (the table holds them all).
FAILURES_SHOWN = 50
#: Best rows listed per figure.
BEST_SHOWN = 5

#: Rows the table shows at once; the others are a click on "next" away.
PAGE_ROWS = 100

_ROWS_SCRIPT = """<script>(function () {
  var table = document.getElementById("sweep-rows");
  var data = JSON.parse(document.getElementById("sweep-data").textContent);
  var body = table.tBodies[0], size = %(page)d, start = 0, col = -1, up = true;
  var info = document.getElementById("sweep-page");
  function cell(r, c) { var x = parseFloat(r[c]); return isNaN(x) ? r[c] : x; }
  function render() {
    var html = [];
    data.slice(start, start + size).forEach(function (r) {
      html.push("<tr>" + r.map(function (v, c) {
        var t = String(v).replace(/&/g, "&amp;").replace(/</g, "&lt;");
        return c === 0 && r[r.length - 1]
          ? '<td><a href="' + r[r.length - 1] + '/">job ' + t + "</a></td>" : "<td>" + t + "</td>";
      }).slice(0, r.length - 1).join("") + "</tr>");
    });
    body.innerHTML = html.join("");
    info.textContent = "rows " + (start + 1) + "–" + Math.min(start + size, data.length)
      + " of " + data.length;
    table.dataset.start = start;
  }
  Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th, c) {
    th.addEventListener("click", function () {
      up = (col === c) ? !up : true; col = c;
      data.sort(function (a, b) {
        var x = cell(a, c), y = cell(b, c);
        var d = (typeof x === typeof y) ? (x < y ? -1 : x > y ? 1 : 0)
                                        : (typeof x === "number" ? -1 : 1);
        return up ? d : -d;
      });
      start = 0; render(); table.dataset.sorted = c;
    });
  });
  document.getElementById("sweep-prev").addEventListener("click", function () {
    start = Math.max(0, start - size); render();
  });
  document.getElementById("sweep-next").addEventListener("click", function () {
    if (start + size < data.length) { start += size; render(); }
  });
  render();
})();</script>"""


def is_sweep(data: dict) -> bool:
    """Whether a folder's JSON is a sweep's (its ``summary.json`` has kind, jobs and counts).

    Parameters
    ----------
    data : dict of str to object
        The folder's parsed JSON files by name.

    Returns
    -------
    bool
    """
    s = data.get("summary.json")
    return isinstance(s, dict) and {"kind", "jobs", "counts"} <= s.keys()


def _rows(folder: Path) -> list[dict]:
    path = folder / "results.csv"
    if not path.is_file():
        return []
    with path.open(encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def _cell(value: str) -> str:
    try:
        x = float(value)
    except ValueError:
        return value
    return value if x.is_integer() and "." not in value else f"{x:.5g}"


def _input_columns(rows) -> list[str]:
    from repetita.sweep_columns import input_columns

    seen: dict = {}
    for r in rows[:50]:  # every job varies the same keys; the first rows name them
        try:
            inputs = json.loads(r.get("inputs") or "{}")
        except json.JSONDecodeError:
            continue
        seen.update(dict.fromkeys(input_columns(inputs)))
    return [c for c in seen if c in rows[0]]


def _table(rows, columns, *, ident: str = "", link: bool = True) -> str:
    e = html.escape
    head = "".join(f"<th><code>{e(c)}</code></th>" for c in columns)
    out = []
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c) or ""
            if c == "index" and link and r.get("folder"):
                cells.append(f'<td><a href="{e(r["folder"])}/">job {e(v)}</a></td>')
            else:
                cells.append(f"<td>{e(_cell(v))}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    attr = f' id="{ident}"' if ident else ""
    return (
        f'<div class="scroll"><table class="summary"{attr}><thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(out)}</tbody></table></div>"
    )


def sweep_body(folder, summary: dict) -> list[str]:
    """The sections of a sweep's page: counts, best rows, failures, the sortable rows.

    Parameters
    ----------
    folder : ResultsFolder
        The sweep's folder.
    summary : dict
        Its ``summary.json``.

    Returns
    -------
    list of str
        HTML pieces, in page order.
    """
    from repetita.sweep_columns import BEST_BY

    e = html.escape
    rows = _rows(folder.path)
    kind = summary.get("kind", "?")
    counts = summary.get("counts") or {}
    out = ["<h2>Jobs</h2>"]
    out.append(
        '<div class="scroll"><table class="summary"><thead><tr><th>status</th><th>jobs</th>'
        "</tr></thead><tbody>"
        + "".join(f"<tr><td>{e(k)}</td><td>{int(v)}</td></tr>" for k, v in counts.items())
        + f"<tr><td>in results.csv</td><td>{len(rows)}</td></tr>"
        + f"<tr><td>finished before this run (skipped)</td><td>{int(summary.get('skipped', 0))}"
        "</td></tr>"
        + (
            f"<tr><td>rows of an earlier specification, in results-earlier.csv</td>"
            f"<td>{int(summary['earlier_rows_moved'])}</td></tr>"
            if summary.get("earlier_rows_moved")
            else ""
        )
        + "</tbody></table></div>"
    )
    if not rows:
        out.append("<p>results.csv holds no rows.</p>")
        return out
    inputs = _input_columns(rows)
    figures = [name for name, _ in BEST_BY.get(kind, ()) if name in rows[0]]
    ok = [r for r in rows if r.get("status") == "ok"]
    for name, lower in BEST_BY.get(kind, ()):
        good = [r for r in ok if _number(r.get(name)) is not None]
        if not good:
            continue
        good.sort(key=lambda r: _number(r[name]), reverse=not lower)
        out.append(
            f"<h3>Best <code>{e(name)}</code> ({'lowest' if lower else 'highest'}; "
            f"{len(good)} jobs have it)</h3>"
        )
        out.append(_table(good[:BEST_SHOWN], ["index", name, *inputs]))
    bad = [r for r in rows if r.get("status") not in ("ok", None)]
    out.append(f"<h2>Failures ({len(bad)})</h2>")
    if bad:
        out.append(_table(bad[:FAILURES_SHOWN], ["index", "status", "error", *inputs]))
        if len(bad) > FAILURES_SHOWN:
            out.append(
                f"<p>The first {FAILURES_SHOWN} of {len(bad)}; the table below holds them all.</p>"
            )
    else:
        out.append("<p>None: every job of the table finished ok.</p>")
    columns = ["index", "status", *inputs, *figures, "elapsed_s", "error"]
    columns = [c for c in dict.fromkeys(columns) if c in rows[0]]
    out.append(f"<h2>Every row ({len(rows)})</h2>")
    out.append(
        f"<p>{PAGE_ROWS} rows at a time; click a column's heading to sort all of them by it "
        "(again to reverse). A row's link opens its job's folder; results.csv and "
        "results.parquet hold every column.</p>"
    )
    # The rows as data, drawn a page at a time: 10,000 rows of table open in a blink.
    data = [[_cell(r.get(c) or "") for c in columns] + [r.get("folder") or ""] for r in rows]
    text = json.dumps(data, separators=(",", ":"), ensure_ascii=False).replace("</", "<\\/")
    head = "".join(f"<th><code>{e(c)}</code></th>" for c in columns)
    out.append(
        '<p><button type="button" id="sweep-prev">previous</button> '
        '<button type="button" id="sweep-next">next</button> <span id="sweep-page"></span></p>'
        f'<div class="scroll"><table class="summary" id="sweep-rows" data-rows="{len(rows)}">'
        f"<thead><tr>{head}</tr></thead><tbody></tbody></table></div>"
        f'<script type="application/json" id="sweep-data">{text}</script>'
    )
    out.append(_ROWS_SCRIPT % {"page": PAGE_ROWS})
    return out


def _number(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return None
