"""Periodic references: one period of a joint trajectory or of an input.

A :class:`Cycle` holds samples of ``q, q̇, q̈`` and ``u`` over one period,
``t`` from 0 up to (not including) the period. Between samples the motion is
the quintic Hermite interpolant of ``(q, q̇, q̈)``, which is exact for the
quintic moves of :func:`rest_to_rest` and accurate to O(h⁶) otherwise.

A cycle comes in two forms:

* a joint trajectory (:func:`joint_trajectory`, :func:`rest_to_rest`); the input
  follows from inverse dynamics (the arm is fully actuated);
* a periodic input (:class:`PeriodicInput`); its periodic orbit is found by
  Newton shooting on ``x(T) − x(0)`` (:func:`find_periodic_orbit`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from repetita.errors import ConvergenceError, InputError
from repetita.models.arm import Arm
from repetita.simulate import rk4_sweep, step_grid

__all__ = [
    "Cycle",
    "PeriodicInput",
    "check_samples",
    "find_periodic_orbit",
    "joint_trajectory",
    "pick_place_times",
    "rest_to_rest",
    "samples_per_period",
    "seed_cycle",
    "step_grid",
]

#: The pick-and-place task of seed 000, §3.2: pick and place (rad), dwell and move (s).
SEED_WAYPOINTS = ((0.4, 0.1), (-0.2, -1.2))
SEED_DWELL = 0.2
SEED_MOVE = 1.4


def samples_per_period(period: float, dt: float, error: type[Exception] = ValueError) -> int:
    """The number N of ``dt`` samples in one period, which must be whole.

    A controller or a held input runs on a fixed sample time, so the cycle
    must repeat after a whole number of samples; 1e-9 of the period is
    allowed for the rounding of decimal times (3.2 s of 2 ms samples).

    Parameters
    ----------
    period, dt : float
        Period and sample time, s.
    error : type of Exception
        Raised otherwise: ``ValueError`` for the library, ``InputError`` where
        the values come from the user's files.

    Returns
    -------
    int
        ``N ≥ 1``.
    """
    n = round(period / dt)
    if n < 1 or abs(n * dt - period) > 1e-9 * max(1.0, period):
        raise error(f"the period {period:g} s is not a whole number of {dt:g} s samples")
    return n


def _quintic_coefficients(h, y0, d0, a0, y1, d1, a1):
    """Monomial coefficients in s = (t − t0)/h of the quintic Hermite interpolant."""
    dy = y1 - y0
    c3 = 10 * dy - h * (6 * d0 + 4 * d1) - h**2 * (1.5 * a0 - 0.5 * a1)
    c4 = -15 * dy + h * (8 * d0 + 7 * d1) + h**2 * (1.5 * a0 - a1)
    c5 = 6 * dy - 3 * h * (d0 + d1) - 0.5 * h**2 * (a0 - a1)
    return np.stack([y0, h * d0, 0.5 * h**2 * a0, c3, c4, c5])


def _poly(c, s, h, order):
    """Evaluate the ``order``-th time derivative of ``Σ c_j s^j`` (c: (6, K, n))."""
    out = np.zeros_like(c[0])
    for j in range(5, order - 1, -1):
        coef = np.prod(np.arange(j - order + 1, j + 1)) if order else 1.0
        out = out * s[:, None] + coef * c[j]
    return out / h[:, None] ** order


@dataclass(frozen=True, eq=False)
class Cycle:
    """One period of a periodic reference for an arm.

    Attributes
    ----------
    arm : Arm
        The model the cycle is for.
    period : float
        Period T, s.
    t : ndarray, shape (N,)
        Sample times, increasing, ``t[0] = 0`` and ``t[-1] < period``.
    q, qd, qdd : ndarray, shape (N, n)
        Joint positions (rad), velocities (rad/s) and accelerations (rad/s²).
    u : ndarray, shape (N, m)
        Input at the samples (V or Nm).
    rest : tuple of (float, float)
        Intervals where the arm stands still; there the linearisation is
        constant and the transition matrix is an exact matrix exponential.
    kind : {"trajectory", "input"}
        How the cycle was defined.
    input_hold : {"linear", "zoh"}
        How ``u`` is interpolated between samples.
    input_bound : tuple of float, optional
        ``|u_j| ≤ input_bound[j]`` (V or Nm) when the cycle was designed with that bound
        (:mod:`repetita.design`); learning on it keeps within it. None when not known.
    """

    arm: Arm
    period: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray
    rest: tuple[tuple[float, float], ...] = ()
    kind: Literal["trajectory", "input"] = "trajectory"
    input_hold: Literal["linear", "zoh"] = "linear"
    input_bound: tuple[float, ...] | None = None
    _coef: np.ndarray = field(init=False, repr=False)
    _input: PeriodicInput = field(init=False, repr=False)

    def __post_init__(self):
        t = np.asarray(self.t, float)
        knots = np.append(t, self.period)
        h = np.diff(knots)
        q, qd, qdd = (np.asarray(a, float) for a in (self.q, self.qd, self.qdd))
        wrap = [np.vstack([a, a[:1]]) for a in (q, qd, qdd)]
        coef = _quintic_coefficients(
            h[:, None],
            wrap[0][:-1],
            wrap[1][:-1],
            wrap[2][:-1],
            wrap[0][1:],
            wrap[1][1:],
            wrap[2][1:],
        )
        object.__setattr__(self, "_coef", coef)
        # Built (and validated) once: simulators call input_at at every step.
        object.__setattr__(self, "_input", PeriodicInput(t, self.u, self.period, self.input_hold))

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q.shape[1]

    @property
    def x(self) -> np.ndarray:
        """States ``(q, p)`` at the samples, shape (N, 2n)."""
        return self.arm.state(self.q, self.qd)

    def _locate(self, t):
        tau = np.mod(np.atleast_1d(np.asarray(t, float)), self.period)
        idx = np.clip(np.searchsorted(self.t, tau, side="right") - 1, 0, len(self.t) - 1)
        knots = np.append(self.t, self.period)
        h = knots[idx + 1] - knots[idx]
        return idx, (tau - knots[idx]) / h, h

    def joint_at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q̇, q̈)`` at times ``t`` (any real, wrapped into one period).

        Between samples the joints follow the quintic that matches ``q``,
        ``q̇`` and ``q̈`` at both ends (so the interpolant is C² and exact for
        the quintic moves of :func:`rest_to_rest`).

        Parameters
        ----------
        t : float or array_like, shape (K,)
            Times, s.

        Returns
        -------
        q, qd, qdd : ndarray, shape (K, n)
            rad, rad/s and rad/s².
        """
        idx, s, h = self._locate(t)
        c = self._coef[:, idx]
        return tuple(_poly(c, s, h, k) for k in range(3))

    def state_at(self, t) -> np.ndarray:
        """States ``(q, p)`` at times ``t`` (wrapped into one period).

        Parameters
        ----------
        t : float or array_like, shape (K,)
            Times, s.

        Returns
        -------
        ndarray, shape (K, 2n)
        """
        q, qd, _ = self.joint_at(t)
        return self.arm.state(q, qd)

    def input_at(self, t) -> np.ndarray:
        """Input at times ``t`` (periodic), held as ``input_hold`` says.

        Parameters
        ----------
        t : float or array_like, shape (K,)
            Times, s.

        Returns
        -------
        ndarray, shape (K, m)
            V or Nm.
        """
        return self._input(t)

    def zoh_input(self, t, dt: float) -> np.ndarray:
        """The input to hold over each ``[t_k, t_k + dt)``, shape (K, m).

        The inverse-dynamics input at the middle of each hold interval, which
        makes a zero-order hold second-order accurate in ``dt``: the nominal
        first cycle of a digital controller.

        Parameters
        ----------
        t : array_like, shape (K,)
            Start times of the hold intervals, s.
        dt : float
            Hold interval, s.
        """
        q, qd, qdd = self.joint_at(np.asarray(t, float) + 0.5 * dt)
        return self.arm.inverse_dynamics(q, qd, qdd)

    def end_effector(self) -> np.ndarray:
        """End-effector positions at the samples, m, shape (N, 2)."""
        return self.arm.end_effector(self.q)

    def resampled(self, dt: float) -> Cycle:
        """The same cycle on a uniform grid of step ``dt`` (s), e.g. a controller's rate.

        Parameters
        ----------
        dt : float
            Requested step, s; rounded so that a whole number of steps fills
            the period.

        Returns
        -------
        Cycle
            Joints from :meth:`joint_at`; the input re-sampled (``kind="input"``)
            or recomputed by inverse dynamics (``kind="trajectory"``).
        """
        n_samples = round(self.period / dt)
        t = np.arange(n_samples) * (self.period / n_samples)
        q, qd, qdd = self.joint_at(t)
        u = self.input_at(t) if self.kind == "input" else self.arm.inverse_dynamics(q, qd, qdd)
        rest = self.rest
        return Cycle(
            self.arm,
            self.period,
            t,
            q,
            qd,
            qdd,
            u,
            rest,
            self.kind,
            self.input_hold,
            self.input_bound,
        )


# -- joint trajectories ------------------------------------------------------------------------
def _rest_intervals(t, period, q, qd, qdd, tol=1e-12):
    """Maximal runs of samples with the arm exactly at rest (wrapping around)."""
    still = (np.abs(qd).max(axis=1) <= tol) & (np.abs(qdd).max(axis=1) <= tol)
    same_next = np.abs(np.roll(q, -1, axis=0) - q).max(axis=1) <= tol
    knots = np.append(t, period)
    runs, start = [], None
    for k in range(len(t)):
        ok = still[k] and still[(k + 1) % len(t)] and same_next[k]
        if ok and start is None:
            start = knots[k]
        if not ok and start is not None:
            runs.append((start, knots[k]))
            start = None
    if start is not None:
        runs.append((start, period))
    return tuple((float(a), float(b)) for a, b in runs if b - a > 0)


def check_samples(t, period, arrays: dict[str, np.ndarray], where: str) -> np.ndarray:
    """Validate sample times and signals; raise :class:`InputError` naming the problem.

    ``t`` must start at 0, increase strictly and stay below ``period``; every
    array in ``arrays`` must be finite with one row per sample.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s.
    period : float
        Period, s.
    arrays : dict of str to ndarray or None
        Signals by the name used in messages, each with N rows; None entries
        are skipped.
    where : str
        Location named in messages (file name).

    Returns
    -------
    ndarray, shape (N,)
        ``t`` as floats.
    """
    t = np.asarray(t, float)
    if t.ndim != 1 or len(t) < 2:
        raise InputError(f"{where}: need at least 2 time samples")
    if not np.all(np.isfinite(t)):
        raise InputError(f"{where}: time column has NaN or infinite values")
    if abs(t[0]) > 1e-12:
        raise InputError(f"{where}: time must start at 0, got {t[0]:g}")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        raise InputError(f"{where}: time does not increase at sample {k + 1}")
    if not np.isfinite(period) or period <= t[-1]:
        raise InputError(f"{where}: period {period:g} s must exceed the last time {t[-1]:g} s")
    for name, a in arrays.items():
        if a is None:
            continue
        if a.shape[0] != len(t):
            raise InputError(f"{where}: {name} has {a.shape[0]} rows, time has {len(t)}")
        if not np.all(np.isfinite(a)):
            row = int(np.argmax(~np.all(np.isfinite(a.reshape(len(t), -1)), axis=1)))
            raise InputError(f"{where}: {name} has NaN or infinite values (row {row + 1})")
    return t


def pick_place_times(cycle: Cycle) -> np.ndarray:
    """Times of the pick and the place in a cycle, s, shape (2,).

    The pick and place happen while the arm stands still: the middles of the
    cycle's first and second rest interval (seed 000 §3.2: a dwell of 0.2 s at
    each). A cycle without two rest intervals falls back to 0 and half the
    period.

    Parameters
    ----------
    cycle : Cycle
        Gives the rest intervals.

    Returns
    -------
    ndarray, shape (2,)
    """
    if len(cycle.rest) >= 2:
        return np.array([0.5 * (a + b) for a, b in cycle.rest[:2]])
    return np.array([0.0, 0.5 * cycle.period])


def joint_trajectory(
    arm: Arm,
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray | None = None,
    qdd: np.ndarray | None = None,
    *,
    period: float,
    u: np.ndarray | None = None,
    where: str = "cycle",
) -> Cycle:
    """A cycle from samples of a periodic joint trajectory.

    Parameters
    ----------
    arm : Arm
    t : ndarray, shape (N,)
        Sample times from 0 up to (not including) ``period``, s.
    q : ndarray, shape (N, n)
        Joint positions, rad.
    qd, qdd : ndarray, shape (N, n), optional
        Velocities and accelerations. Missing ones come from a periodic
        quintic spline through ``q`` (and ``qd``).
    period : float
        Period, s.
    u : ndarray, shape (N, m), optional
        Input; by default from inverse dynamics.
    where : str
        Name used in error messages (e.g. the file name).

    Raises
    ------
    InputError
        For NaN, non-increasing time, wrong shapes, or samples that do not
        close into a periodic motion.
    """
    q = np.atleast_2d(np.asarray(q, float))
    arrays = {"q": q, "qd": qd, "qdd": qdd, "u": u}
    arrays = {
        k: (None if v is None else np.asarray(v, float).reshape(len(q), -1))
        for k, v in arrays.items()
    }
    t = check_samples(t, float(period), arrays, where)
    q, qd, qdd, u = (arrays[k] for k in ("q", "qd", "qdd", "u"))
    if q.shape[1] != arm.n:
        raise InputError(f"{where}: {q.shape[1]} joint columns, the model has {arm.n} joints")
    if (qd is None or qdd is None) and len(t) < 6:
        raise InputError(f"{where}: need at least 6 samples to derive velocities")
    _check_closes(t, period, q, qd, where)
    if qd is None or qdd is None:
        # Only samples without derivatives need the spline, and scipy.interpolate
        # costs more to import than a whole Floquet analysis.
        from scipy.interpolate import make_interp_spline
    knots = np.append(t, period)
    if qd is None:
        spl = make_interp_spline(knots, np.vstack([q, q[:1]]), k=5, bc_type="periodic")
        qd = spl.derivative(1)(t)
        if qdd is None:
            qdd = spl.derivative(2)(t)
    if qdd is None:
        spl = make_interp_spline(knots, np.vstack([qd, qd[:1]]), k=5, bc_type="periodic")
        qdd = spl.derivative(1)(t)
    if u is None:
        u = arm.inverse_dynamics(q, qd, qdd)
    rest = _rest_intervals(t, period, q, qd, qdd)
    return Cycle(arm, float(period), t, q, qd, qdd, u, rest, "trajectory")


def _check_closes(t, period, q, qd, where):
    """Reject samples whose last point does not run on smoothly into the first one.

    The wrap-around step (last sample, then the first one at ``t = period``)
    must look like the steps inside the file: its residual in a local
    consistency formula may not exceed ten times the largest residual inside.
    With velocities the formula is the trapezoidal rule
    ``Δq ≈ h (q̇ₖ + q̇ₖ₊₁)/2``; without, it is the second divided difference.
    """
    knots = np.append(t, period)
    qq = np.vstack([q, q[:1]])
    h = np.diff(knots)
    if qd is not None:
        vv = np.vstack([qd, qd[:1]])
        res = np.abs(np.diff(qq, axis=0) - h[:, None] * 0.5 * (vv[1:] + vv[:-1]))
        inner, wrap = res[:-1], res[-1]
    else:
        # Periodic extension by two samples on each side of the wrap.
        ext_t = np.concatenate([t[-2:] - period, t, t[:2] + period])
        ext_q = np.vstack([q[-2:], q, q[:2]])
        slope = np.diff(ext_q, axis=0) / np.diff(ext_t)[:, None]
        d2 = np.abs(np.diff(slope, axis=0)) / (0.5 * (ext_t[2:] - ext_t[:-2]))[:, None]
        # d2[k] sits at ext_t[k+1]: entries 1 and -2 are the first and last samples.
        wrap = np.maximum(d2[1], d2[-2])
        inner = d2[2:-2]
    scale = np.max(np.abs(q), axis=0) + 1.0
    limit = 10 * inner.max(axis=0) + 1e-9 * scale / (h.min() ** (0 if qd is not None else 2))
    bad = np.nonzero(wrap > limit)[0]
    if bad.size:
        j = int(bad[0])
        gap = abs(q[0, j] - q[-1, j])
        raise InputError(
            f"{where}: not periodic: q{j + 1} does not run on from the last sample into the "
            f"first one (jump {gap:.3g} rad at the end of the period)"
        )


def rest_to_rest(
    arm: Arm,
    waypoints: Sequence[Sequence[float]],
    dwell: float | Sequence[float],
    move: float | Sequence[float],
    *,
    dt: float = 1e-3,
) -> Cycle:
    """A pick-and-place cycle: dwell at each waypoint, quintic moves between them.

    The cycle starts with the dwell at ``waypoints[0]``, moves to the next
    waypoint, dwells, ... and finally moves back to the first. Each move is the
    minimum-jerk profile ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵``, at rest at both ends.

    Parameters
    ----------
    arm : Arm
    waypoints : sequence of (n,) joint positions, rad
    dwell, move : float or sequence
        Dwell time at each waypoint and duration of each move, s.
    dt : float
        Sample spacing, s.
    """
    W = np.asarray(waypoints, float)
    K = len(W)
    if W.ndim != 2 or W.shape[1] != arm.n or K < 2:
        raise InputError(f"need at least 2 waypoints with {arm.n} joint angles each")
    dwell = np.broadcast_to(np.asarray(dwell, float), (K,))
    move = np.broadcast_to(np.asarray(move, float), (K,))
    if np.any(dwell < 0) or np.any(move <= 0):
        raise InputError("dwell times must be non-negative and move times positive")
    segments = []  # (t0, duration, start, end)
    t0 = 0.0
    # fsum keeps 0.2 + 1.4 + 0.2 + 1.4 at exactly 3.2.
    period = round(math.fsum(np.concatenate([dwell, move])), 12)
    for k in range(K):
        segments.append((t0, dwell[k], W[k], W[k]))
        t0 += dwell[k]
        segments.append((t0, move[k], W[k], W[(k + 1) % K]))
        t0 += move[k]
    n_samples = max(round(period / dt), 8)
    t = np.arange(n_samples) * (period / n_samples)
    q = np.empty((n_samples, arm.n))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    rest = []
    for start_t, dur, a, b in segments:
        if dur <= 0:
            continue
        sel = (t >= start_t - 1e-12) & (t < start_t + dur - 1e-12)
        tau = (t[sel] - start_t) / dur
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / dur
        sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / dur**2
        q[sel] = a + np.outer(s, b - a)
        qd[sel] = np.outer(sd, b - a)
        qdd[sel] = np.outer(sdd, b - a)
        if np.array_equal(a, b):
            rest.append((float(start_t), float(start_t + dur)))
    u = arm.inverse_dynamics(q, qd, qdd)
    return Cycle(arm, float(period), t, q, qd, qdd, u, tuple(rest), "trajectory")


def seed_cycle(arm: Arm | None = None, dt: float = 1e-3) -> Cycle:
    """The pick-and-place task of seed 000 §3.2 as a quintic rest-to-rest cycle.

    Pick at (0.4, 0.1) rad, place at (−0.2, −1.2) rad, 0.2 s dwell at each,
    1.4 s per move: a 3.2 s period. ``arm`` defaults to the ``scara`` preset.

    Parameters
    ----------
    arm : Arm, optional
        The model; default :func:`repetita.models.scara`.
    dt : float
        Sample spacing, s.

    Returns
    -------
    Cycle
    """
    if arm is None:
        from repetita.models.presets import scara

        arm = scara()
    return rest_to_rest(arm, SEED_WAYPOINTS, SEED_DWELL, SEED_MOVE, dt=dt)


# -- periodic inputs ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class PeriodicInput:
    """A periodic input signal given by samples.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Sample times from 0 up to (not including) ``period``, s.
    u : ndarray, shape (K, m)
        Input samples (V or Nm).
    period : float
        Period, s.
    hold : {"linear", "zoh"}
        Piecewise-linear (wrapping from the last sample to the first at the
        period) or zero-order hold.
    """

    t: np.ndarray
    u: np.ndarray
    period: float
    hold: Literal["linear", "zoh"] = "linear"

    def __post_init__(self):
        u = np.asarray(self.u, float)
        object.__setattr__(self, "u", u.reshape(len(u), -1))
        object.__setattr__(self, "t", np.asarray(self.t, float))
        check_samples(self.t, float(self.period), {"u": self.u}, "input")
        if self.hold not in ("linear", "zoh"):
            raise InputError(f"input hold must be 'linear' or 'zoh', not {self.hold!r}")

    def __call__(self, t) -> np.ndarray:
        """Input at times ``t`` (wrapped), shape (len(t), m); a 1-D t of length 1 gives (1, m)."""
        tau = np.mod(np.atleast_1d(np.asarray(t, float)), self.period)
        if self.hold == "zoh":
            idx = np.searchsorted(self.t, tau, side="right") - 1
            return self.u[np.clip(idx, 0, len(self.t) - 1)]
        knots = np.append(self.t, self.period)
        vals = np.vstack([self.u, self.u[:1]])
        return np.column_stack([np.interp(tau, knots, vals[:, j]) for j in range(vals.shape[1])])

    @property
    def breakpoints(self) -> np.ndarray:
        """Times where the input has a kink or jump, in [0, period]."""
        return np.append(self.t, self.period)


def _input_grid(inp: PeriodicInput, max_step: float):
    """Sub-steps of one period that end on every input sample.

    Returns the step start times (K,), step lengths (K,) and the input at the
    start, middle and end of each step (K, 3m): on each step the input is
    linear (or constant), so a Runge–Kutta step is not spoilt by a kink.
    """
    edges = step_grid(inp.breakpoints, max_step)
    t0, h = edges[:-1], np.diff(edges)
    if inp.hold == "zoh":
        ua = inp(t0)
        um = ub = ua
    else:
        # Linear interpolation is continuous, so the end value of a step is the
        # value at its end time (wrapping to the first sample at the period).
        ua, um, ub = inp(t0), inp(t0 + 0.5 * h), inp(t0 + h)
    return t0, h, np.hstack([ua, um, ub])


class _PeriodMap:
    """One period of ``ẋ = f(x) + B u(t)`` as a compiled RK4 sweep on the input's grid."""

    def __init__(self, arm: Arm, inp: PeriodicInput, max_step: float):
        self.arm = arm
        self.t0, h, uu = _input_grid(inp, max_step)
        self.par = np.hstack([h[:, None], uu]).T
        K = len(h)
        self.sweep = rk4_sweep(arm, K)
        self.sweep_phi = rk4_sweep(arm, K, with_phi=True)

    def final(self, x0):
        """``(x(T), Φ(T))`` from ``x0``."""
        n = self.arm.nx
        y0 = np.concatenate([x0, np.eye(n).ravel(order="F")])
        yT = self.sweep_phi(y0, self.par).full()[:, -1]
        return yT[:n], yT[n:].reshape(n, n, order="F")

    def states(self, x0):
        """States at the step start times ``t0`` (K, 2n) and at the period."""
        X = self.sweep(np.asarray(x0, float), self.par).full().T
        return np.vstack([x0[None], X[:-1]]), X[-1]


def find_periodic_orbit(
    arm: Arm,
    periodic_input: PeriodicInput,
    x0: np.ndarray | None = None,
    *,
    tol: float = 1e-11,
    max_iter: int = 20,
    max_step: float = 1e-3,
) -> Cycle:
    """The periodic orbit of ``ẋ = f(x) + B u(t)`` by Newton shooting.

    Newton's method on ``F(x0) = x(T; x0) − x0`` with the Jacobian
    ``Φ(T) − I`` from the variational equation ``Φ̇ = ∂f/∂x Φ``. One period is
    a compiled sweep of classical RK4 steps of at most ``max_step`` that end
    on every input sample, so the input is smooth within each step.

    Parameters
    ----------
    arm : Arm
    periodic_input : PeriodicInput
    x0 : ndarray, shape (2n,), optional
        Initial guess; by default the state reached after three periods from
        rest at the origin (an open-loop stable orbit attracts it).
    tol : float
        Convergence tolerance on ``‖x(T) − x0‖∞ / max(1, ‖x0‖∞)``.
    max_iter : int
    max_step : float
        Largest RK4 step, s; the returned cycle is sampled on these steps.

    Returns
    -------
    Cycle
        ``kind="input"``, with the input's own samples kept for ``u``.

    Raises
    ------
    ConvergenceError
        When Newton does not converge (no periodic orbit near the guess, or the
        orbit has a multiplier at 1).
    """
    inp = periodic_input
    if inp.u.shape[1] != arm.m:
        raise InputError(f"input has {inp.u.shape[1]} columns, the model has {arm.m} inputs")
    pmap = _PeriodMap(arm, inp, max_step)
    if x0 is None:
        x0 = np.zeros(arm.nx)
        for _ in range(3):
            x0 = pmap.states(x0)[1]
    x0 = np.asarray(x0, float)
    n = arm.nx
    residual = np.inf
    for _ in range(max_iter):
        xT, Phi = pmap.final(x0)
        F = xT - x0
        residual = np.max(np.abs(F)) / max(1.0, np.max(np.abs(x0)))
        if not np.all(np.isfinite(F)) or residual < tol:
            break
        try:
            x0 = x0 - np.linalg.solve(Phi - np.eye(n), F)
        except np.linalg.LinAlgError:
            raise ConvergenceError("shooting: Φ(T) − I is singular (a multiplier at 1)") from None
    if not residual < tol:
        raise ConvergenceError(
            f"shooting did not find a periodic orbit: ‖x(T) − x(0)‖ = {residual:.3g} after "
            f"{max_iter} Newton steps (is the motion open-loop stable?)"
        )
    xs, _ = pmap.states(x0)
    ts = pmap.t0
    q, qd = arm.split(xs)
    u = inp(ts)
    qdd = arm.acceleration(xs, u)
    return Cycle(arm, float(inp.period), ts, q, qd, qdd, u, (), "input", inp.hold)
