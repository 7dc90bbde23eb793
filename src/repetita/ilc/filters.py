"""Learning filters of seed 002 (De Luca & Mataloni): WCAM zero-phase filters
(eqs. 13–17) and the lead-lag learning gain α̂ (eq. 27) with its non-causal
shift.

Every filter here acts on a whole recorded trial at once (the learning update
is computed off line between trials, seed 002 §3.2), so non-causal operations
such as a centred average or a backward shift are allowed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "LeadLag",
    "WCAMCondition",
    "WCAMFilter",
    "apply_wcam",
    "solve_wcam",
    "trial_factors",
    "wcam_cam",
    "wcam_eq16",
    "wcam_flat",
    "wcam_order1",
]


@dataclass(frozen=True)
class WCAMCondition:
    """One linear condition on a WCAM frequency response (seed 002, eqs. 15–16).

    ``d^k W(jω)/dω^k = value`` at ``omega``, with ``omega`` given as a fraction
    of the sampling angular frequency ``ω_c = 2π/T_c`` (so ``0.5`` is Nyquist).

    Attributes
    ----------
    omega : float
        Frequency as a fraction of ω_c.
    value : float
        Required value of the response or derivative.
    derivative : int
        Derivative order k with respect to ω (0 for the response itself).
    """

    omega: float
    value: float = 0.0
    derivative: int = 0


@dataclass(frozen=True)
class WCAMFilter:
    """A weighted centred arithmetic mean filter of order ``n`` (seed 002, eq. 13).

    ``W(s) = [a_0 + Σ_{i=1..n} a_i (e^{-s i T_c} + e^{s i T_c})] / (2n+1)``.

    The weights ``a_i`` carry the eq. 13 normalisation: they are divided by
    ``2n + 1``, so the unweighted CAM has ``a_i = 1``. Eq. 17's weights
    (1.875, 1.25, 0.3125) are in that convention.

    Attributes
    ----------
    weights : tuple of float
        ``(a_0, a_1, ..., a_n)``.
    """

    weights: tuple[float, ...]

    def __post_init__(self):
        w = tuple(float(a) for a in self.weights)
        if len(w) < 1 or not all(np.isfinite(w)):
            raise ValueError("WCAM weights must be a non-empty sequence of finite numbers")
        object.__setattr__(self, "weights", w)

    @property
    def order(self) -> int:
        """The order ``n`` (the filter uses ``2n+1`` samples)."""
        return len(self.weights) - 1

    @property
    def taps(self) -> np.ndarray:
        """Impulse response over samples ``-n..n``, shape (2n+1,), summing to W(0)."""
        a = np.asarray(self.weights)
        return np.concatenate([a[:0:-1], a]) / (2 * self.order + 1)

    def response(self, omega, dt: float) -> np.ndarray:
        """Real frequency response ``W(jω)`` (eq. 14) at ``omega`` rad/s, sample time ``dt`` s.

        ``W(jω) = [a_0 + 2 Σ_{i=1..n} a_i cos(i ω T_c)] / (2n+1)``, which is
        eq. 14's ``cos(2π i ω/ω_c)`` with ``ω_c = 2π/T_c``.

        Parameters
        ----------
        omega : float or array_like
            Angular frequencies, rad/s.
        dt : float
            Sample time T_c, s.

        Returns
        -------
        ndarray, shape of ``omega``
            The response (real: the filter has zero phase, up to a sign).
        """
        omega = np.asarray(omega, float)
        a = np.asarray(self.weights)
        i = np.arange(1, self.order + 1)
        cos = np.cos(np.multiply.outer(omega * dt, i))
        return (a[0] + 2.0 * cos @ a[1:]) / (2 * self.order + 1)

    def apply(self, x: np.ndarray) -> np.ndarray:
        """Filter the samples ``x`` (N,) or (N, k) along axis 0; see :func:`apply_wcam`.

        Parameters
        ----------
        x : ndarray, shape (N,) or (N, k)
            Samples on a uniform grid, any unit.

        Returns
        -------
        ndarray, same shape as ``x``
            In the unit of ``x``.
        """
        return apply_wcam(self, x)


def solve_wcam(n: int, conditions: Sequence[WCAMCondition]) -> WCAMFilter:
    """Solve the weights of an order-``n`` WCAM filter from ``n + 1`` linear conditions.

    Each condition fixes ``d^k W(jω)/dω^k`` (eq. 14, with ω in units of ω_c) at
    one frequency: eq. 15 is ``W(0) = 1`` plus ``n`` zeros, eq. 16 replaces
    some zeros by zero derivatives. The response is linear in the weights, so
    this is one linear solve.

    Parameters
    ----------
    n : int
        Filter order (``2n + 1`` samples).
    conditions : sequence of WCAMCondition
        Exactly ``n + 1`` conditions.

    Returns
    -------
    WCAMFilter

    Raises
    ------
    ValueError
        When the number of conditions is wrong or they do not determine the
        weights (for example a first derivative at ω_c/2, which is zero for
        every weight choice).
    """
    if n < 0:
        raise ValueError("WCAM order must be non-negative")
    if len(conditions) != n + 1:
        raise ValueError(
            f"an order-{n} WCAM filter needs {n + 1} conditions, got {len(conditions)}"
        )
    rows, rhs = [], []
    # With x = 2π ω/ω_c, W = [a_0 + Σ 2 a_i cos(i x)] / (2n+1); d/dω = (2π/ω_c) d/dx.
    # Derivatives are taken with respect to x (ω in units of ω_c/2π): a constant
    # positive factor per row, which does not change zero conditions and keeps
    # the rows well scaled. Non-zero derivative values are given in that unit.
    for c in conditions:
        x = 2.0 * np.pi * c.omega
        k = c.derivative
        row = np.zeros(n + 1)
        row[0] = 1.0 if k == 0 else 0.0
        for i in range(1, n + 1):
            # d^k/dx^k cos(i x) = i^k cos(i x + k π/2)
            row[i] = 2.0 * i**k * np.cos(i * x + k * np.pi / 2.0)
        rows.append(row / (2 * n + 1))
        rhs.append(c.value)
    A = np.array(rows)
    if np.linalg.matrix_rank(A) < n + 1:
        raise ValueError("the WCAM conditions do not determine the weights (singular system)")
    return WCAMFilter(tuple(np.linalg.solve(A, np.array(rhs))))


def wcam_cam(n: int) -> WCAMFilter:
    """The unweighted centred mean of order ``n`` (dashed line of seed 002, Fig. 2).

    Eq. 13 with all ``a_i = 1``: the plain mean of ``2n + 1`` samples.

    Parameters
    ----------
    n : int
        Filter order, ``n ≥ 0``.

    Returns
    -------
    WCAMFilter
    """
    return WCAMFilter((1.0,) * (n + 1))


def wcam_order1() -> WCAMFilter:
    """First-order WCAM with ``W(0) = 1`` and a zero at Nyquist: β̂ of eq. 27.

    ``W⁽¹⁾(s) = 1/2 + (e^{-sT_c} + e^{sT_c})/4``, i.e. weights (1.5, 0.75).
    """
    return solve_wcam(1, [WCAMCondition(0.0, 1.0), WCAMCondition(0.5, 0.0)])


def wcam_flat(n: int = 2) -> WCAMFilter:
    """Order-``n`` WCAM that is maximally flat at ω = 0 and zero at Nyquist.

    The conditions are ``W(0) = 1``, ``d^{2k}W/dω^{2k}(0) = 0`` for
    ``k = 1 … n−1`` and ``W(jω_c/2) = 0``: eq. 15 with the derivative option
    the seed offers after it ("impose zero values also to derivatives"),
    placed at DC instead of at Nyquist as in eq. 16. Used as the memory
    filter β̂ of eq. 19, it forgets ``1 − W = O(ω^{2n})`` per trial instead
    of W⁽¹⁾'s ``O(ω²)``, which is what sets the limit error of eq. 11.
    ``n = 1`` is W⁽¹⁾ of eq. 27; ``n = 2`` has weights (3.125, 1.25,
    −0.3125) and the response ``(3 − cos ωT_c)(1 + cos ωT_c)/4``, which
    falls monotonically from 1 to 0.

    Parameters
    ----------
    n : int
        Filter order, ``n ≥ 1`` (``2n + 1`` samples).

    Returns
    -------
    WCAMFilter

    Raises
    ------
    ValueError
        For ``n < 1``.
    """
    if n < 1:
        raise ValueError(f"a flat WCAM filter needs order n >= 1, got {n}")
    conds = [WCAMCondition(0.0, 1.0)]
    conds += [WCAMCondition(0.0, 0.0, derivative=2 * k) for k in range(1, n)]
    conds.append(WCAMCondition(0.5, 0.0))
    return solve_wcam(n, conds)


def wcam_eq16() -> WCAMFilter:
    """Second-order WCAM from eq. 16: ``W(0)=1``, ``W(jω_c/2)=0``, ``W''(jω_c/2)=0``.

    Its weights are those of eq. 17 and its response is never negative.
    """
    return solve_wcam(
        2,
        [WCAMCondition(0.0, 1.0), WCAMCondition(0.5, 0.0), WCAMCondition(0.5, 0.0, derivative=2)],
    )


def apply_wcam(filt: WCAMFilter, x: np.ndarray) -> np.ndarray:
    """Zero-phase WCAM filtering of a finite record, along axis 0.

    The record is extended at both ends by holding its first and last samples
    (the arm is at rest before and after a trial, so the signals there are
    best guessed by their end values). This keeps a constant signal constant,
    which mirror or zero padding would not.

    Parameters
    ----------
    filt : WCAMFilter
    x : ndarray, shape (N,) or (N, k)

    Returns
    -------
    ndarray, same shape as ``x``
    """
    x = np.asarray(x, float)
    n = filt.order
    if n == 0:
        return filt.taps[0] * x
    pad = [(n, n)] + [(0, 0)] * (x.ndim - 1)
    xp = np.pad(x, pad, mode="edge")
    taps = filt.taps
    out = np.zeros_like(x)
    N = x.shape[0]
    for j, a in enumerate(taps):
        out += a * xp[j : j + N]
    return out


_DISCRETISATIONS = ("bilinear", "zoh", "foh", "backward_diff")


@dataclass(frozen=True)
class LeadLag:
    """The learning gain α̂(s) = e^{sΔ} k (1 + s τ_z)/(1 + s τ_p) of seed 002, eq. 27.

    The seed designs α̂ in continuous time and checks condition (10) on its
    frequency response; it does not say how α̂ was discretised. The rational
    part is discretised at the sample time by the bilinear (Tustin)
    transform by default, because of the methods tried it keeps α̂(jω) best
    where the error lives: within 2 % in gain and 0.3° in phase up to 20 rad/s,
    and it maps the stable pole to a stable pole at every sample time. With
    τ_p = 0.0083 s ≈ T_c/3 the pole 1/τ_p = 120 rad/s sits just below Nyquist
    (126 rad/s), so the methods part ways above about 20 rad/s. The
    zero-order-hold (step-invariant) equivalent, ``discretisation="zoh"``,
    treats the record as a held input, which a sampled force record is not:
    it raises |α̂| by 30 % at 3 rad/s and 2.3× at 10 rad/s. It speeds the
    learning up (example 1: 0.031 of trial 1 after 10 trials against 0.070)
    only because it is a larger gain than eq. 30's, so it is offered for
    comparison, not used. The lead ``e^{sΔ}`` is applied off line as a
    backward shift of the filtered record by ``round(Δ / T_c)`` samples
    (§3.2: "a backward shifting of Δ future samples of the output of filter
    α"), i.e. ``y(t + Δ)``, a time advance, as ``e^{sΔ}`` in eq. 19 says; the
    last sample is held for the samples shifted in.

    Attributes
    ----------
    gain : float
        k_α (eq. 30: 0.5).
    tau_z, tau_p : float
        Zero and pole time constants, s (eq. 30: 0.1 and 0.0083).
    lead : float
        Δ, s (eq. 30: 0.025).
    discretisation : {"bilinear", "zoh", "foh", "backward_diff"}
        How the rational part is discretised: Tustin (default, closed form)
        or one of scipy's ``cont2discrete`` methods.
    """

    gain: float = 0.5
    tau_z: float = 0.1
    tau_p: float = 0.0083
    lead: float = 0.025
    discretisation: str = "bilinear"

    def __post_init__(self):
        if self.discretisation not in _DISCRETISATIONS:
            raise ValueError(
                f"unknown discretisation {self.discretisation!r} "
                f"(known: {', '.join(_DISCRETISATIONS)})"
            )
        for name in ("gain", "tau_z", "tau_p", "lead"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"lead-lag {name} must be finite")
        if self.tau_p <= 0 or self.tau_z < 0 or self.lead < 0:
            raise ValueError("lead-lag needs tau_p > 0, tau_z >= 0 and lead >= 0")

    def shift(self, dt: float) -> int:
        """The lead in samples, ``round(Δ / dt)``.

        Parameters
        ----------
        dt : float
            Sample time T_c, s.

        Returns
        -------
        int
            Samples of advance (1 for eq. 30's Δ = T_c = 0.025 s).
        """
        return round(self.lead / dt)

    def discrete(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients ``(b, a)`` of the discretised rational part at sample time ``dt``.

        Tustin (default): ``s = (2/dt)(z − 1)/(z + 1)`` in
        ``k (1 + s τ_z)/(1 + s τ_p)`` gives ``(b0 + b1 z⁻¹)/(1 + a1 z⁻¹)``;
        returned as ``b = (b0, b1)``, ``a = (1, a1)``. Other methods come from
        ``scipy.signal.cont2discrete`` in the same form. The lead ``e^{sΔ}``
        is not included (see :meth:`shift`).

        Parameters
        ----------
        dt : float
            Sample time T_c, s.

        Returns
        -------
        b, a : ndarray, shape (2,)
            Numerator and denominator coefficients in powers of ``z⁻¹``,
            normalised so that ``a[0] = 1``.
        """
        if self.discretisation != "bilinear":
            from scipy.signal import cont2discrete

            num = [self.gain * self.tau_z, self.gain]
            b, a, _ = cont2discrete((num, [self.tau_p, 1.0]), dt, self.discretisation)
            b, a = np.ravel(b), np.ravel(a)
            return b / a[0], a / a[0]
        cz, cp = 2.0 * self.tau_z / dt, 2.0 * self.tau_p / dt
        d = cp + 1.0
        b = self.gain * np.array([cz + 1.0, 1.0 - cz]) / d
        return b, np.array([1.0, (1.0 - cp) / d])

    def response(self, omega, dt: float | None = None) -> np.ndarray:
        """Complex response at ``omega`` rad/s.

        With ``dt`` None, the continuous α̂(jω) of eq. 27 (lead included); with
        ``dt``, that of the discrete implementation of :meth:`apply`, whose lead
        is the integer shift ``e^{jω dt·shift}``.

        Parameters
        ----------
        omega : float or array_like
            Angular frequencies, rad/s.
        dt : float, optional
            Sample time T_c, s; None for the continuous α̂.

        Returns
        -------
        ndarray of complex, shape of ``omega``
            Dimensionless gain α̂(jω) (it multiplies a force and gives a force).
        """
        omega = np.asarray(omega, float)
        if dt is None:
            s = 1j * omega
            return np.exp(s * self.lead) * self.gain * (1 + s * self.tau_z) / (1 + s * self.tau_p)
        b, a = self.discrete(dt)
        z = np.exp(1j * omega * dt)
        h = np.polyval(b, z) / np.polyval(a, z)
        return h * z ** self.shift(dt)

    def apply(self, x: np.ndarray, dt: float) -> np.ndarray:
        """Filter a trial record ``x`` (N,) or (N, k) along axis 0, then shift it back.

        Implements α̂ of eq. 27 on a recorded trial: the discretised rational
        part ``k (1 + sτ_z)/(1 + sτ_p)`` of :meth:`discrete` as the recursion
        ``y_i = b0 x_i + b1 x_{i−1} − a1 y_{i−1}``, then the lead ``e^{sΔ}`` as
        ``y(t + shift · dt)``, holding the last sample. The filter starts in
        the steady state of the first sample, as if the signal had been
        constant before the trial.

        Parameters
        ----------
        x : ndarray, shape (N,) or (N, k)
            The record (in eq. 19, the feedback force u′, N) on a uniform grid.
        dt : float
            Sample time T_c of the record, s.

        Returns
        -------
        ndarray, same shape as ``x``
            In the unit of ``x``.
        """
        x = np.asarray(x, float)
        (b0, b1), (_, a1) = self.discrete(dt)
        y = np.empty_like(x)
        # First-order recursion; before the trial, input and output at rest at
        # x[0] and k·x[0] (unit DC gain of the rational part times k).
        x_prev, y_prev = x[0], self.gain * x[0]
        for i in range(x.shape[0]):
            y[i] = b0 * x[i] + b1 * x_prev - a1 * y_prev
            x_prev, y_prev = x[i], y[i]
        k = self.shift(dt)
        if k == 0:
            return y
        return np.concatenate([y[k:], np.repeat(y[-1:], k, axis=0)], axis=0)


def trial_factors(alpha, beta, smoothing, W):
    """The per-trial factors of eq. 19 on a linearised loop (seed 002, eq. 10).

    Per task direction, ``β̂ − α̂_j w_jj`` (condition 10 as printed) and
    ``F (β̂ − α̂_j w_jj)`` (the update that runs, with the outer WCAM ``F``);
    for the coupled loop, the spectral radius of ``F (β̂ I − diag(α̂) W)``.

    Parameters
    ----------
    alpha : ndarray, shape (K, m), complex
        α̂_j at K frequencies.
    beta, smoothing : ndarray, shape (K,)
        β̂ and ``F`` at the same frequencies (ones for no outer filter).
    W : ndarray, shape (..., K, m, m), complex
        The task-frame loop (eq. 26) at those frequencies; leading axes are
        several loops.

    Returns
    -------
    contraction, filtered : ndarray, shape (..., K, m), complex
        ``β̂ − α̂_j w_jj`` and ``F (β̂ − α̂_j w_jj)``.
    spectral : ndarray, shape (..., K)
        Spectral radius of ``F (β̂ I − diag(α̂) W)``.
    """
    alpha, beta, F = (np.asarray(a) for a in (alpha, beta, smoothing))
    W = np.asarray(W)
    w = np.diagonal(W, axis1=-2, axis2=-1)
    contraction = beta[:, None] - alpha * w
    filtered = F[:, None] * contraction
    m = W.shape[-1]
    M = F[:, None, None] * (beta[:, None, None] * np.eye(m) - alpha[:, :, None] * W)
    return contraction, filtered, np.abs(np.linalg.eigvals(M)).max(axis=-1)
