"""Open-loop recovery from a disturbance, predicted from the cycle's linearisation.

A start that is off the cycle by ``δx₀`` is, to first order, off by
``δx(t + kT) = Φ(t) Mᵏ δx₀`` after ``k`` whole cycles, with ``Φ(t)`` the
transition matrix of the linearisation along the cycle and ``M = Φ(T)`` its
monodromy (seed 000, eq. 7). The gripper's distance from the cycle at a point
``t`` of the cycle is then ``‖J(q(t)) δq‖`` with ``J`` the task Jacobian and
``δq`` the position part of ``δx``.

That gives two answers an engineer needs before running a cycle with no
feedback (seed 000 §4.2, Fig. 4):

* :func:`predict_recovery`: how many cycles a given knock takes to die out
  below a tolerance at the pick and the place;
* :func:`recovery_radius`: the largest start offset, in the worst direction,
  from which the gripper is back within the tolerance after a given number of
  cycles. Because ``‖Mᵏ‖`` falls no faster than the largest multiplier ``ρ``
  to the power ``k``, this is where the cycle, not the learning, sets the limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.cycles import Cycle, pick_place_times
from repetita.floquet import FloquetResult, PeriodicSystem, floquet, step_matrices

__all__ = [
    "RecoveryPrediction",
    "RecoveryRadius",
    "cycles_to_recover",
    "predict_recovery",
    "recovery_radius",
]

#: Longest horizon, in cycles, over which a worst-case deviation is searched.
_MAX_HORIZON = 10_000


def cycles_to_recover(deviation, tol: float) -> int | None:
    """Cycles completed before a deviation is within ``tol`` for good.

    Parameters
    ----------
    deviation : array_like, shape (K, P)
        Distance from the cycle at ``P`` points in each of ``K`` cycles, m.
    tol : float
        Distance counted as recovered, m.

    Returns
    -------
    int or None
        The first cycle index ``k`` from which every later cycle is within
        ``tol`` at every point (0: already within it in the first cycle); None
        if the last cycle is still outside.
    """
    dev = np.asarray(deviation, float)
    dev = dev.reshape(len(dev), -1)
    ok = np.all(dev <= tol, axis=1)
    bad = np.nonzero(~ok)[0]
    if len(bad) == 0:
        return 0
    k = int(bad[-1]) + 1
    return k if k < len(ok) else None


def _check_tol(tol: float) -> float:
    tol = float(tol)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive distance in m, got {tol:g}")
    return tol


def _point_times(cycle: Cycle, times) -> np.ndarray:
    t = pick_place_times(cycle) if times is None else np.atleast_1d(np.asarray(times, float))
    if t.ndim != 1 or len(t) == 0 or not np.all(np.isfinite(t)):
        raise ValueError("times must be a non-empty list of finite times, s")
    if np.any(t < 0) or np.any(t >= cycle.period):
        raise ValueError(f"times must lie in [0, {cycle.period:g}) s, the cycle's period")
    return t


def _transition_at(system: PeriodicSystem, fl: FloquetResult, times: np.ndarray) -> np.ndarray:
    """``Φ(t)`` at arbitrary times of the first period, (P, 2n, 2n).

    From the Floquet grid's nearest earlier point, one more fourth-order
    Magnus step reaches ``t``. The grid steps are short, so this keeps the
    grid's accuracy, and inside a rest interval, where ``A`` is constant, the
    Magnus exponent is ``A h`` and the step exact.
    """
    grid = fl.t
    g = np.clip(np.searchsorted(grid, times, side="right") - 1, 0, len(grid) - 2)
    out = fl.Phi[g].copy()
    for i in np.flatnonzero(times - grid[g] > 1e-15):
        edges = np.array([grid[g[i]], times[i]])
        out[i] = step_matrices(system, edges, np.array([False]))[0] @ out[i]
    return out


def _output_maps(
    cycle: Cycle, times: np.ndarray, fl: FloquetResult | None, system: PeriodicSystem | None = None
):
    """``C(t) Φ(t)`` at ``times`` and the monodromy: gripper offset per state offset.

    ``system`` is the linearisation, default the cycle's own in ``(q, p)``;
    both coordinates have ``δq`` first.
    """
    system = PeriodicSystem.from_cycle(cycle) if system is None else system
    fl = floquet(system) if fl is None else fl
    Phi_t = _transition_at(system, fl, times)
    q, _, _ = cycle.joint_at(times)
    d = cycle.arm.task_dim
    J = cycle.arm.task_jacobian(q).reshape(len(times), d, cycle.n)
    # δ(gripper) = J δq; the state is (q, p), so δq is its first n entries.
    C = np.einsum("pij,pjk->pik", J, Phi_t[:, : cycle.n, :])
    return C, fl


def _state_offset(cycle: Cycle, perturbation, velocity: bool = False) -> np.ndarray:
    d = np.asarray(perturbation, float).ravel()
    n = cycle.n
    if d.shape != (2 * n,) or not np.all(np.isfinite(d)):
        raise ValueError(
            f"perturbation must be {2 * n} finite numbers (Δq and Δq̇, rad and rad/s), got {d.size}"
        )
    if velocity:
        return d  # in (q, q̇) the offset is the perturbation itself
    q0, qd0 = cycle.q[0], cycle.qd[0]
    # The exact state difference of the perturbed start, not its linearisation:
    # this is the state a simulator or a reset arm starts from.
    return cycle.arm.state(q0 + d[:n], qd0 + d[n:]) - cycle.arm.state(q0, qd0)


@dataclass(frozen=True, eq=False)
class RecoveryPrediction:
    """The linear prediction of the open-loop recovery from a perturbed start.

    Attributes
    ----------
    times : ndarray, shape (P,)
        Points of the cycle where the gripper is checked (default the pick and
        the place), s.
    deviation : ndarray, shape (K, P)
        Predicted distance of the gripper from the cycle at each point in
        cycles ``0 … K−1``, m.
    tol : float
        Distance counted as recovered, m.
    spectral_radius : float
        Largest Floquet multiplier modulus of the cycle.
    perturbation : ndarray, shape (2n,)
        Start offset ``(Δq, Δq̇)``, rad and rad/s.
    """

    times: np.ndarray
    deviation: np.ndarray
    tol: float
    spectral_radius: float
    perturbation: np.ndarray

    @property
    def cycles_to_recover(self) -> int | None:
        """Cycles before ``deviation`` is within ``tol`` for good (None: not by the last)."""
        return cycles_to_recover(self.deviation, self.tol)

    def to_dict(self) -> dict:
        """The JSON summary."""
        return {
            "cycles_to_recover": self.cycles_to_recover,
            "recover_tol_m": self.tol,
            "deviation_m": self.deviation,
            "spectral_radius": self.spectral_radius,
        }

    def plot(self, ax=None):
        """Predicted deviation against cycle, on a log scale, with the tolerance.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.recovery import recovery_plot

        return recovery_plot(self, ax=ax)


def predict_recovery(
    cycle: Cycle,
    perturbation,
    *,
    tol: float = 1e-3,
    cycles: int = 20,
    times=None,
    floquet_result: FloquetResult | None = None,
    velocity_system: PeriodicSystem | None = None,
) -> RecoveryPrediction:
    """Predict, to first order, how the gripper returns to the cycle from a perturbed start.

    Parameters
    ----------
    cycle : Cycle
        The cycle run open-loop (its own model and input).
    perturbation : array_like, shape (2n,)
        Offset of the start from the cycle's first sample, ``(Δq, Δq̇)`` in rad
        and rad/s (seed 000 Fig. 4).
    tol : float
        Distance counted as recovered, m.
    cycles : int
        Number of cycles to predict.
    times : array_like, shape (P,), optional
        Points of the cycle to check, s; default the pick and the place
        (:func:`~repetita.cycles.pick_place_times`).
    floquet_result : FloquetResult, optional
        A Floquet analysis of ``cycle`` (of ``velocity_system`` when given)
        already at hand, to reuse.
    velocity_system : PeriodicSystem, optional
        The linearisation to predict on, in velocity coordinates ``(q, q̇)``,
        instead of the cycle's own in ``(q, p)``: the hybrid cycle of a
        payload (:func:`~repetita.robust.payload.payload_system`).

    Returns
    -------
    RecoveryPrediction

    Raises
    ------
    ValueError
        For a perturbation of the wrong length, a non-positive ``tol``, fewer
        than one cycle, or times outside the period.
    """
    tol = _check_tol(tol)
    if int(cycles) < 1:
        raise ValueError(f"cycles must be at least 1, got {cycles}")
    t = _point_times(cycle, times)
    dx0 = _state_offset(cycle, perturbation, velocity_system is not None)
    C, fl = _output_maps(cycle, t, floquet_result, velocity_system)
    dev = np.empty((int(cycles), len(t)))
    dx = dx0
    for k in range(int(cycles)):
        dev[k] = np.linalg.norm(C @ dx, axis=1)
        dx = fl.monodromy @ dx
    return RecoveryPrediction(
        t,
        dev,
        tol,
        float(fl.spectral_radius),
        np.asarray(perturbation, float).ravel(),
    )


#: Largest joint offset, rad, that the recovery radius reports as a number: half
#: a turn, past which an offset is no perturbation of the cycle to first order.
LINEAR_RANGE_RAD = float(np.pi)


@dataclass(frozen=True, eq=False)
class RecoveryRadius:
    """How large a knock a cycle takes back within a tolerance in a given number of cycles.

    Attributes
    ----------
    cycles : int
        Open-loop cycles allowed.
    tol : float
        Distance counted as recovered, m.
    radius : float
        Largest gripper offset of a start at rest, m, from which the gripper is
        within ``tol`` at every checked point from cycle ``cycles`` on, whatever
        the direction of the offset (to first order). 0 for an unstable cycle.
    direction : ndarray, shape (2,) or (3,)
        The worst direction of the gripper offset (unit vector; 3-D for a spatial chain).
    joint_radius : float
        The same bound for joint offsets, rad (2-norm of ``Δq``).
    spectral_radius : float
        Largest Floquet multiplier modulus of the cycle.
    """

    cycles: int
    tol: float
    radius: float
    direction: np.ndarray
    joint_radius: float
    spectral_radius: float

    def to_dict(self) -> dict:
        """The JSON summary."""
        return {
            "cycles": self.cycles,
            "recover_tol_m": self.tol,
            "radius_m": self.radius,
            "joint_radius_rad": self.joint_radius,
            "within_linear_range": self.within_linear_range,
            "worst_direction": self.direction,
            "spectral_radius": self.spectral_radius,
        }

    @property
    def within_linear_range(self) -> bool:
        """Whether the bound is an offset the linearisation can speak for.

        A joint offset of more than :data:`LINEAR_RANGE_RAD` is no small
        perturbation of the cycle: a bound beyond it (1e+79 rad after 400
        cycles of a strongly contracting cycle, or inf once ``Mᴺ`` is below the
        smallest float) says only that the linear model limits nothing there.
        """
        return bool(self.joint_radius <= LINEAR_RANGE_RAD)

    @property
    def message(self) -> str:
        """The radius in plain words, in mm.

        For example "a start at rest up to 1.3 mm off at the gripper comes
        back within 1 mm in 2 cycles". Beyond the linear range
        (:attr:`within_linear_range`) it says so instead of a number.
        """
        cycles = f"{self.cycles} cycle" + ("" if self.cycles == 1 else "s")
        if not self.within_linear_range:
            return (
                f"to first order every start at rest comes back within {1e3 * self.tol:g} mm "
                f"in {cycles}: the linear bound is beyond half a turn in the joints, where "
                "the linearisation no longer holds (the basin, --basin, tells how far)"
            )
        return (
            f"a start at rest up to {1e3 * self.radius:.3g} mm off at the gripper comes back "
            f"within {1e3 * self.tol:g} mm in {cycles}"
        )


def _position_offset_map(cycle: Cycle) -> np.ndarray:
    """``∂x/∂q`` at the start for a change of position with the velocity kept, (2n, n)."""
    n = cycle.n
    q0, qd0 = cycle.q[0], cycle.qd[0]
    # p = M(q) q̇ depends on q unless the start is at rest: central differences
    # of the exact state map, whose O(h²) error at h = 1e-6 rad is ~1e-12.
    h = 1e-6
    cols = []
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        cols.append((cycle.arm.state(q0 + e, qd0) - cycle.arm.state(q0 - e, qd0)) / (2 * h))
    return np.column_stack(cols)


def recovery_radius(
    cycle: Cycle,
    cycles: int = 2,
    *,
    tol: float = 1e-3,
    times=None,
    floquet_result: FloquetResult | None = None,
    velocity_system: PeriodicSystem | None = None,
) -> RecoveryRadius:
    """The largest start offset that the cycle brings back within ``tol`` in ``cycles`` cycles.

    The gripper offset after ``k`` cycles at point ``t_i`` is
    ``G_ki δp₀ = J(t_i) Φ(t_i) Mᵏ X J₀⁺ δp₀`` for a start moved by ``δp₀`` at
    the cycle's start velocity (``X = ∂x/∂q``, ``J₀⁺`` the least-norm joint
    offset that moves the gripper by ``δp₀``). Recovery from cycle ``N`` on
    needs ``‖G_ki δp₀‖ ≤ tol`` for every ``k ≥ N`` and every point, so the
    radius is ``tol / max σ_max(G_ki)``. The maximum is taken over ``k`` until
    ``‖Mᵏ‖`` has fallen a million-fold below its value at ``N``, which covers a
    transient growth of a non-normal monodromy.

    Parameters
    ----------
    cycle : Cycle
        The cycle run open-loop.
    cycles : int
        Open-loop cycles allowed, ``N ≥ 0``.
    tol : float
        Distance counted as recovered, m.
    times : array_like, shape (P,), optional
        Points of the cycle to check, s; default the pick and the place.
    floquet_result : FloquetResult, optional
        A Floquet analysis of ``cycle`` (of ``velocity_system`` when given)
        already at hand, to reuse.
    velocity_system : PeriodicSystem, optional
        The linearisation to predict on, in velocity coordinates ``(q, q̇)``,
        instead of the cycle's own in ``(q, p)``: the hybrid cycle of a
        payload (:func:`~repetita.robust.payload.payload_system`).

    Returns
    -------
    RecoveryRadius

    Raises
    ------
    ValueError
        For a negative ``cycles``, a non-positive ``tol`` or times outside the period.
    """
    tol = _check_tol(tol)
    N = int(cycles)
    if N < 0:
        raise ValueError(f"cycles must be 0 or more, got {cycles}")
    t = _point_times(cycle, times)
    C, fl = _output_maps(cycle, t, floquet_result, velocity_system)
    rho = float(fl.spectral_radius)
    if velocity_system is None:
        X = _position_offset_map(cycle)
    else:
        X = np.eye(2 * cycle.n)[:, : cycle.n]  # in (q, q̇) a position change is δq itself
    d = cycle.arm.task_dim
    J0 = cycle.arm.task_jacobian(cycle.q[0]).reshape(d, cycle.n)
    P = X @ np.linalg.pinv(J0)
    if not rho < 1.0:
        return RecoveryRadius(N, tol, 0.0, np.eye(d)[0], 0.0, rho)
    Mk = np.linalg.matrix_power(fl.monodromy, N)
    worst, worst_dir = 0.0, np.eye(d)[0]  # d-vector, as for an unstable cycle
    worst_joint = 0.0
    start_norm = np.linalg.norm(Mk, 2)
    powers = []  # M^k from k = N until ‖M^k‖ has fallen a million-fold
    for _ in range(_MAX_HORIZON):
        powers.append(Mk)
        if np.linalg.norm(Mk, 2) < 1e-6 * start_norm:
            break
        Mk = fl.monodromy @ Mk
    # Every cycle and point at once (the same products, one SVD call per map):
    # G[k, i] = C_i M^k, in the order of cycles, then points.
    G = np.matmul(C[None], np.array(powers)[:, None])
    _, s, vt = np.linalg.svd(G @ P)
    s_joint = np.linalg.svd(G @ X, compute_uv=False)
    first = np.unravel_index(np.argmax(s[..., 0]), s.shape[:2])
    if s[first][0] > worst:
        worst, worst_dir = float(s[first][0]), vt[first][0]
    worst_joint = max(worst_joint, float(s_joint[..., 0].max()))
    radius = np.inf if worst == 0 else tol / worst
    joint = np.inf if worst_joint == 0 else tol / worst_joint
    # A unit direction is defined up to sign; report the one with a positive first entry.
    worst_dir = worst_dir * (1 if worst_dir[0] >= 0 else -1)
    return RecoveryRadius(N, tol, float(radius), worst_dir, float(joint), rho)
