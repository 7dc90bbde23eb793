"""The shared learning API: a :class:`Plant` runs one trial, a :class:`Learner`
turns it into the next feedforward, and :func:`run_learning` repeats that.

One trial is one pass of the repeated motion on a fixed time grid of ``N``
samples. Iterative learning control (seed 002) resets the plant to the same
initial state before every trial; repetitive control (seed 000) does not: the
next cycle starts where the last one ended. The plant says which through
:attr:`Plant.resets`, and the same loop serves both.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Learner", "LearningHistory", "Plant", "Trial", "run_learning"]


@dataclass(frozen=True)
class Trial:
    """What one trial did and what the sensors saw.

    Attributes
    ----------
    index : int
        Trial (or cycle) number, 0-based.
    t : ndarray, shape (N,)
        Sample times within the trial, s, starting at 0.
    feedforward : ndarray, shape (N, m)
        The learned feedforward that was applied.
    feedback : ndarray, shape (N, m)
        Feedback effort (total input minus feedforward); zeros when the plant
        runs open-loop.
    y : ndarray, shape (N, ny)
        Measured output (task coordinates, joint angles or states).
    y_ref : ndarray, shape (N, ny)
        Reference output.
    x : ndarray, shape (N, nx), optional
        True state, when the plant is a simulation.
    extras : mapping
        Plant-specific signals (for example joint torques, manipulability).
    """

    index: int
    t: np.ndarray
    feedforward: np.ndarray
    feedback: np.ndarray
    y: np.ndarray
    y_ref: np.ndarray
    x: np.ndarray | None = None
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``y_ref - y``, shape (N, ny)."""
        return self.y_ref - self.y

    @property
    def rms_error(self) -> float:
        """RMS over time of the Euclidean norm of the error."""
        return self.rms_of(slice(None))

    def rms_of(self, columns) -> float:
        """RMS over time of the Euclidean norm of some error columns.

        Parameters
        ----------
        columns : slice or sequence of int
            Output columns of one unit, e.g. ``slice(0, n)`` for the joint angles
            of a repetitive-control cycle (rad) and ``slice(n, 2 * n)`` for its
            joint velocities (rad/s).

        Returns
        -------
        float
            In the unit of those columns.
        """
        sq = self.error[:, columns] ** 2
        # Column by column, the sum numpy's reduction over a row takes in the
        # same order, at about half its cost over a last axis of a few channels.
        total = sq[:, 0].copy()
        for j in range(1, sq.shape[1]):
            total += sq[:, j]
        return float(np.sqrt(np.mean(total)))

    @property
    def u(self) -> np.ndarray:
        """Total input, feedforward plus feedback, shape (N, m)."""
        return self.feedforward + self.feedback


@runtime_checkable
class Plant(Protocol):
    """Something that runs one trial with a given feedforward.

    ``resets`` is True for iterative learning control (every trial starts from
    the same state) and False for repetitive control (no reset between
    cycles).
    """

    resets: bool

    @property
    def t(self) -> np.ndarray:
        """Sample times of one trial, shape (N,)."""
        ...

    def initial_feedforward(self) -> np.ndarray:
        """The feedforward of the first trial, shape (N, m)."""
        ...

    def run(self, feedforward: np.ndarray, index: int = 0) -> Trial:
        """Run one trial with ``feedforward`` (N, m) and return what was seen.

        Parameters
        ----------
        feedforward : ndarray, shape (N, m)
            Learned input on the trial's sample times (plant units: V, Nm or N).
        index : int
            Trial (cycle) number, 0-based, recorded in the :class:`Trial`.

        Returns
        -------
        Trial
        """
        ...


@runtime_checkable
class Learner(Protocol):
    """Turns the last trial into the next feedforward."""

    def update(self, trial: Trial) -> np.ndarray:
        """Return the feedforward for the next trial, shape (N, m).

        Parameters
        ----------
        trial : Trial
            The trial just run, with the feedforward it applied.

        Returns
        -------
        ndarray, shape (N, m)
        """
        ...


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
        of the trial at which the learning was stopped for diverging; None
        when every trial ran.
    """

    trials: tuple[Trial, ...]
    feedforward: np.ndarray
    success: bool
    message: str
    stopped_at: int | None = None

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
        from repetita.report.notebook import result_html

        rms = self.rms_error
        return result_html(
            "Learning history",
            [
                ("trials", len(self.trials)),
                ("RMS error, first trial", f"{rms[0]:.4g}" if rms.size else "—"),
                ("RMS error, last trial", f"{rms[-1]:.4g}" if rms.size else "—"),
                ("success", "yes" if self.success else "no"),
                ("message", self.message),
            ],
            self.plot(),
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

    Returns
    -------
    LearningHistory
    """
    if n < 1:
        raise ValueError("n must be at least 1")
    ff = np.array(plant.initial_feedforward() if feedforward is None else feedforward, float)
    trials: list[Trial] = []
    best_rms, best_ff = np.inf, ff
    success, message, stopped_at = True, f"{n} {pass_name}s run", None

    bar = _progress(progress, description, n)
    try:
        for k in range(n):
            trial = plant.run(ff, index=k)
            trials.append(trial)
            rms = trial.rms_error
            if not np.isfinite(rms) or rms > divergence_factor * best_rms:
                success = False
                message = (
                    f"learning diverged at {pass_name} {k + 1}: RMS error {rms:.3g} is more than "
                    f"{divergence_factor:g}x the best {best_rms:.3g}; kept the best feedforward"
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
    return LearningHistory(tuple(trials), ff, success, message, stopped_at)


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
