"""MJCF of a spatial chain with a plant's springs, dampers, motors and armature.

:func:`chain_mjcf` writes the chain that repetita read from a URDF, an MJCF
or an overlay (:class:`~repetita.models.chain.ChainParams`) as MuJoCo bodies:
each joint frame is a body placed by the joint's fixed ``rotation`` and
``translation`` in its parent, with a hinge (revolute) or a slide (prismatic)
about the joint's axis and the joint's body inertia (mass, centre of mass and
full inertia tensor in the joint frame). The mass matrix and the gravity
torques are then MuJoCo's own, from the same numbers the model uses.

What acts on a coordinate acts on the model coordinate ``q_j``, as in the
model (docs/architecture.md): with ``θ = S q`` (:attr:`ChainParams.coordinate_map`)
``q_j = Σ_i (S⁻¹)_{ji} θ_i``. For ``S = I`` that is the joint itself; otherwise
it is a fixed tendon with those coefficients, whose ``stiffness``,
``springlength``, ``damping``, ``frictionloss`` and ``armature`` are the
coordinate's, and whose force enters the joints as ``S⁻ᵀ f``, the generalised
force on ``q``. The inputs are ``motor`` actuators on the same joints or
tendons, with ``gear`` the input gain (``kt g / R`` in Nm/V for a motor, 1 for
a torque) and ``ctrlrange`` the input limit.

Contacts and joint limits are off: the model has neither, and a plant that
follows a cycle inside its limits never reaches them.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np

__all__ = ["actuator_note", "chain_mjcf", "file_armature", "joint_quaternion", "mujoco_inertia"]


def _num(x: float) -> str:
    return repr(float(x))


def _fmt(values) -> str:
    return " ".join(_num(v) for v in np.ravel(values))


def joint_quaternion(R) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of a proper rotation matrix (MuJoCo's order).

    Parameters
    ----------
    R : array_like, shape (3, 3)

    Returns
    -------
    ndarray, shape (4,)
        With ``w ≥ 0``.
    """
    R = np.asarray(R, float)
    # Shepperd's method: the largest of the four squared components first.
    tr = np.trace(R)
    cands = [tr, R[0, 0], R[1, 1], R[2, 2]]
    k = int(np.argmax(cands))
    if k == 0:
        w = np.sqrt(1.0 + tr) / 2
        q = [
            w,
            (R[2, 1] - R[1, 2]) / (4 * w),
            (R[0, 2] - R[2, 0]) / (4 * w),
            (R[1, 0] - R[0, 1]) / (4 * w),
        ]
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        s = np.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m]) * 2
        v = np.zeros(3)
        v[i] = s / 4
        v[j] = (R[j, i] + R[i, j]) / s
        v[m] = (R[m, i] + R[i, m]) / s
        w = (R[m, j] - R[j, m]) / s
        q = [w, *v]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def mujoco_inertia(inertia) -> tuple[np.ndarray, bool]:
    """The nearest inertia MuJoCo accepts: positive principal moments, none above the others' sum.

    A planar link (only ``I_zz``, as :func:`~repetita.models.chain.chain_from_planar`
    gives) or a point mass is a valid model but not a rigid body MuJoCo compiles.
    The deficient principal moments are raised just enough (the two smaller ones
    by half the triangle's deficit each, then every one to at least 1e-6 of the
    largest), about the same principal axes. On a planar chain those moments are
    about axes that never turn, so the motion is unchanged.

    Parameters
    ----------
    inertia : array_like, shape (3, 3)
        About the centre of mass, kg m².

    Returns
    -------
    (ndarray, bool)
        The inertia, shape (3, 3), and whether it was changed.
    """
    I3 = np.asarray(inertia, float)
    w, V = np.linalg.eigh(I3)
    top = max(float(w[-1]), 0.0)
    if top == 0.0:
        return I3, False
    new = np.maximum(w, 0.0)
    gap = new[2] - new[0] - new[1]
    if gap > 0:
        new[:2] += gap / 2
    new = np.maximum(new, 1e-6 * top)
    if np.array_equal(new, w):
        return I3, False
    return (V * new) @ V.T, True


def file_armature(params) -> np.ndarray:
    """The joint armature of the chain's MJCF, per joint of the chain, kg m² (0 for a URDF).

    MuJoCo adds a joint's ``armature`` (the reflected rotor inertia) to the
    diagonal of its mass matrix; on a UR10e MJCF it is 0.1 kg m² on the wrist,
    500 times the link's own inertia there. A model that carries it already
    (joints with an ``armature`` attribute) gets nothing added here.

    Parameters
    ----------
    params : ChainParams
        Its ``source`` is the file it was read from, its joint names those of the file.

    Returns
    -------
    ndarray, shape (n,)
    """
    out = np.zeros(params.n)
    source = getattr(params, "source", "") or ""
    if not source.lower().endswith(".xml") or any(hasattr(j, "armature") for j in params.joints):
        return out
    import mujoco

    try:
        model = mujoco.MjModel.from_xml_path(source)
    except ValueError:
        return out
    for i, jt in enumerate(params.joints):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, jt.name)
        if jid >= 0:
            out[i] = float(model.dof_armature[model.jnt_dofadr[jid]])
    return out


def chain_mjcf(
    params,
    *,
    timestep: float,
    integrator: str = "implicitfast",
    gains: Sequence[float] | None = None,
    input_limit: float = np.inf,
    frictionloss: Sequence[float] | None = None,
    armature: Sequence[float] | None = None,
) -> str:
    """The MJCF text of ``params`` (module docstring).

    Parameters
    ----------
    params : ChainParams
        The plant's chain: its joints' ``stiffness``, ``rest`` and ``damping``
        become the coordinates' springs and dampers (a motor's back-EMF
        damping included, :attr:`ChainParams.damping_matrix`).
    timestep : float
        Physics step, s.
    integrator : str
        MuJoCo's integrator name (``implicitfast``, ``RK4``, ``Euler``, ``implicit``).
    gains : sequence of float, optional
        Input gain of each *actuated* joint, in order (Nm per unit input);
        default the chain's own (:meth:`ChainParams.input_matrix`).
    input_limit : float
        ``|u| ≤ input_limit`` (V or Nm); inf for none.
    frictionloss, armature : sequence of float, shape (n,), optional
        Dry friction (Nm) and rotor inertia (kg m²) on each model coordinate.
        The armature of the arm itself (a joint's ``armature`` attribute, or
        else the MJCF's, :func:`file_armature`) is added on its joint.

    Returns
    -------
    str
    """
    n = params.n
    S = params.coordinate_map
    identity = np.array_equal(S, np.eye(n))
    Sinv = np.linalg.inv(S)
    fric = np.zeros(n) if frictionloss is None else np.asarray(frictionloss, float)
    arma = np.zeros(n) if armature is None else np.asarray(armature, float)
    # The file's armature is the arm's: on the joint, whatever the coordinates.
    on_joints = np.array([float(getattr(j, "armature", 0.0) or 0.0) for j in params.joints])
    on_joints = on_joints + file_armature(params)
    damping = np.diag(params.damping_matrix)
    act = [i for i, j in enumerate(params.joints) if j.actuated]
    if gains is None:
        G = params.input_matrix
        gains = [G[i, col] for col, i in enumerate(act)]
    root = ET.Element("mujoco", model=params.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true", balanceinertia="false")
    opt = ET.SubElement(
        root, "option", timestep=_num(timestep), integrator=integrator, gravity=_fmt(params.gravity)
    )
    ET.SubElement(
        opt, "flag", contact="disable", constraint="disable" if not np.any(fric) else "enable"
    )
    parent = ET.SubElement(root, "worldbody")
    names = []
    for i, (jt, body) in enumerate(zip(params.joints, params.bodies, strict=True)):
        b = ET.SubElement(
            parent,
            "body",
            name=f"body{i}",
            pos=_fmt(jt.translation),
            quat=_fmt(joint_quaternion(jt.rotation)),
        )
        attrs = {
            "name": f"joint{i}",
            "type": "hinge" if jt.kind == "revolute" else "slide",
            "axis": _fmt(jt.axis),
            "limited": "false",
            "armature": _num(on_joints[i] + (arma[i] if identity else 0.0)),
        }
        if identity:
            attrs.update(
                stiffness=_num(jt.stiffness),
                springref=_num(jt.rest),
                damping=_num(damping[i]),
                frictionloss=_num(fric[i]),
            )
        ET.SubElement(b, "joint", attrs)
        I3, _ = mujoco_inertia(body.inertia)
        if body.mass > 0:
            ET.SubElement(
                b,
                "inertial",
                pos=_fmt(body.com),
                mass=_num(body.mass),
                fullinertia=_fmt([I3[0, 0], I3[1, 1], I3[2, 2], I3[0, 1], I3[0, 2], I3[1, 2]]),
            )
        names.append(f"joint{i}")
        parent = b
    if not identity:
        tendons = ET.SubElement(root, "tendon")
        for j, jt in enumerate(params.joints):
            # springlength is the rest of q_j; the tendon length is q_j itself.
            t = ET.SubElement(
                tendons,
                "fixed",
                name=f"q{j}",
                stiffness=_num(jt.stiffness),
                springlength=_num(jt.rest),
                damping=_num(damping[j]),
                armature=_num(arma[j]),
                frictionloss=_num(fric[j]),
                limited="false",
            )
            for i in range(n):
                if Sinv[j, i] != 0.0:
                    ET.SubElement(t, "joint", joint=names[i], coef=_num(Sinv[j, i]))
    if act:
        acts = ET.SubElement(root, "actuator")
        for col, i in enumerate(act):
            a = {"name": f"u{col}", "gear": _num(gains[col])}
            a["joint" if identity else "tendon"] = names[i] if identity else f"q{i}"
            if np.isfinite(input_limit):
                a["ctrlrange"] = f"{_num(-input_limit)} {_num(input_limit)}"
                a["ctrllimited"] = "true"
            ET.SubElement(acts, "motor", a)
    return ET.tostring(root, encoding="unicode")


def actuator_note(params) -> str | None:
    """One line naming the actuators of the arm's MJCF that the MuJoCo plant does not use.

    The plant drives each model coordinate by the model's own input (a motor
    or a torque, :func:`chain_mjcf`), so that the model-based laws and the
    plant agree on what ``u`` is; a position servo or a gear of the file's
    ``<actuator>`` would be a different plant.

    Parameters
    ----------
    params : ChainParams
        Its ``source`` is the file it was read from.

    Returns
    -------
    str or None
        None when the source is not an MJCF or has no actuators.
    """
    source = getattr(params, "source", "") or ""
    if not source.lower().endswith(".xml"):
        return None
    try:
        root = ET.parse(source).getroot()
    except (OSError, ET.ParseError):
        return None
    names = [a.get("name") or a.tag for block in root.iter("actuator") for a in block if a.tag]
    if not names:
        return None
    shown = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    return (
        f"{source}: its {len(names)} actuators ({shown}) are not used; the MuJoCo plant drives "
        "each joint by the model's input (docs/models.md)"
    )
