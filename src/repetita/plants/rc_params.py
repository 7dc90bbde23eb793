"""The parameters of a run-on (repetitive-control) plant and their TOML reader."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from repetita.config import require_finite
from repetita.models.mjcf_export import Payload
from repetita.plants.mismatch import for_joints, one_value_lists, per_joint_values
from repetita.plants.sensors import SensorParams, pop_sensor_table

__all__ = ["ENGINES", "FlexibleLink", "ScaraPlantParams", "plant_params_from_mapping"]


#: No-load current of the Maxon RE30 60 W 24 V motor (catalogue no. 310007), A.
#: Times the torque constant it is the motor's own friction torque, 2.2 mNm.
RE30_NO_LOAD_CURRENT = 0.0856


@dataclass(frozen=True)
class FlexibleLink:
    """Link 2 as two rigid bodies joined by a torsional spring (the bending of seed 000 §5.2).

    Attributes
    ----------
    split : float
        Where the hinge sits, as a fraction of link 2's length (default 0.5).
    frequency : float
        Natural frequency of the distal part on the hinge spring with the
        proximal part held, Hz. Default 15 Hz: the 18 × 1.5 mm stainless tube
        of seed 000 §3.1 (EI ≈ 515 N m²) as a 0.45 m cantilever with about
        1 kg at its tip has its first bending mode near 21 Hz; the timing belt
        and the parallelogram add compliance, so somewhat lower.
    damping_ratio : float
        Structural damping ratio of that mode (default 0.02, typical of a
        bolted steel structure).
    """

    split: float = 0.5
    frequency: float = 15.0
    damping_ratio: float = 0.02

    def __post_init__(self):
        if not 0.05 <= self.split <= 0.95:
            raise ValueError("flexible link split must lie in [0.05, 0.95]")
        if self.frequency <= 0 or self.damping_ratio < 0:
            raise ValueError("flexible link frequency must be positive and damping non-negative")


#: The per-joint (and per-link) settings of :class:`ScaraPlantParams`: lists of
#: one value per joint of the arm the plant is built for.
_PER_JOINT = (
    "extra_stiffness",
    "damping_scale",
    "gain_scale",
    "coulomb",
    "mass_scale",
    "inertia_scale",
    "armature",
)


#: Simulators of the plant (:attr:`ScaraPlantParams.engine`).
ENGINES = ("compiled", "mujoco")


@dataclass(frozen=True)
class ScaraPlantParams:
    """Mismatch, actuator and sensor settings of the simulated SCARA.

    Every default is a plausible error of the seed-000 arm, not a fitted
    value; the source of each is given. Every per-joint and per-link setting
    is a tuple of one value per joint of the arm (2 for the SCARA, the
    defaults below; 7 for the Panda of ``data/robots/panda-plant.toml``).

    Attributes
    ----------
    extra_stiffness : tuple of float
        Added stiffness on joints 1 and 2, Nm/rad. Default (0.15, 0.5): half
        of the uncertainty bounds ±0.3 and ±1.0 Nm/rad of seed 000 §3.3, with
        the positive sign that the bending of joint 2 (§5.2) suggests.
    damping_scale : tuple of float
        Factor on the damping of each joint (Table 1: 7.48, 0.56 Nms/rad).
        Default (0.95, 1.15): the back-EMF damping falls with the winding
        resistance rising as the motor warms; joint 2's belt and parallelogram
        add viscous loss that Table 1 leaves out.
    gain_scale : tuple of float
        Factor on the motor gain ``kt g / R`` (Nm/V). Default (0.93, 0.93): a
        20 K warmer copper winding (+0.39 %/K) has an 8 % higher resistance.
    coulomb : tuple of float
        Coulomb friction on each joint, Nm. Default (0.18, 0.05): the RE30's
        no-load friction ``I_0 kt`` = 2.2 mNm at the motor times the gear
        ratios 82.5 and 22.5; seed 000 §3.1 neglects it as small.
    coulomb_velocity : float
        Velocity scale of the ``tanh`` that smooths the friction sign, rad/s
        (default 0.01).
    flexible : FlexibleLink or None
        The optional bending degree of freedom of link 2 (default off).
    voltage_limit : float
        Saturation of the amplifier output, V (default 24: the motor's
        nominal voltage); for a torque-driven arm the torque limit, Nm.
    dt : float
        Sample time, s (default 0.002: the 500 Hz real-time target of seed
        000 §2.4).
    substeps : int, optional
        Physics steps per sample (RK4 on the compiled engine, MuJoCo's
        integrator on MuJoCo). Default None: from the plant arm's fastest mode
        (:func:`repetita.plants.steps.mode_substeps`), with steps of at most 1 ms
        (2 per sample of the default 2 ms).
    sensor : SensorParams
        Encoder, velocity filter and delay.
    engine : {"compiled", "mujoco"}
        Which simulator runs the plant: this module's compiled RK4 (default)
        or MuJoCo (:mod:`repetita.plants.mujoco_rc`), selected by
        :func:`repetita.plants.factory.make_scara_plant`.
    mass_scale, inertia_scale : tuple of float
        Factor on each link's mass and on its moment of inertia about its
        centre of mass (default 1: the model's). Both engines apply them.
    armature : tuple of float
        Rotor inertia reflected to each joint coordinate, kg m² (MuJoCo's
        ``armature``; default 0). The RE30's rotor, 33.3 g cm², times 82.5²
        and 22.5² would be 0.023 and 0.0017 kg m²; Table 1 leaves it out.
        MuJoCo engine only.
    integrator : {"implicitfast", "RK4"} or None
        MuJoCo's integrator (MuJoCo engine only). Default None:
        ``implicitfast``, MuJoCo's recommended integrator (first order, the
        damping implicit), three times faster than its RK4 on this arm
        (``benchmarks/bench_mujoco_plant.py``); ``RK4`` is the compiled
        plant's method, for comparisons at the integration error.
    payload : Payload or None
        A payload held at the gripper from the pick to the place of every
        cycle (:class:`~repetita.models.mjcf_export.Payload`; MuJoCo engine
        only; default none).
    """

    extra_stiffness: tuple[float, float] = (0.15, 0.5)
    damping_scale: tuple[float, float] = (0.95, 1.15)
    gain_scale: tuple[float, float] = (0.93, 0.93)
    coulomb: tuple[float, float] = (0.18, 0.05)
    coulomb_velocity: float = 0.01
    flexible: FlexibleLink | None = None
    voltage_limit: float = 24.0
    dt: float = 0.002
    substeps: int | None = None
    sensor: SensorParams = field(default_factory=SensorParams)
    engine: str = "compiled"
    mass_scale: tuple[float, float] = (1.0, 1.0)
    inertia_scale: tuple[float, float] = (1.0, 1.0)
    armature: tuple[float, float] = (0.0, 0.0)
    integrator: str | None = None
    payload: Payload | None = None

    def __post_init__(self):
        for name in _PER_JOINT:
            value = per_joint_values(getattr(self, name), name)
            if not value:
                raise ValueError(f"{name} needs finite values, one per joint")
            object.__setattr__(self, name, value)
        # One value stands for every joint (:meth:`for_joints`); the others agree.
        lengths = {len(getattr(self, name)) for name in _PER_JOINT} - {1}
        if len(lengths) > 1:
            raise ValueError(
                f"{', '.join(_PER_JOINT)} need one value per joint (or one for all), "
                "the same number"
            )
        if min(self.damping_scale) <= 0 or min(self.gain_scale) <= 0:
            raise ValueError("damping_scale and gain_scale must be positive")
        # require_finite refuses nan and ±inf by the field's name; the checks here the rest.
        velocity = require_finite(self.coulomb_velocity, "coulomb_velocity")
        if min(self.coulomb) < 0 or velocity <= 0:
            raise ValueError("coulomb must be non-negative and coulomb_velocity positive")
        limit, dt = (
            require_finite(self.voltage_limit, "voltage_limit"),
            require_finite(self.dt, "dt"),
        )
        positive = limit > 0 and dt > 0
        substeps_ok = self.substeps is None or (
            not isinstance(self.substeps, bool)
            and self.substeps >= 1
            and float(self.substeps).is_integer()
        )
        if not positive or not substeps_ok:
            raise ValueError("voltage_limit and dt must be positive, substeps a whole number >= 1")
        if min(self.mass_scale) <= 0 or min(self.inertia_scale) <= 0 or min(self.armature) < 0:
            raise ValueError("mass_scale and inertia_scale must be positive, armature >= 0")
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {', '.join(ENGINES)}, not {self.engine!r}")
        if self.integrator not in (None, "RK4", "implicitfast"):
            raise ValueError(f"integrator must be 'RK4' or 'implicitfast', not {self.integrator!r}")
        if self.engine == "compiled":
            if self.payload is not None or max(self.armature) > 0 or self.integrator is not None:
                raise ValueError('payload, armature and integrator need engine = "mujoco"')
        elif self.flexible is not None:
            raise ValueError('the flexible link needs engine = "compiled"')

    def for_joints(self, n: int) -> ScaraPlantParams:
        """These settings for an arm of ``n`` joints: a one-value list holds for every joint.

        Parameters
        ----------
        n : int

        Returns
        -------
        ScaraPlantParams

        Raises
        ------
        ValueError
            When a per-joint or per-link list has neither 1 nor ``n`` values.
        """
        changes = {name: for_joints(getattr(self, name), n, name) for name in _PER_JOINT}
        return dataclasses.replace(self, **changes)

    @classmethod
    def nominal(cls, **changes) -> ScaraPlantParams:
        """No mismatch, ideal sensors: the nominal model sampled at 500 Hz.

        Parameters
        ----------
        **changes
            Fields to set on top of the nominal values (e.g. ``dt=...``); an
            unknown field raises :class:`TypeError`.

        Returns
        -------
        ScaraPlantParams
        """
        base = cls(
            extra_stiffness=(0.0, 0.0),
            damping_scale=(1.0, 1.0),
            gain_scale=(1.0, 1.0),
            coulomb=(0.0, 0.0),
            sensor=SensorParams(counts_per_rev=0.0, delay=0),
        )
        return dataclasses.replace(base, **changes)


def plant_params_from_mapping(mapping, where: str = "plant") -> ScaraPlantParams:
    """:class:`ScaraPlantParams` from a TOML mapping; unknown keys are errors.

    Top-level keys are the fields of :class:`ScaraPlantParams` (per-joint and
    per-link settings as lists of one number per joint, or one number for
    all; ``torque_limit`` is another name of ``voltage_limit`` for a
    torque-driven arm); the tables ``[sensor]``,
    ``[payload]`` and ``[flexible]`` hold :class:`SensorParams`,
    :class:`Payload` and :class:`FlexibleLink` (an empty ``[flexible]``
    table switches the flexible link on with its defaults).

    Parameters
    ----------
    mapping : mapping
        The ``[plant]`` table of a TOML file.
    where : str
        Location named in error messages.

    Returns
    -------
    ScaraPlantParams

    Raises
    ------
    InputError
        On an unknown key or invalid values.
    """
    from repetita.config import dataclass_from_mapping
    from repetita.errors import InputError

    data = dict(mapping)
    if "torque_limit" in data:
        # The same saturation, named for a torque-driven arm.
        if "voltage_limit" in data:
            raise InputError(f"{where}: give voltage_limit or torque_limit, not both")
        data["voltage_limit"] = data.pop("torque_limit")
    one_value_lists(data, _PER_JOINT)
    overrides = pop_sensor_table(data, where)
    if "payload" in data:
        overrides["payload"] = dataclass_from_mapping(
            Payload, data.pop("payload"), f"{where} [payload]"
        )
    if "flexible" in data:
        overrides["flexible"] = dataclass_from_mapping(
            FlexibleLink, data.pop("flexible"), f"{where} [flexible]"
        )
    return dataclass_from_mapping(ScaraPlantParams, data, where, **overrides)
