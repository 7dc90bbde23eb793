"""Logged hardware trials as a :class:`~repetita.plants.protocol.Plant`.

On a real arm the learning loop is split in two: the hardware runs trial k
with the feedforward ``ff_k`` and logs what its sensors saw to a CSV file;
repetita reads every logged trial and proposes ``ff_{k+1}``. No learner state
is stored between the two: :func:`next_feedforward` replays all logged trials
through a freshly built learner with :func:`~repetita.trials.run_learning`,
which rebuilds the learner's state deterministically, and the update after the
last trial is the next feedforward.

A log folder holds ``plant.toml`` and one CSV per trial, ``trial_000.csv``,
``trial_001.csv``, …::

    # plant.toml
    resets = false                         # true for ILC (reset between trials)
    outputs = ["q1", "q2", "qd1", "qd2"]   # names of the columns y1..yk
    units = ["rad", "rad", "rad/s", "rad/s"]
    delay = 1                              # optional: sensor delay, samples

    # trial_003.csv
    t,ff1,ff2,y1,y2,y3,y4[,fb1,fb2]
    0.0,1.25,0.03,0.4,0.1,0.0,0.0

``t`` is the sample time within the trial (s, from 0), ``ff1..ffm`` the
feedforward that was applied, ``y1..yk`` the measured outputs (in the order
and units of ``plant.toml``) and ``fb1..fbm``, optional, the feedback effort
(total input minus feedforward; zero when absent). Lines starting with ``#``
are comments.
"""

from __future__ import annotations

import io as _io
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from repetita.errors import InputError
from repetita.plants.protocol import Trial
from repetita.trials import LearningHistory, run_learning

__all__ = [
    "FEEDFORWARD_RTOL",
    "LogInfo",
    "LoggedPlant",
    "check_empty_log",
    "next_feedforward",
    "read_log_info",
    "read_trial_csv",
    "trial_path",
    "write_feedforward_csv",
    "write_log",
    "write_log_info",
    "write_trial_csv",
]

#: Default relative tolerance between the logged and the proposed feedforward.
#: A controller that logs its command with 7 significant digits is off by at
#: most 5e-7 of the value, which is below 1e-6 of the largest value; a
#: different input (another trial's, a scaled or shifted one) is far above it.
FEEDFORWARD_RTOL = 1e-6

_TRIAL_RE = re.compile(r"^trial_(\d{3,})\.csv$")
_INFO_KEYS = ("resets", "outputs", "units", "delay")


@dataclass(frozen=True)
class LogInfo:
    """The contents of a log folder's ``plant.toml``.

    Attributes
    ----------
    resets : bool
        True when every trial starts from the same state (ILC), False when each
        cycle starts where the last one ended (repetitive control).
    outputs : tuple of str
        Names of the measured outputs, in the order of the columns ``y1..yk``.
    units : tuple of str
        Unit of each output (SI, as the rest of repetita).
    delay : int
        Delay of the sensor chain, samples (default 0). The model-based RC law
        undoes it.
    """

    resets: bool
    outputs: tuple[str, ...]
    units: tuple[str, ...]
    delay: int = 0

    def __post_init__(self):
        outputs = tuple(str(v) for v in self.outputs)
        units = tuple(str(v) for v in self.units)
        if not outputs:
            raise ValueError("outputs must name at least one output")
        if len(units) != len(outputs):
            raise ValueError(f"{len(outputs)} outputs but {len(units)} units")
        if not isinstance(self.resets, bool):
            raise ValueError(f"resets must be true or false, got {self.resets!r}")
        if isinstance(self.delay, bool) or not isinstance(self.delay, int) or self.delay < 0:
            raise ValueError(f"delay must be a whole number of samples >= 0, got {self.delay!r}")
        object.__setattr__(self, "outputs", outputs)
        object.__setattr__(self, "units", units)


def read_log_info(folder: str | os.PathLike) -> LogInfo:
    """Read and check ``folder/plant.toml``.

    Parameters
    ----------
    folder : str or path-like
        The log folder.

    Returns
    -------
    LogInfo

    Raises
    ------
    InputError
        When the folder or the file is missing, a key is unknown or missing, or
        a value is invalid.
    """
    from repetita.config import check_keys, load_toml

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: is a file, not a log folder")
    if not folder.is_dir():
        raise InputError(f"{folder}: log folder not found")
    path = folder / "plant.toml"
    data = load_toml(path)
    check_keys(data, _INFO_KEYS, str(path))
    for key in ("resets", "outputs", "units"):
        if key not in data:
            raise InputError(f"{path}: key '{key}' is missing")
    try:
        return LogInfo(
            resets=data["resets"],
            outputs=tuple(data["outputs"]),
            units=tuple(data["units"]),
            delay=data.get("delay", 0),
        )
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise InputError(f"{path}: {exc}") from None


def write_log_info(folder: str | os.PathLike, info: LogInfo) -> Path:
    """Write ``folder/plant.toml`` atomically.

    Parameters
    ----------
    folder : str or path-like
        The log folder (created if needed).
    info : LogInfo
        What to write.

    Returns
    -------
    Path
        The file written.
    """
    import json

    from repetita.io import atomic_write_text

    # JSON strings are TOML basic strings; one line per key reads best.
    def strings(values):
        return "[" + ", ".join(json.dumps(v) for v in values) + "]"

    text = (
        f"resets = {'true' if info.resets else 'false'}\n"
        f"outputs = {strings(info.outputs)}\n"
        f"units = {strings(info.units)}\n"
        f"delay = {info.delay}\n"
    )
    return atomic_write_text(Path(folder) / "plant.toml", text)


def trial_path(folder: str | os.PathLike, index: int) -> Path:
    """The file of trial ``index`` (0-based) in ``folder``: ``trial_000.csv``, ….

    Parameters
    ----------
    folder : str or path-like
        The log folder.
    index : int
        Trial number, 0-based.

    Returns
    -------
    Path
    """
    return Path(folder) / f"trial_{int(index):03d}.csv"


def _table(rows: list[np.ndarray], header: list[str]) -> str:
    from repetita.io import csv_cell

    buf = _io.StringIO()
    buf.write(",".join(header) + "\n")
    # The shortest text that reads back to the same float64: a simulated log
    # round-trips exactly.
    for row in np.column_stack(rows):
        buf.write(",".join(csv_cell(v) for v in row) + "\n")
    return buf.getvalue()


def write_trial_csv(path: str | os.PathLike, trial: Trial, *, feedback: bool | None = None) -> Path:
    """Write one trial in the logged format (``t, ff…, y…[, fb…]``), atomically.

    Parameters
    ----------
    path : str or path-like
        Final location (normally :func:`trial_path`).
    trial : Trial
        Its ``t`` (N,), ``feedforward`` (N, m), ``y`` (N, k) and ``feedback``
        (N, m) are written at full float64 precision.
    feedback : bool, optional
        Write the ``fb`` columns; default only when the feedback is not all
        zero.

    Returns
    -------
    Path
        The final path.
    """
    from repetita.io import atomic_write_text

    ff = np.atleast_2d(np.asarray(trial.feedforward, float))
    y = np.atleast_2d(np.asarray(trial.y, float))
    fb = np.asarray(trial.feedback, float)
    if feedback is None:
        feedback = bool(np.any(fb != 0))
    m, k = ff.shape[1], y.shape[1]
    header = ["t"] + [f"ff{j}" for j in range(1, m + 1)] + [f"y{j}" for j in range(1, k + 1)]
    cols = [np.asarray(trial.t, float), ff, y]
    if feedback:
        header += [f"fb{j}" for j in range(1, m + 1)]
        cols.append(fb)
    return atomic_write_text(path, _table(cols, header))


def write_feedforward_csv(path: str | os.PathLike, t, feedforward) -> Path:
    """Write a feedforward to send to the hardware: ``t, ff1..ffm``, atomically.

    Parameters
    ----------
    path : str or path-like
        Final location.
    t : array_like, shape (N,)
        Sample times within the trial, s.
    feedforward : array_like, shape (N, m)
        The input (V, N m or N).

    Returns
    -------
    Path
        The final path.
    """
    from repetita.io import atomic_write_text

    ff = np.asarray(feedforward, float)
    header = ["t"] + [f"ff{j}" for j in range(1, ff.shape[1] + 1)]
    return atomic_write_text(path, _table([np.asarray(t, float), ff], header))


def write_log(folder: str | os.PathLike, info: LogInfo, trials) -> list[Path]:
    """Write ``plant.toml`` and every trial of ``trials`` in the logged format.

    A simulated plant's trials written this way replay through
    :class:`LoggedPlant` exactly as a hardware log would.

    Parameters
    ----------
    folder : str or path-like
        The log folder (created if needed). It must not hold trial files
        already: a new log mixed with an old one would not replay.
    info : LogInfo
        The ``plant.toml`` to write.
    trials : sequence of Trial
        Written to ``trial_{trial.index:03d}.csv`` by :func:`write_trial_csv`.

    Returns
    -------
    list of Path
        The files written, ``plant.toml`` first.

    Raises
    ------
    InputError
        When ``folder`` already holds trial files.
    """
    check_empty_log(folder)
    files = [write_log_info(folder, info)]
    files += [write_trial_csv(trial_path(folder, tr.index), tr) for tr in trials]
    return files


def check_empty_log(folder: str | os.PathLike) -> None:
    """Raise :class:`InputError` when ``folder`` exists and holds trial files.

    Parameters
    ----------
    folder : str or path-like
        Where a new log is to be written.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: not a folder")
    if folder.is_dir() and any(_TRIAL_RE.match(p.name) for p in folder.iterdir()):
        raise InputError(f"{folder}: already holds trial files; give an empty or new folder")


def read_trial_csv(path: str | os.PathLike, n_outputs: int):
    """Read one trial CSV of the logged format (module docstring).

    Parameters
    ----------
    path : str or path-like
        The trial file.
    n_outputs : int
        Number of output columns ``y1..yk`` expected (from ``plant.toml``).

    Returns
    -------
    t : ndarray, shape (N,)
        s.
    feedforward : ndarray, shape (N, m)
    y : ndarray, shape (N, k)
    feedback : ndarray, shape (N, m), or None
        None when the file has no ``fb`` columns.

    Raises
    ------
    InputError
        A missing file, a missing or unknown column, or a value that is not
        finite; the message names the file.
    """
    from repetita.formats import read_cycle_table

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: trial file not found")
    header, data, _ = read_cycle_table(path)
    if "t" not in header:
        raise InputError(f"{path}: column 't' is missing")
    m = 0
    while f"ff{m + 1}" in header:
        m += 1
    if m == 0:
        raise InputError(f"{path}: column 'ff1' is missing")
    names = ["t"] + [f"ff{j}" for j in range(1, m + 1)]
    names += [f"y{j}" for j in range(1, n_outputs + 1)]
    fb_names = [f"fb{j}" for j in range(1, m + 1)]
    has_fb = any(n in header for n in fb_names)
    if has_fb:
        names += fb_names
    for name in names:
        if name not in header:
            raise InputError(f"{path}: column '{name}' is missing")
    for name in header:
        if name not in names:
            raise InputError(f"{path}: unknown column '{name}'")
    cols = {name: data[:, header.index(name)] for name in names}
    t = cols["t"]
    ff = np.column_stack([cols[f"ff{j}"] for j in range(1, m + 1)])
    y = np.column_stack([cols[f"y{j}"] for j in range(1, n_outputs + 1)])
    fb = np.column_stack([cols[n] for n in fb_names]) if has_fb else None
    return t, ff, y, fb


class LoggedPlant:
    """A folder of logged trials, replayed as a :class:`~repetita.plants.protocol.Plant`.

    :meth:`run` does not run anything: it reads the file of trial ``index`` and
    checks that the logged feedforward is the one proposed. The checks catch a
    log that does not belong to the learning being replayed:

    * the file for the index is missing (a trial was skipped or misnamed);
    * a column is missing, unknown or not finite (a truncated or corrupt log);
    * the time grid differs from the reference's (another sample rate, length
      or trial);
    * the logged feedforward differs from the proposed one by more than
      ``rtol · max|ff| + atol`` (the hardware ran another input than the
      learner proposed, so the learner's state would not match the arm).

    Parameters
    ----------
    folder : str or path-like
        Folder with ``plant.toml`` and ``trial_000.csv``, ``trial_001.csv``, …
        (module docstring).
    t : array_like, shape (N,)
        Sample times of one trial, s; every file's ``t`` must match them to
        ``1e-6`` of the sample time.
    y_ref : array_like, shape (N, k)
        Reference of the ``k`` outputs at ``t``, in the units of ``plant.toml``.
    frame : array_like, shape (N, k, k), optional
        Rotation of the error into the frame of the feedforward; each trial
        then carries ``extras["task_error"] = frame @ (y_ref − y)``, the error
        the classic ILC laws use (:func:`repetita.ilc.laws.task_error`).
    rtol : float
        Relative tolerance of the feedforward check (default
        :data:`FEEDFORWARD_RTOL`).
    atol : float
        Absolute tolerance of the feedforward check, in the feedforward's unit
        (default 1e-9: the feedforward of an all-zero proposal).

    Attributes
    ----------
    resets : bool
        From ``plant.toml``.
    info : LogInfo
        The folder's ``plant.toml``.
    folder : Path
    """

    def __init__(
        self,
        folder: str | os.PathLike,
        t,
        y_ref,
        *,
        frame=None,
        rtol: float = FEEDFORWARD_RTOL,
        atol: float = 1e-9,
    ):
        self.folder = Path(folder)
        self.info = read_log_info(self.folder)
        self.resets = self.info.resets
        self._t = np.asarray(t, float)
        self.y_ref = np.asarray(y_ref, float)
        k = len(self.info.outputs)
        if self._t.ndim != 1 or self._t.size < 2:
            raise ValueError("t must hold at least two sample times")
        if self.y_ref.shape != (self._t.size, k):
            raise ValueError(
                f"y_ref must have shape ({self._t.size}, {k}) for the outputs of plant.toml, "
                f"got {self.y_ref.shape}"
            )
        self.frame = None if frame is None else np.asarray(frame, float)
        if self.frame is not None and self.frame.shape != (self._t.size, k, k):
            raise ValueError(f"frame must have shape ({self._t.size}, {k}, {k})")
        if not (rtol >= 0 and atol >= 0):
            raise ValueError("rtol and atol must be non-negative")
        self.rtol, self.atol = float(rtol), float(atol)

    @property
    def t(self) -> np.ndarray:
        """Sample times of one trial, s, shape (N,)."""
        return self._t

    @property
    def n_trials(self) -> int:
        """Number of logged trials, ``trial_000.csv`` … ``trial_{n−1}.csv``.

        Raises :class:`InputError` when the numbering has a gap.
        """
        found = sorted(
            int(m.group(1)) for p in self.folder.iterdir() if (m := _TRIAL_RE.match(p.name))
        )
        for expected, got in enumerate(found):
            if got != expected:
                raise InputError(
                    f"{trial_path(self.folder, expected)}: trial file not found "
                    f"({trial_path(self.folder, got).name} exists)"
                )
        return len(found)

    def read(self, index: int) -> Trial:
        """The logged trial ``index`` as a :class:`~repetita.plants.protocol.Trial`, unchecked.

        Parameters
        ----------
        index : int
            Trial number, 0-based.

        Returns
        -------
        Trial
            ``feedforward`` and ``feedback`` (zeros without ``fb`` columns)
            as logged, ``y`` the logged outputs, ``y_ref`` the reference and,
            with ``frame``, ``extras["task_error"]``.

        Raises
        ------
        InputError
            A missing file or column, NaN, or a time grid other than :attr:`t`.
        """
        path = trial_path(self.folder, index)
        t, ff, y, fb = read_trial_csv(path, len(self.info.outputs))
        dt = float(self._t[1] - self._t[0])
        if t.shape != self._t.shape:
            raise InputError(
                f"{path}: {t.size} samples, the reference has {self._t.size} "
                f"(t from 0 to {self._t[-1]:g} s every {dt:g} s)"
            )
        gap = float(np.max(np.abs(t - self._t)))
        if gap > 1e-6 * dt:
            raise InputError(f"{path}: column 't' differs from the reference grid by {gap:.3g} s")
        extras = {}
        if self.frame is not None:
            extras["task_error"] = np.einsum("kij,kj->ki", self.frame, self.y_ref - y)
        return Trial(
            index=int(index),
            t=self._t.copy(),
            feedforward=ff,
            feedback=np.zeros_like(ff) if fb is None else fb,
            y=y,
            y_ref=self.y_ref.copy(),
            extras=extras,
        )

    def initial_feedforward(self) -> np.ndarray:
        """The feedforward logged in ``trial_000.csv``, shape (N, m).

        The first trial may have run any input (the nominal inverse dynamics,
        zero, an earlier result): the learning starts from what ran.
        """
        return self.read(0).feedforward

    def run(self, feedforward: np.ndarray, index: int = 0) -> Trial:
        """The logged trial ``index``, after checking it ran ``feedforward``.

        Parameters
        ----------
        feedforward : ndarray, shape (N, m)
            The feedforward the learner proposed for this trial.
        index : int
            Trial number, 0-based: the file ``trial_{index:03d}.csv``.

        Returns
        -------
        Trial
            As :meth:`read`; its ``feedforward`` is the logged one.

        Raises
        ------
        InputError
            As :meth:`read`, or when the logged feedforward differs from
            ``feedforward`` by more than ``rtol · max|feedforward| + atol``.
        """
        trial = self.read(index)
        path = trial_path(self.folder, index)
        ff = np.asarray(feedforward, float)
        if ff.shape != trial.feedforward.shape:
            raise InputError(
                f"{path}: {trial.feedforward.shape[1]} feedforward columns, "
                f"the learner proposes {ff.shape[1] if ff.ndim == 2 else ff.shape}"
            )
        diff = np.abs(trial.feedforward - ff)
        tol = self.rtol * float(np.max(np.abs(ff))) + self.atol
        worst = np.unravel_index(int(np.argmax(diff)), diff.shape)
        if diff[worst] > tol:
            raise InputError(
                f"{path}: logged ff{worst[1] + 1} differs from the proposed feedforward by "
                f"{diff[worst]:.3g} at t = {self._t[worst[0]]:g} s (tolerance {tol:.3g}): "
                "the hardware ran another input than the learner proposed"
            )
        return trial


def next_feedforward(
    plant: LoggedPlant,
    learner,
    *,
    feedforward=None,
    divergence_factor: float = 10.0,
) -> tuple[np.ndarray, LearningHistory]:
    """Replay every logged trial through ``learner``; return the next feedforward.

    :func:`~repetita.trials.run_learning` runs the learner over trials
    0 … n−1 of ``plant``, each checked against the learner's proposal
    (:meth:`LoggedPlant.run`). The learner is freshly built by the caller, so
    its state after the replay is the state it had on the arm, and its update
    after the last trial is the feedforward of trial n. When the logged errors
    grew past ``divergence_factor`` times the best, ``run_learning`` stops there
    and keeps the best feedforward (``history.success`` is False); the trials
    after that one are not replayed.

    Parameters
    ----------
    plant : LoggedPlant
        The logged trials, with the reference.
    learner : Learner
        A new learner (no trial seen yet) for the same law and reference that
        proposed the logged inputs.
    feedforward : ndarray, shape (N, m), optional
        The feedforward trial 0 should have run; default the one it logged.
    divergence_factor : float
        As in :func:`~repetita.trials.run_learning`.

    Returns
    -------
    feedforward : ndarray, shape (N, m)
        The input for the next trial.
    history : LearningHistory
        The replayed trials.

    Raises
    ------
    InputError
        When no trial is logged, or any check of :meth:`LoggedPlant.run` fails.
    """
    n = plant.n_trials
    if n == 0:
        raise InputError(f"{plant.folder}: no trial logged (trial_000.csv not found)")
    history = run_learning(
        plant, learner, n, feedforward=feedforward, divergence_factor=divergence_factor
    )
    return history.feedforward, history
