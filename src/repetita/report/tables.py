"""Summary tables of a results folder, read from its JSON files.

Every number in a table keeps where it came from (file, key path and the
scale applied for display), so a test can compare the page with the JSON.
Each kind of result is recognised by its keys, not by its file name, so the
tables follow the files whatever folder layout the command used.
"""

from __future__ import annotations

from dataclasses import dataclass

from repetita.report.values import is_number, lookup, number_text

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


def _seed(applies: bool, text: str) -> Cell:
    return _t(text if applies else "—")


def _pipeline(r: _Reader) -> list[Table]:
    """A demo's summary: one row per figure it holds, the seed's only where it applies."""
    from repetita.report.runs import (
        arm_label,
        certificates,
        input_unit,
        learning_runs,
        seed_task_ran,
    )

    d = r.data
    seed = seed_task_ran(d)
    rows = []

    def row(stage, quantity, cell, published=""):
        if cell.source is None and cell.text == "—":
            return  # the file has no such figure: no row
        rows.append((_t(stage), _t(quantity), cell, _seed(seed and bool(published), published)))

    unit = input_unit(d)
    row("design", "spectral radius ρ", r.num("design.spectral_radius"), "0.70")
    key = "design.max_abs_input_nm" if "max_abs_input_nm" in (d.get("design") or {}) else None
    key = key or "design.max_abs_input"
    for j in range(len(lookup(d, key) or [])):
        row("design", f"max |u{j + 1}| ({unit})", r.num(f"{key}.{j}", ".3f"), "≤ 5")
    row("design", "IPOPT iterations", r.num("design.iterations", "d"))
    row("payload", "mass (kg)", r.num("payload.mass_kg", ".3g"))
    for k, name in enumerate(("lowest", "highest")):
        row("payload", f"{name} mass of the box (kg)", r.num(f"payload.mass_bounds_kg.{k}", ".3g"))
    row("hybrid", "spectral radius ρ with the payload", r.num("hybrid.spectral_radius"))
    for m in (d.get("hybrid") or {}).get("spectral_radius_at_mass_kg") or {}:
        row("hybrid", f"ρ with {m} kg", r.num(f"hybrid.spectral_radius_at_mass_kg.{m}"))
    for c in certificates(d):
        row(
            "certify",
            f"ε_x, {c.method} certificate",
            r.num(c.key("eps_x")),
            "0.038" if c.method == "paper" else "",
        )
        if c.audited:
            row("audit", f"first unstable ε ({c.method})", r.num(c.unstable_key))
            if c.eps_unstable is None:
                rows.append(
                    (
                        _t("audit"),
                        _t(f"first unstable ε ({c.method})"),
                        _t("none found"),
                        _seed(False, ""),
                    )
                )
    for k, name in enumerate(("lowest", "highest")):
        row(
            "certify",
            f"{name} certified payload mass (kg)",
            r.num(f"certified_payload_mass_kg.{k}", ".3g"),
        )
    for run in learning_runs(d):
        law = f"{run.law} law"
        for cyc, (pick, place) in sorted(run.errors.items()):
            published = run.law == "seed" and cyc == 40
            row(
                "learn",
                f"{law}: pick error, cycle {cyc} (mm)",
                r.num(pick, ".2f", 1e3),
                "10" if published else "",
            )
            row(
                "learn",
                f"{law}: place error, cycle {cyc} (mm)",
                r.num(place, ".2f", 1e3),
                "25" if published else "",
            )
        if run.first_within:
            row("learn", f"{law}: first cycle within 1 mm", r.num(run.first_within, "d"))
        if run.recover:
            row(
                "open loop",
                f"{law}: cycles back to 1 mm after the knock",
                r.num(run.recover, "d"),
                "≈ 2",
            )
            if lookup(d, run.recover) is None:
                rows.append(
                    (
                        _t("open loop"),
                        _t(f"{law}: cycles back to 1 mm after the knock"),
                        _t("not within the run"),
                        _seed(False, ""),
                    )
                )
        if run.predicted:
            row(
                "open loop",
                f"{law}: same, predicted from the linearisation",
                r.num(run.predicted, "d"),
            )
        if run.radius:
            n = lookup(d, run.radius_cycles) if run.radius_cycles else None
            within = f"{n} cycles" if is_number(n) else "the cycles of the criterion"
            row(
                "open loop",
                f"{law}: largest knock back to 1 mm in {within} (mm)",
                r.num(run.radius, ".2f", 1e3),
            )
        if run.steady_pick:
            row("open loop", f"{law}: settled pick error (mm)", r.num(run.steady_pick, ".2f", 1e3))
            row(
                "open loop", f"{law}: settled place error (mm)", r.num(run.steady_place, ".2f", 1e3)
            )
    row("run", "elapsed (s)", r.num("elapsed_s", ".1f"))
    columns = ("stage", "quantity", "this run") + (("seed 000",) if seed else ())
    if not seed:
        rows = [t[:3] for t in rows]
    return [Table(f"Summary: {arm_label(d)}", columns, tuple(rows))]


def _redundant_overview(r: _Reader) -> list[Table]:
    rows = []
    for name, res in r.data.items():
        n = len(res.get("rms_error_m") or [])
        rows.append(
            (
                _t(name.replace("_", " ")),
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
        (
            _t("parametrisation"),
            _t(_WORDS.get(d.get("parametrization"), str(d.get("parametrization")))),
            _t("piecewise-linear input"),
        ),
        (
            _t("objective"),
            _t(_WORDS.get(d.get("objective"), str(d.get("objective")))),
            _t("smallest spectral radius"),
        ),
    ]
    from repetita.report.runs import input_unit

    unit = input_unit(d)
    for j in range(len(d.get("max_abs_input") or [])):
        rows.append((_t(f"max |u{j + 1}| ({unit})"), r.num(f"max_abs_input.{j}", ".3f"), _t("≤ 5")))
    mu = [complex(*z) for z in d.get("multipliers") or [] if isinstance(z, list) and len(z) == 2]
    if mu:
        from repetita.labels import multiplier_labels

        rows.append((_t("Floquet multipliers μ"), _t(", ".join(multiplier_labels(mu))), _t("—")))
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
                _t(
                    f"{str(p.get('name', k)).replace('_', ' ')}: certified ± "
                    + f"({param_unit(p.get('name'))}of ±{p.get('bound')})"
                ),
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
    # The recovery above is to the learned orbit; back to the targets is its own figure,
    # n/a when the learned orbit itself passes farther than the tolerance from them.
    rec[2:2] = [
        (
            _t("cycles back to 1 mm of the pick and place targets"),
            r.num("open_loop.cycles_to_targets", "d"),
            _t("—"),
        ),
    ]
    rec[0] = (
        _t("cycles back to 1 mm of the learned orbit after the knock"),
        r.num("open_loop.cycles_to_recover", "d"),
        _t("≈ 2"),
    )
    if isinstance(lookup(d, "open_loop.joint_limit_crossing"), dict):
        rec.insert(-1, _crossing_row(r, "open_loop.joint_limit_crossing", "knocked run: "))
    recovery = Table("Open loop after the knock", ("quantity", "this run", "seed 000"), rec)
    return [
        errors,
        *_judged(r, "cycle", "m", 1e3, "mm", "larger of pick and place error"),
        recovery,
    ]


def _crossing_row(r: _Reader, path: str, lead: str = "") -> tuple:
    """One row naming the first joint-limit crossing at ``path`` of the JSON."""
    hit = lookup(r.data, path)
    unit = "rad" if hit.get("kind") == "position" else "rad/s"
    return (
        _t(f"{lead}joint limit crossed: {hit.get('joint')} {hit.get('kind')}, limit"),
        r.num(f"{path}.value", ".4g", 1.0, f" {unit}"),
        r.num(f"{path}.limit", ".4g", 1.0, f" {unit}"),
    )


def _judged(
    r: _Reader, pass_name: str, unit: str, scale: float, shown: str, what: str
) -> list[Table]:
    """The window's verdict, the input against its bound, and any joint-limit crossing.

    ``unit`` is the suffix of the window's keys (``"m"`` or ``"ratio"``), shown as
    ``shown`` after scaling by ``scale``; ``what`` names the judged figure. Empty for a
    JSON written before these keys.
    """
    d = r.data
    tables = []
    if isinstance(d.get("window"), dict):
        w = d["window"]
        first, size = w.get("first"), w.get("window")
        span = (
            f"{pass_name}s {first}–{first + size - 1}"
            if is_number(first) and is_number(size)
            else ""
        )
        rows = [
            (_t(f"{what}: median over {span}"), r.num(f"window.median_{unit}", ".3g", scale)),
            (_t(f"{what}: max over {span}"), r.num(f"window.max_{unit}", ".3g", scale)),
            (_t("target"), r.num(f"window.target_{unit}", ".3g", scale)),
            (_t(f"trend per {pass_name}"), r.num(f"window.trend_{unit}_per_pass", ".2g", scale)),
            (_t("bursting (a value above 3× the median)"), r.text("window.bursting")),
            (_t("growing"), r.text("window.growing")),
            (_t("converged"), r.text("window.converged")),
            (_t("success"), r.text("success")),
        ]
        if w.get("reason"):
            rows.append((_t("why not"), r.text("window.reason")))
        column = f"this run ({shown})" if shown else "this run"
        tables.append(Table(f"Judged over the last {pass_name}s", ("quantity", column), rows))
    inp = d.get("input")
    if isinstance(inp, dict) and isinstance(inp.get("max_abs_input"), list):
        u = inp.get("unit", "")
        rows = []
        for j in range(len(inp["max_abs_input"])):
            rows.append(
                (
                    _t(f"actuator {j + 1}"),
                    r.num(f"input.max_abs_input.{j}", ".4g"),
                    r.num(f"input.max_abs_input_learning.{j}", ".4g"),
                    r.num(f"input.bound.{j}", ".4g"),
                    r.num(f"input.active_s.{j}", ".3g"),
                )
            )
        if isinstance(d.get("joint_limit_crossing"), dict):
            hit = _crossing_row(r, "joint_limit_crossing")
            rows.append((*hit, _t(""), _t("")))
        tables.append(
            Table(
                "Learned input against its bound",
                (
                    "",
                    f"learned, max |u| ({u})",
                    f"while learning, max |u| ({u})",
                    f"bound ({u})",
                    "learned, time on the bound (s)",
                ),
                rows,
            )
        )
    return tables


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
    return tables + _judged(r, "trial", "ratio", 1.0, "", "RMS error over trial 1's")


#: Words for the values of a design's ``parametrization`` and ``objective``.
_WORDS = {
    "joint": "joint-space moves",
    "pwl": "piecewise-linear input (the seed's)",
    "spectral_radius": "smallest spectral radius",
    "robust": "largest certified ε_x with ρ at or below its target",
}
#: Units of the uncertain parameters, by the start of their names.
PARAM_UNITS = (("stiffness", "Nm/rad"), ("damping", "Nm·s/rad"), ("payload_mass", "kg"))


def param_unit(name, sep: str = ", ") -> str:
    """The unit of an uncertain parameter by its name, followed by ``sep`` (``""`` if none)."""
    unit = next((u for start, u in PARAM_UNITS if str(name).startswith(start)), "")
    return unit + sep if unit else ""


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
    "scara_overview": _pipeline,
    "redundant_overview": _redundant_overview,
    "design": _design,
    "certificate": _certificate,
    "repetitive": _repetitive,
    "ilc": _ilc,
}


def summary_tables(data: dict, seed=None) -> tuple[list[Table], set[str]]:
    """The summary tables of a folder's JSON files and the kinds of result found.

    Parameters
    ----------
    data : dict of str to object
        Parsed JSON files by file name (:attr:`ResultsFolder.data`).
    seed : callable, optional
        ``seed(obj)``: whether the seed's figures apply to a file; where they do
        not, a table's seed column is left out. Default: they apply.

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
        built = _BUILDERS[kind](_Reader(name, obj))
        if seed is not None and not seed(obj):
            built = [_without_seed(t) for t in built]
        tables += built
    return tables, kinds


def _without_seed(table: Table) -> Table:
    if not table.columns or not table.columns[-1].startswith("seed"):
        return table
    return Table(table.title, table.columns[:-1], tuple(row[:-1] for row in table.rows))
