"""Identification of the plant's mismatch from the measured cycles (the model law's model)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from repetita.models.arm import Arm
from repetita.signals.savgol import savgol_periodic

__all__ = ["MismatchEstimate", "identify_mismatch"]


@dataclass(frozen=True)
class MismatchEstimate:
    """Per-joint mismatch of the plant against the nominal model, from data.

    Attributes
    ----------
    gain_scale : ndarray, shape (n,)
        Factor on the motor gain ``kt g / R``.
    extra_stiffness : ndarray, shape (n,)
        Added joint stiffness, Nm/rad (the uncertainty of seed 000 §3.3).
    extra_damping : ndarray, shape (n,)
        Added viscous damping, Nms/rad.
    coulomb : ndarray, shape (n,)
        Coulomb friction, Nm.
    residual : ndarray, shape (n,)
        RMS of the regression residual per joint, V.
    """

    gain_scale: np.ndarray
    extra_stiffness: np.ndarray
    extra_damping: np.ndarray
    coulomb: np.ndarray
    residual: np.ndarray

    def arm(self, nominal: Arm) -> Arm:
        """The nominal arm with this mismatch (Coulomb friction has no place in it and is left out).

        The estimates are clipped to a physical range: a gain factor in
        [0.5, 2], a total stiffness and damping that stay non-negative. A
        joint with a motor takes the gain factor on its torque constant and
        the damping change on the motor's damping; a joint without one (a
        torque-driven chain) takes the damping change on its own damping and
        keeps its unit gain: the gain factor has no parameter there to go to,
        and the norm-optimal update tolerates a few per cent of gain error.

        Parameters
        ----------
        nominal : Arm
            A planar arm (the ``scara`` preset) or a spatial chain, every
            joint actuated.

        Returns
        -------
        Arm
        """
        from repetita.models.chain import ChainParams

        P = nominal.params
        parts = P.joints if isinstance(P, ChainParams) else P.links
        out = []
        for j, part in enumerate(parts):
            mot = part.motor
            stiffness = max(part.stiffness + float(self.extra_stiffness[j]), 0.0)
            if mot is None:
                damping = max(part.damping + float(self.extra_damping[j]), 0.1 * part.damping)
                out.append(dataclasses.replace(part, stiffness=stiffness, damping=damping))
                continue
            gain = float(np.clip(self.gain_scale[j], 0.5, 2.0))
            damping = max(
                mot.back_emf_damping + float(self.extra_damping[j]), 0.1 * mot.back_emf_damping
            )
            new_motor = dataclasses.replace(mot, kt=mot.kt * gain, damping=damping)
            out.append(dataclasses.replace(part, stiffness=stiffness, motor=new_motor))
        field_name = "joints" if isinstance(P, ChainParams) else "links"
        return Arm(dataclasses.replace(P, **{field_name: tuple(out)}))


def identify_mismatch(
    arm: Arm,
    records,
    dt: float,
    delay: int = 0,
    *,
    window: int = 41,
    friction_velocity: float = 0.01,
    payload=None,
    held=None,
) -> MismatchEstimate:
    """Least-squares estimate of gain, stiffness, damping and friction errors.

    On the plant, ``s_g G u = M q̈ + c + (K + δ) q + (D + ΔD) q̇ + F tanh(q̇/v)``;
    the nominal inverse dynamics gives ``G u_ID = M q̈ + c + K q + D q̇`` from the
    same measured motion. Per joint therefore

        u_ID = s_g u − (δ/G) q − (ΔD/G) q̇ − (F/G) tanh(q̇/v) + b,

    linear in the unknowns. ``q``, ``q̇``, ``q̈`` come from the encoder angles
    (delay undone) by a periodic Savitzky–Golay filter (cubic, ``window``
    samples); ``u`` is the mean of the two held inputs around each sample.
    This uses the arm being fully actuated, as the cycle design does.

    Parameters
    ----------
    arm : Arm
        The nominal (voltage-driven) model.
    records : sequence of (q_meas (N, n), u (N, m))
        Recorded cycles: measured angles and the applied feedforward.
    dt : float
        Sample time, s.
    delay : int
        Measurement delay, samples.
    window : int
        Savitzky–Golay window, samples (odd).
    friction_velocity : float
        Velocity scale of the friction sign, rad/s.
    payload : Payload, optional
        Carried on the samples ``held``: there the nominal inverse dynamics is
        the loaded arm's (:func:`~repetita.hybrid.payload_arm`).
    held : ndarray of bool, shape (N,), optional
        The samples with the payload (required with ``payload``).
    """
    rows = {j: ([], []) for j in range(arm.n)}
    if payload is not None:
        from repetita.hybrid import payload_arm

        if held is None:
            raise ValueError("a payload needs the samples that hold it")
        held = np.asarray(held, bool)
        loaded = Arm(payload_arm(arm.params, payload))
    for q_meas, u in records:
        q = np.roll(np.asarray(q_meas, float), -delay, axis=0)
        # The last `delay` rows wrap to the cycle's start: drop them below.
        qs = savgol_periodic(q, window, 3)
        qd = savgol_periodic(q, window, 3, deriv=1, delta=dt)
        qdd = savgol_periodic(q, window, 3, deriv=2, delta=dt)
        u_id = arm.inverse_dynamics(qs, qd, qdd)
        if payload is not None:
            u_id[held] = loaded.inverse_dynamics(qs[held], qd[held], qdd[held])
        um = 0.5 * (u + np.roll(u, 1, axis=0))
        keep = slice(window, len(q) - window - delay)
        for j in range(arm.n):
            X = np.column_stack(
                [
                    um[:, j],
                    qs[:, j],
                    qd[:, j],
                    np.tanh(qd[:, j] / friction_velocity),
                    np.ones(len(q)),
                ]
            )
            rows[j][0].append(X[keep])
            rows[j][1].append(u_id[keep, j])
    g = np.diag(arm.G)
    out = np.zeros((5, arm.n))
    for j in range(arm.n):
        X, y = np.vstack(rows[j][0]), np.concatenate(rows[j][1])
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        a, b, c, d, _ = coef
        out[:, j] = [a, -b * g[j], -c * g[j], -d * g[j], np.sqrt(np.mean((X @ coef - y) ** 2))]
    return MismatchEstimate(*out)
