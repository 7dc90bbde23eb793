"""The result of a repetitive-control run: trials, recovery, open-loop check, figures."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.recovery import (
    RecoveryPrediction,
    RecoveryRadius,
)
from repetita.settled import WindowVerdict
from repetita.signals.bounded import active_intervals
from repetita.trials import LearningHistory

__all__ = ["RepetitiveResult", "model_words"]


def model_words(prediction_model: str) -> str:
    """The model a recovery was predicted on, in words, for tables and titles.

    Parameters
    ----------
    prediction_model : str
        :attr:`RepetitiveResult.prediction_model`: "nominal", "identified",
        "identified with friction" or "identified with friction and payload".

    Returns
    -------
    str
        For example ``"identified model with its Coulomb friction"``.
    """
    if prediction_model == "identified with friction":
        return "identified model with its Coulomb friction"
    if prediction_model == "identified with friction and payload":
        return "identified hybrid model with its Coulomb friction and the payload"
    return f"{prediction_model} model"


@dataclass(frozen=True, eq=False)
class RepetitiveResult:
    """Learning by repetitive control, then the open-loop check (seed 000 §4.2).

    Attributes
    ----------
    law : str
        ``"seed"`` or ``"model"``.
    history : LearningHistory
        Every learning cycle.
    feedforward : ndarray, shape (N, m)
        The learned input (the last good one if learning was stopped).
    t : ndarray, shape (N,)
        Sample times of one cycle, s.
    reference : ndarray, shape (N, 2n)
        Desired ``(q, q̇)``.
    reference_end_effector : ndarray, shape (N, 2)
        Desired gripper path, m.
    pick_error, place_error : ndarray, shape (n_learn,)
        Gripper distance from the desired pick and place per learning cycle, m.
    open_loop : tuple of Trial
        The learned input run with learning off, from the perturbed start.
    open_loop_pick_error, open_loop_place_error : ndarray, shape (n_open,)
        The same errors per open-loop cycle, m.
    cycles_to_recover : int or None
        Open-loop cycles completed before the gripper is back within
        ``recover_tol`` of the unperturbed learned motion at both pick and
        place and stays there; None if it never is.
    recover_tol : float
        m.
    deviation : ndarray, shape (n_open, 2)
        Pick and place distance from the unperturbed learned motion, m.
    steady_error : ndarray, shape (2,)
        Pick and place error of the learned input run open-loop without
        perturbation, once settled, m: the accuracy the learning delivered.
    perturbation : ndarray, shape (4,)
        Start offset ``(Δq1, Δq2, Δq̇1, Δq̇2)``.
    predicted : RecoveryPrediction
        The same start predicted from the cycle's linearisation
        (:func:`repetita.recovery.predict_recovery`) on the model named by
        ``prediction_model``.
    radius : RecoveryRadius
        Largest start offset that model's cycle takes back within
        ``recover_tol`` in :data:`RECOVERY_RADIUS_CYCLES` cycles
        (:func:`repetita.recovery.recovery_radius`).
    predicted_without_friction : RecoveryPrediction or None
        With ``"identified with friction"`` (and payload): the same prediction with the
        friction left out, which shows what friction changes (on the default
        plant one cycle more: the dwells hold the arm). None otherwise.
    prediction_model : {"nominal", "identified", "identified with friction", \
"identified with friction and payload"}
        ``"identified"`` when the learner corrected the model from data (the
        model law), ``"identified with friction"`` when that model also has
        the identified Coulomb friction (:mod:`repetita.rc.friction`),
        ``"... and payload"`` when the model law knows a payload: then the
        prediction is the hybrid cycle's, in velocity coordinates
        (:func:`repetita.robust.payload.payload_system`), else the nominal model.
    success : bool
        True only when learning ran to the end, converged over the window
        (``verdict``) and the learned input, run open loop, kept within the joint
        limits.
    message : str
    verdict : WindowVerdict or None
        The pick/place error (the larger of the two, m) judged over the last cycles
        (:func:`repetita.settled.judge_window`).
    open_loop_crossing : Crossing or None
        The first joint-limit crossing of the perturbed open-loop run (the recovery
        probe). Reported, not fatal: the perturbation is the toolkit's, not the task's.
    input_bound : ndarray, shape (m,), or None
        ``ū`` the learning kept to, V or Nm.
    input_unit : str
        ``"V"`` or ``"Nm"``.
    cycles_to_targets : int or None
        Open-loop cycles before the gripper is back within ``recover_tol`` of the pick
        and place targets themselves (not of the learned orbit) and stays there; None
        when it is not within the run, or when the learned orbit is itself farther
        from the targets than ``recover_tol`` (:attr:`targets_reachable` False: n/a).
    """

    law: str
    history: LearningHistory
    feedforward: np.ndarray
    t: np.ndarray
    reference: np.ndarray
    reference_end_effector: np.ndarray
    pick_error: np.ndarray
    place_error: np.ndarray
    open_loop: tuple
    open_loop_pick_error: np.ndarray
    open_loop_place_error: np.ndarray
    cycles_to_recover: int | None
    recover_tol: float
    deviation: np.ndarray
    steady_error: np.ndarray
    perturbation: np.ndarray
    predicted: RecoveryPrediction
    radius: RecoveryRadius
    prediction_model: str
    success: bool
    message: str
    predicted_without_friction: RecoveryPrediction | None = None
    verdict: WindowVerdict | None = None
    open_loop_crossing: object | None = None
    input_bound: np.ndarray | None = None
    input_unit: str = "V"
    cycles_to_targets: int | None = None

    @property
    def targets_reachable(self) -> bool:
        """The learned orbit is within ``recover_tol`` of both targets (else "back within
        ``recover_tol`` of the targets" does not apply)."""
        return bool(np.max(self.steady_error) <= self.recover_tol)

    @property
    def max_abs_input(self) -> np.ndarray:
        """Largest ``|u_j|`` of the learned input per actuator, shape (m,), V or Nm."""
        return np.max(np.abs(self.feedforward), axis=0)

    @property
    def max_abs_input_learning(self) -> np.ndarray:
        """Largest ``|u_j|`` over every learning cycle per actuator, shape (m,), V or Nm."""
        return np.max([np.max(np.abs(tr.feedforward), axis=0) for tr in self.history.trials], 0)

    def active_bound(self):
        """Where the learned input sits on its bound: a list of
        :class:`~repetita.signals.bounded.ActiveInterval` (samples and seconds)."""
        return active_intervals(self.feedforward, self.input_bound, float(self.t[1] - self.t[0]))

    def input_dict(self) -> dict:
        """The input figures of the JSON: ``max_abs_input`` per actuator, its unit, the bound
        and where the bound is active."""
        act = self.active_bound()
        return {
            "unit": self.input_unit,
            "max_abs_input": self.max_abs_input,
            "max_abs_input_learning": self.max_abs_input_learning,
            "bound": self.input_bound,
            "active": [a.to_dict() for a in act],
            "active_s": [
                sum(a.duration for a in act if a.actuator == j)
                for j in range(self.feedforward.shape[1])
            ],
        }

    @property
    def stopped_at(self) -> int | None:
        """Cycle (1-based) at which the learning was stopped for diverging, or None."""
        return self.history.stopped_at

    def summary(self, tol: float = 1e-3) -> dict:
        """The few figures a demonstration reports of the learning and the open-loop run.

        Parameters
        ----------
        tol : float
            "Within" means a gripper error at pick and at place of at most this, m.

        Returns
        -------
        dict
            ``law``, ``cycles``, the last cycle's ``pick_error_m_last`` and
            ``place_error_m_last``, ``first_cycle_within_1mm`` (1-based, None if
            never), the open-loop ``open_loop_cycles_to_recover`` and its
            prediction, ``prediction_model``, the steady open-loop errors, the
            window's max and median, ``max_abs_input`` of the learned input and
            ``max_abs_input_learning`` over all cycles with the ``input_bound`` and
            its unit, ``success`` and ``message``.
        """
        worst = np.maximum(self.pick_error, self.place_error)
        within = np.nonzero(worst <= tol)[0]
        return {
            "law": self.law,
            "cycles": len(worst),
            "pick_error_m_last": float(self.pick_error[-1]),
            "place_error_m_last": float(self.place_error[-1]),
            "first_cycle_within_1mm": int(within[0]) + 1 if len(within) else None,
            "open_loop_cycles_to_recover": self.cycles_to_recover,
            "open_loop_predicted_cycles_to_recover": self.predicted.cycles_to_recover,
            "prediction_model": self.prediction_model,
            "steady_pick_error_m": float(self.steady_error[0]),
            "steady_place_error_m": float(self.steady_error[1]),
            "window_max_error_m": None if self.verdict is None else self.verdict.max,
            "window_median_error_m": None if self.verdict is None else self.verdict.median,
            "max_abs_input": [float(v) for v in self.max_abs_input],
            "max_abs_input_learning": [float(v) for v in self.max_abs_input_learning],
            "input_bound": None if self.input_bound is None else list(map(float, self.input_bound)),
            "input_unit": self.input_unit,
            "success": bool(self.success),
            "message": self.message,
        }

    def to_dict(self) -> dict:
        """The JSON summary (the ``repetita learn rc --json`` keys)."""
        return {
            "law": self.law,
            "success": self.success,
            "message": self.message,
            "stopped_at": self.stopped_at,
            "pick_error_m": self.pick_error,
            "place_error_m": self.place_error,
            "window": None if self.verdict is None else self.verdict.to_dict("m"),
            "input": self.input_dict(),
            "joint_limit_crossing": (
                None if self.history.crossing is None else vars(self.history.crossing)
            ),
            "open_loop": {
                "pick_error_m": self.open_loop_pick_error,
                "place_error_m": self.open_loop_place_error,
                "cycles_to_recover": self.cycles_to_recover,
                "recover_tol_m": self.recover_tol,
                "steady_pick_error_m": self.steady_error[0],
                "steady_place_error_m": self.steady_error[1],
                # The recovery above is to the learned orbit; the orbit's own distance
                # from the targets is the steady error; back to the targets is apart.
                "recovery_reference": "learned orbit",
                "joint_limit_crossing": (
                    None if self.open_loop_crossing is None else vars(self.open_loop_crossing)
                ),
                "cycles_to_targets": (self.cycles_to_targets if self.targets_reachable else "n/a"),
                "perturbation": self.perturbation,
                "predicted_cycles_to_recover": self.predicted.cycles_to_recover,
                "prediction_model": self.prediction_model,
                "predicted_cycles_to_recover_without_friction": (
                    None
                    if self.predicted_without_friction is None
                    else self.predicted_without_friction.cycles_to_recover
                ),
                "predicted_deviation_m": self.predicted.deviation,
                "deviation_m": self.deviation,
                "recovery_radius": self.radius.to_dict(),
            },
        }

    def _repr_html_(self) -> str:
        """A short table and the error per cycle, for notebooks."""
        from repetita.report.notebook import notebook_html

        rec = self.cycles_to_recover
        return notebook_html(
            self,
            f"Repetitive control, {self.law} law",
            [
                ("learning cycles", len(self.pick_error)),
                (
                    "last cycle: pick / place error (mm)",
                    f"{1e3 * self.pick_error[-1]:.3g} / {1e3 * self.place_error[-1]:.3g}",
                ),
                (
                    "open loop: cycles back to tolerance",
                    "not within the run" if rec is None else rec,
                ),
            ],
        )

    def plot(self, ax=None):
        """Pick and place error against cycle (Fig. 5 style).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.repetitive import error_plot

        return error_plot(self, ax=ax)
