"""report.html built from a results folder: tables against the JSON, captions,
differences from the seeds, the run header, atomic writing, animations, and
the ``_repr_html_`` of the result objects.

The folders are made by the real library code on short runs (3 ILC trials,
2 repetitive-control cycles), so that every file a command writes is there.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from io import BytesIO
from pathlib import Path

import numpy as np
import pytest
from tests.shown import check_report_page

from repetita.report import build_report, write_report, write_reports
from repetita.report.captions import caption_for


class _Page(HTMLParser):
    """Collects the numeric cells, images, figure captions, links and text of a page."""

    def __init__(self):
        super().__init__()
        self.cells, self.images, self.captions, self.links = [], [], [], []
        self.text = []
        self._cell = None
        self._caption = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "td" and "data-source" in a:
            self._cell = [a["data-source"], float(a["data-scale"]), ""]
        elif tag == "img":
            self.images.append(a.get("src", ""))
        elif tag == "figcaption":
            self._caption = ""
        elif tag == "a":
            self.links.append(a.get("href", ""))

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            self.cells.append(tuple(self._cell))
            self._cell = None
        elif tag == "figcaption":
            self.captions.append(self._caption)
            self._caption = None

    def handle_data(self, data):
        self.text.append(data)
        if self._cell is not None:
            self._cell[2] += data
        if self._caption is not None:
            self._caption += data


def _parse(html_text: str) -> _Page:
    page = _Page()
    page.feed(html_text)
    return page


def _check_cells(folder: Path):
    # The scale of each cell from its label and the JSON key's SI unit (tests/shown.py),
    # not the page's own data-scale: a page that declares a wrong scale fails.
    check_report_page(folder, (folder / "report.html").read_text())


@pytest.fixture(scope="module")
def ilc_run():
    from repetita.ilc.run import run_ilc
    from repetita.models import deluca3r
    from repetita.paths import example_path
    from repetita.plants.model_ilc import RedundantArmPlant

    return run_ilc(
        RedundantArmPlant(deluca3r(), example_path("straight")), "deluca", trials=3, name="straight"
    )


@pytest.fixture(scope="module")
def ilc_folder(tmp_path_factory, ilc_run):
    """The folder ``run_redundant_demo`` writes for one example, and its summary."""
    from repetita.io import write_json
    from repetita.writers.ilc import run_redundant_demo

    out = tmp_path_factory.mktemp("ilc")
    summary = run_redundant_demo(out, trials=3, cases=("straight", "singular_off"))
    write_json(out / "summary.json", summary)
    return out


@pytest.fixture(scope="module")
def rc_run(seed_cycle):
    from repetita.rc.run import run_repetitive

    return run_repetitive(seed_cycle, law="model", cycles=2, open_loop_cycles=3)


@pytest.fixture(scope="module")
def rc_folder(tmp_path_factory, rc_run, seed_cycle):
    from repetita.writers.rc import write_repetitive

    out = tmp_path_factory.mktemp("rc")
    write_repetitive(rc_run, out, seed_cycle)
    return out


def test_ilc_report_tables_equal_the_json(ilc_folder):
    write_reports(ilc_folder)
    for folder in (ilc_folder / "straight", ilc_folder):
        _check_cells(folder)


def test_every_figure_is_embedded_with_its_registered_caption(ilc_folder, rc_folder):
    for folder in (ilc_folder / "straight", rc_folder):
        write_report(folder)
        page = _parse((folder / "report.html").read_text())
        pngs = sorted(folder.glob("*.png"))
        assert len([s for s in page.images if s.startswith("data:image/png;base64,")]) >= len(pngs)
        for png in pngs:
            cap = caption_for(png.stem)
            assert cap.text != "No caption is registered for this figure.", png.name
            assert any(c.startswith(cap.title) and png.name in c for c in page.captions), png.name
        # The embedded images are the files themselves, byte for byte.
        embedded = {base64.b64decode(s.split(",", 1)[1]) for s in page.images}
        assert all(p.read_bytes() in embedded for p in pngs)


def test_report_makes_no_reference_outside_the_page(ilc_folder, rc_folder):
    for folder in (ilc_folder / "straight", rc_folder, ilc_folder):
        text = build_report(folder)
        # Only data: images, no src/href to http(s) and no external stylesheet or script.
        assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:|//)""", text, re.I)
        assert "<link" not in text
        assert re.findall(r"<script[^>]*\bsrc=", text) == []


def test_differences_from_the_seed_are_explained_with_links(ilc_folder):
    write_reports(ilc_folder)
    folder = ilc_folder / "straight"
    text = (folder / "report.html").read_text()
    page = _parse(text)
    body = " ".join(page.text)
    assert "two orders of magnitude in ten trials" in body
    # The reason is computed from this run's trials: the factors per trial it states.
    rms = json.loads((folder / "result.json").read_text())["rms_error_m"]
    steps = [b / a for a, b in zip(rms, rms[1:])]
    assert f"by a factor {min(steps):.2f}–{max(steps):.2f} per trial" in body
    # The docs sections cited are carried in the page, not linked into the package.
    assert '<details class="docs"><summary>docs/ilc.md, “Results”</summary>' in text
    assert [h for h in page.links if ".md" in h] == []
    singular = " ".join(_parse((ilc_folder / "singular_off" / "report.html").read_text()).text)
    hmin = json.loads((ilc_folder / "singular_off" / "result.json").read_text())
    assert f"H = {hmin['min_manipulability']:.3f}" in singular


def test_scara_overview_explains_recovery_and_eps(tmp_path):
    """The demo's summary: 6 cycles against ≈ 2 and ε_x against 0.038, with the reasons."""
    summary = {
        "design": {"spectral_radius": 0.5249, "max_abs_input": [4.99, 4.98]},
        "robustness": {
            "paper": {"eps_x": 0.2352, "method": "paper", "audit": {"eps_unstable": 0.4201}},
        },
        "learning": {
            "model": {
                "pick_error_m_cycle10": 7e-4,
                "place_error_m_cycle10": 3e-4,
                "pick_error_m_cycle40": 2.7e-5,
                "place_error_m_cycle40": 2.9e-6,
                "open_loop_cycles_to_recover": 6,
                "open_loop_predicted_cycles_to_recover": 5,
                "recovery_radius_m": 1.14e-3,
            }
        },
        "elapsed_s": 8.5,
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    write_report(tmp_path)
    page = _parse((tmp_path / "report.html").read_text())
    _check_cells(tmp_path)
    body = " ".join(page.text)
    assert "0.038" in body and "≈ 2" in body
    assert "1 cycle later than the 5 the linearisation predicts" in body
    assert f"{0.2352 / 0.038:.3g} times the seed's 0.038" in body
    assert "the true margin lies between 0.2352 and 0.4201" in body
    # The answers at the top come from the same numbers.
    assert "ρ = 0.5249 < 1" in body


def _sentences(folder: Path) -> str:
    """The page's prose: "At a glance" and the reasons of the comparisons."""
    text = build_report(folder)
    glance = re.search(r"<h2>At a glance</h2>(.*?)</ul>", text, re.S).group(1)
    why = " ".join(re.findall(r"<p><b>Why:</b> (.*?)</p>", text, re.S))
    return html.unescape(re.sub(r"<[^>]+>", " ", glance + " " + why))


def test_sentences_change_with_the_results(tmp_path):
    """Every figure and every comparison in the prose follows the JSON it is built from.

    Two summaries that differ in every figure, and on every side of each comparison
    (ρ below and above the seed's 0.70, a sound and an unsound certificate, recovery
    sooner and later than predicted, errors below and above the seed's level), give
    sentences that state each run's own figures and verdicts and none of the other's.
    """

    def summary(rho, eps, eps_u, rec, pred, pick, place):
        return {
            "design": {
                "arm": "scara",
                "spectral_radius": rho,
                "period": 3.2,
                "input_bound": [5.0, 5.0],
                "max_abs_input": [4.9, 4.8],
            },
            "robustness": {
                "paper": {
                    "eps_x": eps,
                    "method": "paper",
                    "audit": {"eps_unstable": eps_u},
                    "sound": eps < eps_u,
                }
            },
            "learning": {
                "seed": {
                    "pick_error_m_cycle40": pick,
                    "place_error_m_cycle40": place,
                    "open_loop_cycles_to_recover": rec,
                    "open_loop_predicted_cycles_to_recover": pred,
                }
            },
        }

    runs = {
        "a": summary(0.5249, 0.2352, 0.4201, 6, 7, 8.08e-3, 8.81e-3),
        "b": summary(0.8123, 0.0911, 0.0733, 9, 4, 31.4e-3, 12.6e-3),
    }
    text = {}
    for name, s in runs.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(json.dumps(s))
        text[name] = _sentences(tmp_path / name)
    a, b = text["a"], text["b"]
    assert "ρ = 0.5249 < 1" in a and "ρ = 0.8123 < 1" in b
    assert "shrinks to about 52.5 %" in a and "shrinks to about 81.2 %" in b
    assert "lower than the seed's 0.70" in a and "higher than the seed's 0.70" in b
    assert "the margin is sound" in a and "UNSOUND" in b and "UNSOUND" not in a
    assert "between 0.2352 and 0.4201" in a and "0.4201" not in b
    assert "1 cycle sooner than the 7" in a and "5 cycles later than the 4" in b
    assert "at or below the published level at both points" in a
    assert (
        "above the published level at the pick" in b
        and "the place" not in b.split("above the published level at the pick")[1][:12]
    )
    for figure in ("0.5249", "0.2352", "8.08 mm", "8.81 mm"):
        assert figure in a and figure not in b


def test_unsound_certificate_is_called_unsound(tmp_path):
    cert = {"eps_x": 2.46, "method": "paper", "audit": {"eps_unstable": 0.0854}, "sound": False}
    (tmp_path / "paper.json").write_text(json.dumps(cert))
    body = " ".join(_parse(build_report(tmp_path)).text)
    assert "UNSOUND" in body


def test_the_model_line_names_the_arm_of_the_results(tmp_path):
    """A design of another arm is not described as the seed's SCARA, nor compared with it."""
    design = {"arm": "panda", "spectral_radius": 0.1784, "parametrization": "joint"}
    (tmp_path / "cycle.json").write_text(json.dumps(design))
    body = " ".join(_parse(build_report(tmp_path)).text)
    assert "Franka Panda" in body and "SCARA of seed 000" not in body
    assert "Differences from the published numbers" not in body and "0.70" not in body
    (tmp_path / "cycle.json").write_text(json.dumps(design | {"arm": "scara"}))
    assert "SCARA of seed 000" in " ".join(_parse(build_report(tmp_path)).text)


def test_header_reads_the_manifest(tmp_path, rc_folder):
    import shutil

    folder = tmp_path / "run"
    shutil.copytree(rc_folder, folder)
    data = (folder / "history.json").read_bytes()
    manifest = {
        "schema": 1,
        "tool": "repetita",
        "version": "0.1.0",
        "command": ["repetita", "learn", "rc", "my cycle.csv", "--outdir", "run"],
        "cwd": "/somewhere",
        "started": "2026-01-01T00:00:00Z",
        "finished": "2026-01-01T00:00:09Z",
        "complete": True,
        "status": 0,
        "inputs": [{"path": "my cycle.csv", "sha256": "ab" * 32, "bytes": 1234}],
        "files": [
            {"path": "history.json", "sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
        ],
    }
    (folder / "manifest.json").write_text(json.dumps(manifest))
    body = " ".join(_parse(build_report(folder)).text)
    assert "repetita learn rc 'my cycle.csv' --outdir run" in body
    assert "ab" * 32 in body and hashlib.sha256(data).hexdigest() in body
    assert "has no manifest.json" not in body
    # Without a manifest the header says so instead of inventing a command line.
    (folder / "manifest.json").unlink()
    assert "has no manifest.json" in " ".join(_parse(build_report(folder)).text)


def test_report_is_written_atomically_and_reads_only(rc_folder):
    before = {p.name: p.read_bytes() for p in rc_folder.iterdir() if p.name != "report.html"}
    path = write_report(rc_folder)
    assert path == rc_folder / "report.html"
    after = {p.name: p.read_bytes() for p in rc_folder.iterdir() if p.name != "report.html"}
    assert after == before  # nothing recomputed or rewritten, no temporary file left


def test_unreadable_json_is_named_not_fatal(tmp_path):
    (tmp_path / "broken.json").write_text("{not json")
    body = " ".join(_parse(build_report(tmp_path)).text)
    assert "broken.json" in body


def test_animation_players_and_files(tmp_path, rc_run, seed_cycle, ilc_run):
    from PIL import Image

    from repetita.report.animate import (
        animation_html,
        check_animation_path,
        cycle_animation,
        repetitive_animation,
        save_animation,
    )

    # Frames fixed in time: 1 per second of motion over two 3.2 s cycles is 4 + 4 frames
    # (t = 0, 1, 2, 3 s of each), played at 1000 ms a frame, in real time.
    html_text = animation_html(repetitive_animation(rc_run, seed_cycle, cycles=2, fps=1))
    frames = json.loads(re.search(r'class="anim-data">(.*?)</script>', html_text, re.S).group(1))
    assert len(frames) == 2 * 4
    assert "}, 1000);" in html_text
    images = [Image.open(BytesIO(base64.b64decode(f))) for f in frames]
    assert all(im.size == images[0].size for im in images)
    # The arm moves: consecutive frames differ.
    arrays = [np.asarray(im.convert("RGB"), float) for im in images]
    assert all(np.abs(a - b).sum() > 0 for a, b in zip(arrays, arrays[1:]))

    gif = save_animation(cycle_animation(seed_cycle, fps=2), tmp_path / "cycle.gif")
    assert Image.open(gif).n_frames == round(seed_cycle.period * 2)  # 6 for 3.2 s
    from repetita.writers.ilc import ilc_animation

    mp4 = save_animation(ilc_animation(ilc_run), tmp_path / "ilc.mp4")
    assert mp4.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    from repetita.errors import InputError

    with pytest.raises(InputError, match=r"\.gif or \.mp4"):
        check_animation_path(tmp_path / "x.avi")
    with pytest.raises(InputError, match="does not exist"):
        check_animation_path(tmp_path / "missing" / "x.gif")


def _figure_ok(html_text: str):
    if "<svg" in html_text:
        svg = html_text[html_text.index("<svg") : html_text.rindex("</svg>") + 6]
        ET.fromstring(svg)  # well-formed
    else:
        from PIL import Image

        src = re.search(r'src="data:image/png;base64,([^"]+)"', html_text).group(1)
        assert Image.open(BytesIO(base64.b64decode(src))).size[0] > 0


def test_repr_html_of_the_results(seed_cycle, ilc_run, rc_run):
    from repetita.floquet import floquet
    from repetita.robust import SEED_UNCERTAINTY, certify

    fl = floquet(seed_cycle)
    text = fl._repr_html_()
    assert f"{fl.spectral_radius:.6g}" in text and "open-loop stable" in text
    _figure_ok(text)

    rob = certify(seed_cycle, SEED_UNCERTAINTY, method="paper", run_audit=False)
    text = rob._repr_html_()
    assert f"{rob.eps_x:.6g}" in text and "not audited" in text
    _figure_ok(text)
    _figure_ok(rob.certificate._repr_html_())

    text = ilc_run._repr_html_()
    assert f"{ilc_run.rms_error[-1]:.4g}" in text
    _figure_ok(text)
    text = ilc_run.history._repr_html_()
    assert f"{ilc_run.history.rms_error[0]:.4g}" in text
    _figure_ok(text)

    text = rc_run._repr_html_()
    assert f"{1e3 * rc_run.pick_error[-1]:.3g}" in text
    _figure_ok(text)


def test_repr_html_of_a_design():
    from repetita.design import default_task
    from repetita.design.optimize import optimize_cycle

    res = optimize_cycle(default_task())
    text = res._repr_html_()
    assert f"{res.spectral_radius:.6g}" in text and "Designed cycle" in text
    _figure_ok(text)


def test_spatial_arm_is_drawn_in_3d():
    """An arm whose link points are 3-D gets a 3-D stick figure."""
    from repetita.report.animate import animation_html, arm_animation

    class Spatial:
        def link_points(self, q):
            q = np.atleast_2d(q)
            # Two unit links: the first turns about z, the second lifts by q2.
            p1 = np.stack([np.cos(q[:, 0]), np.sin(q[:, 0]), 0 * q[:, 0]], axis=-1)
            p2 = p1 + np.stack([0 * q[:, 1], 0 * q[:, 1], np.sin(q[:, 1]) + 0.5], axis=-1)
            out = np.stack([np.zeros_like(p1), p1, p2], axis=1)
            return out[0] if out.shape[0] == 1 else out

    q = np.column_stack([np.linspace(0, 1, 4), np.linspace(0, 1, 4)])
    anim = arm_animation(Spatial(), q, desired=np.array([[1, 0, 0.5], [0.5, 0.8, 1.3]]))
    assert anim.figure.axes[0].name == "3d"
    frames = json.loads(
        re.search(r'class="anim-data">(.*?)</script>', animation_html(anim), re.S).group(1)
    )
    assert len(frames) == 4 and len(set(frames)) == 4  # the arm moves in every frame


def test_every_cited_docs_section_exists():
    """A reason's docs section is carried in the page: each one cited must be found."""
    import inspect

    from repetita.report import compare
    from repetita.report.docs import docs_section

    cited = set(re.findall(r'\("(\w+\.md)", "([^"]+?)"\)', inspect.getsource(compare)))
    cited |= set(re.findall(r"\(\"(\w+\.md)\", '([^']+?)'\)", inspect.getsource(compare)))
    assert len(cited) >= 6, cited
    missing = [c for c in cited if docs_section(*c) is None]
    assert missing == []


def test_certificate_plots_share_one_scale(seed_cycle):
    """Two certificates of one cycle, one of them on a log axis: both end on the same one."""
    from repetita.plots.robust import share_eps_scale
    from repetita.robust import SEED_UNCERTAINTY, certify

    certs = [
        certify(seed_cycle, SEED_UNCERTAINTY, m, run_audit=False) for m in ("paper", "optimized")
    ]
    figs = [c.plot() for c in certs]
    share_eps_scale(figs)
    axes = [f.axes[0] for f in figs]
    assert axes[0].get_ylim() == axes[1].get_ylim()
    assert axes[0].get_yscale() == axes[1].get_yscale()
    # Each one's ε_x lies within the shared range.
    lo, hi = axes[0].get_ylim()
    assert all(lo <= c.eps_x <= hi for c in certs)
