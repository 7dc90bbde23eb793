"""The remaining classes of issue 23, each tried on the real command.

A folder where a file belongs, a path that does not move, the gain rule's
settings out of range, a locked joint no posture has, a MuJoCo simulation that
goes unstable, and warning text of an overflowed analysis.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.cli.helpers import assert_bad_input, run_cli

DATA = Path(__file__).parents[1] / "data"


@pytest.mark.parametrize(
    ("args", "folder"),
    [
        (["model", "{d}/arm.urdf"], "arm.urdf"),
        (["model", "{d}/arm.xml"], "arm.xml"),
        (["model", "{d}/arm.toml"], "arm.toml"),
        (["floquet", "{d}/c.csv"], "c.csv"),
        (["floquet", "--system", "{d}/s.npz"], "s.npz"),
        (["learn", "ilc", "--example", "straight", "--model", "{d}/arm.urdf"], "arm.urdf"),
        (["learn", "ilc", "--path", "{d}/c.csv"], "c.csv"),
        (["learn", "ilc", "--example", "straight", "--plant", "{d}/arm.toml"], "arm.toml"),
        (["optimize", "{d}/arm.toml", "-o", "{d}/x.csv"], "arm.toml"),
    ],
)
def test_a_folder_where_a_file_belongs_is_named_a_folder(tmp_path, args, folder):
    # Before: "arm.urdf: no such file" for a folder that is there.
    (tmp_path / folder).mkdir()
    proc = run_cli(*(a.format(d=tmp_path) for a in args))
    assert_bad_input(proc, f"{folder}: is a folder, not a file")


def test_a_file_where_the_log_folder_belongs_is_named_a_file(tmp_path):
    # Before: "log folder not found" of a file that is there.
    log = tmp_path / "log.csv"
    log.write_text("t,x\n")
    proc = run_cli("learn", "ilc", "--example", "straight", "--log", log, "-o", tmp_path / "n.csv")
    assert_bad_input(proc, "log.csv: is a file, not a log folder")


@pytest.mark.parametrize("columns", ["t,x,y", "t,x,y,z"])
def test_a_path_that_does_not_move_is_refused(tmp_path, columns):
    # Before: a planar run judged round-off (1e-13 mm) "not converged", exit 4;
    # a spatial one printed numpy's RuntimeWarning and learned NaN.
    point = [0.5, 0.3, 0.4][: len(columns.split(",")) - 1]
    rows = "".join(f"{t:g}," + ",".join(map(str, point)) + "\n" for t in np.linspace(0, 1, 21))
    path = tmp_path / "still.csv"
    path.write_text(columns + "\n" + rows)
    model = [] if columns == "t,x,y" else ["--model", DATA / "spatial4.xml"]
    proc = run_cli("learn", "ilc", "--path", path, *model)
    assert_bad_input(proc, "still.csv: the path does not move")


@pytest.mark.parametrize("option", ["--bandwidth", "--damping-ratio"])
@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("nan", "must be finite"),
        ("inf", "must be finite"),
        ("-inf", "must be finite"),
        ("-1", "must be positive"),
        ("0", "must be positive"),
        ("1e100", "is over the limit"),
    ],
)
def test_a_gain_rule_setting_out_of_range_is_refused_naming_the_option(option, value, fragment):
    # Before: 1e308 was blamed on "joint dampings"; 1e100 printed a 47-digit number.
    proc = run_cli("learn", "ilc", "--example", "straight", "--gains", "arm", f"{option}={value}")
    assert_bad_input(proc, f"error: {option} ")
    assert fragment in proc.stderr


def test_a_plant_files_gain_rule_setting_past_its_limit_is_refused(tmp_path):
    plant = tmp_path / "plant.toml"
    plant.write_text('gains = "arm"\ndamping_ratio = 1e300\n')
    proc = run_cli("learn", "ilc", "--example", "straight", "--plant", plant)
    assert_bad_input(proc, "damping_ratio 1e+300 is over the limit of 100")


def test_a_basin_plot_of_a_bad_format_names_its_own_option(tmp_path, seed_cycle):
    from repetita.formats import write_cycle_csv

    cycle = write_cycle_csv(tmp_path / "c.csv", seed_cycle)
    proc = run_cli("floquet", cycle, "--basin", "--basin-plot", tmp_path / "b.txt")
    assert_bad_input(proc, "--basin-plot ")


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        ("lock_off_path = 1e300\n", "joint 'right' locked at 1e+300 rad"),
        ("lock_off_path = -7.0\n", "joint 'right' locked at -7 rad"),
        ("lock_off_path = 0.0\n[joints.left]\nlock = 1e9\n", "joint 'left' locked at 1e+09 rad"),
    ],
)
def test_a_locked_joint_beyond_a_turn_is_refused(tmp_path, extra, fragment):
    pytest.importorskip("pinocchio")
    overlay = tmp_path / "arm.toml"
    overlay.write_text(f'urdf = "{DATA / "branched.urdf"}"\ntip = "l2"\n{extra}')
    assert_bad_input(run_cli("model", overlay, "--no-check"), fragment)


def test_a_lock_within_a_turn_is_kept(tmp_path):
    pytest.importorskip("pinocchio")
    overlay = tmp_path / "arm.toml"
    overlay.write_text(f'urdf = "{DATA / "branched.urdf"}"\ntip = "l2"\nlock_off_path = -1.0\n')
    proc = run_cli("model", overlay, "--no-check")
    assert proc.returncode == 0, proc.stderr
    assert "right = -1" in proc.stdout


def test_an_unstable_mujoco_trial_is_a_blow_up_with_no_log_file_or_warning(tmp_path):
    # Before: MuJoCo printed "WARNING: Nan, Inf or huge value in QACC", wrote
    # MUJOCO_LOG.TXT into the current folder, restarted from rest and the run
    # reported 1.22e+03 mm as a trial's error.
    pytest.importorskip("mujoco")
    plant = tmp_path / "plant.toml"
    plant.write_text('engine = "mujoco"\nintegrator = "RK4"\nextra_stiffness = [1e9, 1e9, 1e9]\n')
    proc = run_cli(
        "learn", "ilc", "--example", "straight", "--plant", plant, "--trials", "2", cwd=tmp_path
    )
    assert proc.returncode == 4, proc.stderr
    assert "WARNING" not in proc.stderr + proc.stdout
    assert "the simulation blew up" in " ".join(proc.stdout.split())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plant.toml"]


def test_an_overflowed_system_plots_without_warning_text(tmp_path):
    system = tmp_path / "big.npz"
    np.savez(system, A=np.full((2, 2, 2), 1e3), t=np.array([0.0, 5.0]), period=np.array(10.0))
    proc = run_cli("floquet", "--system", system, "--plot", tmp_path / "m.png")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "", proc.stderr
    assert (tmp_path / "m.png").stat().st_size > 0


def test_a_recovery_bound_beyond_the_linear_range_prints_no_number(tmp_path, seed_cycle):
    # Before: "up to 9.3e+81 mm off at the gripper comes back within 1 mm in 400
    # cycles ... (4.1e+79 rad in the joints)", and inf mm once M^N underflowed.
    import json

    from repetita.formats import write_cycle_csv

    cycle = write_cycle_csv(tmp_path / "c.csv", seed_cycle)
    proc = run_cli("floquet", cycle, "--recovery", "400")
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())
    assert "beyond half a turn in the joints" in text
    assert "e+" not in text.split("Richardson")[-1] and "inf" not in text
    short = json.loads(run_cli("floquet", cycle, "--recovery", "2", "--json").stdout)
    assert short["recovery"]["within_linear_range"] is True
    assert short["recovery"]["joint_radius_rad"] <= np.pi


@pytest.mark.parametrize(
    ("inertial", "fragment"),
    [
        (
            '<mass value="1e30"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>',
            "link 'b' (moved by joint 'j1'): mass 1e+30 kg is beyond",
        ),
        (
            '<mass value="1"/><inertia ixx="1e9" iyy="1e9" izz="1e9" ixy="0" ixz="0" iyz="0"/>',
            "link 'b' (moved by joint 'j1'): inertia 1e+09 kg m² is beyond",
        ),
    ],
)
def test_a_body_beyond_any_arm_is_refused_naming_its_link(tmp_path, inertial, fragment):
    # Before: 1e30 kg on the first link blamed joint j2, then passed the check.
    pytest.importorskip("pinocchio")
    unit = '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="arm"><link name="a"/>'
        f'<link name="b"><inertial>{inertial}</inertial></link>'
        f'<link name="c"><inertial><mass value="1"/>{unit}</inertial></link>'
        '<joint name="j1" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint>'
        '<joint name="j2" type="continuous"><parent link="b"/><child link="c"/>'
        '<origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint></robot>'
    )
    assert_bad_input(run_cli("model", urdf), fragment)
