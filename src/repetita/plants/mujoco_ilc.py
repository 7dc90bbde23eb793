"""The redundant 3R arm of seed 002 on MuJoCo, under its Cartesian feedback, as an ILC plant.

:class:`MujocoRedundantPlant` runs the same trial as
:class:`~repetita.plants.model_ilc.RedundantArmPlant` (from rest at ``q0``,
``resets = True``, the law of eq. 18 with the learned task-frame
feedforward ``v``), but the arm is MuJoCo's, exported by
:func:`repetita.models.mjcf_export.to_mjcf` from the model with the plant's
link masses and inertias (:class:`~repetita.plants.ilc_params.ILCPlantParams`),
with Coulomb friction (``frictionloss``) and armature on the motor joints.

The feedback is a digital controller: every physics step of
``dt / substeps`` (1 ms by default) it reads the state, evaluates eq. 18 on
the *model's* kinematics (the plant and the model share them) with the
desired path at that instant and the feedforward interpolated linearly
between its samples, and holds the generalised force ``u`` (absolute
coordinates; the tendons of the MJCF turn it into the motor torques
``Tᵀ u`` of eq. 20) over the step. The compiled plant instead integrates the
feedback in continuous time.

With :attr:`~repetita.plants.ilc_params.ILCPlantParams.sensor` the
feedback reads the motor-joint encoders through a
:class:`~repetita.plants.sensors.SensorModel` at the feedback rate
(quantised, delayed angles and the filtered difference as the velocity),
turned into absolute coordinates as the true state is; without it (the
default) the feedback reads the true state, bit for bit as before.

The recorded states are ``x = (q, M̂(q) q̇)`` with ``M̂`` the *model's* mass
matrix, so that every signal of the trial (``Trial.extras``) is computed by
the same code as on the compiled plant. The model-based learning laws
linearise :attr:`MujocoRedundantPlant.model_plant`, the compiled plant of the
nominal model, never this plant.
"""

from __future__ import annotations

from functools import cached_property

import casadi as cs
import numpy as np

from repetita.models import Arm
from repetita.models.mjcf_export import coordinate_matrix, to_mjcf
from repetita.plants.ilc_params import ILCPlantParams, plant_arm
from repetita.plants.mismatch import for_joints
from repetita.plants.mjcf_chain import actuator_note, chain_mjcf
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.plants.mujoco_engine import DEFAULT_INTEGRATOR, require_mujoco, went_unstable
from repetita.plants.sensors import SensorModel
from repetita.plants.steps import loop_substeps

__all__ = ["DEFAULT_SUBSTEPS", "MujocoRedundantPlant"]

#: Physics and feedback steps per 25 ms learning sample: a 1 kHz controller.
DEFAULT_SUBSTEPS = 25


class MujocoRedundantPlant(RedundantArmPlant):
    """The closed loop of eq. 18 on MuJoCo's arm (module docstring).

    Parameters
    ----------
    model : Arm
        The nominal model (absolute angles, generalised-force input).
    path : CartesianPath
    gains : CartesianGains, optional
    q0 : array_like, shape (n,), optional
    params : ILCPlantParams, optional
        The plant's mismatch, friction, integrator and steps per sample.
    dt : float
        Learning sample time, s.
    avoidance : SingularityAvoidance, optional

    Attributes
    ----------
    arm : Arm
        The model (its kinematics give the recorded signals).
    model_plant : RedundantArmPlant
        The compiled plant of the model, for the model-based laws.
    mjcf : str
        The plant's MJCF.
    """

    def __init__(
        self,
        model: Arm,
        path,
        gains=None,
        q0=None,
        *,
        params: ILCPlantParams | None = None,
        dt: float = 0.025,
        avoidance=None,
    ):
        mujoco = require_mujoco()
        self._mj = mujoco
        self.params = p = ILCPlantParams(engine="mujoco") if params is None else params
        n = model.n
        coulomb = np.asarray(for_joints(p.coulomb or (0.0,), n, "coulomb"), float)
        armature = np.asarray(for_joints(p.armature or (0.0,), n, "armature"), float)
        arm_params = plant_arm(model.params, p)
        # The nominal model's own simulation (its default substeps), for the model-based laws.
        self.model_plant = RedundantArmPlant(model, path, gains, q0, dt=dt, avoidance=avoidance)
        substeps = p.substeps or max(
            DEFAULT_SUBSTEPS, loop_substeps(Arm(arm_params), self.model_plant, dt)
        )
        q0 = self.model_plant.q0  # the model's start, computed once
        super().__init__(
            model,
            path,
            gains,
            q0,
            dt=dt,
            substeps=substeps,
            avoidance=avoidance,
            torque_limit=p.torque_limit,
        )
        h = self.dt / substeps
        integrator = p.integrator or DEFAULT_INTEGRATOR
        if hasattr(arm_params, "links"):
            self.mjcf = to_mjcf(arm_params, timestep=h, integrator=integrator)
            self._T = coordinate_matrix(arm_params)
            self.notes = ()
        else:
            # Friction and armature on the model coordinates, as springs and dampers.
            self.mjcf = chain_mjcf(
                arm_params,
                timestep=h,
                integrator=integrator,
                frictionloss=coulomb,
                armature=armature,
            )
            self._T = np.linalg.inv(arm_params.coordinate_map)
            self.notes = tuple(filter(None, [actuator_note(model.params)]))
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
        if hasattr(arm_params, "links"):
            # Friction and rotor inertia sit on the motor joints (the hinges), not
            # on the absolute angles the MJCF's tendons carry.
            self.model.dof_frictionloss[:] = coulomb
            self.model.dof_armature[:] = armature
        self.data = mujoco.MjData(self.model)
        self._Ti = np.linalg.inv(self._T)
        # Desired path at the start of every physics step.
        n_steps = (self.t.size - 1) * substeps
        ts = np.arange(n_steps) * h
        pd, vd, _, phi = path.sample(ts)
        self._step_ref = np.column_stack([pd, vd, phi.reshape(n_steps, -1)])
        self._step_lambda = (np.arange(n_steps) % substeps) / substeps
        # The encoders at the feedback rate; counts per joint revolution.
        self.sensor = None if p.sensor is None else SensorModel(p.sensor, np.ones(n), h)

    @cached_property
    def _law_qqd(self) -> cs.Function:
        """``(q, q̇, ref, v) -> u``: eq. 18 from joint velocities (ref: p_d, v_d, frame)."""
        arm, n, d = self.arm, self.arm.n, self.task_dim
        q, qd = cs.SX.sym("q", n), cs.SX.sym("qd", n)
        ref, v = cs.SX.sym("ref", self._width), cs.SX.sym("v", d)
        x = cs.vertcat(q, arm.cs_momentum(q, qd))
        u = self._law(x, ref[0:d], ref[d : 2 * d], ref[2 * d :], v)[0]
        return cs.Function("law_qqd", [cs.vertcat(q, qd, ref, v)], [u])

    def simulate(self, feedforward: np.ndarray) -> np.ndarray:
        """States ``(q, M̂(q) q̇)`` at the sample times, shape (N, 2n).

        Parameters
        ----------
        feedforward : ndarray, shape (N, 2)
            Task-frame feedforward force v at the sample times, N; linear in
            time between samples.

        Returns
        -------
        ndarray, shape (N, 2n)
            Row 0 is :attr:`x0`.
        """
        mj = self._mj
        v = np.asarray(feedforward, float)
        S, N, n = self.substeps, self.t.size, self.arm.n
        lam = self._step_lambda[:, None]
        k = np.repeat(np.arange(N - 1), S)
        v_steps = (1 - lam) * v[k] + lam * v[k + 1]
        inputs = np.hstack([self._step_ref, v_steps])
        m, d = self.model, self.data
        mj.mj_resetData(m, d)
        d.qpos[:] = self._Ti @ self.q0
        law = self._law_qqd
        T = self._T
        qs = np.empty((N, n))
        qds = np.empty((N, n))
        qs[0], qds[0] = self.q0, 0.0
        buf = np.empty(2 * n + self._width + self.task_dim)
        sensor = self.sensor
        if sensor is not None:
            sensor.reset(d.qpos)  # at rest at q0 since long before the trial
        for i in range(inputs.shape[0]):
            if sensor is None:
                buf[:n] = T @ d.qpos
                buf[n : 2 * n] = T @ d.qvel
            else:
                theta, theta_dot = sensor.measure(d.qpos[None, :])
                buf[:n] = T @ theta[0]
                buf[n : 2 * n] = T @ theta_dot[0]
            buf[2 * n :] = inputs[i]
            d.ctrl[:] = law(buf).full().ravel()
            mj.mj_step(m, d)
            if (i + 1) % S == 0:
                j = (i + 1) // S
                qs[j], qds[j] = T @ d.qpos, T @ d.qvel
        # MuJoCo restarts an unstable simulation from rest: the states after it
        # are finite but not the arm's, so the trial is reported as blown up.
        if went_unstable(d) or not (np.all(np.isfinite(qs)) and np.all(np.isfinite(qds))):
            return np.full((N, 2 * n), np.nan)
        return np.hstack([qs, self.arm.momentum(qs, qds)])

    def lifted_jacobian(self, feedforward: np.ndarray | None = None) -> np.ndarray:
        """The *model's* lifted linearisation (:attr:`model_plant`), shape (2N, 2N).

        Parameters
        ----------
        feedforward : ndarray, shape (N, 2), optional
            Feedforward of the trial to linearise along; default zero.

        Returns
        -------
        ndarray, shape (2N, 2N)
        """
        return self.model_plant.lifted_jacobian(feedforward)

    def trial_sensitivities(self, feedforward: np.ndarray | None = None):
        """The *model's* per-interval sensitivities (:attr:`model_plant`).

        Parameters
        ----------
        feedforward : ndarray, shape (N, d), optional
            Feedforward of the trial to linearise along; default zero.

        Returns
        -------
        tuple of ndarray
            ``(A, B0, B1, C)`` of
            :meth:`~repetita.plants.model_ilc.RedundantArmPlant.trial_sensitivities`.
        """
        return self.model_plant.trial_sensitivities(feedforward)
