"""Joint limits read from a robot file, and a task waypoint outside them."""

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
