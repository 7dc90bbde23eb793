"""A realistic simulated SCARA: the stand-in for the hardware of seed 000.

The same plant serves any arm of n joints, planar or a spatial chain, with
torque or voltage input: the per-joint settings are lists of one value per
joint, and the mismatch is applied to the arm's own parameters (links, or a
chain's joints and bodies) with ``dataclasses.replace``; see
``docs/repetitive.md``. What follows describes the SCARA.

The plant is *not* the nominal model. It has deliberate, configurable
mismatch and the sensors of a 500 Hz real-time target (see
:mod:`repetita.plants.sensors`), and it implements the
:class:`~repetita.plants.protocol.Plant` protocol with ``resets = False``: each
:meth:`ScaraPlant.run` is one cycle that starts where the last one ended
(repetitive control, seed 000 §2.4).

Dynamics (absolute angles, momentum form, as :class:`~repetita.models.Arm`):

    ṗ = −∂H/∂q − diag(s_μ μ) q̇_motor + diag(s_g G) sat(u) − F_c tanh(q̇_motor / v_c)
        − k_b (q_b − q_2) − c_b (q̇_b − q̇_2)      (flexible link only)

with ``H`` the kinetic energy plus the springs ``½ (k_1 + δ_1) q_1² + ½ δ_2 q_2²``.
The extra stiffness ``δ_j`` is the uncertainty "stiffness on joint j" of
seed 000 §3.3 (bounds ±0.3 and ±1.0 Nm/rad) and of DESIGN.md. With the
flexible option link 2 is two rigid bodies joined by a torsional spring at
``split`` of its length: the motor and encoder see the proximal part ``q_2``,
the gripper moves with the distal part ``q_b``.

The inputs are held constant over each 2 ms sample (zero-order hold) and the
plant is advanced by classical RK4 sub-steps, compiled once with CasADi and
unrolled over one cycle with ``mapaccum``: one call per cycle.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from dataclasses import dataclass

import casadi as cs
import numpy as np

from repetita.cycles import Cycle
from repetita.models.arm import Arm, ArmParams, Link
from repetita.plants.mismatch import mismatched_params
from repetita.plants.rc_params import _PER_JOINT, ScaraPlantParams
from repetita.plants.sampled import _SampledCyclePlant
from repetita.plants.sensors import SensorModel
from repetita.plants.steps import mode_substeps

__all__ = ["ScaraPlant", "compile_function"]


def _split_link(link: Link, split: float) -> tuple[Link, Link]:
    """Two rigid parts with the mass, first and second moment of ``link``.

    Each part's centre of mass sits at its middle; the masses follow from the
    total mass and first moment, and the remaining inertia is shared in
    proportion to mass.
    """
    a = split * link.length
    b = link.length - a
    ca, cb = 0.5 * a, a + 0.5 * b
    mb = link.mass * (link.com - ca) / (cb - ca)
    ma = link.mass - mb
    if ma <= 0 or mb <= 0:
        raise ValueError("flexible link: the split leaves a part with no mass")
    j_total = link.inertia + link.mass * link.com**2
    j_rest = j_total - ma * ca**2 - mb * cb**2
    if j_rest < 0:
        raise ValueError("flexible link: the split cannot keep the link's inertia")
    ja, jb = j_rest * ma / link.mass, j_rest * mb / link.mass
    proximal = Link(mass=ma, length=a, com=ca, inertia=ja)
    distal = Link(mass=mb, length=b, com=0.5 * b, inertia=jb)
    return proximal, distal


@dataclass(frozen=True, eq=False)
class _PlantModel:
    arm: Arm  # torque-input arm (one more coordinate with the flexible link)
    xdot: cs.Function  # (x, u) -> ẋ, u in the nominal arm's input unit
    gear: np.ndarray  # motor gear ratios of the measured coordinates


def _check_lengths(p: ScaraPlantParams, n: int) -> None:
    """Every per-joint and per-link list of ``p`` has one value for each of ``n`` joints."""
    for name in _PER_JOINT:
        if len(getattr(p, name)) != n:
            raise ValueError(f"{name} needs {n} values, one per joint, not {len(getattr(p, name))}")


def _unmotored(part, gains: list, gain_scale: float):
    """``part`` (a link or a joint) without its motor, the back-EMF kept as damping.

    Appends the motor gain times ``gain_scale`` (1 without a motor) to ``gains``.
    """
    mot = part.motor
    gains.append((mot.voltage_gain if mot else 1.0) * gain_scale)
    back_emf = mot.back_emf_damping if mot else 0.0
    return dataclasses.replace(part, damping=part.damping + back_emf, motor=None)


def _mismatched(nominal, p: ScaraPlantParams, parts: str):
    """The arm with the mismatch (:func:`~repetita.plants.mismatch.mismatched_params`),
    the motors of its ``parts`` ("links" or "joints") taken out; their gains returned."""
    gains: list[float] = []
    bare = tuple(
        _unmotored(part, gains, p.gain_scale[j]) for j, part in enumerate(getattr(nominal, parts))
    )
    params = mismatched_params(
        dataclasses.replace(nominal, **{parts: bare}),
        p.mass_scale,
        p.inertia_scale,
        p.extra_stiffness,
        p.damping_scale,
    )
    return params, gains


def _mismatched_planar(nominal: ArmParams, p: ScaraPlantParams):
    """Planar arm: links with the mismatch, the motors taken out (their gains returned)."""
    params, gains = _mismatched(nominal, p, "links")
    links = list(params.links)
    if p.flexible is not None:
        prox, dist = _split_link(links[1], p.flexible.split)
        prox = dataclasses.replace(prox, stiffness=links[1].stiffness, damping=links[1].damping)
        links = [links[0], prox, dist]
    return dataclasses.replace(nominal, links=tuple(links)), gains, links


def _mismatched_chain(nominal, p: ScaraPlantParams):
    """Spatial chain: joints and bodies with the mismatch, the motors taken out.

    The same ``dataclasses.replace`` on the chain's own parameters as for the
    planar links: the plant is the model's Hamiltonian with other numbers.
    """
    return _mismatched(nominal, p, "joints")


def _build_model(nominal, p: ScaraPlantParams) -> _PlantModel:
    """The plant's torque-input arm and ``ẋ(x, u)`` for a planar arm or a chain of n joints.

    ``u`` is the nominal arm's input (volts with motors, newton metres
    without); it is saturated at ``voltage_limit`` and multiplied by the
    motor gain times ``gain_scale`` of each actuated joint.
    """
    from repetita.models.chain import ChainParams

    n = nominal.n
    _check_lengths(p, n)
    chain = isinstance(nominal, ChainParams)
    if chain:
        if p.flexible is not None:
            raise ValueError("the flexible link needs a planar 2-joint arm")
        params, gains = _mismatched_chain(nominal, p)
        actuated = [i for i, jt in enumerate(nominal.joints) if jt.actuated]
        gear = [jt.motor.gear if jt.motor else 1.0 for jt in nominal.joints]
    else:
        if p.flexible is not None and n != 2:
            raise ValueError("the flexible link needs a planar 2-joint arm")
        params, gains, links = _mismatched_planar(nominal, p)
        actuated = list(range(n))
        gear = [lk.motor.gear if lk.motor else 1.0 for lk in nominal.links]
    params = dataclasses.replace(params, name=f"{nominal.name}-plant")
    arm = Arm(params)
    n_plant = arm.n
    x = cs.SX.sym("x", 2 * n_plant)
    m = len(actuated)
    u = cs.SX.sym("u", m)
    q, pm = x[:n_plant], x[n_plant:]
    qd = arm.cs_velocity(q, pm)
    us = cs.fmin(cs.fmax(u, -p.voltage_limit), p.voltage_limit)
    tau = [0] * n_plant
    for col, j in enumerate(actuated):
        tau[j] = gains[j] * us[col]
    for j in range(n):
        if p.coulomb[j]:
            tau[j] = tau[j] - p.coulomb[j] * cs.tanh(qd[j] / p.coulomb_velocity)
    if p.flexible is not None:
        dist = links[2]
        j_hinge = dist.inertia + dist.mass * dist.com**2
        k_b = (2 * np.pi * p.flexible.frequency) ** 2 * j_hinge
        c_b = 2 * p.flexible.damping_ratio * np.sqrt(k_b * j_hinge)
        bend = k_b * (q[2] - q[1]) + c_b * (qd[2] - qd[1])
        tau[1] = tau[1] + bend
        tau[2] = tau[2] - bend
    # The plant arm has no motors: the torques above enter the momentum
    # equation directly, on every coordinate (passive joints get friction only).
    # Common subexpressions (the velocities, the sines and cosines) merged: a
    # cycle of RK4 steps runs a fifth faster, with the same floating-point
    # operations on the same operands, so the states are bit for bit the same.
    xdot = cs.cse(arm.cs_f(x) + cs.vertcat(cs.SX.zeros(n_plant), cs.vertcat(*tau)))
    fn = cs.Function("plant_xdot", [x, u], [xdot], ["x", "u"], ["xdot"])
    return _PlantModel(arm, fn, np.array(gear))


def _rk4_step(xdot: cs.Function, nx: int, dt: float, substeps: int) -> cs.Function:
    """One zero-order-hold sample of ``dt`` s by ``substeps`` RK4 steps."""
    x = cs.SX.sym("x", nx)
    u = cs.SX.sym("u", xdot.size1_in(1))
    h = dt / substeps
    y = x
    for _ in range(substeps):
        k1 = xdot(y, u)
        k2 = xdot(y + 0.5 * h * k1, u)
        k3 = xdot(y + 0.5 * h * k2, u)
        k4 = xdot(y + h * k3, u)
        y = y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return cs.Function("plant_step", [x, u], [y])


def compile_function(fn: cs.Function) -> tuple[cs.Function, bool]:
    """``fn`` compiled to machine code with the C compiler, or ``fn`` itself.

    Through :func:`repetita.models.compiled.compiled_function` at ``-O2``: the
    shared library is kept in its on-disk cache (``$REPETITA_CACHE``, default
    ``~/.cache/repetita``), keyed by the generated C code, so a plant with the
    same parameters compiles once, in any process. ``REPETITA_NO_COMPILE`` (or
    ``REPETITA_COMPILE=0``), or no working C compiler, leaves the function in
    CasADi's virtual machine, about five times slower; results are the same.

    Parameters
    ----------
    fn : casadi.Function
        The function to compile.

    Returns
    -------
    (Function, bool)
        The function to call and whether it is compiled.
    """
    from repetita.models.compiled import compiled_function

    if os.environ.get("REPETITA_NO_COMPILE"):
        return fn, False
    fast = compiled_function(fn, "-O2")
    return (fn, False) if fast is None else (fast, True)


def _plant_cycle(nominal, p: ScaraPlantParams, n_samples: int):
    """The plant's model and its function of one cycle, ``(x0, u) ↦ (states, gripper)``.

    A pure function of the parameters and of the compile settings in the
    environment, kept for the process when they hash (a chain's parameters
    hold arrays and do not): building the symbolic cycle and generating its C
    source to look it up in the on-disk cache costs about 10 ms, a tenth of
    a whole run of 40 cycles, and both laws of ``repetita demo`` or a sweep's
    jobs build the same plant again.

    Returns
    -------
    (_PlantModel, Function, Function, bool)
        The model, the cycle in CasADi's virtual machine, the function to
        call (compiled when it could be) and whether it is compiled.
    """
    from repetita.models.compiled import cache_dir

    settings = tuple(os.environ.get(v) for v in ("REPETITA_NO_COMPILE", "REPETITA_COMPILE", "CC"))
    key = (nominal, p, int(n_samples), settings, str(cache_dir()))
    try:
        hash(key)
    except TypeError:
        return _build_plant_cycle(*key)
    return _cached_plant_cycle(*key)


def _build_plant_cycle(nominal, p: ScaraPlantParams, n_samples: int, *_settings):
    """:func:`_plant_cycle` without the process cache (``_settings`` only key it)."""
    model = _build_model(nominal, p)
    nx = model.arm.nx
    step = _rk4_step(model.xdot, nx, p.dt, p.substeps)
    x0_sym = cs.MX.sym("x0", nx)
    u_sym = cs.MX.sym("u", step.size1_in(1), n_samples)
    roll = step.mapaccum("plant_cycle_map", n_samples)
    X_sym = roll(x0_sym, u_sym)
    # The gripper positions at the sample instants 0..N−1, in the same call.
    states = cs.horzcat(x0_sym, X_sym[:, :-1])
    ee = model.arm.cs_end_effector.map(n_samples)(states[: model.arm.n, :])
    vm = cs.Function("plant_cycle", [x0_sym, u_sym], [X_sym, ee])
    fn, compiled = compile_function(vm)
    return model, vm, fn, compiled


_cached_plant_cycle = functools.lru_cache(maxsize=8)(_build_plant_cycle)


class ScaraPlant(_SampledCyclePlant):
    """The simulated SCARA as a repetitive-control :class:`~repetita.plants.protocol.Plant`.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle, for the nominal model (``cycle.arm``).
    params : ScaraPlantParams
        Mismatch and sensors.
    x0 : ndarray, shape (2n,), optional
        Initial ``(q, q̇)`` of the n motor-side joints (rad, rad/s);
        default: the cycle's state at t = 0 (the arm placed at the start).

    Attributes
    ----------
    resets : bool
        False: no reset between cycles.
    reference : ndarray, shape (N, 2n)
        Desired ``(q, q̇)`` at the samples.
    pick_index, place_index : int
        Samples of the pick and the place (:func:`pick_place_indices`).
    """

    def __init__(self, cycle: Cycle, params: ScaraPlantParams | None = None, x0=None):
        self.cycle = cycle
        params = ScaraPlantParams() if params is None else params
        self.params = p = params.for_joints(cycle.arm.n)
        self._sample_cycle(cycle, p.dt)
        if p.substeps is None:
            arm = _build_model(cycle.arm.params, p).arm
            ref = self.reference[0]
            n = cycle.arm.n
            if arm.n != n:  # the flexible link: its hinge starts undeflected
                ref = np.concatenate([ref[:n], ref[n - 1 : n], ref[n:], ref[-1:]])
            p = self.params = dataclasses.replace(p, substeps=mode_substeps(arm, ref, p.dt))
        self.model, self._roll_vm, self._roll, self.compiled = _plant_cycle(
            cycle.arm.params, p, self.N
        )
        self.nx = self.model.arm.nx
        # Measured joints (the nominal arm's) and inputs; a chain's gripper is 3-D.
        self.n, self.m = cycle.arm.n, cycle.arm.m
        self._n_ee = cycle.arm.task_dim
        self._buffer = self._roll.buffer()
        self.sensor = SensorModel(p.sensor, self.model.gear, p.dt)
        from repetita.plants.joint_limits import JointLimits

        # The true velocities are worked out only for an arm whose file limits them.
        self._limited = JointLimits.of(cycle.arm) is not None
        self.reset(x0)

    @property
    def state(self) -> np.ndarray:
        """The plant's current state (its own coordinates), shape (nx,)."""
        return self._x.copy()

    def joint_state(self, q, qd) -> np.ndarray:
        """Plant state from motor-side ``q``, ``q̇`` (n,), a flexible link undeflected.

        Parameters
        ----------
        q : array_like, shape (n,)
            Motor-side joint angles, rad.
        qd : array_like, shape (n,)
            Joint velocities, rad/s.

        Returns
        -------
        ndarray, shape (2n,)
            State ``(q, p)`` of the plant's arm (n = 3 with the flexible link).
        """
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        if self.params.flexible is not None:
            q, qd = np.append(q, q[1]), np.append(qd, qd[1])
        return self.model.arm.state(q, qd)

    def _place(self, x0: np.ndarray) -> None:
        """The plant's state at ``(q, q̇)`` (2n,), the flexible link undeflected; clock at 0."""
        self._x = self.joint_state(x0[: self.n], x0[self.n :])
        self._time = 0.0

    def _cycle(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x0 = np.array(self._x, float)
        X = np.empty((self.N + 1, self.nx))
        X[0] = x0
        ee = np.empty((self.N, self._n_ee))
        # CasADi reads and writes numpy memory directly (its column-major
        # 2 × N is numpy's row-major N × 2): converting to and from DM took a
        # third of the time of a whole cycle.
        buf, evaluate = self._buffer
        u = np.ascontiguousarray(u, float)
        buf.set_arg(0, memoryview(x0))
        buf.set_arg(1, memoryview(u))
        buf.set_res(0, memoryview(X[1:]))
        buf.set_res(1, memoryview(ee))
        evaluate()
        return X, ee

    def _advance(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """One cycle on; see :class:`~repetita.plants.sampled._SampledCyclePlant`."""
        X, ee = self._cycle(u)
        self._x = X[-1].copy()
        self._time += self.N * self.dt
        x = X[:-1]
        qd = self.model.arm.split(x)[1][:, : self.n] if self._limited else None
        return x, ee, qd
