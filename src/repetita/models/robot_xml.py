"""What a robot file says before Pinocchio reads it: its errors by name, and what is ignored.

Pinocchio's parsers accept some files that are not serial arms and report
others through urdfdom's own lines on the terminal. This module reads the
XML first, with the standard library, and turns each defect into one line
that names the element at fault:

* URDF: a link that is the child of two joints (a closed loop), a negative
  mass, an inertia that is not positive semi-definite or violates the
  triangle inequality of its principal moments, a zero joint axis;
* MJCF: an ``<include>`` of a file that is not there.

It also lists, one line each, what of the file the model leaves out (MJCF
actuators, tendons and equality constraints, URDF transmissions, friction
and effort limits), so that ``repetita model`` can say so. Mimic joints are
reported by name, for :mod:`repetita.models.robot_files` to refuse unless
they leave the model.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from repetita.errors import InputError

__all__ = ["FileNotes", "check_inertia", "read_notes"]

#: Relative slack of the inertia checks: a file's inertias are typed with a
#: few digits, and the merged inertias of real links meet the inequalities
#: with room; 1e-6 of the largest moment lets rounded files through.
_INERTIA_SLACK = 1e-6


@dataclass(frozen=True)
class FileNotes:
    """What :func:`read_notes` found in a robot file.

    Attributes
    ----------
    ignored : tuple of str
        One line per kind of element the model leaves out.
    mimic : tuple of (str, str)
        Each mimic joint and the joint it follows (URDF ``<mimic>``).
    """

    ignored: tuple[str, ...] = ()
    mimic: tuple[tuple[str, str], ...] = ()


#: Largest mass (kg) and inertia entry (kg m²) of a body: a thousand tonnes, far
#: beyond any arm's link, as the bound on a CSV's numbers (repetita.io.VALUE_BOUND).
#: A body of 1e30 kg passed the conformance check and made every other result noise.
BODY_BOUND = 1e6


def check_inertia(mass: float, inertia, what: str) -> None:
    """Refuse a mass or rotational inertia that no rigid body has.

    Parameters
    ----------
    mass : float
        kg.
    inertia : array_like, shape (3, 3)
        About the centre of mass, kg m².
    what : str
        The body's name for the message.

    Raises
    ------
    InputError
        A negative, non-finite or over :data:`BODY_BOUND` mass or inertia
        entry, an inertia that is not positive semi-definite, or principal
        moments ``I₁ > I₂ + I₃`` (no mass distribution has them:
        ``I₂ + I₃ − I₁ = 2 ∫ x₁² dm ≥ 0``).
    """
    if not (np.isfinite(mass) and mass >= 0.0):
        raise InputError(f"{what}: mass {mass:g} kg must be a non-negative number")
    if mass > BODY_BOUND:
        raise InputError(f"{what}: mass {mass:g} kg is beyond {BODY_BOUND:g} kg (a typo or a unit)")
    a = np.asarray(inertia, float)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{what}: inertia must be finite")
    if np.max(np.abs(a)) > BODY_BOUND:
        raise InputError(
            f"{what}: inertia {np.max(np.abs(a)):g} kg m² is beyond {BODY_BOUND:g} kg m² "
            "(a typo or a unit)"
        )
    a = 0.5 * (a + a.T)
    moments = np.linalg.eigvalsh(a)
    slack = _INERTIA_SLACK * max(float(np.max(np.abs(moments))), 1e-300)
    if moments[0] < -slack:
        raise InputError(
            f"{what}: inertia is not positive semi-definite (principal moment "
            f"{moments[0]:.3g} kg m²)"
        )
    big, rest = moments[2], moments[0] + moments[1]
    if big > rest + slack:
        raise InputError(
            f"{what}: inertia violates the triangle inequality: principal moment "
            f"{big:.4g} kg m² exceeds the sum of the other two, {rest:.4g}"
        )


def _floats(text: str | None, count: int, default: float = 0.0) -> list[float]:
    if text is None:
        return [default] * count
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        return [np.nan] * count
    return values if len(values) == count else [np.nan] * count


def _attr(el: ET.Element, name: str) -> float:
    """A numeric attribute, 0 when absent; NaN (not zero) when it is not a number."""
    return _floats(el.get(name), 1)[0]


def _urdf(root: ET.Element, where: str) -> FileNotes:
    parent_of: dict[str, str] = {}
    ignored, mimic = [], []
    for joint in root.iter("joint"):
        name = joint.get("name", "?")
        child = joint.find("child")
        parent = joint.find("parent")
        if child is not None and parent is not None:
            c = child.get("link")
            if c in parent_of:
                raise InputError(
                    f"{where}: link '{c}' is the child of joints '{parent_of[c]}' and "
                    f"'{name}': a closed loop, and a URDF describes only trees"
                )
            parent_of[c] = name
        if joint.get("type") in ("revolute", "continuous", "prismatic"):
            axis = joint.find("axis")
            if axis is not None:
                xyz = _floats(axis.get("xyz"), 3)
                if not np.all(np.isfinite(xyz)) or np.linalg.norm(xyz) < 1e-12:
                    raise InputError(
                        f"{where}: joint '{name}' has axis '{axis.get('xyz')}': "
                        "it must be a non-zero direction"
                    )
        m = joint.find("mimic")
        if m is not None:
            mimic.append((name, m.get("joint", "?")))
    links = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name", "?")
        mass_el = inertial.find("mass")
        mass = _floats(None if mass_el is None else mass_el.get("value"), 1)[0]
        el = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        v = dict.fromkeys(keys, 0.0)
        if el is not None:
            for k in keys:
                v[k] = _floats(el.get(k), 1)[0]
        inertia = [
            [v["ixx"], v["ixy"], v["ixz"]],
            [v["ixy"], v["iyy"], v["iyz"]],
            [v["ixz"], v["iyz"], v["izz"]],
        ]
        links[name] = (mass, inertia)
        joint = parent_of.get(name)
        what = f"{where}: link '{name}'" + (f" (moved by joint '{joint}')" if joint else "")
        check_inertia(mass, inertia, what)
    if root.find("transmission") is not None:
        count = len(root.findall("transmission"))
        ignored.append(f"{count} <transmission>: the input is the joint torque or a motor overlay")
    friction = [
        j.get("name", "?")
        for j in root.iter("joint")
        if (d := j.find("dynamics")) is not None and _attr(d, "friction") != 0
    ]
    if friction:
        ignored.append(f"<dynamics friction> of {len(friction)} joints: no Coulomb friction")
    return FileNotes(tuple(ignored), tuple(mimic))


def _mjcf_includes(root: ET.Element, folder: Path, where: str, seen: set[Path]) -> None:
    for inc in root.iter("include"):
        name = inc.get("file")
        path = (folder / name).resolve() if name else None
        if path is not None and path.is_dir():
            raise InputError(f"{where}: <include file='{name}'> names a folder, not a file")
        if path is None or not path.is_file():
            raise InputError(f"{where}: <include file='{name}'> names a file that is not there")
        if path in seen:
            continue
        seen.add(path)
        try:
            sub = ET.parse(path).getroot()
        except ET.ParseError as exc:
            raise InputError(f"{where}: included {name}: not valid XML ({exc})") from None
        _mjcf_includes(sub, path.parent, where, seen)


def _mjcf(root: ET.Element, path: Path, where: str) -> FileNotes:
    _mjcf_includes(root, path.parent, where, set())
    ignored = []
    kinds = {
        "actuator": "the input is the joint torque, or a motor overlay",
        "tendon": "tendons are not modelled",
        "equality": "equality constraints are not modelled",
        "contact": "contacts are not modelled",
    }
    for tag, why in kinds.items():
        count = sum(len(list(sec)) for sec in root.iter(tag))
        if count:
            ignored.append(f"{count} <{tag}> element(s): {why}")
    loss = [j.get("name", "?") for j in root.iter("joint") if _attr(j, "frictionloss") != 0]
    if loss:
        ignored.append(f"frictionloss of {len(loss)} joints: no Coulomb friction")
    springs = [j.get("name", "?") for j in root.iter("joint") if _attr(j, "stiffness") != 0]
    if springs:
        ignored.append(
            f"stiffness of {len(springs)} joints ({', '.join(springs[:3])}"
            + (", ..." if len(springs) > 3 else "")
            + "): give springs in an overlay"
        )
    return FileNotes(tuple(ignored))


def read_notes(path: str | Path, fmt: str, where: str | None = None) -> FileNotes:
    """Check a URDF or MJCF file's XML and list what the model leaves out.

    Parameters
    ----------
    path : str or path-like
        The robot file.
    fmt : {"urdf", "mjcf"}
    where : str, optional
        Location named in error messages; default the path.

    Returns
    -------
    FileNotes

    Raises
    ------
    InputError
        On the defects of the module docstring, or XML that does not parse.
    """
    path = Path(path)
    where = where or str(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"{where}: not valid XML ({exc})") from None
    except OSError as exc:
        raise InputError(f"{where}: cannot be read ({exc.strerror})") from None
    return _urdf(root, where) if fmt == "urdf" else _mjcf(root, path, where)
