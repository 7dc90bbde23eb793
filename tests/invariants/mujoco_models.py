"""MuJoCo models of repetita's test arms, for the engine comparisons."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

__all__ = ["mujoco_model"]


def mujoco_model(path, fmt, params, locked=(), passive=False):
    """A MuJoCo model of a URDF or MJCF file, set up like repetita's chain ``params``.

    URDFs go through MuJoCo's own importer, without their meshes (it would need
    the mesh files) and with the ``locked`` joints fixed at 0. Gravity is set
    from ``params``; constraint (limit and contact) forces are off, because
    random test states lie outside some joint limits. With ``passive`` the
    joint springs and dampers of ``params`` become MuJoCo's joint stiffness,
    spring reference and damping (relative coordinates only); otherwise they
    are zero and the caller applies them as forces.
    """
    if fmt == "mjcf":
        model = mujoco.MjModel.from_xml_path(str(path))
    else:
        root = ET.parse(path).getroot()
        for link in root.findall("link"):
            for tag in ("visual", "collision"):
                for e in link.findall(tag):
                    link.remove(e)
        for j in root.findall("joint"):
            if j.get("name") in locked:
                j.set("type", "fixed")
        ext = ET.SubElement(root, "mujoco")
        ET.SubElement(
            ext,
            "compiler",
            {"fusestatic": "true", "discardvisual": "true", "balanceinertia": "false"},
        )
        model = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    model.opt.gravity[:] = params.gravity
    # The drive inertias of the chain: the file's armature (or the overlay's) on the
    # joint coordinate, and a motor's rotor reflected through its gear.
    model.dof_armature[:] = [
        j.armature + (j.motor.reflected_inertia if j.motor is not None else 0.0)
        for j in params.joints
    ]
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    if passive:
        if params.coordinates is not None and not np.array_equal(
            params.coordinate_map, np.eye(params.n)
        ):
            raise ValueError("MuJoCo's joint springs act on relative coordinates only")
        model.jnt_stiffness[:] = [j.stiffness for j in params.joints]
        model.qpos_spring[:] = [j.rest for j in params.joints]
        model.dof_damping[:] = np.diag(params.damping_matrix)
    else:
        model.dof_damping[:] = 0.0
        model.jnt_stiffness[:] = 0.0
    return model
