"""Convergence of a learning run judged over its last cycles or trials, not one sample.

A learning law can look converged at the cycle that happens to be the last one and be
bursting around it: on the demo's plant, the seed law's pick error over cycles 31–40 ranged
from 0.62 mm to 29.96 mm while cycle 40 alone read 8.08 mm. :func:`judge_window` looks at
the last ``window`` values of an error sequence: their median, their max and their trend,
and says whether the run is converged, in words.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BURST_RATIO", "DEFAULT_WINDOW", "GROWTH_FLOOR", "WindowVerdict", "judge_window"]

#: Cycles or trials over which convergence is judged (issue-level default).
DEFAULT_WINDOW = 10

#: A window whose max exceeds this many times its median is bursting: the error comes back
#: in spikes between quiet cycles, which a converged law does not do.
BURST_RATIO = 3.0


@dataclass(frozen=True)
class WindowVerdict:
    """The figures of the last cycles of a learning run and the verdict on them.

    Attributes
    ----------
    window : int
        Number of values judged (the last ``window``, fewer if the run was shorter).
    first : int
        1-based number of the first cycle or trial of the window.
    median, max : float
        Median and max of the error over the window, in the error's unit.
    trend : float
        Least-squares slope of the error over the window, unit per cycle; positive grows.
    growth : float
        ``trend × (window − 1) / max(median, GROWTH_FLOOR × target)``: how much the fitted
        line rises across the window, relative to the median or a tenth of the target,
        whichever is larger (0 when flat).
    target : float or None
        The error the run must keep within over the whole window; None for none.
    within : bool
        The window's max is at most ``target`` (True without a target).
    bursting : bool
        ``max > burst_ratio × median``.
    growing : bool
        The fitted line rises by more than ``growth_tol`` of the median across the window.
    converged : bool
        Within, not bursting, not growing and not worse than the start.
    reason : str
        Why not converged, in words ("" when converged).
    worse : bool
        The run ends worse than it started: the window's median above the first value (and
        above :data:`GROWTH_FLOOR` × ``target``, so that a run that starts within a tenth of
        its target is not judged on the jitter below it).
    """

    window: int
    first: int
    median: float
    max: float
    trend: float
    growth: float
    target: float | None
    within: bool
    bursting: bool
    growing: bool
    converged: bool
    reason: str
    worse: bool = False

    def to_dict(self, unit: str) -> dict:
        """The JSON keys, the unit in the names (``median_m``, ``max_m``, ``trend_m_per_cycle``).

        Parameters
        ----------
        unit : str
            Unit suffix of the keys, e.g. ``"m"``.

        Returns
        -------
        dict
        """
        return {
            "window": self.window,
            "first": self.first,
            f"median_{unit}": self.median,
            f"max_{unit}": self.max,
            f"trend_{unit}_per_pass": self.trend,
            "growth": self.growth,
            f"target_{unit}": self.target,
            "within": self.within,
            "bursting": self.bursting,
            "growing": self.growing,
            "converged": self.converged,
            "worse_than_start": self.worse,
            "reason": self.reason,
        }


#: Fraction of the target below which an error's rise is measured against this much of the
#: target rather than its own median. On a noisy floor the fitted line of 10 values wanders
#: by a good part of the floor: over 200 ILC trials on an arm with quantised encoders at
#: 5e-4 of trial 1's error (target 0.1), 14 of 181 windows rose by more than half their
#: median; none rose by half of a tenth of the target. A divergence is still caught long
#: before the target: from a tenth of it, within one window.
GROWTH_FLOOR = 0.1


def judge_window(
    errors,
    *,
    window: int = DEFAULT_WINDOW,
    target: float | None = None,
    burst_ratio: float = BURST_RATIO,
    growth_tol: float = 0.5,
    what: str = "error",
    scale: float = 1.0,
    unit: str = "",
    pass_name: str = "cycle",
) -> WindowVerdict:
    """Judge the last ``window`` values of an error sequence.

    Converged means: not worse than the start (the window's median above the first value),
    the window's max within ``target``, no burst (max ≤ ``burst_ratio`` ×
    median) and no growth (the least-squares line over the window rises by at most
    ``growth_tol`` × median from its first to its last value; × a tenth of the target where
    that is larger). A non-finite value anywhere in
    the window is never converged.

    Two rules keep a run that is still falling from reading as a burst or as a short run
    judged by its start:

    * the window is the last ``window`` values, and at most the second half of the run
      (``ceil(n / 2)``): a 10-trial run is judged on trials 6–10, not on trial 1;
    * the burst test leaves out the window's leading decline (the values down to the first
      one that is higher than the one before): a fall is not a burst, a rise after it is.

    Parameters
    ----------
    errors : array_like, shape (n,)
        One error per cycle or trial, non-negative (m, or a ratio).
    window : int
        Values judged, at least 1; a shorter run is judged over all of it.
    target : float, optional
        Bound on the window's max, same unit as ``errors``.
    burst_ratio : float
        Max over median above which the window is bursting (:data:`BURST_RATIO`).
    growth_tol : float
        Rise of the fitted line across the window, relative to the median (or to
        :data:`GROWTH_FLOOR` × ``target`` where that is larger), above which the error is
        growing (default 0.5: half the median over the window; a converged run's noise
        moves the line far less, a diverging one far more).
    what : str
        Name of the error in the reason, e.g. ``"pick/place error"``.
    scale, unit : float, str
        The figures in the reason are ``scale × value`` followed by ``unit`` (e.g. 1e3, "mm").
    pass_name : str
        What one value is called in the reason: ``"cycle"`` or ``"trial"``.

    Returns
    -------
    WindowVerdict
    """
    e = np.asarray(errors, float).ravel()
    if e.size == 0:
        raise ValueError("no errors to judge")
    if window < 1:
        raise ValueError(f"window must be at least 1, got {window}")
    w = min(int(window), (e.size + 1) // 2)
    tail = e[-w:]
    first = e.size - w + 1
    if not np.all(np.isfinite(tail)):
        return WindowVerdict(
            w, first, np.nan, np.nan, np.nan, np.nan, target, False, False, False, False,
            f"{what} is not finite over {pass_name}s {first}–{e.size}",
        )  # fmt: skip
    med, top = float(np.median(tail)), float(np.max(tail))
    slope = float(np.polyfit(np.arange(w), tail, 1)[0]) if w >= 3 else 0.0
    # Growth on the scale of the error, or of a tenth of the target where that is larger:
    # a floor far below its target does not grow by its own jitter (module GROWTH_FLOOR).
    ref = max(med, GROWTH_FLOOR * target) if target is not None else med
    rise = slope * (w - 1) / ref if ref > 0 else 0.0
    within = target is None or top <= target
    rises = np.flatnonzero(np.diff(tail) > 0)
    # From the sample before the first rise on: what the error does once it stops falling.
    after = tail[rises[0] :] if rises.size else tail[-1:]
    peak = float(np.max(after))
    bursting = w >= 3 and peak > burst_ratio * med
    growing = w >= 3 and rise > growth_tol
    # Never a success, whatever the target: a run that ends worse than it started.
    start = float(e[0])
    worse = e.size > 1 and med > max(start, GROWTH_FLOOR * target if target is not None else 0.0)
    words = []

    def fmt(v):
        return f"{scale * v:.3g}{(' ' + unit) if unit else ''}"

    span = f"{pass_name}s {first}–{e.size}"
    if not within:
        words.append(f"{what} reaches {fmt(top)} over {span}, above the target {fmt(target)}")
    if bursting:
        words.append(
            f"{what} bursts over {span}: {fmt(peak)} is {peak / med:.1f}x the median {fmt(med)}"
        )
    if growing:
        words.append(
            f"{what} grows over {span} by {fmt(slope)} per {pass_name} "
            f"({100 * rise:.0f} % of the median)"
        )
    if worse:
        words.append(
            f"{what} ends worse than it started: median {fmt(med)} over {span}, "
            f"{fmt(start)} in {pass_name} 1"
        )
    converged = within and not bursting and not growing and not worse
    return WindowVerdict(
        w, first, med, top, slope, rise, target, within, bursting, growing, converged,
        "; ".join(words), worse,
    )  # fmt: skip
