"""``repetita learn ilc --model`` on a spatial arm (the Panda overlay)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from repetita.learning.paths import circle3d_path
from repetita.models.robot_data import bundled_robot, example_robot_dir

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
    assert r.returncode == 0, r.stderr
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
        (("--example", "circle3d", "--method", "deluca-designed"), "planar arms only"),
    ],
)
def test_spatial_bad_input_is_one_line_and_exit_2(args, needle):
    r = _run("--model", str(bundled_robot("panda.toml")), *args)
    assert r.returncode == 2
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_xyz_path_on_the_planar_arm_is_bad_input():
    r = _run("--example", "circle3d")
    assert r.returncode == 2
    assert "give a t,x,y path" in r.stderr
