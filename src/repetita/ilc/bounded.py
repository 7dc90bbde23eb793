"""Cartesian ILC within the actuators' torque limit.

The learned feedforward of seed 002's ILC is a task-frame force ``v`` (eq. 18), but the
limit is on each joint torque, and the torque the plant applies is the feedback's and the
feedforward's together: ``u = Jᵀ Rᵀ (u′ + v) − K_D q̇ (+ eq. 33)``. Along the last
trial's states that law is linear in ``v``, so the next trial's torque is predicted
exactly as long as the states repeat:

    τ(v′) = τ + A (v′ − v),     A = ∂τ/∂v = M Jᵀ Rᵀ  (per sample),

with ``τ`` the free (unsaturated) law's torque of the last trial
(:meth:`~repetita.plants.model_ilc.RedundantArmPlant.torque_sensitivity`). Every law's
update ``v′`` is then replaced by the nearest feedforward (in the Euclidean norm of its
samples) whose prediction keeps ``|τ_j| ≤ τ̄_j`` at every sample: a QP with a block per
sample, solved once by Clarabel (:func:`repetita.signals.bounded.box_qp`), and only
when the update's own prediction leaves the limit. Where the last trial already exceeded
the limit at a sample (the feedback alone), the bound there is relaxed to the last
trial's torque, so that the update never asks for more than it had: the problem is
always feasible (``v′ = v`` satisfies it).

This is the projection of the update, not the constrained minimiser of a model-based
law's cost. For norm-optimal ILC the two differ when the bound is active: the projection
keeps the law's step where it fits and moves it the least where it does not.
"""

from __future__ import annotations

import numpy as np

__all__ = ["WithinTorqueLimit", "project_feedforward"]


def project_feedforward(
    v_new: np.ndarray, v: np.ndarray, tau: np.ndarray, A: np.ndarray, limit: np.ndarray
) -> np.ndarray:
    """The feedforward nearest ``v_new`` whose predicted joint torque is within ``limit``.

    Parameters
    ----------
    v_new : ndarray, shape (N, d)
        A law's update, N.
    v : ndarray, shape (N, d)
        The last trial's feedforward, N.
    tau : ndarray, shape (N, n)
        The last trial's free-law joint torques, N m.
    A : ndarray, shape (N, n, d)
        ``∂τ/∂v`` at each sample.
    limit : ndarray, shape (n,)
        ``τ̄`` per joint, N m.

    Returns
    -------
    ndarray, shape (N, d)
        ``v_new`` itself when its prediction is within the limit.
    """
    import scipy.sparse as sp

    from repetita.signals.bounded import box_qp

    v_new, v = np.asarray(v_new, float), np.asarray(v, float)
    N, d = v.shape
    hi = np.maximum(limit, tau)
    lo = np.minimum(-limit, tau)
    predicted = tau + np.einsum("kij,kj->ki", A, v_new - v)
    if np.all((predicted <= hi) & (predicted >= lo)):
        return v_new
    # Unknowns z = v′ − v_new, sample-major: min ½‖z‖² subject to
    # lo − τ − A (v_new − v) ≤ A z ≤ hi − τ − A (v_new − v).
    C = sp.block_diag(list(A), format="csc")
    z = box_qp(
        sp.identity(N * d, format="csc"),
        np.zeros(N * d),
        C,
        (lo - predicted).ravel(),
        (hi - predicted).ravel(),
    )
    return v_new + z.reshape(N, d)


class WithinTorqueLimit:
    """A learning law whose every update is projected within the plant's torque limit.

    Parameters
    ----------
    learner : object
        Any law with ``update(trial) -> ndarray (N, d)``
        (:mod:`repetita.ilc.laws`).
    plant : RedundantArmPlant
        With ``torque_limit`` (n,), N m, and :meth:`torque_sensitivity`.
    """

    def __init__(self, learner, plant):
        self.learner = learner
        self.plant = plant
        #: Trials whose update the limit changed (0-based trial index of the update's input).
        self.projected: list[int] = []

    def __getattr__(self, name):
        # The wrapped law's own attributes (its filters, its lifted map) stay visible.
        if name in ("learner", "plant", "projected"):
            raise AttributeError(name)
        return getattr(self.learner, name)

    def update(self, trial) -> np.ndarray:
        """The wrapped law's update, projected (:func:`project_feedforward`)."""
        v_new = np.asarray(self.learner.update(trial), float)
        tau, A = self.plant.torque_sensitivity(trial)
        out = project_feedforward(v_new, trial.feedforward, tau, A, self.plant.torque_limit)
        if out is not v_new:
            self.projected.append(int(trial.index))
        return out
