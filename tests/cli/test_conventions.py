"""One convention across the sub-commands: help texts, output options, folders, units."""

from __future__ import annotations

import argparse
import json
import os

import pytest

from repetita.cli import build_parser, main

from .helpers import assert_bad_input, run_cli


def _parsers(parser, name="repetita"):
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _parsers(sub, f"{name} {sub_name}")


def _value_options(parser):
    """Options that take a value, outside a required either-or group."""
    required = {
        id(a) for g in parser._mutually_exclusive_groups if g.required for a in g._group_actions
    }
    for action in parser._actions:
        if action.option_strings and action.nargs != 0 and id(action) not in required:
            if not isinstance(action, argparse._HelpAction | argparse._VersionAction):
                yield action


def test_every_option_with_a_value_states_its_default():
    missing = []
    for name, parser in _parsers(build_parser()):
        for action in _value_options(parser):
            text = action.help or ""
            default = action.default
            ok = "default" in text
            if ok and isinstance(default, int | float) and not isinstance(default, bool):
                # The figure itself, as a user would type it (0.001, 1e-08 or 1e-8).
                short = f"{default:g}"
                ok = any(s in text for s in (short, short.replace("e-0", "e-"), repr(default)))
            if not ok:
                missing.append(f"{name} {action.option_strings[-1]}: {text!r}")
    assert not missing, "\n".join(missing)


def test_outdir_is_a_folder_and_output_one_file_everywhere():
    for name, parser in _parsers(build_parser()):
        for action in parser._actions:
            if "--outdir" in action.option_strings:
                assert action.metavar == "DIR", name
            if "--output" in action.option_strings:
                assert action.option_strings == ["-o", "--output"], name
                assert action.metavar.startswith("FILE"), name


def test_simulate_and_demo_describe_themselves():
    parsers = dict(_parsers(build_parser()))
    assert parsers["repetita simulate"].description
    demo = parsers["repetita demo"].description
    assert "repetita-out/scara" in demo and "repetita-out/redundant" in demo


def test_learn_rc_output_is_for_the_log_only(tmp_path):
    proc = run_cli("learn", "rc", "-o", tmp_path / "out", "--cycles", "1")
    assert_bad_input(proc, "-o/--output applies to --log only (results go to --outdir DIR)")
    assert not (tmp_path / "out").exists()


def test_demos_write_to_separate_default_folders(tmp_path, monkeypatch):
    import repetita.cli.demo as demo

    def fake(kind):
        def run(out):
            (out / "summary.json").write_text(json.dumps({"demo": kind}))
            return 0

        return run

    # The pipelines themselves are tested elsewhere; here only where they write.
    monkeypatch.setattr(demo, "_scara", fake("scara"))
    monkeypatch.setattr(demo, "_redundant", fake("redundant"))
    monkeypatch.setattr(demo, "_payload", fake("payload"))
    monkeypatch.chdir(tmp_path)
    assert main(["demo"]) == 0
    assert main(["demo", "redundant"]) == 0
    assert main(["demo", "payload"]) == 0
    for kind in ("scara", "redundant", "payload"):
        folder = tmp_path / "repetita-out" / kind
        assert json.loads((folder / "summary.json").read_text()) == {"demo": kind}
        manifest = json.loads((folder / "manifest.json").read_text())
        assert manifest["complete"] is True
        assert manifest["command"] == ["repetita", "demo"] + ([kind] * (kind != "scara"))
        # The run's file, and the report page built from the finished folder.
        assert [f["path"] for f in manifest["files"]] == ["report.html", "summary.json"]


@pytest.fixture(scope="module")
def rc_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("rc") / "results"
    old = os.umask(0o022)
    try:
        proc = run_cli("learn", "rc", "--law", "model", "--outdir", out, "--json")
    finally:
        os.umask(old)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout), out


def test_learn_rc_folder_has_a_manifest_of_its_files(rc_folder):
    _, out = rc_folder
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["status"] == 0
    on_disk = sorted(p.name for p in out.iterdir() if p.name != "manifest.json")
    assert sorted(f["path"] for f in manifest["files"]) == on_disk
    for entry in manifest["files"]:
        assert entry["bytes"] == (out / entry["path"]).stat().st_size
        # Files follow the umask (022 here): readable by all, not mkstemp's 0600.
        assert (out / entry["path"]).stat().st_mode & 0o777 == 0o644


def test_learn_rc_recovery_agrees_with_the_demo_setting(rc_folder):
    """The command (6 open-loop cycles asked) and the demo (10) report one figure."""
    from repetita.cycles import seed_cycle
    from repetita.rc.run import run_repetitive

    data, _ = rc_folder
    ol = data["open_loop"]
    demo_like = run_repetitive(seed_cycle(), law="model", open_loop_cycles=10)
    assert ol["cycles_to_recover"] is not None
    assert ol["cycles_to_recover"] == demo_like.cycles_to_recover
    assert ol["predicted_cycles_to_recover"] == demo_like.predicted.cycles_to_recover
    # The run went on past the recovery it reports, so the figure is not cut off.
    assert len(ol["deviation_m"]) > ol["cycles_to_recover"]
    assert max(ol["deviation_m"][ol["cycles_to_recover"]]) <= ol["recover_tol_m"]


def test_learn_rc_says_cycles_not_trials():
    proc = run_cli("learn", "rc", "--law", "seed", "--cycles", "2", "--open-loop-cycles", "1")
    assert proc.returncode == 4, proc.stderr  # two cycles are not a converged run
    text = " ".join(proc.stdout.split())
    assert "2 cycles run" in text and "trial" not in text


def test_interrupted_run_leaves_the_folder_marked_incomplete(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from .helpers import _env

    out = tmp_path / "out"
    # 1000 learning cycles take about 10 s here; the run is stopped within the first.
    proc = subprocess.Popen(
        [sys.executable, "-m", "repetita", "learn", "rc", "--cycles", "1000", "--outdir", out],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    deadline = time.monotonic() + 120
    while not (out / "manifest.json").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # into the learning loop
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is False and manifest["status"] == 130
    assert "learned_input.csv" not in {f["path"] for f in manifest["files"]}
