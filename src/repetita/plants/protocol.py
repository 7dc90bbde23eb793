"""The shared learning API: a :class:`Plant` runs one trial, a :class:`Learner`
turns it into the next feedforward, and :func:`run_learning` repeats that.

One trial is one pass of the repeated motion on a fixed time grid of ``N``
samples. Iterative learning control (seed 002) resets the plant to the same
initial state before every trial; repetitive control (seed 000) does not: the
next cycle starts where the last one ended. The plant says which through
:attr:`Plant.resets`, and the same loop serves both.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Learner", "Plant", "Trial"]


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
