"""Floquet analysis of periodic linear systems ``ẋ = A(t) x``, ``A(t + T) = A(t)``.

The transition matrix ``Φ(t)`` (``Φ̇ = A Φ``, ``Φ(0) = I``; seed 000, eq. 7) is
built as a product of step transition matrices on a grid:

* on intervals where ``A`` is constant (the arm at rest), one exact
  ``expm(A h)``;
* on moving intervals, fourth-order Magnus steps
  ``expm(h/2 (A₁ + A₂) + √3/12 h² [A₂, A₁])`` with ``A₁, A₂`` at the two Gauss
  points. Each step is a matrix exponential, so strongly damped directions
  (the SCARA joint 1 decays about 25× per second) are not lost the way a
  single long integration loses them.

The monodromy ``Φ(T)`` gives the Floquet multipliers (eigenvalues), the
spectral radius and the characteristic exponents ``log(μ)/T``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MAX_REFINED_STEPS",
    "RHO_ATOL",
    "RHO_RTOL",
    "FloquetResult",
    "PeriodicSystem",
    "expm_batch",
    "floquet",
    "format_near_one",
    "interpolate_periodic",
    "magnus4_exponent",
    "step_matrices",
    "time_grid",
    "transition_matrices",
]

_SQ3 = np.sqrt(3.0)


def interpolate_periodic(t_samples, values, period, t) -> np.ndarray:
    """Linear interpolation of periodic samples, wrapping from the last sample to the first.

    Parameters
    ----------
    t_samples : ndarray, shape (N,)
        Increasing times in [0, period).
    values : ndarray, shape (N, ...)
    period : float
    t : array_like, shape (K,)

    Returns
    -------
    ndarray, shape (K, ...)
    """
    t_samples = np.asarray(t_samples, float)
    values = np.asarray(values, float)
    knots = np.append(t_samples, period)
    vals = np.concatenate([values, values[:1]], axis=0)
    tau = np.mod(np.atleast_1d(np.asarray(t, float)), period)
    idx = np.clip(np.searchsorted(knots, tau, side="right") - 1, 0, len(t_samples) - 1)
    w = (tau - knots[idx]) / (knots[idx + 1] - knots[idx])
    w = w.reshape((-1,) + (1,) * (values.ndim - 1))
    return (1 - w) * vals[idx] + w * vals[idx + 1]


@dataclass(frozen=True, eq=False)
class PeriodicSystem:
    """A periodic linear system ``ẋ = A(t) x``.

    Attributes
    ----------
    period : float
        Period T, s.
    A_fn : callable
        ``A_fn(t)`` with ``t`` of shape (K,) returns ``A`` of shape (K, n, n).
    n : int
        State dimension.
    rest : tuple of (float, float)
        Intervals on which ``A`` is constant.
    breakpoints : tuple of float
        Times where ``A`` is not smooth (for example sample times of a linearly
        interpolated ``A``); integration steps end on them.
    state_fn : callable, optional
        ``state_fn(t)`` gives the states of the underlying cycle, (K, nx), for
        uncertainties that depend on the state.
    """

    period: float
    A_fn: Callable[[np.ndarray], np.ndarray]
    n: int
    rest: tuple[tuple[float, float], ...] = ()
    breakpoints: tuple[float, ...] = ()
    state_fn: Callable[[np.ndarray], np.ndarray] | None = None

    def A(self, t) -> np.ndarray:
        """The system matrix at the given times.

        Parameters
        ----------
        t : float or array_like, shape (K,)
            Times, s.

        Returns
        -------
        ndarray, shape (K, n, n)
            ``A(t)``, 1/s.
        """
        return self.A_fn(np.atleast_1d(np.asarray(t, float)))

    @classmethod
    def from_cycle(cls, cycle) -> PeriodicSystem:
        """The linearisation ``A(t) = ∂f/∂x`` along a :class:`~repetita.cycles.Cycle` (eq. 4).

        Parameters
        ----------
        cycle : Cycle
            Its rest intervals become the constant intervals of ``A`` and its
            states the ``state_fn``.

        Returns
        -------
        PeriodicSystem
        """
        arm = cycle.arm

        def A_fn(t):
            return arm.jacobian(cycle.state_at(t))

        return cls(cycle.period, A_fn, arm.nx, tuple(cycle.rest), (), cycle.state_at)

    @classmethod
    def from_samples(cls, t, A, period) -> PeriodicSystem:
        """``A(t)`` linearly interpolated between samples, wrapping around (the .npz form).

        Parameters
        ----------
        t : ndarray, shape (N,)
            Sample times from 0, increasing, below ``period``.
        A : ndarray, shape (N, n, n)
            ``A`` at the samples, 1/s.
        period : float
            Period, s.

        Returns
        -------
        PeriodicSystem
            Every sample time is a breakpoint; runs of equal samples are rest
            intervals.
        """
        t = np.asarray(t, float)
        A = np.asarray(A, float)
        knots = np.append(t, period)
        wrapped = np.concatenate([A, A[:1]], axis=0)
        same = np.all(wrapped[1:] == wrapped[:-1], axis=(1, 2))
        rest = tuple((float(knots[k]), float(knots[k + 1])) for k in np.nonzero(same)[0])
        return cls(
            float(period),
            lambda tq: interpolate_periodic(t, A, period, tq),
            A.shape[1],
            _merge_intervals(rest),
            tuple(float(k) for k in knots),
        )


def _merge_intervals(intervals):
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and abs(out[-1][1] - a) < 1e-12:
            out[-1][1] = b
        else:
            out.append([a, b])
    return tuple((a, b) for a, b in out)


def _default_max_step(period: float) -> float:
    # The first grid of the error-controlled default (floquet): 500 steps per
    # period, about 1e-8 in the multipliers of the seed cycle
    # (benchmarks/bench_floquet.py); stiffer or faster arms refine from here.
    return period / 500.0


#: Relative accuracy on ρ that :func:`floquet` refines its grid to by default.
RHO_RTOL = 1e-7
#: Absolute floor of that accuracy: multipliers below about 1e-5 are at the
#: round-off of a product of step matrices with entries of order one.
RHO_ATOL = 1e-12
#: Moving steps beyond which the refinement stops and says so (about 0.2 s of
#: a 14-state analysis, 130 MB of transition matrices at 7 joints).
MAX_REFINED_STEPS = 64_000


#: Norm below which the batched Taylor exponential needs no scaling.
_TAYLOR_THETA = 0.5
_TAYLOR_DEGREE = 14


def expm_batch(omega: np.ndarray) -> np.ndarray:
    """Matrix exponentials of a stack of small matrices, shape (K, n, n).

    Scaling and squaring around a degree-14 Taylor polynomial, vectorised over
    the stack. For ‖Ω‖₁ ≤ 0.5 the truncation error is below 0.5¹⁵/15! ≈ 2e-17
    relative, i.e. round-off; larger norms are scaled down by powers of two and
    squared back. scipy's ``expm`` gives the same result to round-off
    (tests/unit/test_floquet_expm.py) but costs about 30 µs per 4×4 matrix of a
    stack and, measured here, 12 ms for the two long rest steps of the seed
    cycle, against 0.1 ms for this function (docs/architecture.md).

    Parameters
    ----------
    omega : ndarray, shape (K, n, n)
        The exponents (dimensionless, e.g. ``h A``).

    Returns
    -------
    ndarray, shape (K, n, n)
        ``exp(omega[k])`` for each k.
    """
    omega = np.asarray(omega, float)
    if omega.shape[0] == 0:
        return omega.copy()
    norm = np.abs(omega).sum(axis=1).max(axis=1).max()
    s = max(0, int(np.ceil(np.log2(norm / _TAYLOR_THETA)))) if norm > _TAYLOR_THETA else 0
    X = omega / 2.0**s
    n = omega.shape[-1]
    eye = np.broadcast_to(np.eye(n), omega.shape)
    # Horner: I + X(I + X/2(I + X/3(...)))
    E = eye + X / _TAYLOR_DEGREE
    for k in range(_TAYLOR_DEGREE - 1, 0, -1):
        E = eye + (X @ E) / k
    for _ in range(s):
        E = E @ E
    return E


def time_grid(system: PeriodicSystem, max_step: float | None = None):
    """The integration grid: ``(t (K+1,), constant (K,) bool)``.

    Rest intervals are one step each; the rest is split into steps of at most
    ``max_step`` that end on every breakpoint.

    Parameters
    ----------
    system : PeriodicSystem
    max_step : float, optional
        Largest step on moving intervals, s (default: period / 500).

    Returns
    -------
    t : ndarray, shape (K+1,)
        Step edges from 0 to the period, s.
    constant : ndarray of bool, shape (K,)
        True for a step that is a whole rest interval.
    """
    T = system.period
    h_max = _default_max_step(T) if max_step is None else float(max_step)
    rest = [(max(0.0, a), min(T, b)) for a, b in system.rest if b > a]
    cuts = {0.0, T}
    for a, b in rest:
        cuts.update((a, b))
    cuts.update(float(b) for b in np.asarray(system.breakpoints) if 0 < b < T)
    cuts = np.array(sorted(cuts))
    grid, const = [0.0], []
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b - a <= 1e-14:
            continue
        if any(ra - 1e-12 <= a and b <= rb + 1e-12 for ra, rb in rest):
            grid.append(b)
            const.append(True)
            continue
        k = int(np.ceil((b - a) / h_max - 1e-9))
        grid.extend(np.linspace(a, b, k + 1)[1:])
        const.extend([False] * k)
    return np.array(grid), np.array(const, dtype=bool)


def magnus4_exponent(A1, A2, h):
    """Exponent of one fourth-order Magnus step: ``h/2 (A₁ + A₂) + √3/12 h² [A₂, A₁]``.

    ``A₁, A₂`` are ``A`` at the Gauss points ``t0 + h (1/2 ∓ √3/6)``. Works on
    numpy stacks (shape (K, n, n) with ``h`` of shape (K, 1, 1)) and on CasADi
    symbols alike, so the numeric analysis and the symbolic one inside the cycle
    optimisation are the same formula.

    Parameters
    ----------
    A1, A2 : ndarray or casadi SX/MX
        1/s.
    h : float or ndarray
        Step length, s.
    """
    return 0.5 * h * (A1 + A2) + (_SQ3 / 12) * h**2 * (A2 @ A1 - A1 @ A2)


def step_matrices(system: PeriodicSystem, t: np.ndarray, constant: np.ndarray) -> np.ndarray:
    """Transition matrices of each grid step.

    A moving step of length h uses the 4th-order Magnus expansion with the two
    Gauss–Legendre nodes ``t₀ + h(½ ∓ √3/6)``:
    ``Ω = h/2 (A₁ + A₂) + √3/12 h² [A₂, A₁]`` and ``exp(Ω)``. A rest step has
    constant ``A`` and is exact: ``exp(h A)``.

    Parameters
    ----------
    system : PeriodicSystem
    t : ndarray, shape (K+1,)
        Step edges, s (from :func:`time_grid`).
    constant : ndarray of bool, shape (K,)
        Steps on which ``A`` is constant.

    Returns
    -------
    ndarray, shape (K, n, n)
        ``Φ(t_{k+1}, t_k)``.
    """
    return _with_rest_steps(system, t, constant, _rest_steps(system, t, constant))


def _rest_steps(system: PeriodicSystem, t: np.ndarray, constant: np.ndarray) -> np.ndarray:
    """``exp(h A)`` of the rest steps of a grid, shape (R, n, n)."""
    t0, t1 = t[:-1][constant], t[1:][constant]
    if not t0.size:
        return np.empty((0, system.n, system.n))
    return expm_batch(system.A(0.5 * (t0 + t1)) * (t1 - t0)[:, None, None])


def _with_rest_steps(system, t, constant, rest: np.ndarray) -> np.ndarray:
    """The step matrices of a grid, its rest steps' ``rest`` given (R, n, n)."""
    out = np.empty((len(constant), system.n, system.n))
    t0, h = t[:-1][~constant], np.diff(t)[~constant]
    if h.size:
        A = system.A(np.concatenate([t0 + h * (0.5 - _SQ3 / 6), t0 + h * (0.5 + _SQ3 / 6)]))
        # Apart from the rest steps: a long dwell's ‖hA‖ would set the scaling and
        # squaring of every short Magnus step of one stack (5 squarings on the seed cycle).
        out[~constant] = expm_batch(magnus4_exponent(A[: h.size], A[h.size :], h[:, None, None]))
    out[constant] = rest
    return out


def _transitions(steps: np.ndarray) -> np.ndarray:
    """``Φ(t_k)`` from the step matrices (K, n, n): shape (K+1, n, n), ``Φ(t_0) = I``."""
    n = steps.shape[-1]
    Phi = np.empty((len(steps) + 1, n, n))
    Phi[0] = np.eye(n)
    for k, S in enumerate(steps):
        Phi[k + 1] = S @ Phi[k]
    return Phi


def transition_matrices(system: PeriodicSystem, max_step: float | None = None):
    """Transition matrices ``Φ(t_k)`` on the grid of :func:`time_grid` (seed 000, eq. 7).

    ``Φ(t_{k+1}) = Φ(t_{k+1}, t_k) Φ(t_k)`` with the steps of :func:`step_matrices`.

    Parameters
    ----------
    system : PeriodicSystem
    max_step : float, optional
        Largest step on moving intervals, s (default: period / 500, the
        first grid of :func:`floquet`'s refinement).

    Returns
    -------
    t : ndarray, shape (K+1,)
        Grid times from 0 to the period.
    Phi : ndarray, shape (K+1, n, n)
        ``Φ(t_k)``, with ``Phi[0] = I`` and ``Phi[-1]`` the monodromy.
    """
    t, constant = time_grid(system, max_step)
    return t, _transitions(step_matrices(system, t, constant))


@dataclass(frozen=True, eq=False)
class FloquetResult:
    """Floquet analysis of one cycle.

    Attributes
    ----------
    period : float
        s.
    t : ndarray, shape (K+1,)
        Grid times, s.
    Phi : ndarray, shape (K+1, n, n)
        Transition matrices on the grid.
    monodromy : ndarray, shape (n, n)
        ``Φ(T)``.
    multipliers : ndarray, shape (n,), complex
        Eigenvalues of the monodromy, sorted by modulus, largest first.
    spectral_radius : float
        Largest multiplier modulus.
    exponents : ndarray, shape (n,), complex
        Characteristic exponents ``log(μ)/T``, 1/s (``-inf`` for μ = 0).
    stable : bool
        ``spectral_radius < 1``: disturbances die out with no feedback.
    success : bool
    message : str
    error_estimate : float, optional
        Estimate of the error of ``spectral_radius`` (:func:`floquet`'s
        default grid); None on a grid of a given step.
    """

    period: float
    t: np.ndarray
    Phi: np.ndarray
    monodromy: np.ndarray
    multipliers: np.ndarray
    spectral_radius: float
    exponents: np.ndarray
    stable: bool
    success: bool
    message: str
    error_estimate: float | None = None

    def to_dict(self) -> dict:
        """The JSON summary: multipliers as ``[re, im]`` pairs, largest modulus first."""
        return {
            "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
            "spectral_radius": float(self.spectral_radius),
            "stable": bool(self.stable),
        }

    def _repr_html_(self) -> str:
        """A short table and the multipliers in the unit circle, for notebooks."""
        from repetita.report.notebook import notebook_html

        return notebook_html(
            self,
            "Floquet analysis",
            [
                ("spectral radius ρ", f"{self.spectral_radius:.6g}"),
                ("open-loop stable", "yes" if self.stable else "no"),
                ("multipliers", ", ".join(f"{m:.4g}" for m in self.multipliers)),
            ],
        )

    def plot(self, ax=None):
        """The multipliers in the complex plane with the unit circle.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.floquet import multipliers_plot

        return multipliers_plot(self, ax=ax)


def format_near_one(rho: float) -> str:
    """``rho`` in 4 significant digits, or as ``1 - 3e-08`` where those would read 1.

    A 1 µs period has ρ within 1e-6 of 1: "spectral radius 1 < 1" would
    be the message.

    Parameters
    ----------
    rho : float
        A spectral radius.

    Returns
    -------
    str
    """
    text = f"{rho:.4g}"
    if text == "1" and rho != 1.0:
        return f"1 {'-' if rho < 1 else '+'} {abs(1.0 - rho):.2g}"
    return text


#: Round-off of a monodromy as a multiple of ``eps Σ‖A(t_k)‖ h_k`` over its grid:
#: each step's exponential and product carries a relative error of order eps
#: times its ``‖A‖ h``. Measured 0.37 of it on ``A = [[0, 1], [-1, 0]]`` over
#: 1e6 s (|μ| = 1 − 8.3e-11 for an exact 1); four times that covers the
#: products of non-normal steps, whose errors add less favourably.
ROUNDOFF_FACTOR = 4.0


#: Distance of ρ from 1 within which a fixed-grid analysis checks the round-off.
_NEAR_ONE = 1e-3


def _roundoff(system: PeriodicSystem, t: np.ndarray) -> float:
    """An estimate of the round-off in ρ over the grid ``t``: :data:`ROUNDOFF_FACTOR` eps Σ‖A‖h."""
    h = np.diff(t)
    A = system.A(0.5 * (t[:-1] + t[1:]))
    with np.errstate(over="ignore", invalid="ignore"):
        amount = float(np.sum(np.linalg.norm(A, 2, axis=(1, 2)) * h))
    return ROUNDOFF_FACTOR * float(np.finfo(float).eps) * max(amount, 1.0)


def _multipliers(mono: np.ndarray) -> np.ndarray:
    """Eigenvalues of a monodromy (n, n), largest modulus first; inf when it overflowed."""
    if np.all(np.isfinite(mono)):
        mu = np.linalg.eigvals(mono)
        return mu[np.argsort(-np.abs(mu), kind="stable")]
    # Overflowed (an unstable A over a long period): no eigenvalues to take,
    # LAPACK refuses inf; the growth is beyond any float.
    return np.full(mono.shape[0], np.inf, complex)


def _pairwise_product(steps: np.ndarray) -> np.ndarray:
    """``S_{K-1} ⋯ S_1 S_0`` of a stack (K, n, n) by log₂ K batched products of neighbours.

    For a grid whose ρ only feeds the error estimate: the Python loop of
    :func:`_transitions` costs more than the whole stack of products here.
    """
    M = steps
    while len(M) > 1:
        if len(M) % 2:  # the odd last step joins its neighbour first
            M = np.concatenate([M[:-2], (M[-1] @ M[-2])[None]])
        M = M[1::2] @ M[0::2]
    return M[0]


def _refined_grid(system: PeriodicSystem, rtol: float, atol: float):
    """The default grid of :func:`floquet`: ``(t (K+1,), Φ (K+1, n, n), estimate, note)``.

    Each halving of the step needs the whole product again: a Magnus-4 step over
    ``2h`` is not the product of the two over ``h`` (their difference is the local
    error that the estimate measures), and the Gauss points of the halves are not
    those of the whole. What every grid shares is reused: the exact rest steps,
    the same intervals at any step (:func:`time_grid`).
    """
    h = _default_max_step(system.period)
    t, constant = time_grid(system, h)
    rest = _rest_steps(system, t, constant)
    steps = _with_rest_steps(system, t, constant, rest)
    rho = float(np.abs(_multipliers(_pairwise_product(steps))[0]))
    estimate, note = None, ""
    while True:
        h /= 2.0
        t2, constant2 = time_grid(system, h)
        if np.count_nonzero(~constant2) > MAX_REFINED_STEPS:
            note = (
                f"; the grid stopped at {len(t) - 1} steps with ρ accurate to about "
                f"{estimate if estimate is not None else float('nan'):.2g}"
            )
            break
        steps2 = _with_rest_steps(system, t2, constant2, rest)
        rho2 = float(np.abs(_multipliers(_pairwise_product(steps2))[0]))
        rho1, rho = rho, rho2
        t, steps = t2, steps2
        if not (np.isfinite(rho1) and np.isfinite(rho2)):
            break
        estimate = abs(rho1 - rho2) / 15.0
        if estimate <= rtol * rho2 + atol:
            break
    return t, _transitions(steps), estimate, note


def floquet(
    obj, max_step: float | None = None, *, rtol: float = RHO_RTOL, atol: float = RHO_ATOL
) -> FloquetResult:
    """Floquet multipliers of a cycle or a periodic linear system.

    Without ``max_step`` the grid is refined until an error estimate of ρ
    meets ``rtol ρ + atol``: Richardson's between the Magnus-4 products at
    step ``h`` and ``h/2``, whose global error is ``O(h⁴)``, so that
    ``|ρ_{h/2} − ρ| ≈ |ρ_h − ρ_{h/2}| / 15``. It starts at period/500 and
    halves the step, keeping the finer result, up to
    :data:`MAX_REFINED_STEPS` moving steps. Rest intervals are exact at any
    step.

    Parameters
    ----------
    obj : Cycle or PeriodicSystem
    max_step : float, optional
        Largest step on moving intervals, s: one fixed grid, no estimate.
    rtol, atol : float
        The accuracy the default grid is refined to: relative on ρ, and an
        absolute floor.

    Returns
    -------
    FloquetResult
        Its ``error_estimate`` is the estimate of ``|ρ − ρ_exact|``: the
        Richardson estimate, at least the round-off of the products
        (:data:`ROUNDOFF_FACTOR`); None on a fixed grid. A ρ within that
        accuracy of 1 (or of the round-off alone on a fixed grid) is not
        counted as stable: the message says "undecided".
    """
    system = obj if isinstance(obj, PeriodicSystem) else PeriodicSystem.from_cycle(obj)
    # An overflow is reported by the result (finite, message), not as warning text.
    with np.errstate(over="ignore", invalid="ignore"):
        if max_step is not None:
            t, Phi = transition_matrices(system, max_step)
            estimate, note = None, ""
        else:
            t, Phi, estimate, note = _refined_grid(system, rtol, atol)
    mu = _multipliers(Phi[-1])
    mono = Phi[-1]
    finite = bool(np.all(np.isfinite(mono)))
    rho = float(np.abs(mu[0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        exps = np.log(mu.astype(complex)) / system.period
    # The round-off costs an evaluation of A on the grid (half of a fixed-grid
    # analysis): on a given grid, as the audits call it many times, only where
    # it can decide the verdict. It exceeds 1e-3 only for Σ‖A‖h beyond 1e12.
    needed = finite and (max_step is None or abs(rho - 1.0) <= _NEAR_ONE)
    accuracy = max(estimate or 0.0, _roundoff(system, t) if needed else 0.0)
    accuracy = accuracy if finite else np.inf
    if estimate is not None and finite:
        # The grid's error estimate cannot be below the round-off of the products.
        estimate = accuracy
    # Within its accuracy of 1 the verdict is the round-off's: a neutral
    # oscillator over 1e6 s came out as "1 - 8.3e-11 < 1".
    undecided = finite and abs(rho - 1.0) <= accuracy
    stable = finite and rho < 1.0 and not undecided
    if not finite:
        msg = "the transition matrix overflowed"
    elif undecided:
        msg = (
            f"undecided: spectral radius {format_near_one(rho)} is within its accuracy "
            f"{accuracy:.2g} of 1; not counted as open-loop stable"
        )
    elif stable:
        msg = f"open-loop stable: spectral radius {format_near_one(rho)} < 1"
    else:
        msg = f"not open-loop stable: spectral radius {format_near_one(rho)} >= 1"
    return FloquetResult(
        system.period, t, Phi, mono, mu, rho, exps, stable, finite, msg + note, estimate
    )
