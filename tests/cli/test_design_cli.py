"""``repetita optimize`` run as a user would: a real subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


def _run(*args, cwd=None):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run(
        [sys.executable, "-m", "repetita", "optimize", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )


@pytest.fixture(scope="module")
def seed_run(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("optimize")
    # A file of the user's where the old default wrote: it must stay untouched.
    (cwd / "cycle.csv").write_text("keep me\n", encoding="utf-8")
    proc = _run("--json", cwd=cwd)
    return proc, cwd / "repetita-out" / "optimize"


def test_default_task_json_and_files(seed_run):
    proc, out = seed_run
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)  # exactly one JSON object on stdout
    for key in ("spectral_radius", "eps_x", "max_abs_input", "parametrization", "elapsed_s"):
        assert key in summary
    assert summary["parametrization"] == "joint"
    assert summary["spectral_radius"] <= 0.62  # target of the issue (seed 000: 0.70)
    assert max(summary["max_abs_input"]) <= 5.0
    assert summary["eps_x"] > 0
    names = (
        "cycle.csv",
        "cycle.json",
        "cycle.task.toml",
        "cycle.joints.png",
        "cycle.workspace.png",
        "cycle.multipliers.png",
        "cycle.input.png",
        "cycle.animation.html",
        "report.html",
    )
    for name in names:
        assert (out / name).stat().st_size > 0, name
    header = [ln for ln in (out / "cycle.csv").read_text().splitlines() if not ln.startswith("#")]
    assert header[0] == "t,q1,q2,qd1,qd2,qdd1,qdd2,u1,u2"
    # The period is the task's 0.2 + 1.4 + 0.2 + 1.4, written as the user would.
    assert (out / "cycle.csv").read_text().splitlines()[0] == "# period = 3.2"
    # The progress display goes to stderr, not stdout, and names what was written where.
    assert "iter" in proc.stderr
    assert "repetita-out/optimize/" in proc.stderr
    assert (out.parent.parent / "cycle.csv").read_text(encoding="utf-8") == "keep me\n"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["status"] == 0
    assert sorted(f["path"] for f in manifest["files"]) == sorted(names)


def test_output_is_one_file(tmp_path):
    proc = _run("-o", tmp_path / "only.csv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["only.csv"]
    assert "wrote the cycle to" in proc.stderr


def test_written_cycle_is_accepted_by_floquet(seed_run):
    proc, out = seed_run
    flo = subprocess.run(
        [sys.executable, "-m", "repetita", "floquet", str(out / "cycle.csv"), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert flo.returncode == 0, flo.stderr
    rho = json.loads(flo.stdout)["spectral_radius"]
    # Same cycle, same Floquet routine, read back from the CSV's 1 ms samples.
    assert rho == pytest.approx(json.loads(proc.stdout)["spectral_radius"], abs=1e-4)


def _task(tmp_path, text):
    path = tmp_path / "task.toml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD = """
model = "scara"
input_bound = 5.0
[[waypoints]]
q = [0.4, 0.1]
dwell = 0.2
move = 1.4
[[waypoints]]
q = [-0.2, -1.2]
dwell = 0.2
move = 1.4
"""


@pytest.mark.parametrize(
    ("text", "extra", "message"),
    [
        (GOOD + "speed = 3\n", (), "unknown key 'speed'"),
        (GOOD.replace("q = [0.4, 0.1]", 'xy = [3.0, 0.0]\nelbow = "positive"'), (), "out of reach"),
        (GOOD.replace('"scara"', '"nosuch"'), (), "unknown model 'nosuch'"),
        (GOOD.replace("input_bound = 5.0", "input_bound = 0.01"), (), "holding it needs"),
        (GOOD, ("--objective", "robust"), "needs an [uncertainty]"),
        (GOOD, ("--starts", "0"), "--starts: 0 is below the smallest accepted 1"),
        (GOOD, ("-o", "cycle.txt"), "must end in .csv"),
        (GOOD + "[design]\nobjective = 'fast'\n", (), "objective must be one of"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_overwritten(tmp_path, text, extra, message):
    good = tmp_path / "cycle.csv"
    good.write_text("keep me\n", encoding="utf-8")
    args = [_task(tmp_path, text), *extra]
    if "-o" not in extra:
        args += ["-o", good]
    proc = _run(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    assert good.read_text(encoding="utf-8") == "keep me\n"


def test_missing_task_file(tmp_path):
    proc = _run(tmp_path / "absent.toml", cwd=tmp_path)
    assert proc.returncode == 2
    assert "file not found" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("bound", [0.2, 0.35])
def test_an_input_bound_the_moves_cannot_meet_is_one_line_exit_2(tmp_path, bound):
    """Holding the waypoints needs 0.183 V, so the task passes the first check; the moves
    need about 5 V, which no tightening of the NLP's bound can reach (it used to go
    negative and CasADi refused the ill-posed problem with a traceback)."""
    good = tmp_path / "cycle.csv"
    good.write_text("keep me\n", encoding="utf-8")
    task = _task(tmp_path, GOOD.replace("input_bound = 5.0", f"input_bound = {bound}"))
    proc = _run(task, "-o", good, "--no-plots", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "CasADi" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and f"input_bound {bound:g}: the moves cannot be made" in errors[0]
    assert good.read_text(encoding="utf-8") == "keep me\n"
