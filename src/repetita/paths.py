"""Desired end-effector paths for Cartesian learning (seed 002, §5).

A :class:`CartesianPath` gives the desired position, velocity, acceleration
and tangent direction at any time in ``[0, duration]``. The seed's paths are
the straight line of eq. 31 (bang-coast-bang), the parabola of eq. 32
(sinusoidal speed) and the straight line of the singularity example; a circle
and any path read from a ``t,x,y`` CSV file are also provided.

Spatial paths (3-D tip positions, for arms read from URDF/MJCF) carry a
moving frame instead of a tangent angle: the rows tangent, normal and
binormal (:func:`frenet_frame`); a circle in a tilted plane
(:func:`circle3d_path`) and ``t,x,y,z`` CSV files give them.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import casadi as cs
import numpy as np

from repetita.errors import InputError
from repetita.io import csv_lines, csv_number, read_input_text
from repetita.models import Arm

__all__ = [
    "EXAMPLES",
    "CartesianPath",
    "bang_coast_bang",
    "circle3d_path",
    "circle_path",
    "csv_path",
    "example_path",
    "frenet_frame",
    "parabola_path",
    "rest_configuration",
    "singular_path",
    "start_configuration",
    "straight_line",
    "straight_path",
    "task_rotation",
]


@dataclass(frozen=True)
class CartesianPath:
    """A desired end-effector motion over one trial, in the plane (d = 2) or in space (d = 3).

    Attributes
    ----------
    name : str
    duration : float
        Trial length T, s.
    position, velocity, acceleration : callable
        ``f(t)`` for ``t`` of shape (N,), returning (N, d) in m, m/s, m/s².
    tangent_angle : callable or None
        Planar paths: ``f(t)`` -> (N,) angle of the path tangent, rad;
        defined also where the path is at rest (from the path's geometry).
        None for a spatial path.
    q0 : tuple of float, optional
        The start configuration the seed gives for this path (absolute
        angles, rad), or None.
    frame : callable or None
        Spatial paths: ``f(t)`` -> (N, 3, 3) rotations whose rows are the
        unit tangent, normal and binormal (world axes), defined also at rest.
        None for a planar path (its frame comes from ``tangent_angle``).
    """

    name: str
    duration: float
    position: Callable[[np.ndarray], np.ndarray]
    velocity: Callable[[np.ndarray], np.ndarray]
    acceleration: Callable[[np.ndarray], np.ndarray]
    tangent_angle: Callable[[np.ndarray], np.ndarray] | None
    q0: tuple[float, ...] | None = None
    frame: Callable[[np.ndarray], np.ndarray] | None = None

    def __post_init__(self):
        if (self.tangent_angle is None) == (self.frame is None):
            raise ValueError("a path has a tangent angle (planar) or a frame (spatial)")

    @property
    def dim(self) -> int:
        """Number of coordinates of the path: 2 (planar) or 3 (spatial)."""
        return 2 if self.frame is None else 3

    def frame_rotation(self, t) -> np.ndarray:
        """World-to-task rotations ``R(t)``, rows tangent, normal (and binormal), (N, d, d).

        Parameters
        ----------
        t : float or array_like, shape (N,)
            Times, s, clipped to ``[0, duration]``.

        Returns
        -------
        ndarray, shape (N, d, d)
            ``task_rotation(tangent_angle)`` for a planar path (Fig. 3).
        """
        tc = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, self.duration)
        if self.frame is None:
            return task_rotation(self.tangent_angle(tc)).reshape(tc.size, 2, 2)
        return np.asarray(self.frame(tc), float).reshape(tc.size, 3, 3)

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(p, ṗ, p̈, φ)`` at times ``t``, clipped to ``[0, duration]``.

        Outside ``[0, duration]`` the path is held at rest at its end point:
        the position and tangent are those of the nearest end, the velocity
        and acceleration are zero.

        Parameters
        ----------
        t : float or array_like, shape (N,)
            Times, s.

        Returns
        -------
        p : ndarray, shape (N, 2)
            Desired position p_d, m.
        pd : ndarray, shape (N, 2)
            Desired velocity, m/s.
        pdd : ndarray, shape (N, 2)
            Desired acceleration, m/s².
        phi : ndarray, shape (N,) or (N, 9)
            Planar: tangent angle of the path, rad. Spatial: the rows of
            :meth:`frame_rotation`, row-major (the law's frame input).
        """
        t = np.atleast_1d(np.asarray(t, float))
        tc = np.clip(t, 0.0, self.duration)
        moving = (t >= 0) & (t <= self.duration)
        p = self.position(tc)
        v = self.velocity(tc) * moving[:, None]
        a = self.acceleration(tc) * moving[:, None]
        if self.frame is None:
            return p, v, a, self.tangent_angle(tc)
        return p, v, a, self.frame_rotation(tc).reshape(tc.size, 9)


def bang_coast_bang(length: float, duration: float = 1.0, accel_fraction: float = 0.2):
    """Arc length ``s(t)`` with constant acceleration, coast, constant deceleration (eq. 31).

    The acceleration and deceleration phases last ``t_a = accel_fraction ·
    duration`` each, with ``|s̈| = length / (t_a (duration − t_a))`` so that
    the motion covers ``length`` and ends at rest. With length 0.4√2 m, 1 s
    and 0.2 this is eq. 31 of seed 002: s̈ = ±2.5√2 m/s².

    Parameters
    ----------
    length : float
        Arc length covered, m.
    duration : float
        Duration T of the motion, s.
    accel_fraction : float
        Length of each acceleration phase as a fraction of ``duration``, in
        (0, 0.5] (0.5: no coast phase).

    Returns
    -------
    callable
        ``profile(t) -> (s, ṡ, s̈)`` for ``t`` in ``[0, duration]`` (s), three
        arrays of the shape of ``t``, in m, m/s and m/s².

    Raises
    ------
    ValueError
        When ``accel_fraction`` is outside (0, 0.5].
    """
    if not 0 < accel_fraction <= 0.5:
        raise ValueError("accel_fraction must be in (0, 0.5]")
    ta = accel_fraction * duration
    acc = length / (ta * (duration - ta))

    def profile(t):
        t = np.asarray(t, float)
        t1, t2 = ta, duration - ta
        s = np.where(
            t < t1,
            0.5 * acc * t**2,
            np.where(
                t < t2,
                0.5 * acc * t1**2 + acc * t1 * (t - t1),
                length - 0.5 * acc * (duration - t) ** 2,
            ),
        )
        sd = np.where(t < t1, acc * t, np.where(t < t2, acc * t1, acc * (duration - t)))
        sdd = np.where(t < t1, acc, np.where(t < t2, 0.0, -acc))
        return s, sd, sdd

    return profile


def straight_line(p0, p1, duration: float = 1.0, accel_fraction: float = 0.2, name="line", q0=None):
    """A straight line from ``p0`` to ``p1`` with a bang-coast-bang law (eq. 31).

    ``p_d(t) = p0 + s(t) (p1 − p0)/|p1 − p0|`` with ``s(t)`` from
    :func:`bang_coast_bang`; the tangent angle is constant.

    Parameters
    ----------
    p0, p1 : array_like, shape (2,)
        Start and end points, m.
    duration : float
        Trial length T, s.
    accel_fraction : float
        Length of each acceleration phase as a fraction of ``duration``, in
        (0, 0.5].
    name : str
        Name of the path.
    q0 : sequence of float, shape (n,), optional
        Start configuration to store with the path (absolute angles, rad).

    Returns
    -------
    CartesianPath

    Raises
    ------
    ValueError
        When the two points coincide or ``accel_fraction`` is out of range.
    """
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    length = float(np.linalg.norm(d))
    if length <= 0:
        raise ValueError("a straight line needs two distinct points")
    u = d / length
    prof = bang_coast_bang(length, duration, accel_fraction)
    angle = float(np.arctan2(u[1], u[0]))
    return CartesianPath(
        name=name,
        duration=duration,
        position=lambda t: p0 + np.multiply.outer(prof(t)[0], u),
        velocity=lambda t: np.multiply.outer(prof(t)[1], u),
        acceleration=lambda t: np.multiply.outer(prof(t)[2], u),
        tangent_angle=lambda t: np.full(np.shape(t), angle),
        q0=q0,
    )


def straight_path() -> CartesianPath:
    """Example 1 of seed 002 (eq. 31): (0.5, 0) to (0.1, 0.4) in 1 s from q = (−π/2, 0, π/2)."""
    return straight_line(
        (0.5, 0.0), (0.1, 0.4), 1.0, 0.2, name="straight", q0=(-np.pi / 2, 0.0, np.pi / 2)
    )


def singular_path() -> CartesianPath:
    """Example 3 of seed 002 (§5): (−0.25, 0.567) to (0.15, 0.567), bang-coast-bang.

    The seed gives neither the duration nor the acceleration phases; this
    uses those of eq. 31 (1 s, 0.2 s phases). Start q = (−2π/3, π/2, π/2).
    """
    y = 0.5 * (2.0 - np.sqrt(3.0) / 2.0)  # the seed's 0.567, exact for its q0
    return straight_line(
        (-0.25, y), (0.15, y), 1.0, 0.2, name="singular", q0=(-2 * np.pi / 3, np.pi / 2, np.pi / 2)
    )


def _sinusoidal_speed(duration: float):
    """``s(t) = (1 − cos(π t/T))/2``: ṡ = (π/2T) sin(π t/T), as in eq. 32 (T = 1)."""
    w = np.pi / duration

    def profile(t):
        t = np.asarray(t, float)
        return 0.5 * (1 - np.cos(w * t)), 0.5 * w * np.sin(w * t), 0.5 * w**2 * np.cos(w * t)

    return profile


def _circle_angle(duration: float, start_angle: float):
    """``θ(t) = θ₀ + 2π s(t)`` of one turn with :func:`_sinusoidal_speed`: ``(θ, θ̇, θ̈)``."""
    prof = _sinusoidal_speed(duration)

    def ang(t):
        s, sd, sdd = prof(t)
        return start_angle + 2 * np.pi * s, 2 * np.pi * sd, 2 * np.pi * sdd

    return ang


def parabola_path(duration: float = 1.0) -> CartesianPath:
    """Example 2 of seed 002 (eq. 32): p = (0.5 s, 0.5 + 0.5 s⁴), s from 0 to 1.

    ``s(t) = (1 − cos(π t/T))/2``, so ``ṡ = (π/2T) sin(π t/T)``: for
    T = 1 s this is eq. 32's ṡ = 0.5π sin(πt). Start q = (0, π/2, π)
    (absolute angles, rad).

    Parameters
    ----------
    duration : float
        Trial length T, s (the seed: 1).

    Returns
    -------
    CartesianPath
    """
    prof = _sinusoidal_speed(duration)

    def pos(t):
        s = prof(t)[0]
        return np.stack([0.5 * s, 0.5 + 0.5 * s**4], -1)

    def vel(t):
        s, sd, _ = prof(t)
        return np.stack([0.5 * sd, 2.0 * s**3 * sd], -1)

    def acc(t):
        s, sd, sdd = prof(t)
        return np.stack([0.5 * sdd, 6.0 * s**2 * sd**2 + 2.0 * s**3 * sdd], -1)

    def tangent(t):
        s = prof(t)[0]
        return np.arctan2(2.0 * s**3, 0.5 * np.ones_like(s))

    return CartesianPath("parabola", duration, pos, vel, acc, tangent, q0=(0.0, np.pi / 2, np.pi))


def circle_path(
    center=(0.6, 0.4), radius: float = 0.2, duration: float = 1.0, start_angle: float = -np.pi / 2
) -> CartesianPath:
    """A full counter-clockwise circle in ``duration`` s, at rest at both ends.

    The angle follows the sinusoidal-speed law of eq. 32:
    ``θ = θ₀ + 2π (1 − cos(π t/T))/2``, and ``p_d = c + r (cos θ, sin θ)``.
    Not in the seed; the path has no ``q0``, so the start configuration
    comes from :func:`rest_configuration`.

    Parameters
    ----------
    center : array_like, shape (2,)
        Centre c, m.
    radius : float
        Radius r, m.
    duration : float
        Trial length T, s.
    start_angle : float
        θ₀, polar angle of the start point about the centre, rad (default
        −π/2: the start is below the centre).

    Returns
    -------
    CartesianPath
    """
    c = np.asarray(center, float)
    ang = _circle_angle(duration, start_angle)

    def pos(t):
        th = ang(t)[0]
        return c + radius * np.stack([np.cos(th), np.sin(th)], -1)

    def vel(t):
        th, w, _ = ang(t)
        return radius * w[:, None] * np.stack([-np.sin(th), np.cos(th)], -1)

    def acc(t):
        th, w, a = ang(t)
        tang = np.stack([-np.sin(th), np.cos(th)], -1)
        rad = np.stack([np.cos(th), np.sin(th)], -1)
        return radius * (a[:, None] * tang - (w**2)[:, None] * rad)

    return CartesianPath("circle", duration, pos, vel, acc, lambda t: ang(t)[0] + np.pi / 2)


def _nearest(ok: np.ndarray) -> np.ndarray:
    """Index of the nearest True sample of ``ok`` for every sample (``ok`` has one).

    The lower index on a tie. By a sorted search, O(N log N) time and O(N)
    memory: a table of all distances would be N × N (issue 23: 736 MB for the
    6 800 stage times of a 10 s path).
    """
    good = np.flatnonzero(ok)
    i = np.arange(ok.size)
    right = np.searchsorted(good, i).clip(max=good.size - 1)
    left = (right - 1).clip(min=0)
    take_left = np.abs(i - good[left]) <= np.abs(good[right] - i)
    return good[np.where(take_left, left, right)]


def frenet_frame(velocity, acceleration, rtol: float = 1e-6) -> np.ndarray:
    """Rows tangent, normal, binormal of a spatial path from its velocity and acceleration.

    ``t = ṗ/|ṗ|``, ``n`` the unit part of ``p̈`` normal to ``t`` (towards the
    centre of curvature), ``b = t × n``. Where the path is at rest (speed
    below ``rtol`` of the peak) the nearest moving sample's tangent is used;
    where it does not bend (normal acceleration below ``rtol`` of the peak
    acceleration) the nearest bending sample's normal, made normal to ``t``;
    on a path that never bends, the world axis least aligned with ``t``, made
    normal to ``t``.

    Parameters
    ----------
    velocity, acceleration : array_like, shape (N, 3)
        ``ṗ_d`` (m/s) and ``p̈_d`` (m/s²) at N samples.
    rtol : float
        Relative threshold of "at rest" and "straight".

    Returns
    -------
    ndarray, shape (N, 3, 3)
        Rotations from world to task frame (rows t, n, b), right-handed.
    """
    v = np.asarray(velocity, float).reshape(-1, 3)
    a = np.asarray(acceleration, float).reshape(-1, 3)
    speed = np.linalg.norm(v, axis=1)
    moving = speed > rtol * max(speed.max(), 1e-300)
    if not moving.any():
        t = np.tile([1.0, 0.0, 0.0], (v.shape[0], 1))
    else:
        t = (v / np.where(moving, speed, 1.0)[:, None])[_nearest(moving)]
    an = a - np.sum(a * t, axis=1)[:, None] * t
    bend = np.linalg.norm(an, axis=1)
    # Relative to the peak acceleration, so that rounding on a straight path is not a bend.
    bending = bend > rtol * max(np.linalg.norm(a, axis=1).max(), 1e-300)
    axis = np.eye(3)[np.abs(t).argmin(axis=1)]
    n = an[_nearest(bending)] if bending.any() else axis
    n = n - np.sum(n * t, axis=1)[:, None] * t  # normal to this sample's tangent
    # A borrowed normal parallel to this tangent (a sharp turn): fall back to the axis.
    small = np.linalg.norm(n, axis=1) < 1e-3
    n[small] = axis[small] - np.sum(axis[small] * t[small], axis=1)[:, None] * t[small]
    n = n / np.linalg.norm(n, axis=1)[:, None]
    return np.stack([t, n, np.cross(t, n)], axis=1)


def circle3d_path(
    center=(0.45, 0.0, 0.45),
    radius: float = 0.1,
    normal=(0.5, 0.0, 0.8660254037844386),
    duration: float = 2.0,
    start_angle: float = -np.pi / 2,
) -> CartesianPath:
    """A full circle in a tilted plane in ``duration`` s, at rest at both ends.

    ``p_d = c + r (cos θ e₁ + sin θ e₂)`` with ``θ`` by the sinusoidal-speed
    law of eq. 32 (as :func:`circle_path`), counter-clockwise about the unit
    plane normal ``N``; ``e₁`` is the horizontal unit vector ``N × z`` (x when
    ``N`` is vertical) and ``e₂ = N × e₁``. The frame is exact: tangent
    ``−sin θ e₁ + cos θ e₂``, normal towards the centre, binormal ``N``.
    The default is a 0.1 m circle in a plane tilted 30° from horizontal about
    the y axis, in front of the Panda's home posture. Not in the seed.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre c, m.
    radius : float
        Radius r, m.
    normal : array_like, shape (3,)
        Normal of the circle's plane (normalised here).
    duration : float
        Trial length T, s.
    start_angle : float
        θ₀ of the start point, rad.

    Returns
    -------
    CartesianPath
        Spatial (``frame`` set), no ``q0``.
    """
    c = np.asarray(center, float)
    N = np.asarray(normal, float)
    if c.shape != (3,) or N.shape != (3,) or not np.linalg.norm(N) > 0 or not radius > 0:
        raise ValueError("a 3-D circle needs a centre (3,), a non-zero normal (3,), radius > 0")
    N = N / np.linalg.norm(N)
    e1 = np.cross(N, [0.0, 0.0, 1.0])
    e1 = e1 / np.linalg.norm(e1) if np.linalg.norm(e1) > 1e-9 else np.array([1.0, 0.0, 0.0])
    e2 = np.cross(N, e1)
    ang = _circle_angle(duration, start_angle)

    def radial(th):
        return np.multiply.outer(np.cos(th), e1) + np.multiply.outer(np.sin(th), e2)

    def tang(th):
        return -np.multiply.outer(np.sin(th), e1) + np.multiply.outer(np.cos(th), e2)

    def pos(t):
        return c + radius * radial(ang(t)[0])

    def vel(t):
        th, w, _ = ang(t)
        return radius * w[:, None] * tang(th)

    def acc(t):
        th, w, a = ang(t)
        return radius * (a[:, None] * tang(th) - (w**2)[:, None] * radial(th))

    def frame(t):
        th = ang(t)[0]
        return np.stack([tang(th), -radial(th), np.broadcast_to(N, (th.size, 3))], axis=1)

    return CartesianPath("circle3d", duration, pos, vel, acc, None, frame=frame)


#: "At rest" and "straight" for a spline through CSV samples: speed, and normal
#: acceleration, below this fraction of their peaks. Near a rest a cubic spline's
#: derivatives are mostly interpolation error: on tests/data/turntable3r_fold.csv
#: (25 ms samples) a speed of 1.3e-5 of the peak at the ends and an acceleration
#: error of 8e-4 of the peak, more than the centripetal part there, so that the
#: Frenet normal flips. Below 1 % (ten times that error) the frame comes from the
#: nearest faster or bending sample, the limit the path's own frame tends to.
SPLINE_REST_RTOL = 1e-2

#: A CSV path whose points all lie within this distance of the first, m, does
#: not move: 1 nm, far below any arm's repeatability and far above the
#: round-off of coordinates of order 1 m (2e-16 m).
STILL_PATH_M = 1e-9


def csv_path(path: str | os.PathLike) -> CartesianPath:
    """A path read from a CSV file with header ``t,x,y`` (s, m, m) or ``t,x,y,z``.

    Times must start at 0 and increase strictly; at least 4 rows. The samples
    are interpolated by a not-a-knot cubic spline, which gives velocity and
    acceleration. The tangent is the direction of the spline velocity; where
    the path is at rest (speed below :data:`SPLINE_REST_RTOL` of its peak) the
    nearest moving sample's direction is used. With a ``z`` column the path is spatial and
    its frame is :func:`frenet_frame` of the spline's derivatives. Lines
    starting with ``#`` are skipped.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file. The path is named after the file's stem.

    Returns
    -------
    CartesianPath
        Lasting the last time of the file, s; no ``q0``.

    Raises
    ------
    InputError
        For a missing file or column, a non-number, too few rows, bad times
        or a path that does not move.
    """
    path = Path(path)
    rows, _ = csv_lines(read_input_text(path), str(path))
    if not rows:
        raise InputError(f"{path}: empty file")
    header = [h.lower() for h in rows[0][1]]
    for col in ("t", "x", "y"):
        if col not in header:
            raise InputError(f"{path}: column '{col}' is missing (header must be t,x,y or t,x,y,z)")
    cols = ("t", "x", "y", "z") if "z" in header else ("t", "x", "y")
    idx = [header.index(c) for c in cols]
    data = []
    lines = []
    for lineno, row in rows[1:]:
        if len(row) != len(header):
            raise InputError(
                f"{path}: line {lineno} has {len(row)} fields, the header has {len(header)}"
            )
        data.append([csv_number(row[i], str(path), lineno, c) for i, c in zip(idx, cols)])
        lines.append(lineno)
    if len(data) < 4:
        raise InputError(f"{path}: a path needs at least 4 rows, got {len(data)}")
    arr = np.array(data)
    t, xy = arr[:, 0], arr[:, 1:]
    if abs(t[0]) > 1e-12:
        raise InputError(f"{path}: t must start at 0, got {t[0]:g}")
    # A step below 1e-9 of the duration is a typo, not a sample: the spline's second
    # derivative would scale with its inverse square and overflow (t = 1e-308).
    short = np.diff(t) <= 1e-9 * t[-1]
    if np.any(short):
        k = int(np.flatnonzero(short)[0]) + 1
        raise InputError(
            f"{path}: line {lines[k]}: t must increase strictly, by more than 1e-9 of the duration"
        )
    # A path that stays at its first point has no tangent for the task frame and
    # nothing to learn: its errors are round-off, and their ratio to trial 1's
    # would judge the learning on noise. As for a straight line of one point.
    if np.max(np.abs(xy - xy[0])) <= STILL_PATH_M:
        raise InputError(
            f"{path}: the path does not move (every point within {STILL_PATH_M:g} m of the "
            "first); give a path that moves"
        )
    from scipy.interpolate import CubicSpline  # imported here: slow, and only CSV paths need it

    spline = CubicSpline(t, xy, axis=0)
    dspl, ddspl = spline.derivative(1), spline.derivative(2)
    if xy.shape[1] == 3:
        return CartesianPath(
            path.stem,
            float(t[-1]),
            spline,
            dspl,
            ddspl,
            None,
            frame=lambda tt: frenet_frame(dspl(tt), ddspl(tt), rtol=SPLINE_REST_RTOL),
        )

    def tangent(tt):
        v = dspl(tt)
        speed = np.linalg.norm(v, axis=1)
        ref = np.linalg.norm(dspl(np.linspace(0, t[-1], 512)), axis=1).max()
        ok = speed > SPLINE_REST_RTOL * max(ref, 1e-300)
        ang = np.arctan2(v[:, 1], v[:, 0])
        if not ok.any():
            return np.zeros_like(tt)
        return ang[_nearest(ok)]

    return CartesianPath(path.stem, float(t[-1]), spline, dspl, ddspl, tangent)


#: The seed's examples by CLI name.
EXAMPLES: dict[str, Callable[[], CartesianPath]] = {
    "straight": straight_path,
    "parabola": parabola_path,
    "singular": singular_path,
    "circle": circle_path,
    "circle3d": circle3d_path,
}


def example_path(name: str) -> CartesianPath:
    """The path of a named example: a key of :data:`EXAMPLES` (``circle3d`` is spatial).

    Parameters
    ----------
    name : str
        A key of :data:`EXAMPLES`.

    Returns
    -------
    CartesianPath

    Raises
    ------
    InputError
        For an unknown name.
    """
    try:
        return EXAMPLES[name]()
    except KeyError:
        raise InputError(f"unknown example {name!r} (known: {', '.join(EXAMPLES)})") from None


def start_configuration(arm: Arm, path: CartesianPath) -> np.ndarray:
    """The start posture of an ILC trial on ``path`` when none is given.

    The path's own ``q0`` (the seed's, for its examples), else
    :func:`rest_configuration` of its first point. A plant that differs from its
    model starts from the model's posture: the one the operator can compute.

    Parameters
    ----------
    arm : Arm
        The model arm.
    path : CartesianPath

    Returns
    -------
    ndarray, shape (n,)
        Model coordinates, rad.
    """
    if path.q0 is not None:
        return np.asarray(path.q0, float)
    return np.asarray(rest_configuration(arm, path.position(np.array([0.0]))[0]), float)


def rest_configuration(arm: Arm, point, guess=None) -> np.ndarray:
    """The documented inverse-kinematics choice for a path's first point.

    Among all configurations that put the end effector at ``point``, take
    the one of largest manipulability ``H(q)²= det J Jᵀ`` (eq. 34) near
    ``guess``: the start posture farthest from a singularity, which a
    learning law without a model can use safely. Solved by IPOPT from
    ``guess`` (default: the links fanned around the direction of ``point``,
    elbows to the left, ``angle + (−1, 0, 1)`` rad for three links, in general
    ``n`` angles evenly spaced from ``angle − 1`` to ``angle + 1``), which fixes
    the branch. A spatial chain (3-D ``point``) takes instead the posture
    nearest ``guess`` within its joint limits
    (:func:`repetita.models.ik.inverse_kinematics`; default guess: the middle
    of the limits), and from there the posture it rests in with its tip held at
    ``point`` (:func:`repetita.models.ik.held_rest`: least potential energy), so
    that its springs and gravity do not drive the self-motion that the Cartesian
    feedback leaves free. Without that, the Panda's wrist, 0.785 rad from its
    spring's rest at the middle of its limits, starts the trial under 15.7 N m
    that only the joint damping resists (docs/ilc.md).

    Parameters
    ----------
    arm : Arm
        The arm; its task Jacobian and end-effector map are used.
    point : array_like, shape (2,) or (3,)
        End-effector position to reach, m.
    guess : array_like, shape (n,), optional
        Starting point of IPOPT, absolute angles, rad (spatial: model
        coordinates).

    Returns
    -------
    ndarray, shape (n,)
        The configuration, absolute angles, rad.

    Raises
    ------
    InputError
        When ``point`` is out of reach (IPOPT finds no configuration).
    """
    point = np.asarray(point, float)
    if point.size == 3:
        from repetita.models.ik import held_rest, inverse_kinematics

        near = inverse_kinematics(arm, point, guess, where="the path's first point")
        return held_rest(arm, point, near)
    q = cs.SX.sym("q", arm.n)
    J = arm.cs_task_jacobian(q)
    if guess is None:
        a = float(np.arctan2(point[1], point[0]))
        guess = a + np.linspace(-1.0, 1.0, arm.n)
    nlp = {"x": q, "f": -cs.det(J @ J.T), "g": arm.cs_end_effector(q) - point}
    solver = cs.nlpsol(
        "ik",
        "ipopt",
        nlp,
        {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-12},
    )
    sol = solver(x0=np.asarray(guess, float), lbg=0, ubg=0)
    qs = np.array(sol["x"]).ravel()
    if not solver.stats()["success"] or np.linalg.norm(arm.end_effector(qs) - point) > 1e-8:
        reach = sum(lk.length for lk in arm.params.links)
        raise InputError(
            f"no configuration reaches the path's first point ({point[0]:g}, {point[1]:g}) m "
            f"(reach {reach:g} m)"
        )
    return qs


def task_rotation(phi):
    """Rotation from world to task frame, ``R e = (e·t, e·n)`` with tangent angle ``phi``.

    ``R(φ) = [[cos φ, sin φ], [−sin φ, cos φ]]``, so that with the unit tangent
    ``t = (cos φ, sin φ)`` and normal ``n = (−sin φ, cos φ)`` the rows of R
    are ``t`` and ``n`` (seed 002, Fig. 3 and eq. 25).

    Parameters
    ----------
    phi : casadi.SX, casadi.MX, casadi.DM, float or array_like, shape (N,)
        Tangent angle(s) of the path, rad.

    Returns
    -------
    casadi matrix, shape (2, 2), or ndarray, shape (2, 2) or (N, 2, 2)
        A CasADi expression for a CasADi ``phi``; else one numpy matrix per
        angle (shape (2, 2) for a scalar).
    """
    if isinstance(phi, cs.SX | cs.MX | cs.DM):
        c, s = cs.cos(phi), cs.sin(phi)
        return cs.vertcat(cs.horzcat(c, s), cs.horzcat(-s, c))
    phi = np.asarray(phi, float)
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)
