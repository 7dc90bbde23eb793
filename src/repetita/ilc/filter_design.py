"""Design of the learning gains α̂_j of seed 002 (eq. 27) from the linearised loop W(s) (eq. 26).

Seed 002 §3.2 says α(s) "is designed in the frequency-domain, based on the
best available linearized model", that α and β shape the phase "without
modifying the overall gain", and that the shift Δ came from "a simple
optimization procedure ... with respect to the maximum allowable bandwidth";
§4 designs on the diagonal elements w_jj of W(s) only. The seed gives the
result (eq. 30) but not the procedure. This module supplies one:

for each task direction j, choose k_α, τ_z, τ_p and an integer shift Δ (in
samples) to minimise the worst per-trial factor of eq. 19 over a band,

    max_{ω ∈ band} |F(ω) (β̂(ω) − α̂_j(ω) w_jj(ω))|,

subject to condition (10), ``|F (β̂ − α̂_j w_jj)| ≤ limit < 1``, at every
frequency up to Nyquist. ``F`` is the outer WCAM filter of eq. 19 and
α̂_j is evaluated exactly as :class:`~repetita.ilc.filters.LeadLag`
applies it (Tustin-discretised rational part times the integer advance), so
the design is a statement about the update that actually runs. The filters
are then checked on the full d×d W(jω) (d = 2 planar, 3 spatial): the spectral radius of
``F (β̂ I − diag(α̂) W(jω))``, which the seed's diagonal design ignores.

Several loops may be given (for instance the arm linearised at several
configurations along a path); the design then minimises the worst case over
them and imposes condition (10) on each.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import minimize

from repetita.ilc.filters import LeadLag, WCAMFilter, trial_factors, wcam_flat, wcam_order1

__all__ = ["FilterDesign", "default_band", "design_for_plant", "design_lead_lag", "loop_response"]

#: Starting points (k_α, τ_z s, τ_p in units of T_c) of the local searches: eq. 30
#: (0.5, 0.1 s, 0.0083 s ≈ T_c/3) and the unit-gain filters the seed's "without
#: modifying the overall gain" suggests, one slow and one fast. Minimax problems
#: of this kind have several local optima, so a few spread starts are needed.
_STARTS = ((0.5, 0.1, 1 / 3), (1.0, 0.1, 1 / 3), (1.0, 0.3, 2.0), (0.8, 0.5, 4.0))


def loop_response(loop, omega) -> np.ndarray:
    """The task-frame loop ``W(jω)`` as a batch of matrices, shape (K, m, m).

    Parameters
    ----------
    loop : LinearisedLoop or callable
        A :class:`~repetita.ilc.loop.LinearisedLoop` (its
        ``W_task``, eq. 26), or a callable ``omega -> array`` returning either
        the full matrices (K, m, m) or only the diagonal w_jj (K, m).
    omega : array_like, shape (K,)
        Angular frequencies, rad/s.

    Returns
    -------
    ndarray of complex, shape (K, m, m)
        Dimensionless (m/m). A diagonal-only loop gives diagonal matrices.

    Raises
    ------
    ValueError
        When the callable returns an array of another shape.
    """
    omega = np.asarray(omega, float)
    W = loop.W_task(omega) if hasattr(loop, "W_task") else loop(omega)
    W = np.asarray(W, complex)
    K = omega.size
    if W.ndim == 2 and W.shape[0] == K:
        return np.einsum("kj,ij->kij", W, np.eye(W.shape[1]))
    if W.ndim == 3 and W.shape[0] == K and W.shape[1] == W.shape[2]:
        return W
    raise ValueError(
        f"the loop must give (K, m) or (K, m, m) at K = {K} frequencies, got {W.shape}"
    )


def default_band(dt: float, beta: WCAMFilter, outer: WCAMFilter | None, forgetting=0.05):
    """The default design band ``(0, ω_b)``: where the memory filter forgets ≤ ``forgetting``.

    Eq. 19 multiplies the memory by ``F β̂`` every trial, so by eq. 11 the
    limit error at ω is about ``(1 − F β̂)/|α̂ w|`` times the feedback-only
    error: where ``1 − F β̂`` is large no choice of α̂ makes the learning
    exact, and the per-trial rate matters less than condition (10). The band
    is therefore the range where the memory is kept to within
    ``forgetting``. With the W⁽¹⁾ filters of eq. 27 at T_c = 0.025 s,
    ``1 − F β̂ ≈ (ωT_c)²/2`` and 5 % gives ω_b = 12.8 rad/s, which holds
    99.9 % of the energy of the seed's 1 s paths (measured on the mirrored
    references: 3.1, 9.4 and 15.7 rad/s for example 1, example 2 and the
    circle). A narrower band (1 %: 5.7 rad/s) let the factor rise towards
    the bound just above it and learned more slowly on example 1
    (docs/ilc.md).

    Parameters
    ----------
    dt : float
        Sample time T_c, s.
    beta : WCAMFilter
        β̂ of eq. 19.
    outer : WCAMFilter or None
        The outer WCAM filter F of eq. 19 (None: F = 1).
    forgetting : float
        Largest accepted ``1 − F β̂`` in the band, in (0, 1).

    Returns
    -------
    (float, float)
        ``(0, ω_b)``, rad/s.

    Raises
    ------
    ValueError
        When ``forgetting`` is not in (0, 1) or the memory filter forgets
        more than that already at the lowest frequency.
    """
    if not 0 < forgetting < 1:
        raise ValueError(f"forgetting must be in (0, 1), got {forgetting}")
    omega = np.linspace(0.0, np.pi / dt, 4001)
    keep = beta.response(omega, dt) * (outer.response(omega, dt) if outer is not None else 1.0)
    bad = np.flatnonzero(1.0 - keep > forgetting)
    if bad.size and bad[0] == 0:
        raise ValueError("the memory filter F·β̂ forgets more than `forgetting` even at ω = 0")
    return (0.0, float(omega[bad[0] - 1]) if bad.size else float(omega[-1]))


def _evaluate(alphas, W, F, beta):
    """Diagonal factors |F(β̂ − α̂_j w_jj)| (L, K, m) and coupled radii (L, K)."""
    _, filtered, spectral = trial_factors(np.stack(alphas, -1), beta, F, W)
    return np.abs(filtered), spectral


@dataclass(frozen=True)
class FilterDesign:
    """Lead-lag gains α̂_j designed from W(s) for eq. 19, with the achieved contraction.

    Attributes
    ----------
    alpha : tuple of LeadLag
        α̂_j per task direction (eq. 27), Tustin, lead ``shift_j · T_c``.
    shift : tuple of int
        Δ_j in samples.
    beta : WCAMFilter
        β̂ of eq. 19 (W⁽¹⁾ of eq. 27 by default).
    outer : WCAMFilter or None
        The outer WCAM filter F of eq. 19.
    dt : float
        Sample time T_c, s.
    band : (float, float)
        Design band, rad/s.
    limit : float
        Bound imposed on |F(β̂ − α̂w)| at every frequency (condition 10).
    omega : ndarray, shape (K,)
        Check grid, from near 0 to Nyquist π/T_c, rad/s.
    contraction : ndarray, shape (K, m)
        ``max over loops |F(β̂ − α̂_j w_jj)|`` with the designed α̂_j.
    spectral : ndarray, shape (K,)
        ``max over loops`` of the spectral radius of ``F(β̂ I − diag(α̂) W)``.
    reference_contraction : ndarray, shape (K, m)
        The same as ``contraction`` for eq. 30's α̂.
    reference_spectral : ndarray, shape (K,)
        The same as ``spectral`` for eq. 30's α̂.
    success : bool
        True when condition (10) holds up to Nyquist for the diagonal design
        and the coupled radius stays below 1.
    message : str
    design_time : float
        Wall time of the design, s.
    names : tuple of str
        Names of the task directions.
    """

    alpha: tuple[LeadLag, ...]
    shift: tuple[int, ...]
    beta: WCAMFilter
    outer: WCAMFilter | None
    dt: float
    band: tuple[float, float]
    limit: float
    omega: np.ndarray
    contraction: np.ndarray
    spectral: np.ndarray
    reference_contraction: np.ndarray
    reference_spectral: np.ndarray
    success: bool
    message: str
    design_time: float
    names: tuple[str, ...] = field(default=("tangential", "normal"))

    @property
    def _in_band(self) -> np.ndarray:
        return (self.omega >= self.band[0]) & (self.omega <= self.band[1])

    @property
    def band_contraction(self) -> np.ndarray:
        """Designed diagonal factor, worst over the band (the objective), shape (m,)."""
        return self.contraction[self._in_band].max(axis=0)

    @property
    def band_spectral(self) -> float:
        """Coupled radius, worst over the band."""
        return float(self.spectral[self._in_band].max())

    @property
    def reference_band_contraction(self) -> np.ndarray:
        """Eq. 30's diagonal factor, worst over the band, shape (m,)."""
        return self.reference_contraction[self._in_band].max(axis=0)

    @property
    def max_contraction(self) -> np.ndarray:
        """Designed diagonal factor, worst up to Nyquist (condition 10), shape (m,)."""
        return self.contraction.max(axis=0)

    @property
    def max_spectral(self) -> float:
        """Coupled radius, worst up to Nyquist."""
        return float(self.spectral.max())

    def learner(self):
        """The learner of eq. 19 with the designed α̂_j and this design's β̂ and F.

        Returns
        -------
        DeLucaLearner
        """
        from repetita.ilc.laws import DeLucaLearner

        return DeLucaLearner(alpha=self.alpha, beta=self.beta, smoothing=self.outer)

    def plot(self, ax=None):
        """Per-trial factor against frequency, designed and eq. 30, with the band.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.ilc import filter_design_plot

        return filter_design_plot(self, ax=ax)


def _as_loops(loop) -> list:
    if hasattr(loop, "W_task") or callable(loop):
        return [loop]
    loops = list(loop)
    if not loops:
        raise ValueError("at least one loop is needed")
    return loops


def _lead_lag(x, shift, dt) -> LeadLag:
    return LeadLag(gain=x[0], tau_z=np.exp(x[1]), tau_p=np.exp(x[2]), lead=shift * dt)


def _tustin(omega, dt):
    """s' = (2/T_c)(z − 1)/(z + 1) at z = e^{jωT_c}: the s Tustin puts in α̂."""
    z = np.exp(1j * omega * dt)
    return (2.0 / dt) * (z - 1.0) / (z + 1.0)


class _Factor:
    """``max over loops |F (β̂ − α̂(x) w)|`` per frequency, and its gradient in x.

    ``x = (k, ln τ_z, ln τ_p)``; α̂ comes from :meth:`LeadLag.response`, the
    filter that runs, and the gradient from the Tustin form of the same filter
    (that of the loop attaining the maximum). Taking the worst loop per
    frequency keeps SLSQP's constraint count at the number of frequencies:
    with one constraint per loop and frequency its subproblems dominate the
    run time.
    """

    def __init__(self, F, beta, w, sp, omega, shift, dt):
        self.F, self.beta, self.w, self.sp = F, beta, w, sp
        self.omega, self.shift, self.dt = omega, shift, dt
        self.size = omega.size

    def _parts(self, x):
        a = _lead_lag(x, self.shift, self.dt).response(self.omega, self.dt)
        c = self.F * (self.beta - a * self.w)  # (L, K)
        worst = np.abs(c).argmax(axis=0)
        cols = np.arange(self.size)
        return a, c[worst, cols], self.w[worst, cols]

    def __call__(self, x):
        return np.abs(self._parts(x)[1])

    def jac(self, x):
        a, c, w = self._parts(x)
        tz, tp = np.exp(x[1]), np.exp(x[2])
        da = np.stack(
            [
                a / x[0],
                a * self.sp * tz / (1.0 + self.sp * tz),
                -a * self.sp * tp / (1.0 + self.sp * tp),
            ],
            -1,
        )  # (K, 3)
        dc = -(self.F * w)[:, None] * da
        mag = np.maximum(np.abs(c), 1e-12)[:, None]
        return np.real(np.conj(c)[:, None] * dc) / mag


def design_lead_lag(
    loop: object | Sequence[object],
    dt: float,
    *,
    beta: WCAMFilter | None = None,
    outer: WCAMFilter | str | None = "beta",
    band: tuple[float, float] | None = None,
    max_shift: int = 3,
    limit: float = 0.95,
    gain_bounds: tuple[float, float] = (0.05, 2.5),
    tau_bounds: tuple[float, float] = (1e-3, 2.0),
    tau_p_min: float | None = None,
    n_band: int = 40,
    n_check: int = 200,
    names: tuple[str, ...] = ("tangential", "normal"),
) -> FilterDesign:
    """Design α̂_j = e^{sΔ_j} k_j (1 + sτ_z,j)/(1 + sτ_p,j) (eq. 27) for eq. 19 on W(s) (eq. 26).

    Per direction j and per shift Δ_j = 0..``max_shift`` samples, SLSQP
    (scipy) solves the epigraph form of

        min over (k, ln τ_z, ln τ_p) of  max_{loops, ω ∈ band} |F (β̂ − α̂_j w_jj)|
        s.t.  |F (β̂ − α̂_j w_jj)| ≤ limit  for every loop and ω ∈ (0, π/T_c]

    from the starting points of :data:`_STARTS`; the best feasible point
    over starts and shifts is kept. α̂_j is evaluated by
    :meth:`~repetita.ilc.filters.LeadLag.response` with ``dt``, the
    discrete filter that :class:`~repetita.ilc.laws.DeLucaLearner` runs.
    The result is then checked on a finer grid (``n_check`` points) on the
    diagonal and on the full m×m loop, and compared with eq. 30.

    Parameters
    ----------
    loop : LinearisedLoop, callable, or sequence of them
        The linearised loop(s): a :class:`~repetita.ilc.loop.LinearisedLoop`
        (eq. 26, task frame), or a callable ``omega -> W`` with W of shape
        (K, m, m) or its diagonal (K, m). With several, the design is for the
        worst case over them.
    dt : float
        Sample time T_c, s.
    beta : WCAMFilter, optional
        β̂ of eq. 19; default W⁽¹⁾ (eq. 27).
    outer : WCAMFilter or None or "beta"
        The outer WCAM filter F of eq. 19; default "beta", the same filter
        as β̂ (the reading :class:`~repetita.ilc.laws.DeLucaLearner`
        uses); None for no outer filter.
    band : (float, float), optional
        Design band (lo, hi), rad/s, ``0 ≤ lo < hi ≤ π/T_c``; default
        :func:`default_band`.
    max_shift : int
        Largest Δ tried, samples (§3.2 optimises Δ; eq. 30 has 1).
    limit : float
        Bound on the factor at every frequency, in (0, 1): condition (10)
        with a margin, since the design model is only the linearisation.
    gain_bounds : (float, float)
        Bounds on k_α.
    tau_bounds : (float, float)
        Bounds on τ_z and the upper bound on τ_p, s.
    tau_p_min : float, optional
        Lower bound on τ_p, s; default T_c/4. The Tustin pole is at
        ``z = (2τ_p − T_c)/(2τ_p + T_c)``, which tends to −1 (an undamped
        alternating mode) as τ_p → 0; T_c/4 keeps it at −1/3 or above, and
        admits eq. 30's τ_p = 0.0083 s ≈ T_c/3.
    n_band : int
        Frequencies in the band used by the optimiser.
    n_check : int
        Frequencies up to Nyquist used by the optimiser's condition (10)
        (200: 0.63 rad/s apart at T_c = 0.025 s, fine for factors that vary
        on the scale of the loop's poles, ≥ 2 rad/s); the final check, which
        sets ``success``, uses ten times as many.
    names : tuple of str
        Names of the task directions (for the plot and message).

    Returns
    -------
    FilterDesign

    Raises
    ------
    ValueError
        For a non-positive ``dt``, an empty band or one beyond Nyquist, a
        ``limit`` outside (0, 1), bad bounds, or when no shift gives a
        design satisfying condition (10).
    """
    t_start = time.perf_counter()
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be positive, got {dt}")
    nyquist = np.pi / dt
    beta = beta if beta is not None else wcam_order1()
    outer = beta if isinstance(outer, str) and outer == "beta" else outer
    if band is None:
        band = default_band(dt, beta, outer)
    lo, hi = (float(b) for b in band)
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo < 0 or hi <= lo:
        raise ValueError(f"the band ({lo:g}, {hi:g}) rad/s is empty: need 0 <= lo < hi")
    if hi > nyquist * (1 + 1e-12):
        raise ValueError(f"the band edge {hi:g} rad/s is above Nyquist π/T_c = {nyquist:g} rad/s")
    if not 0 < limit < 1:
        raise ValueError(f"limit must be in (0, 1) for condition (10), got {limit}")
    if max_shift < 0:
        raise ValueError(f"max_shift must be non-negative, got {max_shift}")
    tau_p_min = dt / 4 if tau_p_min is None else float(tau_p_min)
    if not (0 < gain_bounds[0] < gain_bounds[1] and 0 < tau_bounds[0] < tau_bounds[1]):
        raise ValueError("gain and time-constant bounds must be positive and increasing")
    if not 0 < tau_p_min < tau_bounds[1]:
        raise ValueError(f"tau_p_min must be in (0, {tau_bounds[1]:g}) s, got {tau_p_min}")
    loops = _as_loops(loop)

    # ω = 0 itself is excluded: W(0) is the limit s → 0, evaluated just above it.
    eps = 1e-3 * min(1.0, hi)
    om_b = np.linspace(max(lo, eps), hi, n_band)
    om_a = np.linspace(eps, nyquist, n_check)
    Wb = np.stack([loop_response(L, om_b) for L in loops])  # (L, Kb, m, m)
    Wa = np.stack([loop_response(L, om_a) for L in loops])
    m = Wb.shape[-1]
    if len(names) != m:
        names = tuple(f"direction {j + 1}" for j in range(m))
    Fb = outer.response(om_b, dt) if outer is not None else np.ones_like(om_b)
    Fa = outer.response(om_a, dt) if outer is not None else np.ones_like(om_a)
    Bb, Ba = beta.response(om_b, dt), beta.response(om_a, dt)

    bounds = [
        gain_bounds,
        (np.log(tau_bounds[0]), np.log(tau_bounds[1])),
        (np.log(tau_p_min), np.log(tau_bounds[1])),
        (0.0, 10.0),  # the epigraph variable t ≥ max |factor|
    ]
    # Tustin is the substitution s → s' = (2/T_c)(z − 1)/(z + 1), so the
    # implemented α̂ = k (1 + s'τ_z)/(1 + s'τ_p) z^Δ has closed-form derivatives
    # in (k, ln τ_z, ln τ_p); exact gradients make SLSQP's steps cheap and sharp.
    sp_b, sp_a = _tustin(om_b, dt), _tustin(om_a, dt)
    alphas, shifts = [], []
    for j in range(m):
        wb, wa = Wb[:, :, j, j], Wa[:, :, j, j]
        best = None
        for shift in range(max_shift + 1):
            band_factor = _Factor(Fb, Bb, wb, sp_b, om_b, shift, dt)
            all_factor = _Factor(Fa, Ba, wa, sp_a, om_a, shift, dt)
            cons = [
                {
                    "type": "ineq",
                    "fun": lambda z, f=band_factor: z[3] - f(z[:3]),
                    "jac": lambda z, f=band_factor: np.column_stack(
                        [-f.jac(z[:3]), np.ones(f.size)]
                    ),
                },
                {
                    "type": "ineq",
                    "fun": lambda z, f=all_factor: limit - f(z[:3]),
                    "jac": lambda z, f=all_factor: np.column_stack(
                        [-f.jac(z[:3]), np.zeros(f.size)]
                    ),
                },
            ]
            for k0, tz0, tp0 in _STARTS:
                x0 = np.clip(
                    [k0, np.log(tz0), np.log(max(tp0 * dt, tau_p_min))],
                    [b[0] for b in bounds[:3]],
                    [b[1] for b in bounds[:3]],
                )
                z0 = np.r_[x0, min(band_factor(x0).max(), 10.0)]
                res = minimize(
                    lambda z: z[3],
                    z0,
                    jac=lambda z: np.array([0.0, 0.0, 0.0, 1.0]),
                    method="SLSQP",
                    bounds=bounds,
                    constraints=cons,
                    options={"maxiter": 200, "ftol": 1e-9},
                )
                x = res.x[:3]
                value = band_factor(x).max()
                # SLSQP may stop on an infeasible point; only feasible ones count.
                if all_factor(x).max() <= limit * (1 + 1e-6) and (best is None or value < best[0]):
                    best = (value, shift, x)
        if best is None:
            raise ValueError(
                f"no lead-lag with Δ = 0..{max_shift} samples satisfies condition (10) "
                f"(|F(β̂ − α̂w)| <= {limit}) in direction {names[j]}"
            )
        alphas.append(_lead_lag(best[2], best[1], dt))
        shifts.append(int(best[1]))

    # Final check on a finer grid, the designed filters and eq. 30 side by side.
    omega = np.linspace(eps, nyquist, 10 * n_check)
    W = np.stack([loop_response(L, omega) for L in loops])
    F = outer.response(omega, dt) if outer is not None else np.ones_like(omega)
    B = beta.response(omega, dt)
    designed = [a.response(omega, dt) for a in alphas]
    seed = [LeadLag().response(omega, dt)] * m
    diag, spec = _evaluate(designed, W, F, B)
    rdiag, rspec = _evaluate(seed, W, F, B)
    design = FilterDesign(
        alpha=tuple(alphas),
        shift=tuple(shifts),
        beta=beta,
        outer=outer,
        dt=float(dt),
        band=(lo, hi),
        limit=float(limit),
        omega=omega,
        contraction=diag.max(0),
        spectral=spec.max(0),
        reference_contraction=rdiag.max(0),
        reference_spectral=rspec.max(0),
        success=False,
        message="",
        design_time=0.0,
        names=tuple(names),
    )
    ok = bool(np.all(design.max_contraction < 1) and design.max_spectral < 1)
    pairs = zip(names, design.band_contraction, design.reference_band_contraction)
    message = (
        f"band {lo:.3g}–{hi:.3g} rad/s: worst factor "
        + ", ".join(f"{n} {c:.3f} (eq. 30: {r:.3f})" for n, c, r in pairs)
        + f"; full {m}×{m} {design.band_spectral:.3f}; up to Nyquist "
        f"{design.max_contraction.max():.3f} ({m}×{m}: {design.max_spectral:.3f}): condition (10) "
        + ("holds" if ok else "fails")
    )
    return replace(design, success=ok, message=message, design_time=time.perf_counter() - t_start)


def design_for_plant(
    plant,
    *,
    every: int = 4,
    band: tuple[float, float] | None = None,
    beta: WCAMFilter | None = None,
):
    """Design α̂_j for a :class:`~repetita.plants.model_ilc.RedundantArmPlant` and its path.

    The loop of eq. 26 is linearised (on the plant's arm, with its gains)
    at ``q0`` with the path's first tangent, and at every ``every``-th
    sample of the plant's trial without feedforward (the configuration the
    arm reaches there and the path tangent there); :func:`design_lead_lag`
    then designs for the worst case over these loops. The seed linearises at
    a single point; on its arm a design at ``q0`` alone learned example 1
    fastest but made example 2 and the circle diverge, because W(s) changes
    along the path (docs/ilc.md, "Designing α̂ from W(s)").

    The memory filter β̂, also used as the outer filter F of eq. 19, is by
    default the second-order WCAM that is flat at ω = 0
    (:func:`~repetita.ilc.filters.wcam_flat`), not eq. 27's W⁽¹⁾: the
    limit error of eq. 11 scales with ``1 − F β̂``, which is O(ω⁴) for it
    and O(ω²) for W⁽¹⁾. On the seed's arm it took the error of trial 10
    from 0.0149 to 0.0013 of trial 1 on example 2 and from 0.0049 to
    0.0009 on example 1 (docs/ilc.md).

    Parameters
    ----------
    plant : RedundantArmPlant
        Gives the arm (the nominal model), gains, ``q0``, path and ``dt``;
        one trial of it is simulated.
    every : int
        Spacing of the linearisation samples along the trial (4: 11 loops
        on a 1 s trial at T_c = 0.025 s).
    band : (float, float), optional
        Design band, rad/s; default :func:`default_band`.
    beta : WCAMFilter, optional
        β̂ and F of eq. 19; default ``wcam_flat(2)``.

    Returns
    -------
    FilterDesign

    Raises
    ------
    ValueError
        When ``every`` is not positive, or from :func:`design_lead_lag`.
    """
    from repetita.ilc.loop import linearised_loop, task_names

    if every < 1:
        raise ValueError(f"every must be a positive number of samples, got {every}")
    q = plant.arm.split(plant.simulate(plant.initial_feedforward()))[0]
    # The frame at each sample: tangent angle (planar) or the rows of R (spatial);
    # ignored by linearised_loop without the task rotation.
    phi = plant.phi_ref
    loops = [linearised_loop(plant.arm, plant.gains, plant.q0, phi[0])] + [
        linearised_loop(plant.arm, plant.gains, q[k], phi[k])
        for k in range(every, plant.t.size, every)
    ]
    names = task_names(plant.task_dim, plant.gains.rotate)
    beta = wcam_flat(2) if beta is None else beta
    return design_lead_lag(loops, plant.dt, beta=beta, outer=beta, band=band, names=names)
