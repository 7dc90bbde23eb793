"""A simulated redundant arm under Cartesian feedback, as an ILC plant (seed 002).

:class:`RedundantArmPlant` runs one trial of the arm of :mod:`repetita.models`
(normally :func:`repetita.models.deluca3r`) from rest at ``q0`` under the law
of eq. 18 (:mod:`repetita.plants.cartesian`) with a learned task-space
feedforward ``v``. Every trial starts from the same state (``resets=True``).

The whole trial is one compiled CasADi graph: fixed-step RK4 with the
feedback inside the step, unrolled over ``substeps`` steps per sample
interval and chained over the trial by ``mapaccum``. The feedforward is
interpolated linearly between its samples; the desired path is evaluated
exactly at every RK4 stage.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.ilc.convergence import convergence_analysis, predicted_limit_error
from repetita.ilc.loop import linearised_loop, task_names
from repetita.plants.model_ilc import RedundantArmPlant

__all__ = ["ILCResult"]


# -- linearised closed loop and convergence analysis (seed 002, eqs. 10–11, 25–26) -------


# -- running a Cartesian ILC experiment ---------------------------------------------------


@dataclass(frozen=True)
class ILCResult:
    """The outcome of :func:`run_ilc`.

    Attributes
    ----------
    name : str
        Path name.
    method : str
    plant : RedundantArmPlant
    history : LearningHistory
    rms_error, rms_tangential, rms_normal : ndarray, shape (n_trials,)
        RMS over the trial of the error norm and of its task-frame components, m.
    final_over_initial : float
        RMS error of the last trial over that of the first.
    success : bool
    message : str
    learner : Learner
        The learning law that was run.
    rms_binormal : ndarray, shape (n_trials,), or None
        RMS binormal error of a spatial path, m; None for a planar one.
    verdict : WindowVerdict or None
        The RMS error over trial 1's judged over the last trials
        (:func:`repetita.settled.judge_window`); ``success`` needs it converged.
    """

    name: str
    method: str
    plant: RedundantArmPlant
    history: object
    rms_error: np.ndarray
    rms_tangential: np.ndarray
    rms_normal: np.ndarray
    final_over_initial: float
    success: bool
    message: str
    learner: object = None
    rms_binormal: np.ndarray | None = None
    verdict: object = None

    @property
    def max_abs_input(self) -> np.ndarray:
        """Largest joint torque ``|τ_j|`` per joint over the last trial, shape (n,), Nm."""
        ex = self.history.trials[-1].extras
        return np.max(np.abs(ex.get("torques", ex.get("u"))), axis=0)

    @property
    def max_abs_input_learning(self) -> np.ndarray:
        """Largest joint torque ``|τ_j|`` per joint over every trial, shape (n,), Nm."""
        return np.max(
            [np.max(np.abs(tr.extras.get("torques", tr.extras.get("u"))), axis=0)
             for tr in self.history.trials],
            axis=0,
        )  # fmt: skip

    def input_dict(self) -> dict:
        """The joint torques against the plant's limit: the JSON's ``input``.

        ``max_abs_input`` of the last trial and ``max_abs_input_learning`` over all,
        N m; the ``bound`` (None without a limit); ``active``, the runs of samples of the
        last trial on the limit (first and last sample, duration, side), and
        ``active_s`` per joint; ``projected_trials``, the 1-based trials whose update
        the limit changed (:mod:`repetita.ilc.bounded`).
        """
        from repetita.signals.bounded import active_intervals

        bound = getattr(self.plant, "torque_limit", None)
        last = self.history.trials[-1]
        tau = last.extras.get("torques", last.extras.get("u"))
        runs = active_intervals(tau, bound, float(self.plant.dt))
        n = tau.shape[1]
        return {
            "unit": "Nm",
            "max_abs_input": self.max_abs_input,
            "max_abs_input_learning": self.max_abs_input_learning,
            "bound": None if bound is None else [float(b) for b in bound],
            "active": [r.to_dict() for r in runs],
            "active_s": [sum(r.duration for r in runs if r.actuator == j) for j in range(n)],
            "projected_trials": [k + 1 for k in getattr(self.learner, "projected", [])],
        }

    def convergence(self) -> dict | None:
        """Eqs. 10–11 for a :class:`~repetita.ilc.laws.DeLucaLearner` run, else None.

        Condition (10) on the loop linearised at the start configuration
        (``analysis``), and the limit error of eq. 11 on the loop linearised
        at mid-path of the last trial, against the last trial's RMS error.
        """
        from repetita.ilc.laws import DeLucaLearner

        # The law itself, also when it ran within a torque limit (ilc.bounded).
        law = getattr(self.learner, "learner", self.learner)
        if not isinstance(law, DeLucaLearner):
            return None
        pl = self.plant
        start = linearised_loop(pl.arm, pl.gains, pl.q0, pl.phi_ref[0])
        names = task_names(pl.task_dim, pl.gains.rotate)
        analysis = convergence_analysis(start, law, pl.dt, names=names)
        mid = (pl.t.size - 1) // 2
        q_mid = self.history.trials[-1].extras["q"][mid]
        e = predicted_limit_error(
            linearised_loop(pl.arm, pl.gains, q_mid, pl.phi_ref[mid]), law, pl.t, pl.p_ref
        )
        return {
            "analysis": analysis,
            "max_contraction": analysis.max_contraction,
            "max_filtered": analysis.max_filtered,
            "condition_10": analysis.success,
            "predicted_limit_rms": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))),
            "last_trial_rms": float(self.rms_error[-1]),
        }

    def trials_to(self, factor: float = 0.01) -> int | None:
        """Trials run until the RMS error first fell to ``factor`` × trial 1 (None if never).

        Parameters
        ----------
        factor : float
            Target RMS error as a fraction of trial 1's (0.01: two orders of
            magnitude, as in seed 002, Fig. 6).

        Returns
        -------
        int or None
            1-based number of the first trial at or below the target.
        """
        hit = np.flatnonzero(self.rms_error <= factor * self.rms_error[0])
        return int(hit[0]) + 1 if hit.size else None

    @property
    def stopped_at(self) -> int | None:
        """Trial (1-based) at which the learning was stopped for diverging, or None."""
        return self.history.stopped_at

    @property
    def min_manipulability(self) -> np.ndarray:
        """Smallest ``H(q)`` of eq. 34 in each trial, shape (n_trials,).

        m² on a planar arm, m³ on a spatial chain (three rows of the tip
        Jacobian): how near each trial came to a singularity.
        """
        return np.array([tr.extras["manipulability"].min() for tr in self.history.trials])

    @property
    def peak_joint_speed(self) -> np.ndarray:
        """Largest ``|q̇_i|`` over the joints and samples of each trial, shape (n_trials,).

        In the model's coordinates ``q``, rad/s (m/s on a prismatic joint).
        """
        return np.array([np.abs(tr.extras["qd"]).max() for tr in self.history.trials])

    def summary(self) -> dict:
        """The JSON summary of the CLI (SI units, named in the keys)."""
        out = {
            "success": self.success,
            "message": self.message,
            "stopped_at": self.stopped_at,
            "rms_error_m": self.rms_error,
            "rms_tangential_m": self.rms_tangential,
            "rms_normal_m": self.rms_normal,
        }
        if self.rms_binormal is not None:
            out["rms_binormal_m"] = self.rms_binormal
        extra = {"final_over_initial": self.final_over_initial}
        if self.verdict is not None:
            extra["window"] = self.verdict.to_dict("ratio")
        extra["input"] = self.input_dict()
        crossing = self.history.crossing
        extra["joint_limit_crossing"] = None if crossing is None else vars(crossing)
        return out | extra

    def _repr_html_(self) -> str:
        """A short table and the RMS error per trial, for notebooks."""
        from repetita.report.notebook import result_html

        return result_html(
            f"ILC on {self.name} ({self.method})",
            [
                ("trials", len(self.rms_error)),
                ("RMS error, trial 1 (m)", f"{self.rms_error[0]:.4g}"),
                ("RMS error, last trial (m)", f"{self.rms_error[-1]:.4g}"),
                ("last / first", f"{self.final_over_initial:.4g}"),
                ("message", self.message),
            ],
            self.plot(),
        )

    def plot(self, ax=None):
        """RMS tangential and normal error per trial (Fig. 6); returns the figure.

        Delegates to :func:`repetita.plots.ilc.ilc_rms_plot`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.ilc import ilc_rms_plot

        return ilc_rms_plot(self.history, ax=ax)

    def figures(self) -> dict:
        """All figures of the seed for this run, by file stem."""
        from repetita.plots import ilc as P

        h, arm = self.history, self.plant.arm
        first, last = h.trials[0], h.trials[-1]
        d = self.plant.task_dim
        names = task_names(d, self.plant.gains.rotate)
        figs = {
            "rms": P.ilc_rms_plot(h),
            "paths": P.ilc_paths_plot(h),
            "arm_first": P.arm_motion_plot(arm, first),
            "arm_last": P.arm_motion_plot(arm, last),
            "feedback_tangential": P.force_plot(h, "feedback", 0, names=names),
            "feedback_normal": P.force_plot(h, "feedback", 1, names=names),
            "learned_tangential": P.force_plot(h, "feedforward", 0, names=names),
            "learned_normal": P.force_plot(h, "feedforward", 1, names=names),
            "torques": P.joint_torque_plot(
                last,
                limit=getattr(self.plant, "torque_limit", None),
                active=self.input_dict()["active"],
            ),
        }
        if d == 3:
            figs["feedback_binormal"] = P.force_plot(h, "feedback", 2, names=names)
            figs["learned_binormal"] = P.force_plot(h, "feedforward", 2, names=names)
        figs |= {"nyquist": conv["analysis"].plot()} if (conv := self.convergence()) else {}
        # Every figure names the example, the law and, where it shows one, the trial.
        what = {
            "rms": "RMS error per trial",
            "paths": "desired and executed paths",
            "arm_first": f"the arm in trial {first.index + 1}",
            "arm_last": f"the arm in trial {last.index + 1}",
            "feedback_tangential": f"feedback force, {names[0]}",
            "feedback_normal": f"feedback force, {names[1]}",
            "learned_tangential": f"learned force, {names[0]}",
            "learned_normal": f"learned force, {names[1]}",
            "feedback_binormal": f"feedback force, {names[-1]}",
            "learned_binormal": f"learned force, {names[-1]}",
            "torques": f"motor torques, trial {last.index + 1}",
            "nyquist": "condition (10) at the start",
        }
        for stem, fig in figs.items():
            fig.axes[0].set_title(f"{self.name}, {self.method}: {what[stem]}", fontsize=10)
        return figs
