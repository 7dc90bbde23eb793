"""report.html built from a results folder: tables against the JSON, captions,
differences from the seeds, the run header, atomic writing, animations, and
the ``_repr_html_`` of the result objects.

The folders are made by the real library code on short runs (3 ILC trials,
2 repetitive-control cycles), so that every file a command writes is there.
"""

from __future__ import annotations

import base64
import hashlib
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
    assert "error floor of eq. 11" in body
    docs = [h for h in page.links if h.endswith(".md")]
    assert docs and all((folder / h).resolve().is_file() for h in docs), docs
    singular = " ".join(_parse((ilc_folder / "singular_off" / "report.html").read_text()).text)
    assert "collapse is not reproduced" in singular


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
    assert "ρ ≤ 0.24" in body  # why 2 cycles are out of reach
    assert "0.078" in body  # Algorithm 1 on the seed's own cycle
    assert "above ε_x, so this margin is sound" in body
    # The answers at the top come from the same numbers.
    assert "ρ = 0.5249 < 1" in body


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
    assert "panda (named in cycle.json)" in body and "SCARA of seed 000" not in body
    assert "No published number applies" in body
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

    html_text = animation_html(repetitive_animation(rc_run, seed_cycle, cycles=2, per_cycle=3))
    frames = json.loads(re.search(r'class="anim-data">(.*?)</script>', html_text, re.S).group(1))
    assert len(frames) == 6
    images = [Image.open(BytesIO(base64.b64decode(f))) for f in frames]
    assert all(im.size == images[0].size for im in images)
    # The arm moves: consecutive frames differ.
    arrays = [np.asarray(im.convert("RGB"), float) for im in images]
    assert all(np.abs(a - b).sum() > 0 for a, b in zip(arrays, arrays[1:]))

    gif = save_animation(cycle_animation(seed_cycle, frames=5), tmp_path / "cycle.gif")
    assert Image.open(gif).n_frames == 5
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
