"""What both engines of a run-on plant share: the cycle sampled at the control
step, and one cycle's :class:`~repetita.plants.protocol.Trial` from its states.
"""

from __future__ import annotations

import numpy as np

from repetita.cycle_samples import pick_place_indices
from repetita.cycles import Cycle
from repetita.plants.protocol import Trial

__all__ = ["cycle_trial"]


class _SampledCyclePlant:
    """What the compiled and the MuJoCo SCARA plants share: one cycle's sample grid.

    Sets ``dt``, ``N``, the sample times and reference ``(q, q̇)`` of
    :func:`~repetita.cycle_samples.cycle_reference`, the reference
    gripper path and the pick and place samples; gives :attr:`t`,
    :meth:`initial_feedforward`, the feedforward's shape check,
    :meth:`reset` and the protocol's :meth:`run` and :meth:`simulate`.

    An engine sets ``n`` (the nominal arm's joints) and ``sensor``, and gives
    ``_place(x0)``, which sets its state to the checked ``(q, q̇)`` (2n,), ``_cycle(u)``,
    the states at the N+1 instants of one cycle from the current state first
    in a tuple, and ``_advance(u)``, which runs that cycle, keeps its end
    state and returns the states at the N samples (N, nx), the true gripper
    positions (N, d) and the true joint velocities (N, n) or None.
    """

    resets = False

    def _sample_cycle(self, cycle: Cycle, dt: float) -> None:
        from repetita.cycle_samples import cycle_reference

        self._t, self.reference = cycle_reference(cycle, dt)
        self.dt, self.N = dt, self._t.size
        self.reference_end_effector = cycle.arm.end_effector(self.reference[:, : cycle.arm.n])
        self.pick_index, self.place_index = pick_place_indices(cycle, self._t)

    @property
    def t(self) -> np.ndarray:
        """Sample times of one cycle, s, shape (N,)."""
        return self._t

    def initial_feedforward(self) -> np.ndarray:
        """The nominal model's input, held over each sample: its value mid-sample, (N, m).

        Taking the inverse-dynamics input at the middle of each hold interval
        makes the zero-order hold second-order accurate in ``dt``.
        """
        return self.cycle.zoh_input(self._t, self.dt)

    def _check(self, feedforward) -> np.ndarray:
        u = np.asarray(feedforward, float)
        m = self.cycle.arm.m
        if u.shape != (self.N, m):
            raise ValueError(f"feedforward must have shape ({self.N}, {m}), got {u.shape}")
        return u

    def reset(self, x0=None) -> None:
        """Place the arm at ``x0 = (q, q̇)`` (default: the cycle's start).

        The sensors are reset to the same state (and the compiled plant's
        clock to 0).

        Parameters
        ----------
        x0 : array_like, shape (2n,), optional
            rad and rad/s.
        """
        x0 = self.reference[0] if x0 is None else np.asarray(x0, float)
        n = self.n
        if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be {2 * n} finite numbers (q, qd) of the {n} joints")
        self._place(x0)
        self.sensor.reset(x0[:n], x0[n:])

    def simulate(self, feedforward: np.ndarray) -> np.ndarray:
        """States at the N+1 instants of one cycle from the current state, which is kept.

        Parameters
        ----------
        feedforward : ndarray, shape (N, m)
            The input of the m actuated joints held over each sample: V on a
            voltage-driven arm, N m on a torque-driven one (N on a prismatic
            joint); see ``cycle.arm.params.input_kind``.

        Returns
        -------
        ndarray, shape (N+1, nx)
            The plant's states in the coordinates of :attr:`state`, the current
            one first.
        """
        return self._cycle(self._check(feedforward))[0]

    def run(self, feedforward: np.ndarray, index: int = 0) -> Trial:
        """Run one cycle from the current state; see :class:`~repetita.plants.protocol.Trial`.

        The cycle ends where the next one starts. ``y`` is the measured
        ``(q, q̇)`` (N, 2n) and ``y_ref`` the desired one; ``x`` the true
        states in the coordinates of :attr:`state` (N, nx). ``extras`` holds
        the true joint coordinates ``q`` (N, n), rad, the true gripper
        positions ``end_effector`` (N, d), m, the applied (saturated) input
        ``u`` (N, m), ``pick_place_error`` (2,): the gripper's distance from
        the desired one at the pick and the place, m, and, where the engine
        gives them, the true joint velocities ``qd`` (N, n), rad/s.

        Parameters
        ----------
        feedforward : ndarray, shape (N, m)
            The input of the m actuated joints held over each sample, saturated
            at ``params.voltage_limit``: V on a voltage-driven arm, N m on a
            torque-driven one (N on a prismatic joint); see
            ``cycle.arm.params.input_kind``.
        index : int
            Cycle number, 0-based.

        Returns
        -------
        Trial
        """
        u = self._check(feedforward)
        x, ee, qd = self._advance(u)
        return cycle_trial(self, index, u, x, x[:, : self.n], ee, qd)


def cycle_trial(plant, index: int, u, x, q, ee, qd=None) -> Trial:
    """The :class:`~repetita.plants.protocol.Trial` of one simulated cycle of an RC plant.

    One place for what the compiled and the MuJoCo plant report: the sensor's
    view of ``q``, the saturated input and the gripper's errors at the pick and
    the place.

    Parameters
    ----------
    plant : ScaraPlant or MujocoScaraPlant
        Gives ``sensor``, ``params.voltage_limit``, ``reference``,
        ``reference_end_effector``, ``pick_index``, ``place_index`` and ``_t``.
    index : int
        Cycle number, 0-based.
    u : ndarray, shape (N, m)
        The feedforward as given (before saturation), V or N m by the arm's input kind.
    x : ndarray, shape (N, 2n)
        The true states at the samples.
    q : ndarray, shape (N, n)
        The true joint coordinates, rad.
    ee : ndarray, shape (N, d)
        The true gripper positions, m.
    qd : ndarray, shape (N, n), optional
        The true joint velocities, rad/s, for the joint-limit check
        (:mod:`repetita.plants.joint_limits`).

    Returns
    -------
    Trial
    """
    q_meas, qd_meas = plant.sensor.measure(q)
    # The gripper's distance from the desired one at the two samples that count.
    at = [plant.pick_index, plant.place_index]
    err = np.linalg.norm(ee[at] - plant.reference_end_effector[at], axis=1)
    lim = plant.params.voltage_limit
    extras = {
        "q": q,
        "end_effector": ee,
        "u": np.clip(u, -lim, lim),
        "pick_place_error": err,
    }
    if qd is not None:
        extras["qd"] = qd
    return Trial(
        index=int(index),
        t=plant._t,
        feedforward=u.copy(),
        feedback=np.zeros_like(u),
        y=np.hstack([q_meas, qd_meas]),
        y_ref=plant.reference,
        x=x,
        extras=extras,
    )
