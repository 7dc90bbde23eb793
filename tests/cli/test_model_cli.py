"""``repetita model`` and robot files through ``--model``, including every bad input."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.cli.helpers import assert_bad_input, run_cli, run_json

pytest.importorskip("pinocchio")

DATA = Path(__file__).resolve().parent.parent / "data"
ROBOTS = Path(__file__).resolve().parents[2] / "src" / "repetita" / "data" / "robots"


def test_model_prints_joints_and_check_of_a_urdf_overlay():
    out = run_json("model", ROBOTS / "scara.toml", "--json")
    assert out["kind"] == "chain" and out["n"] == 2 and out["tip"] == "tip"
    assert [j["name"] for j in out["joints"]] == ["joint1", "joint2"]
    assert [j["mass_kg"] for j in out["joints"]] == [0.809, 1.599]
    assert out["input_kind"] == "voltage"
    assert out["check"]["success"] is True
    table = run_cli("model", ROBOTS / "deluca3r.xml", "--no-check")
    assert table.returncode == 0, table.stderr
    # The table's heading wraps at the terminal width, which depends on the path.
    words = " ".join(table.stdout.split())
    assert "joint3" in words and "3 joints" in words


def test_model_shows_the_joint_limits_of_the_file():
    from repetita.models.robot_data import example_robot_dir

    if example_robot_dir() is None:
        pytest.skip("example-robot-data is not installed")
    out = run_json("model", ROBOTS / "panda.toml", "--no-check", "--json")
    j4 = out["joints"][3]
    # The URDF's <limit lower="-3.0718" upper="-0.0698" velocity="2.175"/> of panda_joint4.
    assert (j4["lower"], j4["upper"], j4["velocity_limit"]) == (-3.0718, -0.0698, 2.175)
    table = run_cli("model", ROBOTS / "panda.toml", "--no-check")
    assert table.returncode == 0, table.stderr
    words = " ".join(table.stdout.split())
    assert "joint limits from the file" in words and "-3.072 rad" in words
    # The planar presets have none: no limits table.
    assert "joint limits" not in run_cli("model", "scara", "--no-check").stdout


def test_model_of_a_mjcf_with_a_slide_and_a_site(tmp_path):
    overlay = tmp_path / "arm.toml"
    overlay.write_text(
        f'mjcf = "{DATA / "spatial4.xml"}"\ntip = "tool"\n[joints.hinge_y]\nactuated = false\n'
    )
    out = run_json("model", overlay, "--json")
    kinds = [j["kind"] for j in out["joints"]]
    assert kinds == ["revolute", "prismatic", "revolute", "revolute"]
    assert [j["actuated"] for j in out["joints"]] == [True, True, True, False]
    assert out["inputs"] == 3
    # The jointless body b2_cap (0.5 kg) is merged into the slide's body (1.3 kg).
    assert out["joints"][1]["mass_kg"] == pytest.approx(1.8, rel=1e-12)
    assert out["gravity_m_s2"] == [1.2, -0.7, -9.5]
    assert out["check"]["success"] is True


def test_floquet_of_the_seed_cycle_with_the_urdf_scara(tmp_path, seed_cycle):
    """The SCARA read from URDF + overlay gives the preset's multipliers."""
    from repetita.floquet import floquet
    from repetita.formats import write_cycle_csv

    write_cycle_csv(tmp_path / "full.csv", seed_cycle)
    expected = floquet(seed_cycle).spectral_radius
    out = run_json("floquet", tmp_path / "full.csv", "--model", ROBOTS / "scara.toml", "--json")
    # Same dynamics to round-off (tests/invariants/test_engines.py); the
    # analysis integrates them the same way, so ρ agrees far below 1e-9.
    assert out["spectral_radius"] == pytest.approx(expected, rel=1e-9)


def _overlay(tmp_path, text):
    path = tmp_path / "overlay.toml"
    path.write_text(text)
    return path


def test_bad_robot_inputs(tmp_path):
    assert_bad_input(run_cli("model", DATA / "branched.urdf"), "name the tip")
    branched = _overlay(tmp_path, f'urdf = "{DATA / "branched.urdf"}"\ntip = "l2"\n')
    assert_bad_input(run_cli("model", branched), "not a serial chain to tip 'l2'")
    unknown_tip = _overlay(tmp_path, f'urdf = "{ROBOTS / "scara.urdf"}"\ntip = "hand"\n')
    assert_bad_input(run_cli("model", unknown_tip), "unknown tip 'hand'")
    no_mass = run_cli("model", DATA / "no_inertial.urdf")
    assert_bad_input(no_mass, "joint 'j2' moves no mass")
    extra_joint = _overlay(
        tmp_path, f'urdf = "{ROBOTS / "scara.urdf"}"\n[joints.elbow]\nstiffness = 1.0\n'
    )
    assert_bad_input(run_cli("model", extra_joint), "no joint 'elbow'")
    assert_bad_input(run_cli("model", DATA / "mesh.stl"), "a mesh file")
    assert_bad_input(run_cli("model", DATA / "not_a_robot.xml"), "not a valid MJCF")
    text = tmp_path / "arm.txt"
    text.write_text("robot\n")
    assert_bad_input(run_cli("model", text), "not a URDF (.urdf) or MJCF (.xml) file")
    both = _overlay(tmp_path, 'urdf = "a.urdf"\nmjcf = "b.xml"\n')
    assert_bad_input(run_cli("model", both), "exactly one of 'urdf' or 'mjcf'")
    missing = _overlay(tmp_path, 'urdf = "nowhere.urdf"\n')
    assert_bad_input(run_cli("model", missing), "file not found")
    # A robot file that is not there is named as such, not as an unknown preset.
    assert_bad_input(run_cli("model", tmp_path / "gone.urdf"), "gone.urdf: file not found")
    bad_key = _overlay(tmp_path, f'urdf = "{ROBOTS / "scara.urdf"}"\n[joints.joint1]\nspring = 1\n')
    assert_bad_input(run_cli("model", bad_key), "unknown key 'spring'")


def test_cycle_csv_with_the_wrong_joint_count(tmp_path):
    csv = tmp_path / "three.csv"
    rows = ["# period = 1.0", "t,q1,q2,q3"] + [f"{k / 10:g},0,0,0" for k in range(10)]
    csv.write_text("\n".join(rows) + "\n")
    proc = run_cli("floquet", csv, "--model", ROBOTS / "scara.toml")
    assert_bad_input(proc, "column 'q3'")


def test_robustness_of_a_spatial_chain_cycle(tmp_path, seed_cycle):
    """A cycle CSV of a 4-joint MJCF arm, certified through --model with an overlay."""
    import numpy as np

    from repetita.cycles import rest_to_rest
    from repetita.formats import write_cycle_csv
    from repetita.models import load_arm

    overlay = tmp_path / "arm.toml"
    lines = [f'mjcf = "{DATA / "spatial4.xml"}"', 'tip = "tool"', "gravity = [0.0, 0.0, 0.0]"]
    for name, k, d in [("hinge_skew", 20, 2), ("slide", 200, 10), ("hinge_x", 5, 0.3)]:
        lines += [f"[joints.{name}]", f"stiffness = {k}", f"damping = {d}"]
    lines += ["[joints.hinge_y]", "stiffness = 2.0", "damping = 0.1"]
    overlay.write_text("\n".join(lines) + "\n")
    arm = load_arm(overlay)
    cycle = rest_to_rest(arm, [np.zeros(4), [0.5, 0.05, -0.4, 0.6]], dwell=0.1, move=0.5)
    write_cycle_csv(tmp_path / "cycle.csv", cycle)
    out = run_json(
        "robustness",
        tmp_path / "cycle.csv",
        "--model",
        overlay,
        "--stiffness",
        "2=20",
        "--damping",
        "4=0.05",
        "--method",
        "paper",
        "--random",
        "4",
        "--json",
    )
    assert out["sound"] is True and out["eps_x"] > 0
    assert 0 < out["spectral_radius"] < 1
    assert [p["name"] for p in out["parameters"]] == ["stiffness[2]", "damping[4]"]
