"""Build ``report.html`` of a results folder from the files in it.

:func:`build_report` reads the folder (:func:`~repetita.report.folder.read_folder`)
and renders: the answers a reader comes for (is the cycle stable, how robust,
how well did learning work), what was run, the summary tables, the animation,
every figure with its caption, the differences from the seeds with links to
the docs, and links to the stages in sub-folders. :func:`write_report` writes
it atomically. Nothing is recomputed.
"""

from __future__ import annotations

import html
import json
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

from repetita.report.captions import caption_for, figure_order, key_figure
from repetita.report.compare import audit_sentence, comparisons
from repetita.report.docs import section_html
from repetita.report.folder import REPORT_NAME, read_folder
from repetita.report.page import figure_html, manifest_html, page_html, table_html
from repetita.report.runs import arm_label, arm_of, certificates, learning_runs, seed_task_ran
from repetita.report.sweep_page import is_sweep, sweep_body
from repetita.report.tables import is_number, lookup, param_unit, summary_tables

__all__ = ["build_report", "without_build_time", "write_report", "write_reports"]

#: The one part of a page that a rebuild changes: when it was written.
_BUILT = re.compile(r'<span class="built">[^<]*</span>')


def without_build_time(page: str) -> str:
    """A page's HTML with its build time blanked: two builds of one folder compare equal.

    Parameters
    ----------
    page : str
        The HTML of a report page.

    Returns
    -------
    str
    """
    return _BUILT.sub('<span class="built"></span>', page)


#: The arm of results that name none: those of the seed-000 and seed-002 commands.
_SEED_ARM = "SCARA of seed 000 (preset scara, Table 1 data)"
_REDUNDANT_ARM = "planar 3R arm of seed 002 (preset deluca3r, data 28)"


def _anchor(stem: str) -> str:
    return "fig-" + re.sub(r"[^A-Za-z0-9_-]", "-", stem)


@dataclass(frozen=True)
class _Run:
    """The run a folder is a stage of: its root folder, manifest and summary.

    ``root`` is None when the folder is a run of its own (it has a manifest,
    or none of its two parents has one).
    """

    root: Path | None
    manifest: dict | None
    summary: dict | None


def _run_of(folder) -> _Run:
    if folder.manifest is not None:
        summary = folder.data.get("summary.json")
        return _Run(None, folder.manifest, summary if isinstance(summary, dict) else None)
    here = folder.path.resolve()
    for parent in list(here.parents)[:2]:
        if (parent / "manifest.json").is_file():
            try:
                manifest = json.loads((parent / "manifest.json").read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError):
                manifest = None
            try:
                summary = json.loads((parent / "summary.json").read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError):
                summary = None
            return _Run(
                parent,
                manifest if isinstance(manifest, dict) else None,
                summary if isinstance(summary, dict) else None,
            )
    return _Run(None, None, None)


def _arm_name(folder, run: _Run) -> str | None:
    for obj in folder.data.values():
        if arm_of(obj) is not None:
            return arm_of(obj)
    return arm_of(run.summary) if run.summary is not None else None


def _arm_words(folder, run: _Run, kinds) -> str:
    name = _arm_name(folder, run)
    if name is not None:
        return arm_label(name)
    if kinds & {"ilc", "redundant_overview"}:
        return _REDUNDANT_ARM
    if kinds:
        return _SEED_ARM
    return ""


def _model_lines(folder, kinds, run: _Run) -> list[tuple[str, str]]:
    lines = []
    for toml in sorted(folder.path.glob("*.task.toml")):
        text = toml.read_text(encoding="utf-8", errors="replace")
        m = re.search(r'^\[model\][^\[]*?^name\s*=\s*"([^"]*)"', text, re.M | re.S)
        if m:
            lines.append(("arm", f"{arm_label(m.group(1))} (from {toml.name})"))
    if not lines:
        arm = _arm_words(folder, run, kinds)
        if arm:
            lines.append(("arm", arm))
    settings = folder.data.get("settings.json")
    if isinstance(settings, dict) and isinstance(settings.get("plant"), dict):
        p = settings["plant"]

        def vec(key, unit=""):
            v = p.get(key)
            if isinstance(v, list):
                v = ", ".join(f"{x:g}" for x in v if is_number(x))
            return f"{v}{' ' + unit if unit else ''}"

        pieces = [
            f"extra stiffness {vec('extra_stiffness', 'Nm/rad')}",
            f"damping × {vec('damping_scale')}",
            f"gain × {vec('gain_scale')}",
            f"Coulomb {vec('coulomb', 'Nm')}",
            f"{vec('dt', 's')} sample time",
        ]
        payload = p.get("payload")
        if isinstance(payload, dict) and is_number(payload.get("mass")):
            pieces.append(f"payload {payload['mass']:g} kg")
        lines.append(("simulated plant", ", ".join(pieces) + " (settings.json)"))
    names = ", ".join(sorted(folder.data)) or "none"
    lines.append(("results read", names))
    return lines


def _rho_sentence(rho, what="the cycle") -> str:
    import math

    from repetita.floquet import format_near_one

    if not (math.isfinite(rho) and rho >= 0):
        # A spectral radius is a modulus: NaN, inf or a negative value in the
        # JSON is no answer, and "shrinks to about nan %" would be the sentence.
        return f"Is {what} stable? The results give no valid spectral radius (ρ = {rho:g})."
    stable = rho < 1
    percent = f"{100 * rho:.3g}"
    if not stable:
        change = "does not shrink."
    elif percent == "100":
        # Within 0.05 % of 1, a rounded percentage would read "100 %".
        change = f"shrinks by only {1 - rho:.2g} of itself in every period."
    else:
        change = f"shrinks to about {percent} % in every period."
    return (
        f"Is {what} stable? {'Yes' if stable else 'No'}: its largest Floquet multiplier is "
        f"ρ = {format_near_one(rho)} {'<' if stable else '≥'} 1, so with no feedback a "
        f"deviation {change}"
    )


def _certificate_sentence(c) -> str:
    params = ", ".join(
        f"{str(p.get('name')).replace('_', ' ')} ±{p.get('certified'):.3g}"
        + (f" {u}" if (u := param_unit(p.get("name"), "")) else "")
        + (f" (of ±{p.get('bound'):g}{' ' + u if u else ''})" if is_number(p.get("bound")) else "")
        for p in c.parameters
        if is_number(p.get("certified"))
    )
    return (
        f"How robust? The {c.method} certificate guarantees stability for ε_x = {c.eps_x:.4g} of "
        "the uncertainty box"
        + (f" ({params})" if params else "")
        + ". "
        + audit_sentence(c.eps_x, c.eps_unstable, c.audited)
    )


def _learning_sentence(obj, run) -> str | None:
    if not run.errors:
        return None
    cyc = max(run.errors)
    pick, place = (lookup(obj, k) for k in run.errors[cyc])
    if not (is_number(pick) and is_number(place)):
        return None
    text = (
        f"How well did learning work ({run.law} law)? After {cyc} cycles the gripper is "
        f"{1e3 * pick:.2f} mm off at the pick and {1e3 * place:.2f} mm at the place"
    )
    if run.first_within and is_number(lookup(obj, run.first_within)):
        text += f"; it was first within 1 mm in cycle {lookup(obj, run.first_within)}"
    if run.recover:
        rec = lookup(obj, run.recover)
        text += "; run open-loop after a knock it is back within 1 mm after " + (
            f"{rec} cycles" if rec is not None else "more cycles than were run"
        )
        pred = lookup(obj, run.predicted) if run.predicted else None
        if is_number(pred):
            text += f" ({pred} predicted)"
    return text + "."


def _audited_in(context, c):
    """The same certificate as ``c``, audited, in the run's summary (a design's ε_x)."""
    if c.audited or context is None or not is_number(c.eps_x):
        return c
    for other in certificates(context):
        if other.audited and is_number(other.eps_x):
            if abs(other.eps_x - c.eps_x) <= 1e-9 * abs(c.eps_x):
                return other
    return c


def _answers(data: dict, context: dict | None = None) -> list[str]:
    """Plain sentences answering the reader's questions, from the folder's JSON.

    ``context`` is the summary of the run a stage belongs to: a design's
    certified ε_x is the run's certificate, whose audit the summary holds.
    """
    out = []
    for obj in data.values():
        if not isinstance(obj, dict):
            continue
        rho = lookup(obj, "design.spectral_radius")
        if rho is None and "parametrization" in obj:
            rho = obj.get("spectral_radius")
        if is_number(rho):
            out.append(_rho_sentence(rho))
        hybrid = obj.get("hybrid") if isinstance(obj.get("hybrid"), dict) else None
        mass = lookup(obj, "payload.mass_kg")
        if hybrid and is_number(hybrid.get("spectral_radius")):
            at = hybrid.get("spectral_radius_at_mass_kg") or {}
            others = ", ".join(f"{v:.4g} at {m} kg" for m, v in at.items() if is_number(v))
            out.append(
                _rho_sentence(
                    hybrid["spectral_radius"],
                    f"the cycle with the {mass:g} kg payload" if is_number(mass) else "the cycle",
                )
                + (f" Across the payload's range: {others}." if others else "")
            )
        for c in certificates(obj):
            if is_number(c.eps_x):
                out.append(_certificate_sentence(_audited_in(context, c)))
        lo, hi = (lookup(obj, f"certified_payload_mass_kg.{k}") for k in (0, 1))
        if is_number(lo) and is_number(hi):
            out.append(f"The certificate holds for a payload mass from {lo:.3g} to {hi:.3g} kg.")
        for run in learning_runs(obj):
            text = _learning_sentence(obj, run)
            if text:
                out.append(text)
        runs = (
            obj.items()
            if obj and all(isinstance(v, dict) and "rms_error_m" in v for v in obj.values())
            else (
                [(f"{obj.get('path', 'this run')}, {obj.get('method', 'deluca')}", obj)]
                if "final_over_initial" in obj
                else []
            )
        )
        for name, r in runs:
            ratio, rms = r.get("final_over_initial"), r.get("rms_error_m") or []
            if is_number(ratio) and rms:
                out.append(
                    f"How well did learning work ({name.replace('_', ' ')})? The RMS path "
                    "error went from "
                    f"{1e3 * rms[0]:.3g} mm in trial 1 to {1e3 * rms[-1]:.3g} mm in trial "
                    f"{len(rms)}, a factor {ratio:.3g}."
                )
    return out


def _animation_caption(kinds) -> str:
    if "ilc" in kinds:
        return (
            "One frame per trial: the end effector's path in that trial (blue; earlier trials "
            "faint) against the desired path (dashed red), and the arm at the end of the trial. "
            "Converging learning pulls the blue path onto the red one, trial by trial."
        )
    if "repetitive" in kinds:
        return (
            "The learned input run with the feedback off, from the knocked start, over three "
            "cycles: the gripper's path (blue) against the desired cycle (dashed red), with the "
            "pick (dot) and the place (star). The blue path closing onto the red one is the "
            "cycle's open-loop stability."
        )
    return (
        "The arm performing one period of the cycle as a stick figure, with the gripper's "
        "path (dashed red) and the pick (dot) and place (star) where it dwells."
    )


def _comparisons_html(comps, figure_stems) -> str:
    e = html.escape
    if not comps:
        return "<p>No published number applies to the results in this folder.</p>"
    from fnmatch import fnmatch

    out = []
    for c in comps:
        figs = [s for s in figure_stems if any(fnmatch(s, p) for p in c.figures)]
        fig_links = ", ".join(f'<a href="#{_anchor(s)}">{e(s)}</a>' for s in figs)
        docs = "".join(section_html(page, section) for page, section in c.docs)
        out.append(
            f'<div class="diff"><h3>{e(c.subject)}</h3>'
            f"<p><b>This run:</b> {e(c.ours)}. <b>Published:</b> {e(c.seed)}.</p>"
            f"<p><b>Why:</b> {e(c.why)}</p>"
            + (f"<p>Figures: {fig_links}.</p>" if fig_links else "")
            + f"<p>Details, measured in the project's docs:</p>{docs}</div>"
        )
    return "\n".join(out)


_KIND_WORDS = {
    "scara_overview": "pipeline summary",
    "redundant_overview": "seed-002 examples summary",
    "design": "designed cycle",
    "hybrid": "hybrid Floquet analysis with the payload",
    "certificate": "robustness certificate",
    "repetitive": "repetitive control",
    "ilc": "iterative learning control",
    "sweep": "sweep",
}
_STAGE_ORDER = {"design": 0, "hybrid": 1, "robustness": 2, "learning": 3}


def _what(inner, kinds) -> str:
    if not kinds and "floquet.json" in inner.data:
        kinds = {"hybrid"}
    if kinds:
        return ", ".join(_KIND_WORDS.get(k, k) for k in sorted(kinds))
    if inner.subfolders:
        return "its runs: " + ", ".join(p.name for p in inner.subfolders)
    return "results"


_SEED_FIGURE = re.compile(r" \(seed 00\d, (Figs?\.|§)[^)]*\)")


def _caption(stem: str, seeded: bool):
    """A figure's caption; its title names the seed's figure only where the seed applies."""
    from dataclasses import replace

    cap = caption_for(stem)
    return cap if seeded else replace(cap, title=_SEED_FIGURE.sub("", cap.title))


def _stages_html(folder) -> tuple[str, int]:
    """Links to the sub-folders' reports (two levels: ``learning/rc-seed``), and figures shown."""
    e = html.escape
    items = []
    # The pipeline's order: design, then robustness, then learning; then the order in
    # which a summary JSON lists its runs (the seed-002 demo); others by name.
    order = dict(_STAGE_ORDER)
    for obj in folder.data.values():
        if isinstance(obj, dict):
            for k, name in enumerate(obj):
                order.setdefault(name, 10 + k)
    todo = sorted(folder.subfolders, key=lambda p: (order.get(p.name, 10**6), p.name))
    shown = 0
    while todo:
        sub = todo.pop(0)
        inner = read_folder(sub)
        rel = sub.relative_to(folder.path).as_posix()
        report = sub / REPORT_NAME
        # A folder's name, shown as the path it is.
        link = (
            f'<a href="{e(rel)}/{REPORT_NAME}"><code>{e(rel)}/</code></a>'
            if report.is_file()
            else f"<code>{e(rel)}</code>"
        )
        kinds = summary_tables(inner.data)[1]
        n = len(inner.figures)
        count = f"; {n} figure{'s' if n != 1 else ''}" if n else ""
        key = key_figure(f.stem for f in inner.figures)
        fig = next((f for f in inner.figures if f.stem == key), None)
        figure = "" if fig is None else figure_html(fig, caption_for(fig.stem), _anchor(rel))
        shown += fig is not None
        items.append(f"<li>{link}: {e(_what(inner, kinds))}{count}{figure}</li>")
        if len(sub.relative_to(folder.path).parts) < 2:
            todo[:0] = sorted(inner.subfolders, key=lambda p: (order.get(p.name, 10**6), p.name))
    if not items:
        return "", 0
    return '<h2>Stages</h2><ul class="stages">' + "".join(items) + "</ul>", shown


def _title(folder, kinds, run: _Run) -> str:
    """The page's title, from what the folder holds (so that a rebuild gives the same)."""
    sweep = folder.data.get("summary.json")
    if isinstance(sweep, dict) and {"kind", "jobs", "counts"} <= sweep.keys():
        return f"sweep: {sweep['jobs']} {sweep['kind']} jobs"
    arm = _arm_words(folder, run, kinds)
    if run.root is not None:
        # Folder names in words: "straight_norm_optimal" is "straight norm optimal".
        stage = folder.path.resolve().relative_to(run.root).as_posix().replace("_", " ")
        what = _what(folder, kinds)
        return f"{stage}: {what}" + (f" — {arm}" if arm else "")
    stages = [p.name for p in sorted(folder.subfolders, key=lambda p: _STAGE_ORDER.get(p.name, 9))]
    mass = lookup(run.summary or {}, "payload.mass_kg")
    if is_number(mass):
        arm += f", with a {mass:g} kg payload"
    if arm and stages:
        return f"{arm}: " + ", ".join(name.replace("_", " ") for name in stages)
    if arm:
        return f"{arm}: {_what(folder, kinds)}"
    return f"repetita results: {folder.path.resolve().name}"


def build_report(path, *, title: str | None = None) -> str:
    """The HTML of the report of a results folder.

    Parameters
    ----------
    path : path-like
        The results folder.
    title : str, optional
        Page title; default names the folder.

    Returns
    -------
    str
        A self-contained page.
    """
    return _page(read_folder(path), title)


def _page(folder, title: str | None) -> str:
    """The report page of a folder already read (:func:`read_folder`)."""
    from repetita import __version__

    e = html.escape
    run = _run_of(folder)

    def seed(obj) -> bool:
        # A file that names its arm says itself; one that does not is judged by its run.
        own = seed_task_ran(obj)
        if arm_of(obj) is not None or run.root is None or run.summary is None:
            return own
        return own and seed_task_ran(run.summary)

    tables, kinds = summary_tables(folder.data, seed)
    figures = sorted(folder.figures, key=lambda f: (figure_order(f.stem), f.stem))
    title = title or _title(folder, kinds, run)
    body = []
    if run.root is not None:
        here = folder.path.resolve()
        up = [(run.root, "the run's index")]
        if here.parent != run.root:
            up.append((here.parent, f"{here.parent.name}/"))
        links = " · ".join(
            f'<a href="{e(Path(os.path.relpath(p / REPORT_NAME, here)).as_posix())}">{e(label)}</a>'
            for p, label in up
        )
        body.append(f'<nav class="up">Up: {links}</nav>')
    body.append(f"<h1>{e(title)}</h1>")
    body.append(
        "<p>One page per results folder: what was run, the results, every figure with how "
        "to read it, and where the numbers differ from the papers and why.</p>"
    )
    sweep = is_sweep(folder.data)
    if sweep:
        tables, kinds = [], {"sweep"}
    answers = [] if sweep else _answers(folder.data, run.summary if run.root else None)
    comps = comparisons(folder.data, folder.path.name, seed)
    if answers:
        body.append(
            "<h2>At a glance</h2><ul>"
            + "".join(f"<li>{e(a)}</li>" for a in answers)
            + (
                '<li><a href="#differences">How does it compare with the papers?</a></li>'
                if comps
                else ""
            )
            + "</ul>"
        )
    body.append("<h2>What was run</h2>")
    stage = "" if run.root is None else folder.path.resolve().relative_to(run.root).as_posix()
    stages, stage_figures = _stages_html(folder)
    lines = _model_lines(folder, kinds, run)
    n = len(figures) + stage_figures
    lines.append(
        (
            "figures on this page",
            f"{n}"
            + (
                f" ({len(figures)} of this folder, {stage_figures} from its stages)"
                if stage_figures and figures
                else (" (from its stages)" if stage_figures else "")
            ),
        )
    )
    body.append(manifest_html(run.manifest, lines, stage))
    if folder.unreadable:
        body.append(
            f'<p class="note">Unreadable files, left out: {e(", ".join(folder.unreadable))}.</p>'
        )
    if sweep:
        body += sweep_body(folder, folder.data["summary.json"])
    if tables:
        body.append("<h2>Summary</h2>")
        body += [table_html(t) for t in tables]
    if folder.animations:
        body.append("<h2>The arm in motion</h2>")
        body.append(
            f"<p>{e(_animation_caption(kinds))} The player loops; pause it or drag "
            "the slider to step through the frames.</p>"
        )
        body += [p.read_text(encoding="utf-8") for p in folder.animations]
    if figures:
        body.append("<h2>Figures</h2>")
        seeded = all(seed(o) for o in folder.data.values() if isinstance(o, dict))
        body += [figure_html(f, _caption(f.stem, seeded), _anchor(f.stem)) for f in figures]
    if comps:
        body.append('<h2 id="differences">Differences from the published numbers</h2>')
        body.append(_comparisons_html(comps, [f.stem for f in figures]))
    body.append(stages)
    body.append(
        f'<hr><p class="mono">Written by repetita {e(__version__)} at '
        f'<span class="built">{e(time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()))}</span> '
        "from the files in this folder; <code>repetita report DIR</code> writes it again.</p>"
    )
    return page_html(title, "\n".join(body))


def write_report(path, *, title: str | None = None) -> Path:
    """Write ``report.html`` into a results folder, atomically.

    Parameters
    ----------
    path : path-like
        The results folder.
    title : str, optional
        Page title.

    Returns
    -------
    Path
        The report's path.
    """
    return _write(read_folder(path), title)


def _write(folder, title: str | None = None) -> Path:
    """Write the report of a folder already read, atomically."""
    from repetita.io import atomic_write_text

    return atomic_write_text(folder.path / REPORT_NAME, _page(folder, title))


def write_reports(path, *, title: str | None = None) -> list[Path]:
    """Write the reports of a folder's result sub-folders (two levels deep), then its own.

    The sub-folders' reports come first so that the folder's page links to them.

    Parameters
    ----------
    path : path-like
        The results folder.
    title : str, optional
        Title of the folder's own page.

    Returns
    -------
    list of Path
        The reports written, the folder's own last.
    """
    # Each folder is read once; a report.html is not a result, so writing the
    # deeper reports first does not change what the outer folders read.
    written = []
    top = read_folder(path)
    for sub in map(read_folder, top.subfolders):
        for deeper in sub.subfolders:
            written.append(write_report(deeper))
        written.append(_write(sub))
    written.append(_write(top, title))
    return written
