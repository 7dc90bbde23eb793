"""Summary tables of a results folder, read from its JSON files.

Every number in a table keeps where it came from (file, key path and the
scale applied for display), so a test can compare the page with the JSON.
Each kind of result is recognised by its keys, not by its file name, so the
tables follow the files whatever folder layout the command used.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Cell", "Table", "is_number", "lookup", "number_text", "summary_tables"]


@dataclass(frozen=True)
class Cell:
    """One table cell: text, or a number read from a JSON file.

    Parameters
    ----------
    text : str
        What is displayed.
    source : str, optional
        ``"file.json:key.path"`` (list items by index) of a displayed number.
    scale : float
        Display value = JSON value × scale (1000 for m shown in mm).
    """

    text: str
    source: str | None = None
    scale: float = 1.0


@dataclass(frozen=True)
class Table:
    """A titled table.

    Parameters
    ----------
    title : str
    columns : tuple of str
    rows : tuple of tuple of Cell
    """

    title: str
    columns: tuple
    rows: tuple


def is_number(value) -> bool:
    """Whether a JSON value is a number (``True``/``False`` are not).

    Parameters
    ----------
    value : object

    Returns
    -------
    bool
    """
    return isinstance(value, int | float) and not isinstance(value, bool)


def number_text(value: float, fmt: str = ".4g", scale: float = 1.0, unit: str = "") -> str:
    """A number as displayed: scaled, formatted, with its unit.

    Parameters
    ----------
    value : float
        The JSON value.
    fmt : str
        Format spec; ``"d"`` rounds to an integer count first.
    scale : float
        Display value = value × scale (1000 for m shown in mm).
    unit : str
        Appended after a space, if not empty.

    Returns
    -------
    str
    """
    shown = value * scale
    if fmt == "d":  # integer counts stay integers (scale 1)
        shown = round(shown)
    return format(shown, fmt) + (f" {unit}" if unit else "")


def lookup(obj, path: str):
    """The value at a dotted key path (``"a.b.0"``; integers index lists).

    Parameters
    ----------
    obj : dict or list
        Parsed JSON.
    path : str
        Dotted key path.

    Returns
    -------
    object
        The value, or None when a key is missing.
    """
    for part in path.split("."):
        if isinstance(obj, list):
            try:
                obj = obj[int(part)]
            except (ValueError, IndexError):
                return None
        elif isinstance(obj, dict):
            if part not in obj:
                return None
            obj = obj[part]
        else:
            return None
    return obj


class _Reader:
    """Formats numbers of one JSON file into cells."""

    def __init__(self, name: str, data):
        self.name, self.data = name, data

    def num(self, path: str, fmt: str = ".4g", scale: float = 1.0, unit: str = "") -> Cell:
        value = lookup(self.data, path)
        if not is_number(value):
            return Cell("—" if value is None else str(value))
        return Cell(number_text(value, fmt, scale, unit), f"{self.name}:{path}", scale)

    def text(self, path: str) -> Cell:
        value = lookup(self.data, path)
        if value is None:
            return Cell("—")
        if isinstance(value, bool):
            return Cell("yes" if value else "no")
        return Cell(str(value))


def _t(s) -> Cell:
    return Cell(str(s))


def _scara_overview(r: _Reader) -> list[Table]:
    rows = [
        (_t("design"), _t("spectral radius ρ"), r.num("design.spectral_radius"), _t("0.70")),
        (
            _t("design"),
            _t("max |u1| (V)"),
            r.num("design.max_abs_input.0", ".3f"),
            _t("≤ 5"),
        ),
        (
            _t("design"),
            _t("max |u2| (V)"),
            r.num("design.max_abs_input.1", ".3f"),
            _t("≤ 5"),
        ),
    ]
    for method in (r.data.get("robustness") or {}).keys():
        base = f"robustness.{method}"
        rows.append(
            (
                _t("certify"),
                _t(f"ε_x, {method} certificate"),
                r.num(f"{base}.eps_x"),
                _t("0.038" if method == "paper" else "—"),
            )
        )
        rows.append(
            (
                _t("audit"),
                _t(f"first unstable ε ({method})"),
                r.num(f"{base}.audit.eps_unstable"),
                _t("—"),
            )
        )
    for law in (r.data.get("learning") or {}).keys():
        base = f"learning.{law}"
        for k in (10, 40):
            rows.append(
                (
                    _t("learn"),
                    _t(f"{law} law: pick error, cycle {k} (mm)"),
                    r.num(f"{base}.pick_error_m_cycle{k}", ".2f", 1e3),
                    _t("10" if (law == "seed" and k == 40) else "—"),
                )
            )
            rows.append(
                (
                    _t("learn"),
                    _t(f"{law} law: place error, cycle {k} (mm)"),
                    r.num(f"{base}.place_error_m_cycle{k}", ".2f", 1e3),
                    _t("25" if (law == "seed" and k == 40) else "—"),
                )
            )
        rows.append(
            (
                _t("open loop"),
                _t(f"{law} law: cycles back to 1 mm after the knock"),
                r.num(f"{base}.open_loop_cycles_to_recover", "d"),
                _t("≈ 2"),
            )
        )
        rows.append(
            (
                _t("open loop"),
                _t(f"{law} law: same, predicted from the linearisation"),
                r.num(f"{base}.open_loop_predicted_cycles_to_recover", "d"),
                _t("—"),
            )
        )
        rows.append(
            (
                _t("open loop"),
                _t(f"{law} law: largest knock back to 1 mm in 2 cycles (mm)"),
                r.num(f"{base}.recovery_radius_m", ".2f", 1e3),
                _t("—"),
            )
        )
    rows.append((_t("run"), _t("elapsed (s)"), r.num("elapsed_s", ".1f"), _t("—")))
    return [
        Table("Summary: seed-000 pipeline", ("stage", "quantity", "this run", "seed 000"), rows)
    ]


def _redundant_overview(r: _Reader) -> list[Table]:
    rows = []
    for name, res in r.data.items():
        n = len(res.get("rms_error_m") or [])
        rows.append(
            (
                _t(name),
                r.num(f"{name}.rms_error_m.0", ".3g", 1e3),
                r.num(f"{name}.rms_error_m.{n - 1}", ".3g", 1e3),
                r.num(f"{name}.final_over_initial", ".3g"),
                r.num(f"{name}.min_manipulability", ".3f"),
                _t("≤ 0.01" if name in ("straight", "parabola") else "—"),
            )
        )
    return [
        Table(
            "Summary: seed-002 examples, Cartesian ILC on the 3R arm",
            (
                "run",
                "RMS error, trial 1 (mm)",
                "last trial (mm)",
                "last / first",
                "min manipulability",
                "seed 002, last / first",
            ),
            rows,
        )
    ]


def _design(r: _Reader) -> list[Table]:
    d = r.data
    rows = [
        (_t("spectral radius ρ"), r.num("spectral_radius"), _t("0.70 (§4.1)")),
        (_t("period (s)"), r.num("period", ".3f"), _t("3.2")),
        (_t("parametrisation"), r.text("parametrization"), _t("piecewise-linear input")),
        (_t("objective"), r.text("objective"), _t("spectral radius")),
    ]
    for j in range(len(d.get("max_abs_input") or [])):
        rows.append((_t(f"max |u{j + 1}| (V)"), r.num(f"max_abs_input.{j}", ".3f"), _t("≤ 5")))
    if isinstance(d.get("robustness"), dict):
        rows.append((_t("certified ε_x"), r.num("robustness.eps_x"), _t("0.038")))
    rows += [
        (_t("IPOPT iterations"), r.num("iterations", "d"), _t("—")),
        (_t("optimisation time (s)"), r.num("elapsed_s", ".2f"), _t("1 (MATLAB)")),
        (_t("result"), r.text("message"), _t("")),
    ]
    return [Table(f"Design ({r.name})", ("quantity", "this run", "seed 000"), rows)]


def _certificate(r: _Reader) -> list[Table]:
    m = r.data.get("method", "?")
    rows = [
        (_t("certified ε_x"), r.num("eps_x"), _t("0.038" if m == "paper" else "—")),
        (_t("smallest at t (s)"), r.num("t_min", ".3f"), _t("—")),
        (_t("audit: first unstable ε"), r.num("audit.eps_unstable"), _t("—")),
        (_t("audit: systems checked"), r.num("audit.systems_checked", "d"), _t("—")),
        (_t("sound (ε_x below the audit)"), r.text("sound"), _t("—")),
        (_t("spectral radius ρ"), r.num("spectral_radius"), _t("0.70")),
    ]
    for k, p in enumerate(r.data.get("parameters") or []):
        rows.append(
            (
                _t(f"{p.get('name', k)}: certified ± (of {p.get('bound')})"),
                r.num(f"parameters.{k}.certified"),
                _t("—"),
            )
        )
    rows.append((_t("result"), r.text("message"), _t("")))
    return [Table(f"Certificate: {m} ({r.name})", ("quantity", "this run", "seed 000"), rows)]


def _repetitive(r: _Reader) -> list[Table]:
    d = r.data
    n = len(d.get("pick_error_m") or [])
    rows = []
    for k in sorted({0, 9, 19, 39, n - 1} & set(range(n))):
        seed = "10 / 25" if (d.get("law") == "seed" and k == 39) else "—"
        rows.append(
            (
                _t(f"learning cycle {k + 1}"),
                r.num(f"pick_error_m.{k}", ".2f", 1e3),
                r.num(f"place_error_m.{k}", ".2f", 1e3),
                _t(seed),
            )
        )
    rows.append(
        (
            _t("open loop, settled"),
            r.num("open_loop.steady_pick_error_m", ".2f", 1e3),
            r.num("open_loop.steady_place_error_m", ".2f", 1e3),
            _t("—"),
        )
    )
    errors = Table(
        f"Repetitive control, {d.get('law', '?')} law: gripper error",
        ("phase", "pick (mm)", "place (mm)", "seed 000 (mm)"),
        rows,
    )
    rec = [
        (
            _t("cycles back to 1 mm after the knock"),
            r.num("open_loop.cycles_to_recover", "d"),
            _t("≈ 2"),
        ),
        (
            _t("same, predicted from the linearisation"),
            r.num("open_loop.predicted_cycles_to_recover", "d"),
            _t("—"),
        ),
        (_t("model of the prediction"), r.text("open_loop.prediction_model"), _t("—")),
        (
            _t("largest knock back to 1 mm in 2 cycles (mm)"),
            r.num("open_loop.recovery_radius.radius_m", ".2f", 1e3),
            _t("—"),
        ),
        (
            _t("largest multiplier of that model"),
            r.num("open_loop.recovery_radius.spectral_radius", ".3f"),
            _t("—"),
        ),
        (_t("result"), r.text("message"), _t("")),
    ]
    recovery = Table("Open loop after the knock", ("quantity", "this run", "seed 000"), rec)
    return [errors, recovery]


def _ilc(r: _Reader) -> list[Table]:
    d = r.data
    n = len(d.get("rms_error_m") or [])
    rows = [
        (
            _t(f"trial {k + 1}"),
            r.num(f"rms_error_m.{k}", ".3g", 1e3),
            r.num(f"rms_tangential_m.{k}", ".3g", 1e3),
            r.num(f"rms_normal_m.{k}", ".3g", 1e3),
        )
        for k in range(n)
    ]
    title = "ILC: RMS path error per trial"
    if d.get("path") or d.get("method"):
        title += f" ({d.get('path', '?')}, {d.get('method', '?')})"
    tables = [Table(title, ("trial", "RMS (mm)", "tangential (mm)", "normal (mm)"), rows)]
    # The seed's two orders of magnitude are claimed for its examples 1 and 2 (Figs. 6, 14).
    seed = "≈ 0.01 (Figs. 6, 14)" if d.get("path") in ("straight", "parabola") else "—"
    info = [(_t("last / first RMS"), r.num("final_over_initial", ".3g"), _t(seed))]
    if "min_manipulability" in d:
        info.append(
            (_t("min manipulability, last trial"), r.num("min_manipulability", ".3f"), _t("—"))
        )
    if isinstance(d.get("convergence"), dict):
        info.append(
            (
                _t("eq. 11 limit RMS (mm)"),
                r.num("convergence.predicted_limit_rms", ".3g", 1e3),
                _t("—"),
            )
        )
        info.append((_t("condition (10) at q0"), r.text("convergence.condition_10"), _t("met")))
    tables.append(Table("ILC: outcome", ("quantity", "this run", "seed 002"), info))
    return tables


def _kind(name: str, data) -> str | None:
    if not isinstance(data, dict):
        return None
    if {"design", "learning"} <= data.keys() or {"design", "robustness"} <= data.keys():
        return "scara_overview"
    if data and all(isinstance(v, dict) and "rms_error_m" in v for v in data.values()):
        return "redundant_overview"
    if "parametrization" in data and "spectral_radius" in data:
        return "design"
    if "eps_x" in data and "method" in data:
        return "certificate"
    if "pick_error_m" in data and "law" in data:
        return "repetitive"
    if "rms_error_m" in data and "final_over_initial" in data:
        return "ilc"
    return None


_BUILDERS = {
    "scara_overview": _scara_overview,
    "redundant_overview": _redundant_overview,
    "design": _design,
    "certificate": _certificate,
    "repetitive": _repetitive,
    "ilc": _ilc,
}


def summary_tables(data: dict) -> tuple[list[Table], set[str]]:
    """The summary tables of a folder's JSON files and the kinds of result found.

    Parameters
    ----------
    data : dict of str to object
        Parsed JSON files by file name (:attr:`ResultsFolder.data`).

    Returns
    -------
    tables : list of Table
    kinds : set of str
        Among ``scara_overview``, ``redundant_overview``, ``design``,
        ``certificate``, ``repetitive``, ``ilc``.
    """
    tables, kinds = [], set()
    for name, obj in data.items():
        kind = _kind(name, obj)
        if kind is None:
            continue
        kinds.add(kind)
        tables += _BUILDERS[kind](_Reader(name, obj))
    return tables, kinds
