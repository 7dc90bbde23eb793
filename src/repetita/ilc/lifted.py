"""The lifted trial map of a reset plant in state-space form, and the norm-optimal
update on it by a Riccati recursion: memory and time linear in the trial's length.

The lifted map ``G`` from the feedforward of a trial to its output is lower
block-triangular and, for a trial of N samples, dense: (dN)² numbers, 512 MB for a
100 s path of the 3R arm at 25 ms and 4.6 GB for a 60 s Panda path, twice over for
``GᵀG`` (issue 23). It is the impulse response of a time-varying linear system
with a state of size ``nx`` (the sensitivity of the arm's state), so it is kept
as that system's N matrices, and ``(q GᵀG + r I)⁻¹ q Gᵀ e`` is the solution of a
finite-horizon linear-quadratic problem, found by the backward Riccati sweep
with which Amann, Owens & Rogers (1996) implement norm-optimal ILC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve

__all__ = ["LiftedTrialMap", "RiccatiNormOptimal", "lifted_trial_map"]


@dataclass(frozen=True)
class LiftedTrialMap:
    """``y = G v`` of a trial as a time-varying linear system (N samples, d inputs).

    ``x_0 = 0``, ``x_{k+1} = A_k x_k + B0_k v_k + B1_k v_{k+1}`` (the
    feedforward is linear in time between samples) and ``y_k = C_k x_k``.
    Time-major vectors: sample k, component j at ``d k + j``, as
    :meth:`~repetita.plants.model_ilc.RedundantArmPlant.lifted_jacobian`.

    Attributes
    ----------
    A : ndarray, shape (N−1, nx, nx)
        State transition of each sample interval.
    B0, B1 : ndarray, shape (N−1, nx, d)
        Sensitivity of the state at the interval's end to the feedforward at
        its start and end, per unit of feedforward.
    C : ndarray, shape (N, d, nx)
        Output per unit of state at each sample.
    """

    A: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    C: np.ndarray

    def __post_init__(self):
        N, d, nx = self.C.shape
        if self.A.shape != (N - 1, nx, nx) or not (
            self.B0.shape == self.B1.shape == (N - 1, nx, d)
        ):
            raise ValueError("A, B0, B1 and C of a lifted map do not fit one another")

    @property
    def samples(self) -> int:
        """N, the samples of a trial."""
        return self.C.shape[0]

    @property
    def inputs(self) -> int:
        """d, the components of the feedforward (and of the output)."""
        return self.C.shape[1]

    @property
    def size(self) -> int:
        """``d N``, the side of the dense ``G``."""
        return self.samples * self.inputs

    def apply(self, v: np.ndarray) -> np.ndarray:
        """``G v`` by one forward pass, shape (N, d).

        Parameters
        ----------
        v : array_like, shape (N, d) or (dN,)
            Feedforward, time-major.

        Returns
        -------
        ndarray, shape (N, d)
        """
        v = np.asarray(v, float).reshape(self.samples, self.inputs)
        x = np.zeros(self.A.shape[1])
        y = np.zeros_like(v)
        for k in range(self.samples - 1):
            x = self.A[k] @ x + self.B0[k] @ v[k] + self.B1[k] @ v[k + 1]
            y[k + 1] = self.C[k + 1] @ x
        return y

    def apply_transpose(self, w: np.ndarray) -> np.ndarray:
        """``Gᵀ w`` by one backward (adjoint) pass, shape (N, d).

        Parameters
        ----------
        w : array_like, shape (N, d) or (dN,)
            Output-sized vector, time-major.

        Returns
        -------
        ndarray, shape (N, d)
        """
        w = np.asarray(w, float).reshape(self.samples, self.inputs)
        lam = np.zeros(self.A.shape[1])  # adjoint of x_{k+1}
        out = np.zeros_like(w)
        for k in range(self.samples - 2, -1, -1):
            lam = lam + self.C[k + 1].T @ w[k + 1]
            out[k] += self.B0[k].T @ lam
            out[k + 1] += self.B1[k].T @ lam
            lam = self.A[k].T @ lam
        return out

    def nbytes(self) -> int:
        """Bytes held by the map's arrays (linear in N)."""
        return sum(a.nbytes for a in (self.A, self.B0, self.B1, self.C))


def lifted_trial_map(plant, feedforward=None) -> LiftedTrialMap:
    """The lifted map ``G = −∂(R e)/∂v`` of ``plant`` along a trial, in state-space form.

    ``G`` maps the feedforward to the output, so that the error of the next
    trial is ``e − G Δv`` (the negated sensitivity of the task-frame error,
    the sign :class:`~repetita.ilc.laws.NormOptimalLearner` takes).

    Parameters
    ----------
    plant : RedundantArmPlant
        Gives the per-interval sensitivities of its compiled step
        (:meth:`~repetita.plants.model_ilc.RedundantArmPlant.trial_sensitivities`).
    feedforward : ndarray, shape (N, d), optional
        The trial to linearise along, N; default zero.

    Returns
    -------
    LiftedTrialMap
        ``−plant.lifted_jacobian(feedforward)`` in state-space form (that dense
        matrix is for small cases and tests only).

    Raises
    ------
    DivergenceError
        When the trial it linearises along does not stay finite.
    """
    A, B0, B1, Cx = plant.trial_sensitivities(feedforward)
    if not all(np.all(np.isfinite(a)) for a in (A, B0, B1, Cx)):
        from repetita.errors import DivergenceError

        raise DivergenceError(
            "norm-optimal ILC: the model's trial to linearise along diverged (non-finite "
            "state): the loop is faster than the plant's integration step"
        )
    return LiftedTrialMap(A, B0, B1, -Cx)


class RiccatiNormOptimal:
    """``(q GᵀG + r I)⁻¹ q Gᵀ e`` for a :class:`LiftedTrialMap` ``G``, in O(N) memory.

    The product is the minimiser ``Δv`` of ``q ‖e − G Δv‖² + r ‖Δv‖²``. With
    the state ``s_k = (x_k, Δv_k)`` of the map (its sensitivity state and the
    feedforward sample that the next interval also needs) this is a
    linear-quadratic problem with input ``Δv_{k+1}``: stage cost
    ``q |e_k − C_k x_k|² + r |Δv_k|²``, dynamics
    ``s_{k+1} = F_k s_k + H_k Δv_{k+1}`` with ``F_k = [[A_k, B0_k], [0, 0]]``,
    ``H_k = [B1_k; I]``, and ``s_0 = (0, Δv_0)`` with ``Δv_0`` free. The
    backward Riccati sweep, which does not depend on ``e``, is run once here;
    each :meth:`solve` is one backward sweep of the linear term and one
    forward pass. The minimiser is unique (``r > 0``), so the result is the
    dense formula's to round-off.

    Parameters
    ----------
    G : LiftedTrialMap
    weight : float
        q, on the error (m⁻² for the redundant-arm plant).
    effort : float
        r, on the change of feedforward (N⁻²).
    """

    def __init__(self, G: LiftedTrialMap, weight: float, effort: float):
        N, d, nx = G.C.shape
        m = nx + d
        q, r = float(weight), float(effort)
        self.G, self.weight, self.effort = G, q, r
        self._closed = np.empty((N - 1, m, m))  # F_k + H_k K_k
        self._gain = np.empty((N - 1, d, m))  # S_k⁻¹ H_kᵀ, the feedforward of p_{k+1}
        self._feedback = np.empty((N - 1, d, m))  # K_k
        P = self._stage(G.C[N - 1], q, r, m, nx)
        for k in range(N - 2, -1, -1):
            F = np.zeros((m, m))
            F[:nx, :nx], F[:nx, nx:] = G.A[k], G.B0[k]
            H = np.vstack([G.B1[k], np.eye(d)])
            PH = P @ H
            # S ≥ r I: the u-block of P carries the stage cost r on Δv_{k+1}.
            S = cho_factor(H.T @ PH)
            L = cho_solve(S, H.T)  # S⁻¹ Hᵀ
            K = -L @ P @ F
            Fc = F + H @ K
            self._closed[k], self._gain[k], self._feedback[k] = Fc, L, K
            P = self._stage(G.C[k], q, r, m, nx) + F.T @ P @ Fc
            P = 0.5 * (P + P.T)  # symmetric in exact arithmetic; keep it so
        self._first = cho_factor(P[nx:, nx:])  # the cost's Hessian in Δv_0

    @staticmethod
    def _stage(C, q, r, m, nx):
        Q = np.zeros((m, m))
        Q[:nx, :nx] = q * C.T @ C
        Q[nx:, nx:] = r * np.eye(m - nx)
        return Q

    def nbytes(self) -> int:
        """Bytes held by the sweep's gains (linear in N)."""
        return self._closed.nbytes + self._gain.nbytes + self._feedback.nbytes

    def solve(self, e: np.ndarray) -> np.ndarray:
        """``Δv = (q GᵀG + r I)⁻¹ q Gᵀ e``, shape (N, d).

        Parameters
        ----------
        e : array_like, shape (N, d) or (dN,)
            Error of the last trial, time-major.

        Returns
        -------
        ndarray, shape (N, d)
        """
        G = self.G
        N, d, nx = G.C.shape
        e = np.asarray(e, float).reshape(N, d)
        m = nx + d
        # Linear term p_k of the value function; lin_k = (−q C_kᵀ e_k, 0).
        ff = np.empty((N - 1, d))
        p = np.zeros(m)
        p[:nx] = -self.weight * G.C[N - 1].T @ e[N - 1]
        for k in range(N - 2, -1, -1):
            ff[k] = -self._gain[k] @ p
            p = self._closed[k].T @ p
            p[:nx] -= self.weight * G.C[k].T @ e[k]
        dv = np.empty((N, d))
        dv[0] = -cho_solve(self._first, p[nx:])
        s = np.concatenate([np.zeros(nx), dv[0]])
        for k in range(N - 1):
            dv[k + 1] = self._feedback[k] @ s + ff[k]
            x = G.A[k] @ s[:nx] + G.B0[k] @ s[nx:] + G.B1[k] @ dv[k + 1]
            s = np.concatenate([x, dv[k + 1]])
        return dv
