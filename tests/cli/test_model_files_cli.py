"""``repetita model`` on robot files that are edge cases or wrong: one class of defect a test."""

from __future__ import annotations

import pytest

from tests.cli.helpers import assert_bad_input, run_cli, run_json

pytest.importorskip("pinocchio")


def _link(name, mass=1.0, ixx=0.01, iyy=0.01, izz=0.01):
    return (
        f'<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def _joint(name, parent, child, axis="0 1 0", kind="revolute", extra=""):
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 0.2"/><axis xyz="{axis}"/>'
        f'<limit lower="-3" upper="3" effort="10" velocity="3"/>{extra}</joint>'
    )


def _urdf(tmp_path, *parts, name="arm.urdf"):
    path = tmp_path / name
    path.write_text('<robot name="r"><link name="base"/>' + "".join(parts) + "</robot>")
    return path


def _two(tmp_path, l1=None, j1=None, j2=None):
    return _urdf(
        tmp_path,
        l1 or _link("l1"),
        _link("l2"),
        j1 or _joint("j1", "base", "l1"),
        j2 or _joint("j2", "l1", "l2"),
    )


@pytest.mark.parametrize("kind", ["revolute", "continuous"])
def test_a_one_joint_urdf_arm_is_checked(tmp_path, kind):
    out = run_json(
        "model", _urdf(tmp_path, _link("l1"), _joint("j1", "base", "l1", kind=kind)), "--json"
    )
    assert out["n"] == 1 and out["check"]["success"] is True


def test_a_one_joint_mjcf_arm_is_checked(tmp_path):
    path = tmp_path / "one.xml"
    path.write_text(
        '<mujoco><worldbody><body name="l1"><joint name="j1" type="hinge" axis="0 1 0"/>'
        '<geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/></body>'
        "</worldbody></mujoco>"
    )
    proc = run_cli("model", path)
    assert proc.returncode == 0, proc.stderr
    assert "all checks passed" in proc.stdout


def test_the_check_table_reads_value_bound_and_whether_it_holds(tmp_path):
    proc = run_cli("model", _two(tmp_path))
    assert proc.returncode == 0, proc.stderr
    row = next(ln for ln in proc.stdout.splitlines() if "mass_matrix_positive" in ln)
    cells = [c.strip() for c in row.strip("│ ").split("│")]
    # The smallest eigenvalue of M relative to its largest: a positive number that must
    # be at least the bound, not a negated value against a negated tolerance.
    assert float(cells[1]) > 0 and cells[2] == "≥ 1e-12" and cells[3] == "yes"
    out = run_json("model", _two(tmp_path), "--json")
    item = next(i for i in out["check"]["items"] if i["name"] == "mass_matrix_positive")
    assert item["relation"] == "at_least" and item["value"] >= item["bound"] and item["holds"]


@pytest.mark.parametrize(
    ("l1", "j1", "fragment"),
    [
        (_link("l1", mass=-1.0), None, "link 'l1' (moved by joint 'j1'): mass -1 kg"),
        (_link("l1", ixx=-0.01), None, "link 'l1' (moved by joint 'j1'): inertia is not positive"),
        # Izz > Ixx + Iyy: no mass distribution has these principal moments.
        (_link("l1", izz=0.05), None, "violates the triangle inequality"),
        (None, _joint("j1", "base", "l1", axis="0 0 0"), "joint 'j1' has axis '0 0 0'"),
        # A mass typed 1e30 is blamed on its link and the joint that carries it, not on
        # its neighbour: past the bound of any body (robot_xml.BODY_BOUND).
        (_link("l1", mass=1e30), None, "link 'l1' (moved by joint 'j1'): mass 1e+30 kg is beyond"),
    ],
)
def test_impossible_bodies_and_axes_are_one_line_errors(tmp_path, l1, j1, fragment):
    assert_bad_input(run_cli("model", _two(tmp_path, l1=l1, j1=j1), "--no-check"), fragment)


def test_a_urdf_loop_names_the_link_and_both_joints(tmp_path):
    path = _urdf(
        tmp_path,
        _link("l1"),
        _link("l2"),
        _joint("j1", "base", "l1"),
        _joint("j2", "l1", "l2"),
        _joint("j3", "l2", "l1"),
    )
    assert_bad_input(run_cli("model", path), "link 'l1' is the child of joints 'j1' and 'j3'")


def test_a_mimic_joint_in_the_model_is_refused_and_locking_it_works(tmp_path):
    mimic = _joint("j2", "l1", "l2", extra='<mimic joint="j1" multiplier="1"/>')
    path = _two(tmp_path, j2=mimic)
    assert_bad_input(run_cli("model", path, "--no-check"), "joint 'j2' mimics 'j1'")
    overlay = tmp_path / "lock.toml"
    overlay.write_text(f'urdf = "{path}"\ntip = "l1"\n[joints.j2]\nlock = 0.0\n')
    assert run_json("model", overlay, "--no-check", "--json")["n"] == 1


def test_urdfdoms_own_error_lines_stay_off_the_terminal(tmp_path):
    path = _urdf(tmp_path, _link("l1"), _joint("j1", "base", "nowhere"))
    # urdfdom prints "Error: ..." lines of its own; the command says one line, naming the cause.
    assert_bad_input(run_cli("model", path), "child link [nowhere] of joint [j1] not found")


def test_an_mjcf_include_of_a_missing_file(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(
        '<mujoco><include file="parts.xml"/><worldbody><body name="l1">'
        '<joint name="j1" type="hinge"/><geom type="sphere" size="0.1" mass="1"/></body>'
        "</worldbody></mujoco>"
    )
    assert_bad_input(run_cli("model", path), "<include file='parts.xml'> names a file that is not")


def test_a_tree_needs_one_key_and_names_what_it_locked(tmp_path):
    # Three fingers off the path to the hand: one message lists them and the key that locks all.
    fingers = []
    for k in range(3):
        fingers += [_link(f"f{k}"), _joint(f"finger{k}", "l2", f"f{k}", axis="1 0 0")]
    hand = [_link("hand"), _joint("wrist", "l2", "hand", axis="0 0 1")]
    path = _urdf(
        tmp_path,
        _link("l1"),
        _link("l2"),
        _joint("j1", "base", "l1"),
        _joint("j2", "l1", "l2"),
        *fingers,
        *hand,
    )
    overlay = tmp_path / "hand.toml"
    overlay.write_text(f'urdf = "{path}"\ntip = "hand"\n')
    assert_bad_input(
        run_cli("model", overlay),
        "3 movable joint(s) off the path ('finger0', 'finger1', 'finger2')",
    )
    overlay.write_text(f'urdf = "{path}"\ntip = "hand"\nlock_off_path = 0.5\n')
    out = run_json("model", overlay, "--no-check", "--json")
    assert out["n"] == 3
    assert out["locked"] == [{"name": f"finger{k}", "value": 0.5} for k in range(3)]
    text = run_cli("model", overlay, "--no-check").stdout
    assert "locked out of the model: finger0 = 0.5, finger1 = 0.5, finger2 = 0.5" in " ".join(
        text.split()
    )


def test_suggest_springs_writes_an_overlay_that_stands_still(tmp_path):
    import numpy as np

    from repetita.models import load_arm

    base = _two(tmp_path)
    out = tmp_path / "sprung.toml"
    proc = run_cli("model", base, "--no-check", "--suggest-springs", out, "--rest", "0.4,-0.8")
    assert proc.returncode == 0, proc.stderr
    arm = load_arm(out)
    x = np.array([0.4, -0.8, 0.0, 0.0])
    # The rest angles are written to 9 digits: equilibrium to about stiffness · 1e-9.
    assert np.max(np.abs(arm.f(x))) < 1e-6
    assert np.max(np.linalg.eigvals(arm.jacobian(x)).real) < 0
    assert "every mode of the rest posture decays" in out.read_text()


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--rest", "0.1"], "--rest applies to --suggest-springs"),
        (["--suggest-springs", "s.toml", "--rest", "0.1"], "--rest needs 2 finite numbers"),
        (["--suggest-springs", "s.toml", "--rest", "a,b"], "--rest must be 2 numbers"),
        (["--suggest-springs", "s.toml", "--spring-margin", "0.5"], "above 1"),
        (["--suggest-springs", "s.csv"], "s.csv"),
    ],
)
def test_bad_spring_options(tmp_path, extra, fragment):
    assert_bad_input(run_cli("model", _two(tmp_path), *extra, cwd=tmp_path), fragment)
    assert not (tmp_path / "s.toml").exists()
