"""``repetita report DIR`` and the reports and animations the commands write."""

from __future__ import annotations

import json

from tests.cli.helpers import assert_bad_input, run_cli


def _without_timestamp(text: str) -> str:
    from repetita.report.build import without_build_time

    return without_build_time(text)


def test_learn_ilc_writes_report_and_animation_and_report_rebuilds_it(tmp_path):
    out = tmp_path / "ilc"
    gif = tmp_path / "ilc.gif"
    proc = run_cli(
        "learn",
        "ilc",
        "--example",
        "straight",
        "--trials",
        "2",
        "--outdir",
        out,
        "--animation",
        gif,
    )
    assert proc.returncode == 4, proc.stderr  # two trials: not converged, folder written
    report = out / "report.html"
    first = report.read_text()
    assert 'class="anim"' in first and gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    report.unlink()
    others = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = run_cli("report", out)
    assert proc.returncode == 0, proc.stderr
    assert _without_timestamp(report.read_text()) == _without_timestamp(first)
    # Nothing else was touched: the report is built from the files, not recomputed.
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != "report.html"} == others


def test_report_bad_input(tmp_path):
    assert_bad_input(run_cli("report", tmp_path / "missing"), "no such folder")
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert_bad_input(run_cli("report", f), "is a file")


def test_animation_bad_suffix_is_checked_before_work(tmp_path):
    proc = run_cli("learn", "rc", "--cycles", "1", "--animation", tmp_path / "a.avi")
    assert_bad_input(proc, ".gif or .mp4")


def test_optimize_writes_the_animation(tmp_path):
    from PIL import Image

    out = tmp_path / "design"
    proc = run_cli("optimize", "--outdir", out, "--animation", tmp_path / "c.gif")
    assert proc.returncode == 0, proc.stderr
    from repetita.report.animate import FRAMES_PER_SECOND

    # Fixed in time: FRAMES_PER_SECOND over the seed task's 3.2 s period (32 frames).
    assert Image.open(tmp_path / "c.gif").n_frames == round(3.2 * FRAMES_PER_SECOND)
    player = (out / "cycle.animation.html").read_text()
    assert 'class="anim"' in player and "http" not in player
    # The folder's page embeds the player and is listed in the manifest.
    assert 'class="anim"' in (out / "report.html").read_text()
    listed = {f["path"] for f in json.loads((out / "manifest.json").read_text())["files"]}
    assert {"report.html", "cycle.animation.html", "cycle.csv"} <= listed


def test_a_folder_without_results_gets_no_page(tmp_path):
    # Before: an empty or unrelated folder got a report.html about nothing, exit 0.
    empty = tmp_path / "empty"
    empty.mkdir()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("not a result\n")
    for folder in (empty, other):
        assert_bad_input(run_cli("report", folder), f"{folder.name}: holds no results")
        assert not (folder / "report.html").exists()


def test_damaged_files_and_changed_results_are_named_on_the_terminal(tmp_path):
    # Before: garbage JSON or PNG was left out in silence, the manifest's SHA-256
    # sums were not checked, and a manifest of [1, 2, 3] read as "no manifest".
    out = tmp_path / "ilc"
    proc = run_cli("learn", "ilc", "--example", "straight", "--trials", "2", "--outdir", out)
    assert proc.returncode == 4, proc.stderr  # two trials: not converged, folder written
    assert run_cli("report", out).stderr.count("note:") == 0  # an untouched folder: no note
    figure = sorted(out.glob("*.png"))[0]
    figure.write_bytes(b"not an image")
    (out / "result.json").write_text(json.dumps({"edited": True}))
    (out / "extra.json").write_text("{not json")
    proc = run_cli("report", out)
    assert proc.returncode == 0, proc.stderr
    notes = [ln for ln in proc.stderr.splitlines() if ln.startswith("note:")]
    assert len(notes) == 2, proc.stderr
    assert f"{figure.name} (not a PNG image)" in notes[0] and "extra.json" in notes[0]
    assert "result.json" in notes[1] and figure.name in notes[1]
    (out / "manifest.json").write_text("[1, 2, 3]")
    proc = run_cli("report", out)
    assert "manifest.json (not a JSON object)" in proc.stderr
