"""Serial chains from URDF and MJCF files, and the model overlay TOML.

The file is parsed by Pinocchio (``buildModelFromUrdf``,
``buildModelFromMJCF``), which merges the links behind fixed joints into
their parent's inertia. This module reduces the parsed tree to the serial
chain from the base to the named tip: joints the overlay locks are removed
with ``buildReducedModel`` (their bodies merged at the locked value), and any
other movable joint off the path to the tip is an error, because the arm is
then not a serial chain.

An overlay TOML names the file and adds what the format lacks::

    urdf = "arm.urdf"            # or mjcf = "arm.xml"; relative to this file, or
                                 # "example-robot-data:NAME" (robot_data.EXAMPLE_ROBOTS)
    tip = "tool0"                # end-effector frame (link, MJCF body or site)
    lock_off_path = 0.0          # optional: lock every movable joint off the path to
                                 # the tip at this value (clamped into its limits)
    tip_offset = [0.0, 0.0, 0.1] # optional, in the tip frame, m
    gravity = [0.0, 0.0, -9.81]  # optional; default from the file, else −z
    name = "ur5"                 # optional label
    coordinates = "relative"     # or "absolute" (planar link angles) or an n×n matrix S, θ = S q
    [joints.shoulder_pan_joint]  # any movable joint, by its name in the file
    stiffness = 5.0              # Nm/rad (N/m for prismatic), spring about `rest`
    rest = 0.0
    damping = 0.5                # viscous, Nms/rad
    motor = { kt = 0.0603, gear = 82.5, resistance = 0.611 }   # optional
    actuated = true              # false: a passive joint without input
    lock = 0.0                   # lock the joint at this value: it leaves the model
    armature = 0.01              # kg m² on the joint coordinate (default: the MJCF's)

A joint's ``damping`` defaults to the file's (URDF ``<dynamics damping>``).
Joint order is the file's order of movable joints; coordinates are the
file's relative joint coordinates unless ``coordinates`` says otherwise.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from repetita.config import check_keys, dataclass_from_mapping, load_toml, require_finite
from repetita.errors import InputError, needs_extra
from repetita.io import input_file
from repetita.models.arm import Motor
from repetita.models.chain import Body, ChainJoint, ChainParams, absolute_map
from repetita.models.robot_xml import check_inertia, read_notes

__all__ = [
    "ROBOT_SUFFIXES",
    "chain_from_file",
    "chain_from_overlay",
    "is_overlay",
    "parse_robot_file",
]

#: File suffixes read as robot descriptions.
ROBOT_SUFFIXES = {".urdf": "urdf", ".xml": "mjcf", ".mjcf": "mjcf"}
_MESH_SUFFIXES = {".stl", ".obj", ".dae", ".ply", ".glb", ".gltf", ".msh", ".step", ".stp"}
_JOINT_KEYS = {"stiffness", "rest", "damping", "motor", "actuated", "lock", "armature"}
_OVERLAY_KEYS = {
    "urdf",
    "mjcf",
    "tip",
    "tip_offset",
    "gravity",
    "name",
    "coordinates",
    "joints",
    "lock_off_path",
}


def _pin():
    try:
        import pinocchio
    except ImportError:
        raise InputError(needs_extra("reading URDF/MJCF", "Pinocchio", "urdf")) from None
    return pinocchio


def parse_robot_file(path: str | os.PathLike, fmt: str | None = None):
    """Parse a URDF or MJCF file with Pinocchio.

    Parameters
    ----------
    path : str or path-like
        The file.
    fmt : {"urdf", "mjcf"}, optional
        Format; by default from the suffix.

    Returns
    -------
    pinocchio.Model
        With fixed joints merged into their parents' inertia.

    Raises
    ------
    InputError
        On a missing file, a mesh or other non-URDF/MJCF file or a parse error.
    """
    pin = _pin()
    path = Path(path)
    return _parse(pin, path, _file_format(path, fmt))[0]


def _file_format(path: Path, fmt: str | None) -> str:
    """The format of a robot file, after the checks that it is one."""
    input_file(path)
    suffix = path.suffix.lower()
    if fmt is None:
        if suffix in _MESH_SUFFIXES:
            raise InputError(f"{path}: a mesh file, not a URDF or MJCF robot description")
        fmt = ROBOT_SUFFIXES.get(suffix)
        if fmt is None:
            raise InputError(f"{path}: not a URDF (.urdf) or MJCF (.xml) file")
    head = path.read_bytes()[:4096].lstrip()
    if not head.startswith(b"<"):
        raise InputError(f"{path}: not a URDF or MJCF file (not XML)")
    return fmt


def _parse(pin, path: Path, fmt: str, where: str | None = None):
    """``(pinocchio.Model, FileNotes)`` of a robot file whose format is known."""
    notes = read_notes(path, fmt, where)
    build = pin.buildModelFromUrdf if fmt == "urdf" else pin.buildModelFromMJCF
    try:
        with _captured_stderr() as said:
            model = build(str(path))
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError/std::exception
        # urdfdom's own "Error:" line names the cause; Pinocchio's says only
        # that the file is not valid.
        lines = [ln.strip() for ln in said if ln.strip().startswith("Error:")]
        text = str(exc).strip()
        first = (
            lines[0][len("Error:") :].strip()
            if lines
            else (text.splitlines()[0] if text else type(exc).__name__)
        )
        raise InputError(f"{where or path}: not a valid {fmt.upper()} model ({first})") from None
    return model, notes


@contextlib.contextmanager
def _captured_stderr():
    """Collect what C++ code writes to file descriptor 2 (urdfdom's console) as lines.

    The parsers print their errors there, past Python's ``sys.stderr``; a
    command must say one line, its own. Yields a list, filled on exit.
    """
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with tempfile.TemporaryFile() as tmp:
            os.dup2(tmp.fileno(), 2)
            try:
                yield lines
            finally:
                os.dup2(saved, 2)
                tmp.seek(0)
                lines.extend(tmp.read().decode(errors="replace").splitlines())
    finally:
        os.close(saved)


def _file_gravity(path: Path, fmt: str):
    """Gravity from an MJCF ``<option gravity>`` (read by MuJoCo if installed)."""
    if fmt != "mjcf":
        return None
    try:
        import mujoco
    except ImportError:
        return None
    try:
        return tuple(float(g) for g in mujoco.MjModel.from_xml_path(str(path)).opt.gravity)
    except Exception:  # MuJoCo may refuse what Pinocchio read; fall back to −z
        return None


def _tip_frame(model, tip: str | None, where: str):
    """The frame id of the tip; without a name, the last body frame of a single chain."""
    if tip is not None:
        if not model.existFrame(tip):
            bodies = [f.name for f in model.frames if str(f.type) in ("BODY", "OP_FRAME")]
            raise InputError(
                f"{where}: unknown tip '{tip}' (frames: {', '.join(bodies[-8:])}"
                + (", ..." if len(bodies) > 8 else "")
                + ")"
            )
        return model.getFrameId(tip)
    children = {}
    for i in range(1, model.njoints):
        children.setdefault(model.parents[i], []).append(i)
    branched = [model.names[k] for k, v in children.items() if len(v) > 1]
    if branched:
        raise InputError(
            f"{where}: the tree branches at joint '{branched[0]}'; name the tip in an overlay"
        )
    last = model.njoints - 1
    frames = [k for k, f in enumerate(model.frames) if f.parentJoint == last]
    body = [k for k in frames if str(model.frames[k].type) in ("BODY", "OP_FRAME")]
    if not body:
        raise InputError(f"{where}: no tip frame found; name the tip in an overlay")
    return body[-1]


def _path_to(model, joint: int) -> list[int]:
    out = []
    while joint > 0:
        out.append(joint)
        joint = model.parents[joint]
    return out[::-1]


def _motion_axis(pin, model, i: int):
    """Kind and unit axis of joint ``i`` from its motion subspace at the neutral pose."""
    jm = model.joints[i]
    if jm.nv != 1:
        raise ValueError(f"joint '{model.names[i]}' ({jm.shortname()}) has {jm.nv} freedoms")
    jd = jm.createData()
    jm.calc(jd, pin.neutral(model))
    S = np.array(jd.S).reshape(6)
    lin, ang = S[:3], S[3:]
    if np.linalg.norm(ang) > 1e-12:
        if np.linalg.norm(lin) > 1e-12:
            raise ValueError(f"joint '{model.names[i]}' ({jm.shortname()}) is a screw joint")
        return "revolute", ang
    return "prismatic", lin


#: Largest locked angle, rad: a turn either way holds every posture; beyond it
#: a value is a unit error (degrees) or a typo, and 1e300 rad has no posture.
LOCK_ANGLE_BOUND = 2 * np.pi

#: Largest locked slide of a joint without limits, m: no arm's linear axis is
#: longer; beyond it a value is a unit error (mm).
LOCK_SLIDE_BOUND = 100.0


def _check_lock(jm, value: float, name: str, where: str) -> None:
    """Refuse a locked value (``lock_off_path`` or ``joints.NAME.lock``) no posture has."""
    kind = jm.shortname()
    # Pinocchio's rotational joints: JointModelR{X,Y,Z}, RevoluteUnaligned, RUB* (continuous).
    rotational = "Revolute" in kind or kind.startswith("JointModelR")
    bound, unit = (LOCK_ANGLE_BOUND, "rad") if rotational else (LOCK_SLIDE_BOUND, "m")
    if abs(value) > bound:
        raise InputError(
            f"{where}: joint '{name}' locked at {value:g} {unit}, beyond ±{bound:.4g} {unit} "
            f"({'a turn either way' if rotational else 'longer than any linear axis'})"
        )


def _joint_q(pin, model, values: Mapping[int, float]):
    """A configuration of ``model`` with the given joint coordinates (neutral elsewhere)."""
    q = pin.neutral(model)
    for i, v in values.items():
        jm = model.joints[i]
        if jm.nq == 1:
            q[jm.idx_q] = v
        elif jm.nq == 2:  # unbounded revolute: (cos, sin)
            q[jm.idx_q : jm.idx_q + 2] = (np.cos(v), np.sin(v))
    return q


def _check_inertia(params: ChainParams, where: str) -> None:
    """Every joint must move some inertia: ``M(q)`` positive definite at sample poses."""
    import casadi as cs

    from repetita.models.chain import chain_terms

    q = cs.SX.sym("q", params.n)
    fM = cs.Function("M", [q], [chain_terms(params, q).M])
    rng = np.random.default_rng(0)
    for k in range(4):
        qk = np.zeros(params.n) if k == 0 else rng.uniform(-1.0, 1.0, params.n)
        M = np.array(fM(qk))
        # Pivots of the LDLᵀ factorisation, each against its own diagonal entry: a
        # joint whose pivot is at round-off level moves no mass or inertia that
        # the joints before it do not already move. (Against the largest
        # diagonal, one absurd mass elsewhere would blame an innocent joint.)
        for j in range(params.n):
            piv = M[j, j] - M[j, :j] @ np.linalg.solve(M[:j, :j], M[:j, j]) if j else M[0, 0]
            if not piv > 1e-12 * abs(M[j, j]):
                raise InputError(
                    f"{where}: joint '{params.joints[j].name}' moves no mass or inertia"
                    " (a link without <inertial>, or with zero mass)"
                )
        diag = np.diag(M)
        big, small = int(np.argmax(diag)), int(np.argmin(diag))
        # Beyond 1e12 the solves with M lose all but four digits: one of the
        # masses or inertias is out of scale (a typo of the exponent).
        if diag[big] > 1e12 * diag[small]:
            raise InputError(
                f"{where}: joint '{params.joints[big].name}' moves {diag[big]:.3g} kg m², "
                f"{diag[big] / diag[small]:.2g} times what joint "
                f"'{params.joints[small].name}' moves: a mass or inertia near joint "
                f"'{params.joints[big].name}' is out of scale"
            )


def chain_from_file(
    path: str | os.PathLike,
    *,
    tip: str | None = None,
    tip_offset=(0.0, 0.0, 0.0),
    gravity=None,
    joints: Mapping[str, Mapping[str, Any]] | None = None,
    coordinates=None,
    name: str | None = None,
    fmt: str | None = None,
    where: str | None = None,
    lock_off_path: float | None = None,
) -> ChainParams:
    """A :class:`ChainParams` from a URDF or MJCF file, reduced to the chain to the tip.

    Parameters
    ----------
    path : str or path-like
        ``.urdf`` or MJCF ``.xml``.
    tip : str, optional
        End-effector frame; by default the last body of an unbranched chain.
    tip_offset : 3 floats
        Point in the tip frame, m.
    gravity : 3 floats, optional
        m/s² in the world frame; default from the file, else (0, 0, −9.81).
    joints : mapping, optional
        Per joint name a table of the overlay keys (see the module docstring).
    coordinates : {"relative", "absolute"} or (n, n) array, optional
        The coordinate map ``θ = S q``.
    name : str, optional
        Label; default the file's stem.
    fmt : {"urdf", "mjcf"}, optional
        Format; by default from the suffix.
    where : str, optional
        Location named in error messages; default the path.
    lock_off_path : float, optional
        Lock every movable joint off the path from the base to the tip at this
        value (rad or m, clamped into the joint's limits), besides those
        ``joints`` lock one by one; None makes such a joint an error.

    Returns
    -------
    ChainParams
        Its ``locked`` lists every joint locked out and its value, its
        ``ignored`` what of the file the model leaves out.

    Raises
    ------
    InputError
        For every bad input: see :func:`parse_robot_file`, a tree that is not a
        serial chain to the tip, an unknown tip or joint name, a joint that
        moves no mass, a mimic joint that stays in the model.
    """
    pin = _pin()
    path = Path(path)
    where = where or str(path)
    fmt = _file_format(path, fmt)
    model, notes = _parse(pin, path, fmt, where)
    joints = dict(joints or {})
    names = list(model.names)
    for jname in joints:
        if jname not in names[1:]:
            raise InputError(f"{where}: the file has no joint '{jname}'")
    lock = {}
    for jname, tab in joints.items():
        if "lock" in tab:
            lock[names.index(jname)] = require_finite(tab["lock"], f"{where}: joints.{jname}.lock")

    tip_id = _tip_frame(model, tip, where)
    tip_name = model.frames[tip_id].name
    on_path = set(_path_to(model, model.frames[tip_id].parentJoint))
    off_path = [i for i in range(1, model.njoints) if i not in on_path and i not in lock]
    if off_path and lock_off_path is None:
        listed = ", ".join(f"'{names[i]}'" for i in off_path[:6])
        more = f" and {len(off_path) - 6} more" if len(off_path) > 6 else ""
        raise InputError(
            f"{where}: not a serial chain to tip '{tip_name}': {len(off_path)} movable joint(s) "
            f"off the path ({listed}{more}); lock them all with lock_off_path = 0.0 in an "
            f"overlay, or one by one ([joints.{names[off_path[0]]}] lock = 0.0)"
        )
    for i in off_path:
        jm = model.joints[i]
        value = float(lock_off_path)
        _check_lock(jm, value, names[i], where)  # as given: a clamp would hide a typo
        if jm.nq == 1 and jm.hasConfigurationLimit[0]:
            lo = float(model.lowerPositionLimit[jm.idx_q])
            hi = float(model.upperPositionLimit[jm.idx_q])
            if np.isfinite(lo) and np.isfinite(hi) and lo <= hi:
                # The stated posture, moved into the joint's range (a finger's 0..0.04 m).
                value = float(np.clip(value, lo, hi))
        lock[i] = value
    for i in lock.keys() - set(off_path):
        _check_lock(model.joints[i], lock[i], names[i], where)
    locked = tuple((names[i], float(v)) for i, v in sorted(lock.items()))
    if lock:
        model = pin.buildReducedModel(model, sorted(lock), _joint_q(pin, model, lock))
        tip_id = model.getFrameId(tip_name)
    path_ids = _path_to(model, model.frames[tip_id].parentJoint)
    if not path_ids:
        raise InputError(f"{where}: tip '{tip_name}' does not move: no movable joint before it")
    kept = {model.names[i] for i in path_ids}
    for follower, leader in notes.mimic:
        if follower in kept:
            raise InputError(
                f"{where}: joint '{follower}' mimics '{leader}' (URDF <mimic>), a coupling the "
                f"model does not have; lock it ([joints.{follower}] lock = 0.0)"
            )

    chain_joints, bodies = [], []
    for i in path_ids:
        jname = model.names[i]
        try:
            kind, axis = _motion_axis(pin, model, i)
        except ValueError as exc:
            raise InputError(f"{where}: {exc}; only revolute and prismatic joints") from None
        jm = model.joints[i]
        lower, upper = -np.inf, np.inf
        if jm.nq == 1 and jm.hasConfigurationLimit[0]:
            lower = float(model.lowerPositionLimit[jm.idx_q])
            upper = float(model.upperPositionLimit[jm.idx_q])
            if not (np.isfinite(lower) and np.isfinite(upper)) or lower >= upper:
                lower, upper = -np.inf, np.inf
        # URDF <limit velocity>; Pinocchio fills a missing one with 0 or the largest float.
        vmax = float(model.velocityLimit[jm.idx_v]) if jm.nv == 1 else np.inf
        if not (0.0 < vmax < 1e10):
            vmax = np.inf
        pl = model.jointPlacements[i]
        extra = _joint_overlay(joints.get(jname, {}), f"{where}: joints.{jname}")
        # The file's own viscous damping (URDF <dynamics damping>) and armature
        # (MJCF) unless the overlay sets them.
        extra.setdefault("damping", max(0.0, float(model.damping[jm.idx_v])))
        extra.setdefault("armature", max(0.0, float(model.armature[jm.idx_v])))
        chain_joints.append(
            ChainJoint(
                name=jname,
                kind=kind,
                axis=tuple(axis),
                rotation=np.array(pl.rotation),
                translation=tuple(np.array(pl.translation)),
                lower=lower,
                upper=upper,
                velocity_limit=vmax,
                **extra,
            )
        )
        inertia = model.inertias[i]
        mass = float(inertia.mass)
        rot = 0.5 * (np.array(inertia.inertia) + np.array(inertia.inertia).T)
        # The merged body of a joint (its link and the fixed ones behind it).
        check_inertia(mass, rot, f"{where}: the body moved by joint '{jname}'")
        bodies.append(Body(mass=mass, com=tuple(np.array(inertia.lever)), inertia=rot))
    # Joints of the reduced model are exactly the path (the others were locked),
    # so the order above is the file's order of movable joints.
    frame = model.frames[tip_id]
    offset = np.asarray(tip_offset, float).reshape(3)
    tip_R = np.array(frame.placement.rotation)
    tip_t = np.array(frame.placement.translation) + tip_R @ offset
    if gravity is None:
        gravity = _file_gravity(path, fmt) or (0.0, 0.0, -9.81)
    n = len(chain_joints)
    if isinstance(coordinates, str):
        if coordinates not in ("relative", "absolute"):
            raise InputError(f"{where}: coordinates must be 'relative', 'absolute' or a matrix")
        coordinates = absolute_map(n) if coordinates == "absolute" else None
    try:
        params = ChainParams(
            joints=tuple(chain_joints),
            bodies=tuple(bodies),
            gravity=tuple(gravity),
            tip=tip_name,
            tip_rotation=tip_R,
            tip_translation=tuple(tip_t),
            coordinates=coordinates,
            name=name or path.stem,
            source=str(path),
            locked=locked,
            ignored=notes.ignored,
        )
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None
    _check_inertia(params, where)
    return params


def _joint_overlay(tab: Mapping[str, Any], where: str) -> dict[str, Any]:
    """ChainJoint fields from one ``[joints.NAME]`` table of the overlay."""
    check_keys(tab, _JOINT_KEYS, where)
    out: dict[str, Any] = {}
    for key in ("stiffness", "rest", "damping", "armature"):
        if key in tab:
            out[key] = require_finite(tab[key], f"{where}.{key}")
            if key != "rest" and out[key] < 0:
                raise InputError(f"{where}.{key}: must be non-negative")
    if "actuated" in tab:
        if not isinstance(tab["actuated"], bool):
            raise InputError(f"{where}.actuated: must be true or false")
        out["actuated"] = tab["actuated"]
    if "motor" in tab:
        if not isinstance(tab["motor"], Mapping):
            raise InputError(f"{where}.motor: must be a table")
        out["motor"] = dataclass_from_mapping(Motor, tab["motor"], f"{where}.motor")
    return out


def _robot_path(overlay: Path, name: str) -> Path:
    """The robot file an overlay names: relative to the overlay, or ``example-robot-data:NAME``."""
    from repetita.models.robot_data import EXAMPLE_PREFIX, example_robot

    if name.startswith(EXAMPLE_PREFIX):
        return example_robot(name[len(EXAMPLE_PREFIX) :])
    return overlay.parent / name


def is_overlay(data: Mapping[str, Any]) -> bool:
    """True when a model TOML names a robot file (``urdf =`` or ``mjcf =``).

    Parameters
    ----------
    data : mapping
        The parsed TOML.

    Returns
    -------
    bool
    """
    return "urdf" in data or "mjcf" in data


def chain_from_overlay(
    path: str | os.PathLike, data: Mapping[str, Any] | None = None
) -> ChainParams:
    """A chain from a model overlay TOML (see the module docstring).

    Parameters
    ----------
    path : str or path-like
        The overlay file; the robot file is relative to its folder.
    data : mapping, optional
        The parsed TOML, if already read.

    Returns
    -------
    ChainParams

    Raises
    ------
    InputError
        On an unknown key, a bad value or any error of :func:`chain_from_file`.
    """
    path = Path(path)
    where = str(path)
    data = load_toml(path) if data is None else data
    check_keys(data, _OVERLAY_KEYS, where)
    if ("urdf" in data) == ("mjcf" in data):
        raise InputError(f"{where}: give exactly one of 'urdf' or 'mjcf'")
    fmt = "urdf" if "urdf" in data else "mjcf"
    if not isinstance(data[fmt], str):
        raise InputError(f"{where}.{fmt}: must be a file name")
    robot = _robot_path(path, data[fmt])

    def vec3(key):
        v = data[key]
        if not isinstance(v, list) or len(v) != 3:
            raise InputError(f"{where}.{key}: must be 3 numbers")
        return tuple(require_finite(x, f"{where}.{key}") for x in v)

    joints = data.get("joints", {})
    if not isinstance(joints, Mapping) or not all(isinstance(t, Mapping) for t in joints.values()):
        raise InputError(f"{where}.joints: must hold one table per joint")
    coords = data.get("coordinates")
    if coords is not None and not isinstance(coords, str):
        try:
            coords = np.asarray(coords, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{where}.coordinates: must be a matrix of numbers") from None
    tip = data.get("tip")
    if tip is not None and not isinstance(tip, str):
        raise InputError(f"{where}.tip: must be a frame name")
    lock_off = data.get("lock_off_path")
    if lock_off is not None:
        lock_off = require_finite(lock_off, f"{where}.lock_off_path")
    return chain_from_file(
        robot,
        tip=tip,
        tip_offset=vec3("tip_offset") if "tip_offset" in data else (0.0, 0.0, 0.0),
        gravity=vec3("gravity") if "gravity" in data else None,
        joints=joints,
        coordinates=coords,
        name=data.get("name") or path.stem,
        fmt=fmt,
        where=where,
        lock_off_path=lock_off,
    )
