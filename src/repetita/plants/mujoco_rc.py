"""The simulated SCARA on MuJoCo: a plant whose physics repetita did not write.

:class:`MujocoScaraPlant` is a drop-in for
:class:`~repetita.plants.model_rc.ScaraPlant` (same settings, same
:class:`~repetita.plants.protocol.Plant` protocol with ``resets = False``, same
:class:`~repetita.plants.protocol.Trial` signals), selected by
``engine = "mujoco"`` in the plant TOML. The arm is the MJCF of
:func:`repetita.models.mjcf_export.to_mjcf` built from the nominal model with
the plant's mismatch:

* link masses and inertias times ``mass_scale`` / ``inertia_scale``;
* joint springs plus ``extra_stiffness``; the viscous and back-EMF damping μ
  times ``damping_scale``, on the coordinate the motor drives (joint 2's is
  the absolute angle, a fixed tendon);
* motor gains times ``gain_scale``, actuator input clipped at
  ``voltage_limit`` (MuJoCo's ``ctrlrange``);
* Coulomb friction ``coulomb`` as MuJoCo's ``frictionloss`` (a soft
  dry-friction constraint, not the compiled plant's ``tanh`` law), and
  ``armature``;
* an optional payload, a body welded at the gripper whose mass is switched
  on at the pick sample and off at the place sample (the arm is at rest
  there, so nothing jumps).

The controller is a zero-order hold at ``dt`` (500 Hz by default): each
sample's voltage is held over ``substeps`` physics steps of ``dt/substeps``
with MuJoCo's own integrator (``integrator``: ``implicitfast`` by default,
MuJoCo's recommended one, first order with the damping implicit; or ``RK4``,
the compiled plant's method, three times slower here). A whole cycle is
one call of :func:`mujoco.rollout.rollout` (one per payload phase), so no
Python runs per step. The encoders, the velocity filter and the delay are
:class:`~repetita.plants.sensors.SensorModel`, as on the compiled plant.

The ``mujoco`` package is an optional extra: ``pip install "repetita[mujoco]"``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from repetita.cycles import Cycle
from repetita.models.arm import Arm, ArmParams
from repetita.models.mjcf_export import coordinate_matrix, to_mjcf
from repetita.plants.mjcf_chain import actuator_note, chain_mjcf
from repetita.plants.model_rc import _mismatched_chain
from repetita.plants.mujoco_engine import DEFAULT_INTEGRATOR, require_mujoco, went_unstable
from repetita.plants.rc_params import ScaraPlantParams
from repetita.plants.sampled import _SampledCyclePlant
from repetita.plants.sensors import SensorModel
from repetita.plants.steps import mode_substeps

__all__ = ["MujocoScaraPlant", "scara_plant_arm"]


def scara_plant_arm(nominal: ArmParams, params: ScaraPlantParams) -> ArmParams:
    """The nominal arm with the plant's mismatch, as MJCF needs it.

    Masses and inertias are scaled, ``extra_stiffness`` is added to the
    springs, the motor gain ``kt g / R`` is scaled through ``kt`` and the
    damping (viscous plus back-EMF) is scaled and carried by the motor, so
    that it acts on the coordinate the motor drives.

    Parameters
    ----------
    nominal : ArmParams
        A voltage-driven arm (the ``scara`` preset).
    params : ScaraPlantParams

    Returns
    -------
    ArmParams
    """
    if nominal.n != 2 or nominal.input_kind != "voltage":
        raise ValueError("the SCARA plant needs a 2-joint voltage-driven arm")
    links = []
    for j, lk in enumerate(nominal.links):
        mot = lk.motor
        motor = dataclasses.replace(
            mot,
            kt=mot.kt * params.gain_scale[j],
            damping=(lk.damping + mot.back_emf_damping) * params.damping_scale[j],
        )
        links.append(
            dataclasses.replace(
                lk,
                mass=lk.mass * params.mass_scale[j],
                inertia=lk.inertia * params.inertia_scale[j],
                stiffness=lk.stiffness + params.extra_stiffness[j],
                damping=0.0,
                motor=motor,
            )
        )
    return dataclasses.replace(nominal, links=tuple(links), name=f"{nominal.name}-mujoco")


class MujocoScaraPlant(_SampledCyclePlant):
    """The SCARA plant simulated by MuJoCo (module docstring).

    Parameters
    ----------
    cycle : Cycle
        The desired cycle, for the nominal model (``cycle.arm``).
    params : ScaraPlantParams
        Mismatch, friction, payload and sensors; ``engine`` is not read here.
    x0 : ndarray, shape (2n,), optional
        Initial ``(q, q̇)`` of the n joints (rad, rad/s); default the cycle's state
        at t = 0.

    Attributes
    ----------
    resets : bool
        False: no reset between cycles.
    reference : ndarray, shape (N, 2n)
        Desired ``(q, q̇)`` at the samples.
    pick_index, place_index : int
        Samples of the pick and the place.
    mjcf : str
        The MJCF text of the plant's arm.
    """

    def __init__(self, cycle: Cycle, params: ScaraPlantParams | None = None, x0=None):
        mujoco = require_mujoco()
        self._mj = mujoco
        self.cycle = cycle
        params = ScaraPlantParams() if params is None else params
        self.params = p = params.for_joints(cycle.arm.n)
        if p.flexible is not None:
            raise ValueError("the flexible link is not available on the MuJoCo plant")
        self._sample_cycle(cycle, p.dt)
        self.n = cycle.arm.n
        nominal = cycle.arm.params
        payload = p.payload
        integrator = p.integrator or DEFAULT_INTEGRATOR
        if hasattr(nominal, "joints"):
            if payload is not None:
                raise ValueError("a payload on the MuJoCo plant needs a planar arm")
            chain, gains = _mismatched_chain(nominal, p)
            self.substeps = p.substeps or mode_substeps(Arm(chain), self.reference[0], p.dt)
            act = [i for i, jt in enumerate(nominal.joints) if jt.actuated]
            self.mjcf = chain_mjcf(
                chain,
                timestep=p.dt / self.substeps,
                integrator=integrator,
                gains=[gains[i] for i in act],
                input_limit=p.voltage_limit,
                frictionloss=p.coulomb,
                armature=p.armature,
            )
            # MuJoCo's θ = S q: the state maps as q = S⁻¹ θ.
            self._T = np.linalg.inv(nominal.coordinate_map)
            gear = [jt.motor.gear if jt.motor else 1.0 for jt in nominal.joints]
            self.notes = tuple(filter(None, [actuator_note(nominal)]))
        else:
            arm_params = scara_plant_arm(nominal, p)
            self.substeps = p.substeps or mode_substeps(Arm(arm_params), self.reference[0], p.dt)
            self.mjcf = to_mjcf(
                arm_params,
                timestep=p.dt / self.substeps,
                integrator=integrator,
                frictionloss=p.coulomb,
                armature=p.armature,
                voltage_limit=p.voltage_limit,
                payload=payload,
            )
            self._T = coordinate_matrix(arm_params)
            gear = [lk.motor.gear for lk in nominal.links]
            self.notes = ()
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        # One kinematic chain: constraint islands only cost time (15 % measured).
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
        self.data = mujoco.MjData(self.model)
        self._Ti = np.linalg.inv(self._T)
        self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self._nstate = mujoco.mj_stateSize(self.model, self._spec)
        # Offsets of qpos and qvel in a full-physics state vector.
        self._iq = mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_TIME)
        self._iv = self._iq + self.model.nq
        self._payload_id = (
            None
            if payload is None
            else mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "payload")
        )
        if self._payload_id is not None:
            self._payload_on = (
                float(self.model.body_mass[self._payload_id]),
                self.model.body_inertia[self._payload_id].copy(),
            )
        self.sensor = SensorModel(p.sensor, gear, p.dt)
        self.reset(x0)

    # -- the protocol --------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The current ``(q, q̇)`` in the arm's coordinates, shape (2n,)."""
        return self._x.copy()

    def _place(self, x0: np.ndarray) -> None:
        """The state at ``(q, q̇)`` (2n,); MuJoCo's warm start cleared."""
        self._x = x0.copy()
        self._warm = np.zeros(self.model.nv)

    def _advance(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One cycle on; see :class:`~repetita.plants.sampled._SampledCyclePlant`.

        MuJoCo's own solver keeps its warm start from the cycle's end; the
        gripper path is the nominal arm's forward kinematics of the true ``q``. The
        states are ``(q, q̇)``, so the joint velocities for the speed-limit check
        are their second half.
        """
        X, self._warm = self._cycle(u)
        self._x = X[-1].copy()
        x = X[:-1]
        return x, self.cycle.arm.end_effector(x[:, : self.n]), x[:, self.n :]

    # -- simulation ------------------------------------------------------------------------
    def _phases(self) -> list[tuple[int, int, bool]]:
        """``(start, stop, payload held)`` sample ranges of one cycle."""
        if self._payload_id is None:
            return [(0, self.N, False)]
        a, b = self.pick_index, self.place_index
        if a <= b:
            cuts = [(0, a, False), (a, b, True), (b, self.N, False)]
        else:  # the cycle starts while the payload is held
            cuts = [(0, b, True), (b, a, False), (a, self.N, True)]
        return [c for c in cuts if c[1] > c[0]]

    def _set_payload(self, held: bool) -> None:
        mass, inertia = self._payload_on
        self.model.body_mass[self._payload_id] = mass if held else 0.0
        self.model.body_inertia[self._payload_id] = inertia if held else 0.0

    def _cycle(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mj, S = self._mj, self.substeps
        state = np.zeros(self._nstate)
        d = self.data
        mj.mj_resetData(self.model, d)
        n = self.n
        d.qpos[:] = self._Ti @ self._x[:n]
        d.qvel[:] = self._Ti @ self._x[n:]
        mj.mj_getState(self.model, d, state, self._spec)
        out = [self._x[None]]
        warm = self._warm
        unstable = False
        for start, stop, held in self._phases():
            if self._payload_id is not None:
                self._set_payload(held)
            ctrl = np.repeat(u[start:stop], S, axis=0)[None]
            states, _ = mj.rollout.rollout(
                self.model, d, state[None], ctrl, initial_warmstart=warm[None]
            )
            states = states[0, S - 1 :: S]
            out.append(
                np.hstack(
                    [
                        states[:, self._iq : self._iq + n] @ self._T.T,
                        states[:, self._iv : self._iv + n] @ self._T.T,
                    ]
                )
            )
            state = states[-1]
            warm = d.qacc_warmstart.copy()
            unstable = unstable or went_unstable(d)
        X = np.vstack(out)
        if unstable:
            # MuJoCo restarted the unstable simulation from rest: the states
            # after it are finite but not the arm's; the cycle blew up.
            X[1:] = np.nan
        return X, warm
