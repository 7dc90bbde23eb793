"""A simulated plant's mismatch applied to a model's own parameters.

One function serves every plant that differs from its model by numbers
(repetitive control's :mod:`~repetita.plants.model_rc` and Cartesian
ILC's :mod:`~repetita.plants.ilc_params`), on planar arms and spatial chains
alike: the plant is the model's Hamiltonian with other masses, inertias,
springs and dampers, built by ``dataclasses.replace`` on the model's links
(planar :class:`~repetita.models.arm.ArmParams`) or on its bodies and joints
(:class:`~repetita.models.chain.ChainParams`). Motors are left as they are.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["for_joints", "mismatched_params", "per_joint_values"]


def per_joint_values(value, name: str) -> tuple[float, ...]:
    """A plant file's per-joint setting as a tuple of finite floats.

    Parameters
    ----------
    value : float or sequence of float
        One number, or one per joint.
    name : str
        The setting, for the message.

    Returns
    -------
    tuple of float

    Raises
    ------
    ValueError
        For an entry that is not a finite number (a string, a boolean, NaN).
    """
    items = value if isinstance(value, list | tuple | np.ndarray) else [value]
    out = []
    for v in np.asarray(items, dtype=object).ravel():
        ok = isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
        if not ok or not math.isfinite(v):
            raise ValueError(f"{name} needs finite numbers, one per joint; got {v!r}")
        out.append(float(v))
    return tuple(out)


def mismatched_params(nominal, mass_scale, inertia_scale, extra_stiffness, damping_scale):
    """``nominal`` with per-joint mass, inertia, spring and damper changes.

    Parameters
    ----------
    nominal : ArmParams or ChainParams
        The model: a planar arm (its links) or a spatial chain (joint ``j``
        and the body it moves).
    mass_scale : sequence of float, length n
        Factor on each link's (body's) mass.
    inertia_scale : sequence of float, length n
        Factor on each link's moment of inertia about its centre of mass (a
        body's whole 3×3 inertia tensor).
    extra_stiffness : sequence of float, length n
        Stiffness added to each joint's spring, N m/rad (N/m on a prismatic joint).
    damping_scale : sequence of float, length n
        Factor on each joint's viscous damping (a motor's back-EMF damping,
        kept with the motor, is not scaled).

    Returns
    -------
    ArmParams or ChainParams
        Same type as ``nominal``, same name.

    Raises
    ------
    ValueError
        When a list does not have one value per joint, or a changed value is
        not valid for the model (e.g. a negative spring).
    """
    from repetita.models.chain import ChainParams

    n = nominal.n
    lists = {
        "mass_scale": mass_scale,
        "inertia_scale": inertia_scale,
        "extra_stiffness": extra_stiffness,
        "damping_scale": damping_scale,
    }
    for name, values in lists.items():
        if len(values) != n:
            raise ValueError(f"{name} needs {n} values, one per joint, not {len(values)}")
    per_joint = list(zip(mass_scale, inertia_scale, extra_stiffness, damping_scale, strict=True))
    if not isinstance(nominal, ChainParams):
        links = tuple(
            dataclasses.replace(
                lk,
                mass=lk.mass * ms,
                inertia=lk.inertia * js,
                stiffness=lk.stiffness + k,
                damping=lk.damping * c,
            )
            for lk, (ms, js, k, c) in zip(nominal.links, per_joint)
        )
        return dataclasses.replace(nominal, links=links)
    joints, bodies = [], []
    for jt, body, (ms, js, k, c) in zip(nominal.joints, nominal.bodies, per_joint, strict=True):
        joints.append(dataclasses.replace(jt, stiffness=jt.stiffness + k, damping=jt.damping * c))
        inertia = np.asarray(body.inertia) * js
        bodies.append(dataclasses.replace(body, mass=body.mass * ms, inertia=inertia))
    return dataclasses.replace(nominal, joints=tuple(joints), bodies=tuple(bodies))


def for_joints(values, n: int, name: str) -> tuple[float, ...]:
    """A per-joint setting for ``n`` joints: one value for all of them, or one each.

    Parameters
    ----------
    values : tuple of float
        From :func:`per_joint_values`: one entry (the same on every joint) or ``n``.
    n : int
        Joints of the arm.
    name : str
        The setting, for the message.

    Returns
    -------
    tuple of float, length n

    Raises
    ------
    ValueError
        For another length.
    """
    values = tuple(values)
    if len(values) == 1:
        return values * n
    if len(values) != n:
        raise ValueError(
            f"{name} needs {n} values, one per joint (or one for all), not {len(values)}"
        )
    return values


def one_value_lists(data: dict, keys) -> dict:
    """A plant file's per-joint keys given as one bare number, as a list of that one value.

    ``mass_scale = 1.05`` means the same as ``mass_scale = [1.05]``: one value for
    every joint (the parameters' ``for_joints``). Wrapping it here lets the strict
    type check of the file (:func:`repetita.config.check_types`) see the list it
    expects, while a string or a boolean is still refused there.

    Parameters
    ----------
    data : dict
        The plant table, changed in place.
    keys : iterable of str
        The per-joint keys.

    Returns
    -------
    dict
        ``data``.
    """
    for key in keys:
        value = data.get(key)
        if isinstance(value, int | float) and not isinstance(value, bool):
            data[key] = [value]
    return data
