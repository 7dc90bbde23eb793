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

For the model-free laws (seed 002's eq. 19, P, PD) that is the projection of the update.
Norm-optimal ILC instead takes its own step with the limit as a constraint (the bounded
least-squares step, :func:`bounded_norm_optimal_step`): minimise
``q ‖e − G δv‖² + r ‖δv‖²`` subject to the predicted torque within the limit. With the
lifted map in state-space form the QP keeps the trial's states as unknowns beside ``δv``
and the map's recursion as equality constraints, so that it stays sparse and linear in
the trial's length, like the Riccati sweep of the free step.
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
    if _fits(predicted, tau, limit):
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


def _fits(predicted: np.ndarray, tau: np.ndarray, limit: np.ndarray) -> bool:
    """The predicted torque within ``limit``, or within the last torque where that was beyond."""
    return bool(
        np.all((predicted <= np.maximum(limit, tau)) & (predicted >= np.minimum(-limit, tau)))
    )


def _torque_rows(A: np.ndarray):
    """The block-diagonal ``∂τ/∂v`` of all samples, (N n, N d), sparse."""
    import scipy.sparse as sp

    return sp.block_diag(list(A), format="csc")


def bounded_norm_optimal_step(
    G, weight: float, effort: float, e: np.ndarray, tau: np.ndarray, A: np.ndarray, limit
) -> np.ndarray:
    """Norm-optimal ILC's step ``δv`` with the predicted joint torque within ``limit``.

    Minimises ``q ‖e − G δv‖² + r ‖δv‖²`` (the free step is
    ``(q GᵀG + r I)⁻¹ q Gᵀ e``) subject to ``lo ≤ τ + A δv ≤ hi`` at every sample, with
    ``hi = max(τ̄, τ)``, ``lo = min(−τ̄, τ)`` (``δv = 0`` is always feasible).

    Parameters
    ----------
    G : LiftedTrialMap or ndarray, shape (N d, N d)
        The lifted map of the law (:class:`~repetita.ilc.laws.NormOptimalLearner`).
    weight, effort : float
        ``q`` (m⁻²) and ``r`` (N⁻²).
    e : ndarray, shape (N, d)
        The last trial's task error, m.
    tau : ndarray, shape (N, n)
        The last trial's free-law joint torques, N m.
    A : ndarray, shape (N, n, d)
        ``∂τ/∂v`` per sample.
    limit : ndarray, shape (n,)
        ``τ̄``, N m.

    Returns
    -------
    ndarray, shape (N, d)
        ``δv``, N.
    """
    import scipy.sparse as sp

    from repetita.ilc.lifted import LiftedTrialMap
    from repetita.signals.bounded import box_qp

    N, d = e.shape
    hi = (np.maximum(limit, tau) - tau).ravel()
    lo = (np.minimum(-limit, tau) - tau).ravel()
    rows = _torque_rows(A)
    if not isinstance(G, LiftedTrialMap):
        G = np.asarray(G, float)
        H = weight * G.T @ G + effort * np.eye(N * d)
        return box_qp(H, -weight * G.T @ e.ravel(), rows, lo, hi).reshape(N, d)
    # z = (δv, x_1, …, x_{N−1}): x_{k+1} = A_k x_k + B0_k δv_k + B1_k δv_{k+1}, x_0 = 0,
    # and y_k = C_k x_k; the cost q Σ ‖e_k − y_k‖² + r ‖δv‖², halved.
    nx = G.A.shape[1]
    nv, ns = N * d, (N - 1) * nx
    Cs = [G.C[k + 1] for k in range(N - 1)]
    H = sp.block_diag([effort * sp.identity(nv)] + [weight * (C.T @ C) for C in Cs], format="csc")
    g = np.concatenate([np.zeros(nv)] + [-weight * C.T @ e[k + 1] for k, C in enumerate(Cs)])
    E = sp.lil_matrix((ns, nv + ns))
    for k in range(N - 1):
        r0 = k * nx
        E[r0 : r0 + nx, nv + r0 : nv + r0 + nx] = np.eye(nx)
        if k > 0:
            E[r0 : r0 + nx, nv + r0 - nx : nv + r0] = -G.A[k]
        E[r0 : r0 + nx, k * d : (k + 1) * d] = -G.B0[k]
        E[r0 : r0 + nx, (k + 1) * d : (k + 2) * d] = -G.B1[k]
    rows_z = sp.hstack([rows, sp.csc_matrix((rows.shape[0], ns))]).tocsc()
    z = box_qp(H, g, rows_z, lo, hi, equality=(E.tocsc(), np.zeros(ns)))
    return z[:nv].reshape(N, d)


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
        """The wrapped law's update within the limit.

        Norm-optimal ILC takes its bounded step (:func:`bounded_norm_optimal_step`); any
        other law has its update projected (:func:`project_feedforward`).

        Parameters
        ----------
        trial : Trial
            The last trial of :attr:`plant`.

        Returns
        -------
        ndarray, shape (N, d)
            The next feedforward, N.
        """
        from repetita.ilc.laws import NormOptimalLearner, task_error

        v_new = np.asarray(self.learner.update(trial), float)
        tau, A = self.plant.torque_sensitivity(trial)
        limit = self.plant.torque_limit
        v = np.asarray(trial.feedforward, float)
        if _fits(tau + np.einsum("kij,kj->ki", A, v_new - v), tau, limit):
            return v_new
        self.projected.append(int(trial.index))
        law = self.learner
        if isinstance(law, NormOptimalLearner):
            # The law's own step with the limit as a constraint, not its projection.
            e = task_error(trial)
            return v + bounded_norm_optimal_step(law.G, law.weight, law.effort, e, tau, A, limit)
        return project_feedforward(v_new, v, tau, A, limit)
