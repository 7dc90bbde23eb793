"""``repetita learn ilc`` run as a real command."""

import json
import subprocess
import sys

import numpy as np
import pytest

from repetita.paths import circle_path


def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "repetita", "learn", "ilc", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


def test_json_output_has_the_documented_keys():
    r = _run("--example", "straight", "--trials", "3", "--json")
    # Three trials of the seed's law do not reach 1/10 of trial 1: exit 4, said why.
    assert r.returncode == 4, r.stderr
    out = json.loads(r.stdout)  # exactly one JSON object on stdout
    assert set(out) == {
        "success",
        "message",
        "stopped_at",
        "rms_error_m",
        "rms_tangential_m",
        "rms_normal_m",
        "final_over_initial",
        "window",
        "input",
        "joint_limit_crossing",
    }
    assert out["success"] is False and "above the target 0.1" in out["message"]
    assert out["window"]["max_ratio"] > out["window"]["target_ratio"] == 0.1
    assert out["input"]["unit"] == "Nm" and len(out["input"]["max_abs_input"]) == 3
    assert len(out["rms_error_m"]) == 3
    assert out["final_over_initial"] == pytest.approx(
        out["rms_error_m"][-1] / out["rms_error_m"][0]
    )
    assert "trial" in r.stderr  # the progress bar goes to stderr


def _circle_csv(tmp_path):
    t = np.linspace(0, 1, 41)
    p = circle_path().position(t)
    f = tmp_path / "circle.csv"
    f.write_text("t,x,y\n" + "\n".join(f"{a:.6f},{b:.9f},{c:.9f}" for a, (b, c) in zip(t, p)))
    return f


def test_csv_path_json_is_the_only_stdout(tmp_path):
    # Without --q0 the start comes from IPOPT, which must not print on stdout.
    r = _run("--path", str(_circle_csv(tmp_path)), "--trials", "1", "--json")
    # One trial learns nothing: not a success (exit 4), and the JSON is all of stdout.
    assert r.returncode == 4, r.stderr
    assert len(json.loads(r.stdout)["rms_error_m"]) == 1


def test_csv_path_with_outdir(tmp_path):
    f = _circle_csv(tmp_path)
    out = tmp_path / "out"
    r = _run("--path", str(f), "--trials", "2", "--method", "pd", "--outdir", str(out))
    # Two trials are not converged (exit 4); the folder is written all the same.
    assert r.returncode == 4, r.stderr
    res = json.loads((out / "result.json").read_text())
    assert len(res["rms_error_m"]) == 2 and res["method"] == "pd"
    for stem in ("rms", "paths", "arm_first", "arm_last", "learned_normal", "torques"):
        assert (out / f"{stem}.png").stat().st_size > 0
    assert "RMS error (mm)" in r.stdout  # the rich table, in mm
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["status"] == 4
    # The path CSV is the input, hashed; every written file is listed.
    assert [i["path"] for i in manifest["inputs"]] == [str(f)]
    assert {e["path"] for e in manifest["files"]} == {
        p.name for p in out.iterdir() if p.name != "manifest.json"
    }


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--path", "missing.csv"], "not found"),
        (["--example", "straight", "--q0", "1,2"], "--q0"),
        (["--example", "straight", "--q0", "0,0,0"], "first point"),
        (["--example", "straight", "--trials", "0"], "--trials"),
        (["--example", "nowhere"], "invalid choice"),
        (["--example", "straight", "--path", "x.csv"], "not allowed"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, needle):
    r = _run(*args, cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_bad_csv_column(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("t,x,z\n0,0,0\n")
    r = _run("--path", str(f))
    assert r.returncode == 2 and "column 'y'" in r.stderr and "Traceback" not in r.stderr


def test_good_result_is_not_overwritten_on_bad_input(tmp_path):
    out = tmp_path / "out"
    # Two trials: a complete folder, not converged (exit 4).
    assert _run("--example", "straight", "--trials", "2", "--outdir", str(out)).returncode == 4
    before = (out / "result.json").read_text()
    r = _run("--example", "straight", "--q0", "0,0,0", "--outdir", str(out))
    assert r.returncode == 2
    assert (out / "result.json").read_text() == before
