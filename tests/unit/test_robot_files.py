"""Robot files read into a chain: armature, rotor inertia, trees locked in one go, the arm list."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from repetita.models import Arm
from repetita.models.robot_data import EXAMPLE_ROBOTS, example_robot_dir
from repetita.models.robot_files import chain_from_file, chain_from_overlay

ARM_XML = """<mujoco>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="l1">
      <joint name="j1" type="hinge" axis="0 1 0" armature="0.1" damping="0.2" frictionloss="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/>
      <body name="l2" pos="0.3 0 0">
        <joint name="j2" type="hinge" axis="0 1 0" armature="0.05"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="j1" gear="50"/><position joint="j2" kp="10"/></actuator>
</mujoco>
"""


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_mjcf_armature_gives_mujocos_own_mass_matrix(tmp_path):
    """M(q) with the file's armature equals MuJoCo's qM, which adds it on the diagonal."""
    mujoco = pytest.importorskip("mujoco")
    path = _write(tmp_path, "arm.xml", ARM_XML)
    params = chain_from_file(path)
    assert [j.armature for j in params.joints] == [0.1, 0.05]
    arm = Arm(params)
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    for q in ([0.0, 0.0], [0.7, -1.2], [-2.0, 2.5]):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(model, data, M)
        # Two independent composite-inertia computations in double precision.
        np.testing.assert_allclose(arm.mass_matrix(q), M, rtol=1e-12, atol=1e-14)


def test_mjcf_parts_the_model_leaves_out_are_listed_one_line_each(tmp_path):
    params = chain_from_file(_write(tmp_path, "arm.xml", ARM_XML))
    assert params.ignored == (
        "2 <actuator> element(s): the input is the joint torque, or a motor overlay",
        "frictionloss of 1 joints: no Coulomb friction",
    )


def test_rotor_inertia_is_reflected_through_the_gear(tmp_path):
    """A motor's rotor adds J·gear² on its joint's diagonal and nothing else."""
    path = _write(tmp_path, "arm.xml", ARM_XML)
    motor = "kt = 0.05, gear = 80.0, resistance = 1.2"
    head = f'mjcf = "{path}"\n'
    plain = _write(
        tmp_path,
        "plain.toml",
        head + f"[joints.j1]\nmotor = {{ {motor} }}\n[joints.j2]\nmotor = {{ {motor} }}\n",
    )
    rotor = _write(
        tmp_path,
        "rotor.toml",
        head + f"[joints.j1]\nmotor = {{ {motor}, rotor_inertia = 2e-6 }}\n"
        f"[joints.j2]\narmature = 0.3\nmotor = {{ {motor} }}\n",
    )
    q = np.array([0.4, -0.9])
    M0 = Arm(chain_from_overlay(plain)).mass_matrix(q)
    M1 = Arm(chain_from_overlay(rotor)).mass_matrix(q)
    # j1: 2e-6 kg m² · 80² = 0.0128 kg m²; j2: the overlay's armature 0.3 replaces the file's 0.05.
    np.testing.assert_allclose(M1 - M0, np.diag([0.0128, 0.25]), rtol=1e-12, atol=1e-15)


def _robots():
    folder = example_robot_dir()
    if folder is None:
        pytest.skip("example-robot-data is not installed")
    return folder


def test_a_tree_is_reduced_to_the_chain_in_one_go():
    """``lock_off_path`` locks the Panda's fingers as the two ``lock`` entries of panda.toml do."""
    folder = _robots()
    urdf = folder / EXAMPLE_ROBOTS["panda"]
    one = chain_from_file(urdf, tip="panda_hand_tcp", lock_off_path=0.0)
    each = chain_from_file(
        urdf,
        tip="panda_hand_tcp",
        joints={"panda_finger_joint1": {"lock": 0.0}, "panda_finger_joint2": {"lock": 0.0}},
    )
    assert one.locked == (("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0))
    assert one.digest() == each.digest()
    # A stated posture outside a joint's range is moved into it: the fingers open 0..0.04 m.
    wide = chain_from_file(urdf, tip="panda_hand_tcp", lock_off_path=1.0)
    assert wide.locked == (("panda_finger_joint1", 0.04), ("panda_finger_joint2", 0.04))


def test_every_serial_arm_of_the_installed_package_is_named():
    """Scan the installed example-robot-data: every unbranched fixed-base URDF is in the table."""
    import pinocchio as pin

    folder = _robots()
    found = set()
    for root, _dirs, files in os.walk(folder):
        for name in files:
            if not name.endswith(".urdf"):
                continue
            path = Path(root) / name
            try:
                model = pin.buildModelFromUrdf(str(path))
            except (RuntimeError, ValueError):
                continue  # ur3.urdf of 4.x does not parse (a xacro leftover)
            parents = [model.parents[i] for i in range(1, model.njoints)]
            if model.njoints > 1 and len(set(parents)) == len(parents):
                found.add(str(path.relative_to(folder)))
    listed = set(EXAMPLE_ROBOTS.values())
    assert found <= listed, sorted(found - listed)
    for rel in listed:
        assert (folder / rel).is_file(), rel


def test_a_bare_mjcf_file_keeps_its_own_gravity(tmp_path):
    """Without an overlay the format comes from the suffix, and <option gravity> is read."""
    pytest.importorskip("mujoco")
    path = _write(tmp_path, "flat.xml", ARM_XML.replace('gravity="0 0 -9.81"', 'gravity="0 0 0"'))
    assert chain_from_file(path).gravity == (0.0, 0.0, 0.0)
