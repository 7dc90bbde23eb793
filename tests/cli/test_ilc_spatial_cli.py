"""``repetita learn ilc --model`` on a spatial arm (the Panda overlay)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from repetita.models.robot_data import bundled_robot, example_robot_dir
from repetita.paths import circle3d_path

needs_panda = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)


def _run(*args):
    return subprocess.run(
        [sys.executable, "-m", "repetita", "learn", "ilc", *args],
        capture_output=True,
        text=True,
        timeout=180,
    )


@needs_panda
def test_panda_tracks_a_xyz_csv(tmp_path):
    t = np.linspace(0.0, 2.0, 81)
    f = tmp_path / "circle3d.csv"
    p = circle3d_path().position(t)
    f.write_text(
        "t,x,y,z\n" + "\n".join(f"{a:.6f},{b:.9f},{c:.9f},{d:.9f}" for a, (b, c, d) in zip(t, p))
    )
    r = _run(
        "--model", str(bundled_robot("panda.toml")), "--path", str(f), "--trials", "2", "--json"
    )
    assert r.returncode == 4, r.stderr  # two trials do not reach 1/10 of trial 1
    out = json.loads(r.stdout)
    assert len(out["rms_binormal_m"]) == 2
    # Trial 1 without feedforward is centimetres off; the seed's law improves on it.
    assert out["rms_error_m"][1] < out["rms_error_m"][0]


@needs_panda
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--example", "straight"), "give a t,x,y,z path"),
        (("--example", "circle3d", "--q0", "0,0,0"), "expected 7"),
    ],
)
def test_spatial_bad_input_is_one_line_and_exit_2(args, needle):
    r = _run("--model", str(bundled_robot("panda.toml")), *args)
    assert r.returncode == 2
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1


@needs_panda
def test_panda_learns_with_designed_filters_from_the_command_line():
    # deluca-designed on the spatial arm: α̂ per tangential, normal and binormal
    # direction from the 3×3 loop; the table reports condition (10) on it. Measured
    # over 3 trials: 0.373 and 0.109 of trial 1 (docs/ilc.md).
    r = _run(
        "--model", str(bundled_robot("panda.toml")), "--example", "circle3d",
        "--method", "deluca-designed", "--trials", "3",
    )  # fmt: skip
    # Trials 2–3 at 0.373 and 0.109 of trial 1: above the default 0.1, exit 4.
    assert r.returncode == 4, r.stderr
    text = " ".join(r.stdout.split())  # rich wraps the lines at the terminal width
    assert "(binormal)" in text and "condition (10) holds" in text
    r = _run(
        "--model", str(bundled_robot("panda.toml")), "--example", "circle3d",
        "--method", "deluca-designed", "--trials", "3", "--json",
    )  # fmt: skip
    rms = json.loads(r.stdout)["rms_error_m"]
    assert rms[2] < 0.2 * rms[0]


@needs_panda
def test_panda_plant_file_changes_the_simulated_arm(tmp_path):
    # tests/data/panda_ilc_plant.toml: masses, inertias, springs and dampers off on
    # every joint. The simulated Panda is that arm (trial 1 differs from the model's:
    # measured 41.22 against 41.39 mm), the designed filters still learn on it
    # (measured 0.358 and 0.089 of trial 1 at trials 2 and 3), and the manifest
    # names the plant file.
    plant = DATA / "panda_ilc_plant.toml"
    base = ("--model", str(bundled_robot("panda.toml")), "--example", "circle3d")
    r = _run(*base, "--trials", "1", "--json")
    nominal = json.loads(r.stdout)["rms_error_m"][0]
    out = tmp_path / "out"
    r = _run(*base, "--plant", str(plant), "--method", "deluca-designed", "--trials", "3",
             "--outdir", str(out))  # fmt: skip
    # Trials 2–3 at 0.358 and 0.089 of trial 1: above the default 0.1, exit 4.
    assert r.returncode == 4, r.stderr
    res = json.loads((out / "result.json").read_text())
    rms = res["rms_error_m"]
    assert abs(rms[0] - nominal) > 1e-5 and rms[2] < 0.2 * rms[0]
    assert res["plant"] == str(plant)
    manifest = json.loads((out / "manifest.json").read_text())
    assert any(Path(i["path"]).name == plant.name for i in manifest["inputs"])


@needs_panda
@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("mass_scale = [1.1, 0.9, 1.1]", "plant.toml: mass_scale needs 7 values"),
        (
            'extra_stiffness = ["a", 0, 0, 0, 0, 0, 0]',
            "extra_stiffness: expected an array of numbers",
        ),
        ("damping_scale = [true, 1, 1, 1, 1, 1, 1]", "damping_scale: expected an array of numbers"),
    ],
)
def test_panda_plant_file_with_a_bad_list_is_one_line_and_exit_2(tmp_path, line, message):
    bad = tmp_path / "plant.toml"
    bad.write_text(line + "\n")
    r = _run("--model", str(bundled_robot("panda.toml")), "--example", "circle3d",
             "--plant", str(bad))  # fmt: skip
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr


def test_xyz_path_on_the_planar_arm_is_bad_input():
    r = _run("--example", "circle3d")
    assert r.returncode == 2
    assert "give a t,x,y path" in r.stderr


DATA = Path(__file__).resolve().parent.parent / "data"
#: The turntable arm's start posture of tests/invariants/test_ilc_singularity.py.
TURNTABLE_Q0 = "0,-1.5707963267948966,1.5707963267948966,1.5707963267948966"


def test_the_fold_csv_is_the_documented_circle():
    # The CSV of docs/ilc.md's command is circle3d_path's circle sampled at the
    # trial's 25 ms (rounded to 1e-9 m: 9 decimals in the file).
    from repetita.paths import csv_path

    tilt = np.radians(30.0)
    exact = circle3d_path(
        center=(0, 0, 0), radius=0.5, normal=(0, np.sin(tilt), np.cos(tilt)), duration=4.0,
        start_angle=0.0,
    )  # fmt: skip
    t = np.linspace(0.0, 4.0, 161)
    path = csv_path(DATA / "turntable3r_fold.csv")
    assert path.duration == 4.0
    assert np.max(np.abs(path.position(t) - exact.position(t))) < 1e-9


@pytest.mark.skipif(
    importlib.util.find_spec("pinocchio") is None, reason="reading MJCF needs Pinocchio"
)
@pytest.mark.parametrize("avoidance", ["off", "on"])
def test_turntable_arm_fold_from_the_command_line(tmp_path, avoidance):
    # The command of docs/ilc.md (task frame, through the CSV's spline); the figures
    # are those of the library run on the exact circle in
    # tests/invariants/test_ilc_singularity.py, with the same thresholds: without
    # avoidance H falls below h0/50 (measured 0.00174 m³), with K_S = 20/H it stays
    # above 0.3 h0 (0.0940) and the joints below twice the path's π²/T (2.69 rad/s).
    r = _run(
        "--model", str(DATA / "turntable3r.xml"), "--path", str(DATA / "turntable3r_fold.csv"),
        "--q0", TURNTABLE_Q0, "--trials", "20",
        "--avoidance", avoidance, "--outdir", str(tmp_path / "out"),
        # The gain applies with avoidance on only (it is refused otherwise).
        *(["--avoidance-gain", "20"] if avoidance == "on" else []),
    )  # fmt: skip
    # Without avoidance the law learns while the arm folds, but over trials 11-20 the
    # error stays above the 0.1 target reduction (0.19 of trial 1's): not converged,
    # exit 4, the result written all the same. With avoidance it converges.
    assert r.returncode == (4 if avoidance == "off" else 0), r.stderr
    res = json.loads((tmp_path / "out" / "result.json").read_text())
    assert res["success"] is (avoidance == "on")
    h, w = res["min_manipulability_per_trial"], res["peak_joint_speed_rad_s"]
    assert len(h) == len(w) == 20
    h0 = 0.2165  # H at the start posture, m³ (tests/invariants/test_ilc_singularity.py)
    if avoidance == "off":
        assert min(h) < h0 / 50
    else:
        assert min(h) > 0.3 * h0 and max(w) < 2 * np.pi**2 / 4.0
    assert res["rms_error_m"][-1] < 0.2 * res["rms_error_m"][0]  # learned in both


#: Lower limit put on the turntable arm's pitch2 for the joint-limit tests, rad. From
#: TURNTABLE_Q0 on the fold circle (the seed's law, default gains) pitch2 reaches
#: -0.2407 rad in trial 1 and -0.2994 rad in trial 2 (first below -0.27 at sample 157,
#: t = 3.925 s, measured): the limit lets trial 1 through and stops trial 2.
PITCH2_LOWER = -0.27


def _limited_turntable(tmp_path, lower: float) -> Path:
    """tests/data/turntable3r.xml with pitch2 limited to [lower, 2] rad."""
    xml = (DATA / "turntable3r.xml").read_text()
    joint = '<joint name="pitch2" type="hinge" axis="0 -1 0"/>'
    assert xml.count(joint) == 1
    limited = f'<joint name="pitch2" type="hinge" axis="0 -1 0" range="{lower} 2.0"/>'
    out = tmp_path / "turntable3r_limited.xml"
    out.write_text(xml.replace(joint, limited))
    return out


def _run_limited(tmp_path, lower: float, *args):
    """``learn ilc --json`` on the fold circle of the turntable arm with pitch2 limited."""
    return _run(
        "--model", str(_limited_turntable(tmp_path, lower)),
        "--path", str(DATA / "turntable3r_fold.csv"), "--q0", TURNTABLE_Q0, "--json", *args,
    )  # fmt: skip


@pytest.mark.skipif(
    importlib.util.find_spec("pinocchio") is None, reason="reading MJCF needs Pinocchio"
)
@pytest.mark.parametrize("soft", [False, True])
def test_a_learning_transient_across_a_joint_limit_stops_the_run(tmp_path, soft):
    r = _run_limited(
        tmp_path, PITCH2_LOWER, "--trials", "3", *(["--soft-joint-limits"] if soft else [])
    )
    # Three trials are far from the 0.1 target, so a soft run exits 4 as well; what
    # tells the two apart is where the run stopped.
    assert r.returncode == 4, r.stderr
    out = json.loads(r.stdout)
    hit = out["joint_limit_crossing"]
    assert hit["joint"] == "pitch2" and hit["kind"] == "position" and hit["limit"] == PITCH2_LOWER
    assert hit["value"] < PITCH2_LOWER and hit["sample"] > 0
    assert "trial 2: joint 'pitch2' position" in out["message"]
    if soft:
        assert out["stopped_at"] is None and len(out["rms_error_m"]) == 3
        assert "joint limits soft" in out["message"]
    else:
        # Trial 2 is not kept: nothing past the crossing is reported as valid.
        assert out["stopped_at"] == 2 and len(out["rms_error_m"]) == 1
        assert out["success"] is False and "stopped there" in out["message"]


@pytest.mark.skipif(
    importlib.util.find_spec("pinocchio") is None, reason="reading MJCF needs Pinocchio"
)
def test_a_crossing_in_trial_one_stops_with_one_line_and_exit_4(tmp_path):
    # -0.2 rad is above trial 1's -0.2407 (PITCH2_LOWER's comment): no trial is valid,
    # so there is no result to print, only the crossing.
    r = _run_limited(tmp_path, -0.2, "--trials", "2")
    assert r.returncode == 4 and r.stdout == ""
    last = r.stderr.strip().splitlines()[-1]
    assert "diverged: trial 1: joint 'pitch2' position" in last
    assert "crosses its limit -0.2 rad" in last
