"""The result of a repetitive-control run: trials, recovery, open-loop check, figures."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.recovery import (
    RecoveryPrediction,
    RecoveryRadius,
)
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
    message : str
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
            prediction, ``prediction_model``, the steady open-loop errors,
            ``success`` and ``message``.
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
            "open_loop": {
                "pick_error_m": self.open_loop_pick_error,
                "place_error_m": self.open_loop_place_error,
                "cycles_to_recover": self.cycles_to_recover,
                "recover_tol_m": self.recover_tol,
                "steady_pick_error_m": self.steady_error[0],
                "steady_place_error_m": self.steady_error[1],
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
        from repetita.report.notebook import result_html

        rec = self.cycles_to_recover
        return result_html(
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
                ("message", self.message),
            ],
            self.plot(),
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
