"""Plant settings of Cartesian ILC (seed 002): which engine, and how the plant
differs from the model.

Without settings :class:`~repetita.plants.model_ilc.RedundantArmPlant` runs
the model itself. With an :class:`ILCPlantParams` the arm that is simulated
has its own link masses and inertias (``mass_scale``, ``inertia_scale``, per
link) and joint springs and dampers (``extra_stiffness``, ``damping_scale``,
per joint), on a planar arm or a spatial chain (its bodies and joints, by
:func:`~repetita.plants.mismatch.mismatched_params`, the function that
repetitive control's plant uses too), and on the MuJoCo engine (planar arms)
also Coulomb friction and rotor inertia on the motor joints. The learning
laws that need a model (norm-optimal ILC and the designed filters) keep
using the nominal model (:func:`~repetita.ilc.run.make_learner`
with ``model=``).
"""

from __future__ import annotations

import dataclasses
import decimal
import math
from dataclasses import dataclass

from repetita.plants.mismatch import (
    for_joints,
    mismatched_params,
    one_value_lists,
    per_joint_values,
)
from repetita.plants.rc_params import ENGINES
from repetita.plants.sensors import SensorParams, pop_sensor_table

__all__ = [
    "LOOP_SETTINGS",
    "ILCPlantParams",
    "ilc_plant_params_from_mapping",
    "loop_setting_problem",
    "plant_arm",
]


#: The accepted range of the gain rule "arm"'s settings: largest value, unit, why.
LOOP_SETTINGS = {
    # The Nyquist frequency π/dt of the ILC plants' 25 ms sample: a faster loop
    # is not followed by its own samples. Above about 100 rad/s the simulated
    # loop already blows up (a run ends with exit status 4).
    "bandwidth": (math.pi / 0.025, "rad/s", "the Nyquist frequency of the 25 ms sample"),
    # Beyond it the slow closed-loop pole, about ω/(2ζ), is 200 times slower
    # than the bandwidth: the loop no longer settles within a trial.
    "damping_ratio": (100.0, "", "its slow pole would be 200 times slower than the bandwidth"),
}


def loop_setting_problem(name: str, value) -> str | None:
    """What is wrong with a bandwidth or damping ratio, or None when it is accepted.

    The one check of these settings, for the command line's options and the
    plant file's keys alike.

    Parameters
    ----------
    name : {"bandwidth", "damping_ratio"}
        A key of :data:`LOOP_SETTINGS`.
    value : object
        The value given.

    Returns
    -------
    str or None
        The problem in a few words (``"must be positive, got -1"``).
    """
    largest, unit, why = LOOP_SETTINGS[name]
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f"must be a number, got {value!r}"
    if isinstance(value, float) and not math.isfinite(value):
        return f"must be finite, got {value!r}"
    # Compared as given: an integer past the float range still compares exactly.
    big = isinstance(value, int) and abs(value) > 1e300  # {:g} would overflow past 1.8e308
    shown = format(decimal.Decimal(value), ".3e") if big else f"{value:g}"
    if not value > 0:
        return f"must be positive, got {shown}"
    if value > largest:
        return f"{shown} is over the limit of {largest:.4g}{' ' + unit if unit else ''} ({why})"
    return None


#: The per-joint mismatch of :class:`ILCPlantParams`, with the value that means "none".
_PER_JOINT = {
    "mass_scale": 1.0,
    "inertia_scale": 1.0,
    "extra_stiffness": 0.0,
    "damping_scale": 1.0,
}


@dataclass(frozen=True)
class ILCPlantParams:
    """The simulated arm of an ILC experiment against its model.

    Attributes
    ----------
    engine : {"compiled", "mujoco"}
        The compiled RK4 closed loop of
        :class:`~repetita.plants.model_ilc.RedundantArmPlant` (default; the
        feedback runs in continuous time) or
        :class:`~repetita.plants.mujoco_ilc.MujocoRedundantPlant` (the
        feedback is a digital controller at ``dt / substeps``).
    mass_scale, inertia_scale : tuple of float
        Factor on each link's mass and on its moment of inertia about its
        centre of mass (a chain body's 3×3 inertia tensor), one per joint;
        default ``()``: 1 on every joint.
    extra_stiffness : tuple of float
        Stiffness added to each joint's spring, N m/rad, one per joint (the
        arm's coordinates q); default ``()``: 0 on every joint.
    damping_scale : tuple of float
        Factor on each joint's viscous damping, one per joint; default
        ``()``: 1 on every joint. (The 3R arm of seed 002 has neither springs
        nor dampers; the Panda overlay has both.)
    coulomb : tuple of float
        Coulomb friction on each motor joint (the relative angles θ of seed
        002, eq. 20; a chain's model coordinates), N m, MuJoCo's
        ``frictionloss``; default ``()``: none. MuJoCo engine only.
    armature : tuple of float
        Rotor inertia reflected to each motor joint (a chain's coordinates),
        kg m², added to any armature of the arm's MJCF; default ``()``: none.
        MuJoCo engine only.
    integrator : {"implicitfast", "RK4"} or None
        MuJoCo's integrator; None is ``implicitfast``. MuJoCo engine only.
    substeps : int or None
        Physics (and feedback) steps per learning sample of 25 ms. None: 8 on
        the compiled engine (its default); on MuJoCo 25 (a 1 kHz controller),
        or more where the closed loop's fastest mode needs it
        (:func:`repetita.plants.steps.loop_substeps`).
    sensor : SensorParams or None
        What the digital feedback reads (:class:`~repetita.plants.sensors.SensorModel`:
        encoder quantisation, differenced and filtered velocity, delay), at the
        feedback rate ``dt / substeps``; the delay counts feedback steps. The
        encoders sit on the motor joints (the relative angles θ), with
        ``counts_per_rev`` per joint revolution (the 3R model has no gearbox).
        Default None: the feedback reads the true state. MuJoCo engine only
        (the compiled feedback runs in continuous time). The recorded trial
        is the true motion either way.
    gains : {"published", "arm"} or None
        The feedback gains (:func:`~repetita.plants.cartesian.select_gains`):
        eq. 29 (None, the default) or from the arm's inertia and springs at
        the start posture (:func:`~repetita.plants.cartesian.arm_gains`).
    bandwidth, damping_ratio : float or None
        ω, rad/s, and ζ of ``gains = "arm"``; None: 10 rad/s and 1.
    torque_limit : tuple of float
        The actuators' limit on each joint torque (the motor joints θ of a planar arm,
        a chain's joints), N m; default ``()``: none. The plant saturates the torque
        there, and learning keeps its prediction of the next trial's torque within it
        (:mod:`repetita.ilc.bounded`).
    """

    engine: str = "compiled"
    mass_scale: tuple[float, ...] = ()
    inertia_scale: tuple[float, ...] = ()
    coulomb: tuple[float, ...] = ()
    armature: tuple[float, ...] = ()
    integrator: str | None = None
    substeps: int | None = None
    sensor: SensorParams | None = None
    extra_stiffness: tuple[float, ...] = ()
    damping_scale: tuple[float, ...] = ()
    gains: str | None = None
    bandwidth: float | None = None
    damping_ratio: float | None = None
    torque_limit: tuple[float, ...] = ()

    def __post_init__(self):
        for name in (*_PER_JOINT, "coulomb", "armature", "torque_limit"):
            object.__setattr__(self, name, per_joint_values(getattr(self, name), name))
        if min(self.mass_scale + self.inertia_scale + self.damping_scale, default=1.0) <= 0:
            raise ValueError("mass_scale, inertia_scale and damping_scale must be positive")
        if min(self.coulomb, default=0.0) < 0 or min(self.armature, default=0.0) < 0:
            raise ValueError("coulomb and armature must be non-negative")
        if min(self.torque_limit, default=1.0) <= 0:
            raise ValueError("torque_limit must be positive (N m)")
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {', '.join(ENGINES)}, not {self.engine!r}")
        if self.integrator not in (None, "RK4", "implicitfast"):
            raise ValueError(f"integrator must be 'RK4' or 'implicitfast', not {self.integrator!r}")
        if self.substeps is not None and self.substeps < 1:
            raise ValueError("substeps must be at least 1")
        if self.engine == "compiled" and (
            max(self.coulomb, default=0.0) > 0
            or max(self.armature, default=0.0) > 0
            or self.integrator is not None
        ):
            raise ValueError('coulomb, armature and integrator need engine = "mujoco"')
        if self.engine == "compiled" and self.sensor is not None:
            raise ValueError('the sensor model needs engine = "mujoco"')
        if self.gains not in (None, "published", "arm"):
            raise ValueError(f'gains must be "published" or "arm", not {self.gains!r}')
        for name in ("bandwidth", "damping_ratio"):
            value = getattr(self, name)
            if value is None:
                continue
            if self.gains != "arm":
                raise ValueError(f'{name} applies to gains = "arm" only')
            problem = loop_setting_problem(name, value)
            if problem is not None:
                raise ValueError(f"{name} {problem}")


def plant_arm(nominal, params: ILCPlantParams):
    """The nominal arm with the plant's masses, inertias, springs and dampers.

    Parameters
    ----------
    nominal : ArmParams or ChainParams
        A planar arm (its links) or a spatial chain (its bodies and joints).
    params : ILCPlantParams
        Each per-joint list is empty (no change) or has one entry per joint.

    Returns
    -------
    ArmParams or ChainParams
        Named ``<model>-plant``.

    Raises
    ------
    ValueError
        When a list has another length, or a changed value is not valid.
    """
    n = nominal.n
    lists = {}
    for name, neutral in _PER_JOINT.items():
        values = getattr(params, name)
        lists[name] = for_joints(values, n, name) if values else (neutral,) * n
    changed = mismatched_params(nominal, **lists)
    return dataclasses.replace(changed, name=f"{nominal.name}-plant")


def ilc_plant_params_from_mapping(mapping, where: str = "plant") -> ILCPlantParams:
    """:class:`ILCPlantParams` from a TOML mapping; unknown keys are errors.

    Parameters
    ----------
    mapping : mapping
        The plant TOML's top-level table (per-link and per-joint settings as
        lists); an optional ``[sensor]`` table holds :class:`SensorParams`.
    where : str
        Location named in error messages.

    Returns
    -------
    ILCPlantParams

    Raises
    ------
    InputError
        On an unknown key or invalid values.
    """
    from repetita.config import dataclass_from_mapping

    data = one_value_lists(dict(mapping), (*_PER_JOINT, "torque_limit"))
    overrides = pop_sensor_table(data, where)
    return dataclass_from_mapping(ILCPlantParams, data, where, **overrides)
