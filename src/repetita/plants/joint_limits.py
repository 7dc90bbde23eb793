"""The joints' position and speed limits of the model file, checked on every simulated
cycle and trial.

IK and the design keep to the limits of the file (:meth:`ChainParams.limits`); a learning
transient need not. A real arm stops when a joint crosses its limit, so the simulated one
does too: :func:`first_crossing` finds the first sample of a trial outside the limits and
:class:`JointLimitCrossed` stops the run with the joint, the sample and the value (exit 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.errors import DivergenceError

__all__ = ["JointLimitCrossed", "JointLimits", "first_crossing", "plant_limits", "trial_crossing"]


@dataclass(frozen=True)
class JointLimits:
    """Position and speed limits of an arm's joints in its coordinates ``q``.

    Attributes
    ----------
    names : tuple of str
        Joint names.
    S : ndarray, shape (r, n)
        Rows of the limited joint coordinates ``S q`` (the identity on a plain chain).
    lower, upper : ndarray, shape (r,)
        ``lower ≤ S q ≤ upper``, rad or m (±inf where there is none).
    speed : ndarray, shape (r,)
        ``|S q̇| ≤ speed``, rad/s or m/s (inf where there is none).
    """

    names: tuple[str, ...]
    S: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray

    @classmethod
    def of(cls, arm) -> JointLimits | None:
        """The limits of ``arm``'s model file, or None when it states none.

        Parameters
        ----------
        arm : Arm

        Returns
        -------
        JointLimits or None
        """
        params = arm.params
        if not hasattr(params, "limits"):
            return None
        S, lower, upper, speed = params.limits()
        if np.all(np.isinf(np.concatenate([lower, upper, speed]))):
            return None
        names = tuple(j.name for j in params.joints)
        return cls(names, np.asarray(S, float), lower, upper, speed)


@dataclass(frozen=True)
class Crossing:
    """The first sample of a trial outside the joint limits.

    Attributes
    ----------
    joint : str
    sample : int
        0-based sample of the trial.
    time : float
        s within the trial.
    value, limit : float
        rad (rad/s for a speed), the value reached and the limit it crossed.
    kind : {"position", "speed"}
    """

    joint: str
    sample: int
    time: float
    value: float
    limit: float
    kind: str

    def words(self, pass_name: str, number: int) -> str:
        """The crossing in one line, e.g. "joint 'j2' position 2.91 rad beyond its limit ..."."""
        unit = "rad" if self.kind == "position" else "rad/s"
        # Four digits, or as many more as it takes for the value not to read as the limit
        # (a crossing by 1e-5 rad is still a crossing).
        digits = next(
            (d for d in range(4, 13) if f"{self.value:.{d}g}" != f"{self.limit:.{d}g}"), 17
        )
        return (
            f"{pass_name} {number}: joint {self.joint!r} {self.kind} {self.value:.{digits}g} "
            f"{unit} crosses its limit {self.limit:.{digits}g} {unit} at sample {self.sample} "
            f"(t = {self.time:.4g} s)"
        )


class JointLimitCrossed(DivergenceError):
    """A simulated cycle or trial crossed a joint limit: the run stops there (exit 4)."""


def first_crossing(
    limits: JointLimits | None, t: np.ndarray, q: np.ndarray, qd: np.ndarray | None
) -> Crossing | None:
    """The first sample at which ``q`` or ``q̇`` leaves the limits, or None.

    Parameters
    ----------
    limits : JointLimits or None
        None: nothing to check.
    t : ndarray, shape (N,)
        Sample times, s.
    q, qd : ndarray, shape (N, n)
        True joint coordinates and velocities, rad and rad/s; ``qd`` may be None.

    Returns
    -------
    Crossing or None
    """
    if limits is None:
        return None
    sq = np.asarray(q, float) @ limits.S.T
    checks = [
        ("position", sq, limits.lower, sq < limits.lower),
        ("position", sq, limits.upper, sq > limits.upper),
    ]
    if qd is not None:
        sqd = np.asarray(qd, float) @ limits.S.T
        checks.append(("speed", sqd, limits.speed, np.abs(sqd) > limits.speed))
    best = None
    for kind, values, bound, out in checks:
        hit = np.argwhere(out)
        if hit.size:
            k, j = hit[np.argmin(hit[:, 0])]
            if best is None or k < best[0]:
                lim = bound[j] if kind == "position" else np.copysign(bound[j], values[k, j])
                best = (k, j, kind, values[k, j], lim)
    if best is None:
        return None
    k, j, kind, value, lim = best
    return Crossing(limits.names[j], int(k), float(t[k]), float(value), float(lim), kind)


def plant_limits(plant) -> JointLimits | None:
    """The joint limits of the arm a plant simulates, from its model file (None: none).

    The nominal arm's file states them (``plant.cycle.arm`` of a run-on plant, ``plant.arm``
    of a reset plant); a logged plant has neither and is not checked.

    Parameters
    ----------
    plant : Plant

    Returns
    -------
    JointLimits or None
    """
    arm = getattr(getattr(plant, "cycle", None), "arm", None) or getattr(plant, "arm", None)
    return None if arm is None else JointLimits.of(arm)


def trial_crossing(limits: JointLimits | None, trial) -> Crossing | None:
    """:func:`first_crossing` on a trial's true joint motion (``extras["q"]``, ``["qd"]``).

    Parameters
    ----------
    limits : JointLimits or None
    trial : Trial

    Returns
    -------
    Crossing or None
    """
    if limits is None or "q" not in trial.extras:
        return None
    q = trial.extras["q"]
    qd = trial.extras.get("qd")
    n = limits.S.shape[1]
    return first_crossing(limits, trial.t, q[:, :n], None if qd is None else qd[:, :n])
