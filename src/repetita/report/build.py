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
import re
import time
from pathlib import Path

from repetita.report.captions import caption_for, figure_order, key_figure
from repetita.report.compare import SEED_ARMS, comparisons
from repetita.report.folder import REPORT_NAME, read_folder
from repetita.report.page import docs_link, figure_html, manifest_html, page_html, table_html
from repetita.report.tables import lookup, summary_tables

__all__ = ["build_report", "write_report", "write_reports"]

_SEED_ARM = "SCARA of seed 000 (preset scara, Table 1 data)"
_REDUNDANT_ARM = "planar 3R arm of seed 002 (preset deluca3r, data 28)"


def _anchor(stem: str) -> str:
    return "fig-" + re.sub(r"[^A-Za-z0-9_-]", "-", stem)


def _model_lines(folder, kinds) -> list[tuple[str, str]]:
    lines = []
    for toml in sorted(folder.path.glob("*.task.toml")):
        text = toml.read_text(encoding="utf-8", errors="replace")
        m = re.search(r'^\[model\][^\[]*?^name\s*=\s*"([^"]*)"', text, re.M | re.S)
        if m:
            lines.append(("model", f"{m.group(1)} (from {toml.name})"))
    if not lines:
        # The arm a result names ("arm" in cycle.json and in demo panda's summary.json).
        for name, obj in sorted(folder.data.items()):
            arm = obj.get("arm") if isinstance(obj, dict) else None
            if isinstance(arm, str) and arm not in SEED_ARMS:
                lines.append(("model", f"{arm} (named in {name})"))
                break
    if not lines:
        if kinds & {"scara_overview", "design", "certificate", "repetitive"}:
            lines.append(("model", _SEED_ARM))
        if kinds & {"ilc", "redundant_overview"}:
            lines.append(("model", _REDUNDANT_ARM))
    settings = folder.data.get("settings.json")
    if isinstance(settings, dict) and isinstance(settings.get("plant"), dict):
        p = settings["plant"]
        lines.append(
            (
                "simulated plant",
                "extra stiffness {} Nm/rad, damping × {}, gain × {}, Coulomb {} Nm, {} s sample "
                "time (settings.json)".format(
                    p.get("extra_stiffness"),
                    p.get("damping_scale"),
                    p.get("gain_scale"),
                    p.get("coulomb"),
                    p.get("dt"),
                ),
            )
        )
    names = ", ".join(sorted(folder.data)) or "none"
    lines.append(("results read", f"{names}; {len(folder.figures)} figures"))
    return lines


def _answers(data: dict) -> list[str]:
    """Plain sentences answering the reader's questions, from the summary JSON."""
    out = []
    for obj in data.values():
        if not isinstance(obj, dict):
            continue
        rho = lookup(obj, "design.spectral_radius")
        if rho is None and "parametrization" in obj:
            rho = obj.get("spectral_radius")
        if isinstance(rho, int | float):
            out.append(
                f"Is the cycle stable? {'Yes' if rho < 1 else 'No'}: its largest Floquet "
                f"multiplier is ρ = {rho:.4g} {'<' if rho < 1 else '≥'} 1, so with no feedback a "
                f"deviation shrinks to about {100 * rho:.0f} % in every period."
            )
        robust = obj.get("robustness") if isinstance(obj.get("robustness"), dict) else None
        certs = (
            robust.values() if robust and "eps_x" not in robust else ([robust] if robust else [])
        )
        if "eps_x" in obj and "method" in obj:
            certs = [obj]
        for r in certs:
            if not isinstance(r, dict) or not isinstance(r.get("eps_x"), int | float):
                continue
            params = ", ".join(
                f"{p.get('name')} ±{p.get('certified'):.3g} (of ±{p.get('bound'):g})"
                for p in r.get("parameters") or []
                if isinstance(p.get("certified"), int | float)
            )
            sound = {
                True: "sound (the audit's first unstable system lies beyond it)",
                False: "UNSOUND (the audit found an unstable system inside it)",
            }.get(r.get("sound"), "not audited")
            out.append(
                f"How robust? The {r.get('method')} certificate guarantees stability for "
                f"ε_x = {r['eps_x']:.4g} of the uncertainty box ({params}); {sound}."
            )
        for law, r in (obj.get("learning") or {}).items():
            if not isinstance(r, dict):
                continue
            p40, q40 = r.get("pick_error_m_cycle40"), r.get("place_error_m_cycle40")
            rec = r.get("open_loop_cycles_to_recover")
            if isinstance(p40, int | float) and isinstance(q40, int | float):
                out.append(
                    f"How well did learning work ({law} law)? After 40 cycles the gripper is "
                    f"{1e3 * p40:.2f} mm off at the pick and {1e3 * q40:.2f} mm at the place; "
                    "run open-loop after a knock it is back within 1 mm after "
                    + (f"{rec} cycles." if rec is not None else "more cycles than were run.")
                )
        if "pick_error_m" in obj and "law" in obj:
            pe, pl = obj.get("pick_error_m") or [], obj.get("place_error_m") or []
            if pe and pl:
                out.append(
                    f"How well did learning work ({obj['law']} law)? In the last of "
                    f"{len(pe)} cycles the gripper is {1e3 * pe[-1]:.2f} mm off at the pick and "
                    f"{1e3 * pl[-1]:.2f} mm at the place."
                )
        runs = (
            obj.items()
            if obj and all(isinstance(v, dict) and "rms_error_m" in v for v in obj.values())
            else (
                [(f"{obj.get('path', 'this run')}, {obj.get('method', '?')}", obj)]
                if "final_over_initial" in obj
                else []
            )
        )
        for name, r in runs:
            ratio, rms = r.get("final_over_initial"), r.get("rms_error_m") or []
            if isinstance(ratio, int | float) and rms:
                out.append(
                    f"How well did learning work ({name})? The RMS path error went from "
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


def _comparisons_html(comps, folder, figure_stems) -> str:
    e = html.escape
    if not comps:
        return "<p>No published number applies to the results in this folder.</p>"
    from fnmatch import fnmatch

    out = []
    for c in comps:
        figs = [s for s in figure_stems if any(fnmatch(s, p) for p in c.figures)]
        fig_links = ", ".join(f'<a href="#{_anchor(s)}">{e(s)}</a>' for s in figs)
        docs = "; ".join(docs_link(page, section, folder) for page, section in c.docs)
        out.append(
            f'<div class="diff"><h3>{e(c.subject)}</h3>'
            f"<p><b>This run:</b> {e(c.ours)}. <b>Published:</b> {e(c.seed)}.</p>"
            f"<p><b>Why:</b> {e(c.why)}</p>"
            + (f"<p>Figures: {fig_links}.</p>" if fig_links else "")
            + f"<p>Details: {docs}.</p></div>"
        )
    return "\n".join(out)


_KIND_WORDS = {
    "scara_overview": "seed-000 pipeline summary",
    "redundant_overview": "seed-002 examples summary",
    "design": "designed cycle",
    "certificate": "robustness certificate",
    "repetitive": "repetitive control",
    "ilc": "iterative learning control",
}


def _stages_html(folder) -> str:
    """Links to the sub-folders' reports (two levels: ``learning/rc-seed``)."""
    e = html.escape
    items = []
    # The pipeline's order: design, then robustness, then learning; then the order in
    # which a summary JSON lists its runs (the seed-002 demo); others by name.
    order = {"design": 0, "robustness": 1, "learning": 2}
    for obj in folder.data.values():
        if isinstance(obj, dict):
            for k, name in enumerate(obj):
                order.setdefault(name, 3 + k)
    todo = sorted(folder.subfolders, key=lambda p: (order.get(p.name, 10**6), p.name))
    while todo:
        sub = todo.pop(0)
        inner = read_folder(sub)
        rel = sub.relative_to(folder.path).as_posix()
        report = sub / REPORT_NAME
        link = f'<a href="{e(rel)}/{REPORT_NAME}">{e(rel)}/</a>' if report.is_file() else e(rel)
        kinds = summary_tables(inner.data)[1]
        what = ", ".join(_KIND_WORDS.get(k, k) for k in sorted(kinds)) or "results"
        key = key_figure(f.stem for f in inner.figures)
        fig = next((f for f in inner.figures if f.stem == key), None)
        shown = "" if fig is None else figure_html(fig, caption_for(fig.stem), _anchor(rel))
        items.append(f"<li>{link}: {e(what)}; {len(inner.figures)} figures{shown}</li>")
        if len(sub.relative_to(folder.path).parts) < 2:
            todo[:0] = inner.subfolders
    if not items:
        return ""
    return '<h2>Stages</h2><ul class="stages">' + "".join(items) + "</ul>"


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
    tables, kinds = summary_tables(folder.data)
    figures = sorted(folder.figures, key=lambda f: (figure_order(f.stem), f.stem))
    title = title or f"repetita results: {folder.path.resolve().name}"
    body = [f"<h1>{e(title)}</h1>"]
    body.append(
        "<p>One page per results folder: what was run, the results, every figure with how "
        "to read it, and where the numbers differ from the papers and why.</p>"
    )
    answers = _answers(folder.data)
    if answers:
        body.append(
            "<h2>At a glance</h2><ul>"
            + "".join(f"<li>{e(a)}</li>" for a in answers)
            + '<li><a href="#differences">How does it compare with the papers?</a></li>'
            "</ul>"
        )
    body.append("<h2>What was run</h2>")
    body.append(manifest_html(folder.manifest, _model_lines(folder, kinds)))
    if folder.unreadable:
        body.append(
            f'<p class="note">Unreadable JSON files, left out: '
            f"{e(', '.join(folder.unreadable))}.</p>"
        )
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
        body += [figure_html(f, caption_for(f.stem), _anchor(f.stem)) for f in figures]
    body.append('<h2 id="differences">Differences from the published numbers</h2>')
    body.append(
        _comparisons_html(
            comparisons(folder.data, folder.path.name), folder.path, [f.stem for f in figures]
        )
    )
    body.append(_stages_html(folder))
    body.append(
        f'<hr><p class="mono">Written by repetita {e(__version__)} at '
        f"{e(time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime()))} from the files in this "
        "folder; <code>repetita report DIR</code> writes it again.</p>"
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
