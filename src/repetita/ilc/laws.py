"""Iterative learning laws: the frequency-domain learner of seed 002 and the
classic P-, PD- and norm-optimal ILC, all as :class:`~repetita.plants.protocol.Learner`.

Each learner maps the last :class:`~repetita.plants.protocol.Trial` to the next
feedforward, in the frame of ``trial.feedforward``. The error they use is
``trial.extras["task_error"]`` when the plant gives it (the error rotated into
the frame of the feedforward, as :class:`~repetita.plants.model_ilc.RedundantArmPlant`
does), else ``trial.error``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from repetita.ilc.filters import LeadLag, WCAMFilter, wcam_order1
from repetita.ilc.lifted import LiftedTrialMap, RiccatiNormOptimal
from repetita.plants.protocol import Trial

__all__ = [
    "DeLucaLearner",
    "NormOptimalLearner",
    "PDLearner",
    "PLearner",
    "task_error",
    "task_error_rate",
]


def task_error(trial: Trial) -> np.ndarray:
    """The error in the frame of the feedforward, shape (N, m).

    Parameters
    ----------
    trial : Trial
        A recorded trial.

    Returns
    -------
    ndarray, shape (N, m)
        ``trial.extras["task_error"]`` when the plant records it (for
        :class:`~repetita.plants.model_ilc.RedundantArmPlant`, ``R(p_d) e``
        in m), else ``trial.error``.
    """
    return np.asarray(trial.extras.get("task_error", trial.error), float)


def task_error_rate(trial: Trial) -> np.ndarray:
    """The error rate in the frame of the feedforward, shape (N, m).

    The plant's ``task_error_rate`` when given, else the central difference
    of :func:`task_error` over ``trial.t``.

    Parameters
    ----------
    trial : Trial
        A recorded trial.

    Returns
    -------
    ndarray, shape (N, m)
        In the unit of :func:`task_error` per second (m/s for
        :class:`~repetita.plants.model_ilc.RedundantArmPlant`, whose rate is
        ``R(p_d) ė``).
    """
    if "task_error_rate" in trial.extras:
        return np.asarray(trial.extras["task_error_rate"], float)
    return np.gradient(task_error(trial), trial.t, axis=0)


def _sample_time(trial: Trial) -> float:
    dt = np.diff(trial.t)
    if dt.size == 0 or np.ptp(dt) > 1e-9 * dt.mean():
        raise ValueError("the learning filters need a uniform sample grid")
    return float(dt.mean())


def _advance(x: np.ndarray, k: int) -> np.ndarray:
    """``x(t + k T_c)`` on the record, holding the last sample (non-causal, off line)."""
    if k == 0:
        return x
    return np.concatenate([x[k:], np.repeat(x[-1:], k, axis=0)], axis=0)


@dataclass(frozen=True)
class DeLucaLearner:
    """The learning update of seed 002, eq. 19, per task component.

    ``v_k = W⁽ⁿ⁾ [α̂ u′ + β̂ v_{k−1}]`` with ``α̂`` the lead-lag of eq. 27
    (:class:`~repetita.ilc.filters.LeadLag`), ``β̂`` and the outer
    smoothing ``W⁽ⁿ⁾``. ``u′`` is ``trial.feedback``, the task-frame feedback
    force ``K_P R e + K_V R ė``: §3.1 says u′ "is present only for a non-zero
    output error", so the joint damping ``K_D q̇`` is not part of it.

    Reading of the filters. Eq. 19 uses one symbol for both filters: the outer
    filter is ``W⁽ⁿ⁾_{j,WCAM}`` and ``β̂_j = W⁽ⁿ⁾_{j,WCAM}``. Eq. 27, the case
    study, sets ``β̂_j = W⁽¹⁾_{j,WCAM}``. The only reading under which both
    equations hold as printed is ``n = 1``, so both default to W⁽¹⁾ (weights
    1.5, 0.75). The second-order filter of eqs. 16–17 is the seed's example of
    a WCAM design (Fig. 2); the case study never assigns it a role. (It equals
    ``(W⁽¹⁾)²``, so taking it as the outer filter with β̂ = W⁽¹⁾ would put
    ``(W⁽¹⁾)³`` on the memory.) Measured on example 1 after 10
    trials: 0.070 of trial 1 with ``n = 1``, 0.072 with the eq. 17 outer
    filter, 0.074 with eq. 17 for both (docs/ilc.md, "Readings examined").

    Attributes
    ----------
    alpha : LeadLag or tuple of LeadLag
        α̂_j, one for all components or one per component (eq. 30).
    beta : WCAMFilter
        β̂ (default W⁽¹⁾, eq. 27).
    smoothing : WCAMFilter or None
        The outer W⁽ⁿ⁾ of eq. 19 (default W⁽¹⁾, the same filter as β̂);
        None to leave it out.
    """

    alpha: LeadLag | tuple[LeadLag, ...] = field(default_factory=LeadLag)
    beta: WCAMFilter = field(default_factory=wcam_order1)
    smoothing: WCAMFilter | None = field(default_factory=wcam_order1)

    def _alphas(self, m: int) -> tuple[LeadLag, ...]:
        if isinstance(self.alpha, LeadLag):
            return (self.alpha,) * m
        if len(self.alpha) != m:
            raise ValueError(f"{m} lead-lag filters needed, got {len(self.alpha)}")
        return tuple(self.alpha)

    def update(self, trial: Trial) -> np.ndarray:
        """Next feedforward (N, m) from the trial's feedback ``u′`` and feedforward.

        ``v_k = W⁽ⁿ⁾ [α̂_j u′_j + β̂ v_{k−1}]`` per component j (eq. 19), with
        α̂_j by :meth:`~repetita.ilc.filters.LeadLag.apply` and the WCAM
        filters by :func:`~repetita.ilc.filters.apply_wcam`.

        Parameters
        ----------
        trial : Trial
            The last trial: ``feedback`` is u′ (N, m), ``feedforward`` is
            v_{k−1} (N, m), both task-frame forces, N; ``t`` (N,) must be a
            uniform grid, s.

        Returns
        -------
        ndarray, shape (N, m)
            v_k, N.

        Raises
        ------
        ValueError
            When ``trial.t`` is not uniform or ``alpha`` holds a number of
            filters other than m.
        """
        dt = _sample_time(trial)
        up = np.asarray(trial.feedback, float)
        learned = np.column_stack(
            [a.apply(up[:, j], dt) for j, a in enumerate(self._alphas(up.shape[1]))]
        )
        v = learned + self.beta.apply(trial.feedforward)
        return self.smoothing.apply(v) if self.smoothing is not None else v


@dataclass(frozen=True)
class PLearner:
    """P-type ILC (Arimoto): ``v_{k+1}(t) = v_k(t) + Γ_P e_k(t + λ T_c)``.

    The error is taken ``lead`` samples ahead (off line), which compensates
    the lag from force to position. ``smoothing`` is an optional zero-phase
    Q-filter applied to the result (None by default: the bare law).

    Attributes
    ----------
    gain : float or tuple of float
        Γ_P per component, N/m (default 200, the feedback K_P of eq. 29).
    lead : int
        λ, samples.
    smoothing : WCAMFilter or None
    """

    gain: float | tuple[float, ...] = 200.0
    lead: int = 1
    smoothing: WCAMFilter | None = None

    def update(self, trial: Trial) -> np.ndarray:
        """Next feedforward (N, m).

        ``v_{k+1}(t) = v_k(t) + Γ_P e_k(t + λ T_c)``, then ``smoothing`` if set.

        Parameters
        ----------
        trial : Trial
            The last trial: ``feedforward`` v_k (N, m) and the error of
            :func:`task_error` (N, m).

        Returns
        -------
        ndarray, shape (N, m)
            v_{k+1}, in the unit of ``trial.feedforward`` (N for the
            redundant-arm plant, with Γ_P in N/m and the error in m).
        """
        e = _advance(task_error(trial), self.lead)
        v = np.asarray(trial.feedforward, float) + np.asarray(self.gain) * e
        return self.smoothing.apply(v) if self.smoothing is not None else v


@dataclass(frozen=True)
class PDLearner:
    """PD-type ILC: ``v_{k+1}(t) = v_k(t) + Γ_P e_k(t + λT_c) + Γ_D ė_k(t + λT_c)``.

    With the defaults (Γ_P = K_P, Γ_D = K_V of eq. 29) the update adds the
    trial's own feedback force, advanced by ``lead`` samples.

    Attributes
    ----------
    kp : float or tuple of float
        Γ_P, N/m.
    kd : float or tuple of float
        Γ_D, N s/m.
    lead : int
        λ, samples.
    smoothing : WCAMFilter or None
        Optional zero-phase Q-filter.
    """

    kp: float | tuple[float, ...] = 200.0
    kd: float | tuple[float, ...] = 40.0
    lead: int = 1
    smoothing: WCAMFilter | None = None

    def update(self, trial: Trial) -> np.ndarray:
        """Next feedforward (N, m).

        ``v_{k+1}(t) = v_k(t) + Γ_P e_k(t + λT_c) + Γ_D ė_k(t + λT_c)``, then
        ``smoothing`` if set; ``ė`` from :func:`task_error_rate`.

        Parameters
        ----------
        trial : Trial
            The last trial: ``feedforward`` v_k (N, m), the error of
            :func:`task_error` and its rate (N, m).

        Returns
        -------
        ndarray, shape (N, m)
            v_{k+1}, in the unit of ``trial.feedforward`` (N for the
            redundant-arm plant).
        """
        e = _advance(task_error(trial), self.lead)
        ed = _advance(task_error_rate(trial), self.lead)
        v = (
            np.asarray(trial.feedforward, float)
            + np.asarray(self.kp) * e
            + np.asarray(self.kd) * ed
        )
        return self.smoothing.apply(v) if self.smoothing is not None else v


class NormOptimalLearner:
    """Norm-optimal ILC on a lifted linear model (Amann, Owens & Rogers, 1996).

    With the lifted model ``e_{k+1} = e_k − G (v_{k+1} − v_k)`` the update
    minimises ``‖e_{k+1}‖²_Q + ‖v_{k+1} − v_k‖²_R``:

        v_{k+1} = v_k + (Gᵀ Q G + R)⁻¹ Gᵀ Q e_k,

    with ``Q = q I`` and ``R = r I``. The matrix ``G`` is the sensitivity of the
    task-frame error to the feedforward, negated: for
    :class:`~repetita.plants.model_ilc.RedundantArmPlant` it is
    ``−lifted_jacobian()``, the exact linearisation of the closed loop along
    the trial without feedforward.

    Parameters
    ----------
    G : LiftedTrialMap or ndarray, shape (N·m, N·m)
        Lifted map from feedforward to output, time-major (sample k,
        component j at index ``m k + j``): in state-space form
        (:func:`~repetita.ilc.lifted.lifted_trial_map`, O(N) memory, solved by
        a Riccati sweep, :class:`~repetita.ilc.lifted.RiccatiNormOptimal`), or
        as a dense matrix (solved by a Cholesky factor of ``q GᵀG + r I``;
        (N·m)² numbers, for small cases).
    weight : float
        q, the error weight (m⁻²).
    effort : float
        r, the weight on the change of feedforward (N⁻²).
    """

    def __init__(self, G, weight: float = 1.0, effort: float = 1e-6):
        if weight <= 0 or effort <= 0:
            raise ValueError("norm-optimal weights must be positive")
        self.weight = float(weight)
        self.effort = float(effort)
        if isinstance(G, LiftedTrialMap):
            self.G = G
            self._size = G.size
            self._solve = RiccatiNormOptimal(G, self.weight, self.effort).solve
            return
        G = np.asarray(G, float)
        if G.ndim != 2 or G.shape[0] != G.shape[1]:
            raise ValueError("G must be a square lifted matrix")
        self.G = G
        self._size = G.shape[0]
        chol = cho_factor(weight * G.T @ G + effort * np.eye(G.shape[1]))
        self._solve = lambda e: cho_solve(chol, self.weight * G.T @ e.ravel())

    def update(self, trial: Trial) -> np.ndarray:
        """Next feedforward (N, m).

        ``v_{k+1} = v_k + (q GᵀG + r I)⁻¹ q Gᵀ e_k`` on the time-major
        vectors of the trial, with the Riccati gains (or the Cholesky factor)
        computed once.

        Parameters
        ----------
        trial : Trial
            The last trial: ``feedforward`` v_k (N, m) and the error e_k of
            :func:`task_error` (N, m), with N·m equal to the size of ``G``.

        Returns
        -------
        ndarray, shape (N, m)
            v_{k+1}, in the unit of ``trial.feedforward``.

        Raises
        ------
        ValueError
            When the trial's error does not match the size of ``G``.
        """
        e = task_error(trial)
        v = np.asarray(trial.feedforward, float)
        if e.size != self._size:
            raise ValueError(f"G is for {self._size} error samples, the trial has {e.size}")
        return v + np.reshape(self._solve(e), v.shape)
