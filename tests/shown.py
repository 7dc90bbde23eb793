"""Numbers shown to a user (terminal tables, report pages) against the JSON, in SI.

The scale a shown number must have is read from its label, ``"pick error (mm)"``,
and from the JSON key's SI unit suffix (``_m``, ``_s``, ``_rad``), never from
the page or the program that printed it: a table that prints metres under a
"(mm)" header, or a page that declares its own wrong scale, fails.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

#: A label's unit: how many of it make one of the SI unit of its dimension.
LABEL_UNITS = {
    "mm": ("m", 1e3),
    "m": ("m", 1.0),
    "mrad": ("rad", 1e3),
    "rad": ("rad", 1.0),
    "ms": ("s", 1e3),
    "s": ("s", 1.0),
}
#: The project's JSON names a quantity with its SI unit as a word of the key
#: (``pick_error_m``, ``pick_error_m_cycle10``, ``t_min_s``; docs/cli.md).
JSON_UNITS = ("m", "s", "rad")


def label_unit(label: str) -> str | None:
    """The unit named in parentheses at a label's end, ``"place error (mm)"`` → ``"mm"``."""
    m = re.search(r"\(([a-z]+)\)\s*$", label.strip())
    return m.group(1) if m and m.group(1) in LABEL_UNITS else None


def json_unit(key: str) -> str | None:
    """The SI unit named in a JSON key (list indices and parents ignored), or None."""
    name = [part for part in key.split(".") if not part.isdigit()][-1]
    words = name.split("_")
    if words[-2:] == ["rad", "s"]:
        return "rad/s"
    return next((w for w in reversed(words[1:]) if w in JSON_UNITS), None)


def expected_scale(label: str, key: str) -> float:
    """Display value / JSON value that the label promises, with the units checked."""
    shown, stored = label_unit(label), json_unit(key)
    if shown is None:
        assert stored is None, f"{key} is in {stored} but its label {label!r} names no unit"
        return 1.0
    dimension, factor = LABEL_UNITS[shown]
    assert stored == dimension, f"{label!r} shows {shown}, but {key} is not in {dimension}"
    return factor


def assert_shown(text: str, si_value: float, scale: float, what: str = "") -> None:
    """``text`` is ``si_value × scale`` rounded to the digits shown (half a unit in the last)."""
    shown = text.split()[0]
    m = re.fullmatch(r"-?\d+(?:\.(\d+))?(?:e([+-]?\d+))?", shown)
    assert m, (what, text)
    tol = 0.5 * 10.0 ** (int(m.group(2) or 0) - len(m.group(1) or ""))
    # 1e-4 of the tolerance for the binary representation of the printed decimal.
    assert abs(float(shown) - si_value * scale) <= tol * 1.0001, (what, text, si_value, scale)


def rich_table(text: str) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the (first) box table that ``rich`` printed in ``text``."""
    header, rows = [], []
    for line in text.splitlines():
        if line.startswith("┃") and not header:
            header = [c.strip() for c in line.strip().strip("┃").split("┃")]
        elif line.startswith("│"):
            rows.append([c.strip() for c in line.strip().strip("│").split("│")])
    return header, rows


def json_value(folder: Path, source: str):
    """The value at ``"file.json:dotted.key.0"`` in a results folder."""
    name, key = source.split(":", 1)
    value = json.loads((Path(folder) / name).read_text())
    for part in key.split("."):
        value = value[int(part)] if isinstance(value, list) else value[part]
    return value


class ReportCells(HTMLParser):
    """The numeric cells of a report page, each with the label that names its unit.

    ``cells`` holds ``(source, text, label)``: the cell's ``data-source``, its
    text, and the label it is read under: a text cell of its row, left of it,
    that names a unit, else its column's header.
    """

    def __init__(self):
        super().__init__()
        self.cells = []
        self._header, self._row, self._cell = [], None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self._header = []
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = [tag, a.get("data-source"), ""]

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(tuple(self._cell))
            self._cell = None
        elif tag == "tr" and self._row is not None:
            if self._row and all(c[0] == "th" for c in self._row):
                self._header = [c[2] for c in self._row]
            else:
                self._finish_row(self._row)
            self._row = None

    def _finish_row(self, row):
        for i, (_, source, text) in enumerate(row):
            if source is None:
                continue
            # The row's own label, a text cell left of the number that names a unit
            # ("largest knock … (mm)"), else the column's header ("pick (mm)").
            named = [c[2] for c in row[:i] if c[1] is None and label_unit(c[2]) is not None]
            if named:
                label = named[-1]
            else:
                label = self._header[i] if i < len(self._header) else ""
            self.cells.append((source, text, label))

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[2] += data


def report_cells(html_text: str) -> list[tuple[str, str, str]]:
    """``(source, text, label)`` of every numeric cell of a report page."""
    page = ReportCells()
    page.feed(html_text)
    return page.cells


def check_report_page(folder: Path, html_text: str) -> int:
    """Every numeric cell equals its JSON value at its label's scale; returns the count."""
    cells = report_cells(html_text)
    assert cells, "no numeric cell"
    for source, text, label in cells:
        key = source.split(":", 1)[1]
        scale = expected_scale(label, key)
        assert_shown(text, json_value(folder, source), scale, f"{source} under {label!r}")
    return len(cells)
