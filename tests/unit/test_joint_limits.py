"""Joint limits read from a robot file, task waypoints outside them, and ``xyz`` waypoints."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from tests.cli.helpers import assert_bad_input, run_cli

from repetita.models import load_params
from repetita.models.robot_data import bundled_robot, example_robot, example_robot_dir

needs_panda = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)


@needs_panda
def test_panda_limits_are_the_urdf_limits():
    """Position and velocity limits against the URDF's own <limit> elements."""
    pytest.importorskip("pinocchio")
    params = load_params(bundled_robot("panda.toml"))
    root = ET.parse(example_robot("panda")).getroot()
    limit = {j.get("name"): j.find("limit") for j in root.iter("joint")}
    S, lower, upper, velocity = params.limits()
    assert np.array_equal(S, np.eye(7))
    for k, name in enumerate(params.joint_names):
        el = limit[name]
        # The file's decimals, parsed twice: equal to the last bit.
        assert lower[k] == float(el.get("lower"))
        assert upper[k] == float(el.get("upper"))
        assert velocity[k] == float(el.get("velocity"))


def test_presets_and_files_without_limits_have_none():
    pytest.importorskip("pinocchio")
    params = load_params(bundled_robot("deluca3r.urdf"))
    _, lower, upper, velocity = params.limits()
    assert np.all(np.isinf(lower)) and np.all(np.isinf(upper)) and np.all(np.isinf(velocity))


@needs_panda
def test_a_waypoint_outside_the_joint_limits_is_bad_input(tmp_path):
    task = tmp_path / "task.toml"
    task.write_text(
        f'model = "{bundled_robot("panda.toml")}"\n'
        "input_bound = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]\n"
        "[[waypoints]]\nname = 'pick'\nq = [0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785]\n"
        "dwell = 0.3\nmove = 0.9\n"
        # Joint 4 of the Panda lives in [-3.0718, -0.0698] rad.
        "[[waypoints]]\nname = 'place'\nq = [0.6, 0.0, 0.2, 0.5, -0.3, 1.4, 1.185]\n"
        "dwell = 0.3\nmove = 0.9\n"
    )
    out = tmp_path / "out"
    proc = run_cli("optimize", task, "--outdir", out, "--no-plots")
    assert_bad_input(proc, "waypoint 'place': panda_joint4 = 0.5 is outside its limits")
    assert not out.exists()


HOME = [0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785]


def _panda_task(tmp_path, pick: str, place: str):
    task = tmp_path / "task.toml"
    task.write_text(
        f'model = "{bundled_robot("panda.toml")}"\n'
        "input_bound = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]\n"
        f"[[waypoints]]\nname = 'pick'\n{pick}\ndwell = 0.3\nmove = 0.9\n"
        f"[[waypoints]]\nname = 'place'\n{place}\ndwell = 0.3\nmove = 0.9\n"
    )
    return task


@needs_panda
def test_xyz_waypoints_are_solved_within_the_limits_near_the_reference(tmp_path):
    pytest.importorskip("pinocchio")
    from repetita.design.task import load_task
    from repetita.models import Arm

    arm = Arm(load_params(bundled_robot("panda.toml")))
    home_tip = [float(v) for v in arm.end_effector(np.array(HOME))]
    task = load_task(
        _panda_task(
            tmp_path,
            f"xyz = {home_tip}\nnear = {HOME}",
            "xyz = [0.45, 0.25, 0.35]",
        )
    )
    # The home posture is the unique posture nearest itself with its own tip
    # (IPOPT to 1e-12; 1e-6 rad after the solve, as tests/unit/test_ik.py).
    assert np.max(np.abs(task.q[0] - HOME)) < 1e-6
    # The place point, solved from the pick posture, is reached within the limits.
    assert np.linalg.norm(task.arm.end_effector(task.q[1]) - [0.45, 0.25, 0.35]) < 1e-9
    _, lower, upper, _ = task.params.limits()
    assert np.all(task.q[1] >= lower - 1e-9) and np.all(task.q[1] <= upper + 1e-9)


@needs_panda
@pytest.mark.parametrize(
    ("pick", "message"),
    [
        ("xyz = [2.0, 0.0, 0.3]", "point (2.0, 0.0, 0.3) is out of reach of 'panda'"),
        ("xy = [0.4, 0.1]\nelbow = 'positive'", "'xy' is for planar 2-link models"),
        (f"q = {HOME}\nnear = {HOME}", "'near' only applies to Cartesian 'xyz' waypoints"),
        ("xyz = [0.4, 0.1]", "waypoints[1].xyz"),
    ],
)
def test_bad_cartesian_waypoints_of_a_chain_are_bad_input(tmp_path, pick, message):
    task = _panda_task(tmp_path, pick, "xyz = [0.45, 0.25, 0.35]")
    proc = run_cli("optimize", task, "--outdir", tmp_path / "out", "--no-plots")
    assert_bad_input(proc, message)


@needs_panda
def test_limit_fraction_narrows_the_file_limits_the_design_keeps_to(tmp_path):
    """``[design] limit_fraction``: speeds scaled, ranges narrowed about their middle."""
    pytest.importorskip("pinocchio")
    from repetita.design.task import load_task

    task_file = _panda_task(tmp_path, f"q = {HOME}", "q = [0.6, 0.0, 0.2, -1.7, -0.3, 1.4, 1.185]")
    full = load_task(task_file)
    task_file.write_text(task_file.read_text() + "[design]\nlimit_fraction = 0.8\n")
    narrow = load_task(task_file)
    _, lo, hi, v = full.design_limits()
    _, lo8, hi8, v8 = narrow.design_limits()
    # Exact arithmetic on the file's numbers: 0.8 of each speed, and each range keeps its
    # middle with 0.8 of its width (rounding of the subtraction only, 1e-12 rad).
    assert np.array_equal(v8, 0.8 * v)
    np.testing.assert_allclose(hi8 - lo8, 0.8 * (hi - lo), rtol=0, atol=1e-12)
    np.testing.assert_allclose(hi8 + lo8, hi + lo, rtol=0, atol=1e-12)
    assert narrow.to_mapping()["design"]["limit_fraction"] == 0.8
    assert "limit_fraction" not in full.to_mapping()["design"]


@needs_panda
@pytest.mark.parametrize("value", ["0", "1.5", "-0.1", "true", "'0.9'"])
def test_a_limit_fraction_outside_0_1_is_bad_input(tmp_path, value):
    task = _panda_task(tmp_path, f"q = {HOME}", "q = [0.6, 0.0, 0.2, -1.7, -0.3, 1.4, 1.185]")
    task.write_text(task.read_text() + f"[design]\nlimit_fraction = {value}\n")
    proc = run_cli("optimize", task, "--outdir", tmp_path / "out", "--no-plots")
    assert_bad_input(proc, "limit_fraction must be a number in (0, 1]")


@needs_panda
def test_a_waypoint_outside_the_narrowed_limits_is_bad_input_and_says_why(tmp_path):
    # Joint 4 of the Panda lives in [-3.0718, -0.0698] rad; 0.5 of that range about its
    # middle (-1.5708) is [-2.3213, -0.8203]: the home posture's -2.0 is inside, the
    # place's -0.5 is not.
    task = _panda_task(tmp_path, f"q = {HOME}", "q = [0.6, 0.0, 0.2, -0.5, -0.3, 1.4, 1.185]")
    task.write_text(task.read_text() + "[design]\nlimit_fraction = 0.5\n")
    out = tmp_path / "out"
    proc = run_cli("optimize", task, "--outdir", out, "--no-plots")
    assert_bad_input(proc, "panda_joint4 = -0.5 is outside its limits")
    assert "(limit_fraction 0.5 of the file's)" in proc.stderr
    assert not out.exists()
