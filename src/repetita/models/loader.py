"""Load an arm from a preset name, a TOML file or a URDF/MJCF robot file.

Robot files and overlay TOMLs are read by :mod:`repetita.models.robot_files`.

A model TOML file looks like::

    name = "my-arm"
    angles = "absolute"      # or "relative"
    gravity = 0.0            # m/s², along −y; 0 for a horizontal plane

    [[links]]
    mass = 0.8
    length = 0.41
    com = 0.07
    inertia = 0.0233
    stiffness = 1.6          # optional, Nm/rad
    rest_angle = 0.0         # optional, rad
    damping = 0.0            # optional, Nms/rad
    motor = { kt = 0.0259, gear = 82.5, resistance = 0.611 }   # optional

Unknown keys are errors.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from repetita.config import (
    check_keys,
    check_types,
    dataclass_from_mapping,
    load_toml,
    require_finite,
)
from repetita.errors import InputError
from repetita.models.arm import Arm, ArmParams, Link, Motor
from repetita.models.chain import ChainParams
from repetita.models.presets import PRESETS
from repetita.models.robot_data import EXAMPLE_PREFIX, example_robot
from repetita.models.robot_files import chain_from_file, chain_from_overlay, is_overlay

__all__ = ["load_arm", "load_params", "params_from_mapping", "params_to_mapping"]


def params_from_mapping(data: Mapping[str, Any], where: str = "model") -> ArmParams:
    """Build :class:`ArmParams` from a TOML-like mapping (see module docstring).

    Parameters
    ----------
    data : mapping
        Keys ``name``, ``angles``, ``gravity`` (m/s²) and ``links`` (a list of
        tables with ``mass`` kg, ``length`` m, ``com`` m, ``inertia`` kg m², and
        optional ``stiffness``, ``rest_angle``, ``damping``, ``motor``).
    where : str
        Location named in error messages (file name or table).

    Returns
    -------
    ArmParams

    Raises
    ------
    InputError
        On an unknown or missing key, a non-finite number or invalid data.
    """
    check_keys(data, {"name", "angles", "gravity", "links"}, where)
    links_data = data.get("links")
    if not isinstance(links_data, list) or not links_data:
        raise InputError(f"{where}: 'links' must be a non-empty array of tables")
    links = []
    for i, lk in enumerate(links_data, start=1):
        lw = f"{where}: links[{i}]"
        if not isinstance(lk, Mapping):
            raise InputError(f"{lw}: must be a table")
        lk = dict(lk)
        motor = lk.pop("motor", None)
        for key, value in lk.items():
            if key in {"mass", "length", "com", "inertia", "stiffness", "rest_angle", "damping"}:
                lk[key] = require_finite(value, f"{lw}.{key}")
        for key in ("mass", "length", "com", "inertia"):
            if key not in lk:
                raise InputError(f"{lw}: key '{key}' is missing")
        if motor is not None:
            if not isinstance(motor, Mapping):
                raise InputError(f"{lw}.motor: must be a table")
            motor = dataclass_from_mapping(Motor, motor, f"{lw}.motor")
        links.append(dataclass_from_mapping(Link, lk, lw, motor=motor))
    kwargs = {k: data[k] for k in ("name", "angles") if k in data}
    check_types(ArmParams, kwargs, where)  # name = 42 is not a name
    if "gravity" in data:
        kwargs["gravity"] = require_finite(data["gravity"], f"{where}.gravity")
    try:
        return ArmParams(links=tuple(links), **kwargs)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None


def params_to_mapping(params: ArmParams) -> dict[str, Any]:
    """The inverse of :func:`params_from_mapping`, for writing resolved settings.

    Parameters
    ----------
    params : ArmParams

    Returns
    -------
    dict
        Plain TOML-ready types; every link field is written out in full.
    """
    links = []
    for lk in params.links:
        d = {
            "mass": lk.mass,
            "length": lk.length,
            "com": lk.com,
            "inertia": lk.inertia,
            "stiffness": lk.stiffness,
            "rest_angle": lk.rest_angle,
            "damping": lk.damping,
        }
        if lk.motor is not None:
            m = {"kt": lk.motor.kt, "gear": lk.motor.gear, "resistance": lk.motor.resistance}
            if lk.motor.damping is not None:
                m["damping"] = lk.motor.damping
            d["motor"] = m
        links.append(d)
    return {"name": params.name, "angles": params.angles, "gravity": params.gravity, "links": links}


def load_params(spec: str | os.PathLike) -> ArmParams | ChainParams:
    """Parameters from a preset name, a model TOML, an overlay TOML, a URDF or an MJCF file.

    Parameters
    ----------
    spec : str or path-like
        A preset name (``scara``, ``deluca3r``); ``example-robot-data:NAME``
        (:data:`~repetita.models.robot_data.EXAMPLE_ROBOTS`); a planar model TOML (see the
        module docstring); an overlay TOML naming a robot file (``urdf =`` or
        ``mjcf =``, see :mod:`repetita.models.robot_files`); a ``.urdf``; an
        MJCF ``.xml``.

    Returns
    -------
    ArmParams or ChainParams
        Planar arms for presets and planar TOML, spatial chains for robot files.

    Raises
    ------
    InputError
        On an unknown name, a missing file or an invalid model.
    """
    spec_s = str(spec)
    if spec_s in PRESETS:
        return PRESETS[spec_s]()
    if spec_s.startswith(EXAMPLE_PREFIX):
        return chain_from_file(example_robot(spec_s[len(EXAMPLE_PREFIX) :]), where=spec_s)
    suffix = Path(spec_s).suffix.lower()
    if suffix == ".toml":
        data = load_toml(spec_s)
        if is_overlay(data):
            return chain_from_overlay(spec_s, data)
        return params_from_mapping(data, where=spec_s)
    if Path(spec_s).exists():
        return chain_from_file(spec_s)
    if suffix in (".urdf", ".xml"):
        raise InputError(f"{spec_s}: file not found")
    known = ", ".join(sorted(PRESETS))
    raise InputError(
        f"unknown model '{spec_s}' (presets: {known}; or give a .toml, .urdf or MJCF .xml file)"
    )


def load_arm(spec: str | os.PathLike) -> Arm:
    """An :class:`Arm` from a preset name or a TOML file.

    Parameters
    ----------
    spec : str or path-like
        As for :func:`load_params`.

    Returns
    -------
    Arm
    """
    return Arm(load_params(spec))
