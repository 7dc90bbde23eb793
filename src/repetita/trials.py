"""The one loop over trials for both families: a learner against a plant,
stopped on divergence, the best feedforward kept (:func:`run_learning`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from repetita.plants.protocol import Learner, Plant, Trial

__all__ = ["LearningHistory", "run_learning"]


@dataclass(frozen=True)
class LearningHistory:
    """The result of :func:`run_learning`.

    Attributes
    ----------
    trials : tuple of Trial
        Every trial that was run, in order.
    feedforward : ndarray, shape (N, m)
        The feedforward to keep: the last one, or the last good one when the
        learning was stopped for diverging.
    success : bool
        False when the learning diverged and was stopped.
    message : str
        What happened, in one line.
    stopped_at : int or None
        Number (1-based, as the tables and messages count; ``Trial.index + 1``)
        of the trial at which the learning was stopped for diverging or for
        crossing a joint limit; None when every trial ran.
    crossing : Crossing or None
        The first joint-limit crossing (:mod:`repetita.plants.joint_limits`):
        the trial that stopped a run with hard limits (that trial is not kept:
        nothing of it past the crossing is valid), or the first one seen with
        soft limits; None when every trial kept within the limits.
    """

    trials: tuple[Trial, ...]
    feedforward: np.ndarray
    success: bool
    message: str
    stopped_at: int | None = None
    crossing: object = None

    @property
    def rms_error(self) -> np.ndarray:
        """RMS tracking error per trial, shape (n_trials,)."""
        return np.array([tr.rms_error for tr in self.trials])

    @property
    def feedback_effort(self) -> np.ndarray:
        """RMS feedback effort per trial, shape (n_trials,)."""
        return np.array(
            [float(np.sqrt(np.mean(np.sum(tr.feedback**2, axis=1)))) for tr in self.trials]
        )

    @property
    def diverged(self) -> bool:
        """True when the learning was stopped because the error grew."""
        return not self.success

    def _repr_html_(self) -> str:
        """A short table and the RMS error per trial, for notebooks."""
        from repetita.report.notebook import notebook_html

        rms = self.rms_error
        return notebook_html(
            self,
            "Learning history",
            [
                ("trials", len(self.trials)),
                ("RMS error, first trial", f"{rms[0]:.4g}" if rms.size else "—"),
                ("RMS error, last trial", f"{rms[-1]:.4g}" if rms.size else "—"),
                ("success", "yes" if self.success else "no"),
            ],
        )

    def plot(self, ax=None):
        """Plot the RMS error per trial on a log scale; returns the figure.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.learning import learning_curve_plot

        return learning_curve_plot(self, ax=ax)


def run_learning(
    plant: Plant,
    learner: Learner,
    n: int,
    *,
    feedforward: np.ndarray | None = None,
    divergence_factor: float = 10.0,
    progress: bool | Callable[[Trial], str] = False,
    description: str = "learning",
    pass_name: str = "trial",
    joint_limits: str = "hard",
) -> LearningHistory:
    """Run ``n`` trials, updating the feedforward after each one.

    Parameters
    ----------
    plant : Plant
        Runs the trials.
    learner : Learner
        Gives the next feedforward from the last trial.
    n : int
        Number of trials (cycles for repetitive control).
    feedforward : ndarray, shape (N, m), optional
        Feedforward of the first trial; ``plant.initial_feedforward()`` if None.
    divergence_factor : float
        The learning is stopped as diverging when a trial's RMS error exceeds
        this factor times the best RMS error so far, or is not finite. The
        feedforward of the best trial is then kept. Learning laws with too high
        gains diverge (seed 000 §3.4 warns of it); this keeps the last good
        input instead of a blown-up one.
    progress : bool or callable
        Show a rich progress bar over the trials (on stderr). A callable
        ``progress(trial) -> str`` gives the text shown after each trial (with
        its unit, e.g. ``"pick error 1.2 mm"``); True shows the RMS error.
    description : str
        Label of the progress bar, e.g. ``"rc model, cycle"``; the pass
        number follows it.
    pass_name : str
        What one pass is called in the messages: ``"trial"`` for ILC,
        ``"cycle"`` for repetitive control.
    joint_limits : {"hard", "soft"}
        Every trial is checked against the position and speed limits of the
        plant's model file (:func:`~repetita.plants.joint_limits.trial_crossing`).
        ``"hard"`` (default) stops at the first crossing, as a real arm does, and
        keeps the best feedforward so far; ``"soft"`` notes the first crossing
        and goes on, for studies.

    Returns
    -------
    LearningHistory
    """
    from repetita.plants.joint_limits import plant_limits, trial_crossing

    if n < 1:
        raise ValueError("n must be at least 1")
    if joint_limits not in ("hard", "soft"):
        raise ValueError(f"joint_limits must be 'hard' or 'soft', got {joint_limits!r}")
    limits, crossing = plant_limits(plant), None
    ff = np.array(plant.initial_feedforward() if feedforward is None else feedforward, float)
    trials: list[Trial] = []
    best_rms, best_ff = np.inf, ff
    success, message, stopped_at = True, f"{n} {pass_name}s run", None

    bar = _progress(progress, description, n)
    try:
        for k in range(n):
            trial = plant.run(ff, index=k)
            hit = trial_crossing(limits, trial)
            if hit is not None and crossing is None:
                crossing = hit
                if joint_limits == "hard":
                    success, stopped_at = False, k + 1
                    message = hit.words(pass_name, k + 1) + "; stopped there, kept the best input"
                    ff = best_ff
                    break
                message += "; joint limits soft: " + hit.words(pass_name, k + 1)
            trials.append(trial)
            rms = trial.rms_error
            if not np.isfinite(rms) or rms > divergence_factor * best_rms:
                success = False
                # A first pass has no best to compare with, and "nan is more than
                # 10x the best inf" would be the message of a blown-up one.
                why = (
                    "the simulation blew up (the RMS error is not finite)"
                    if not np.isfinite(rms)
                    else f"RMS error {rms:.3g} is more than {divergence_factor:g}x "
                    f"the best {best_rms:.3g}"
                )
                message = (
                    f"learning diverged at {pass_name} {k + 1}: {why}; kept the best feedforward"
                )
                ff, stopped_at = best_ff, k + 1
                break
            if rms <= best_rms:
                best_rms, best_ff = rms, ff
            ff = np.array(learner.update(trial), float)
            if not np.all(np.isfinite(ff)):
                success = False
                message = (
                    f"learning produced a non-finite feedforward at {pass_name} {k + 1}; "
                    "kept the best"
                )
                ff, stopped_at = best_ff, k + 1
                break
            if bar is not None:
                text = progress(trial) if callable(progress) else f"RMS error {rms:.3g}"
                bar[0].update(bar[1], advance=1, description=f"{description} {k + 1}: {text}")
    finally:
        if bar is not None:
            from repetita.progress import close_bars

            # A run stopped early would otherwise leave a part-filled bar in a log.
            close_bars(bar[0])
            bar[0].stop()
    return LearningHistory(tuple(trials), ff, success, message, stopped_at, crossing)


def _progress(enabled: bool, description: str, total: int):
    if not enabled:
        return None
    from rich.console import Console
    from rich.progress import Progress

    # Progress goes to stderr so that ``--json`` output on stdout stays clean.
    prog = Progress(transient=False, console=Console(stderr=True))
    prog.start()
    task = prog.add_task(description, total=total)
    return prog, task
