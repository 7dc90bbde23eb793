"""Learning windows of the repetitive controller of seed 000 (eqs. 14, 15, 19, 20).

The window weights the errors of the previous cycle that enter the input
change at one sample. It looks *forward* in the previous cycle (non-causal):
the input acts on the acceleration, so its effect on positions and velocities
shows only some samples later (seed 000 §3.4).
"""

from __future__ import annotations

import numpy as np

__all__ = ["apply_window", "correlate_periodic", "parabolic_window"]


def parabolic_window(length: int = 50) -> np.ndarray:
    """The parabolic window of seed 000, eq. 19, normalised to sum 1.

    ``φ(i) ∝ −(i − 1)(i − length)`` for ``i = 1 … length`` and 0 beyond
    (eq. 20). Read literally, eq. 19 divides the parabola by its own absolute
    value, which is a sign function with 0/0 at both ends; the text says the
    weights sum to 1 (a weighted moving average), so this is the parabola
    divided by its sum. Both end weights are 0.

    Parameters
    ----------
    length : int
        Number of samples ``L`` (50 in the seed, 0.1 s at 500 Hz); at least 3.

    Returns
    -------
    ndarray, shape (length,)
        ``w[i − 1] = φ(i)``, non-negative, summing to 1.
    """
    if length < 3:
        raise ValueError("the parabolic window needs at least 3 samples")
    i = np.arange(1, length + 1, dtype=float)
    w = -(i - 1) * (i - length)
    return w / w.sum()


def apply_window(e: np.ndarray, window: np.ndarray) -> np.ndarray:
    """Forward-looking weighted average of one cycle of a periodic signal (eq. 14).

    ``out[j] = Σ_{i=1}^{L} φ(i) e[(j + i − 1) mod N]``: the change of the input
    at phase ``j`` uses the errors from phase ``j`` to ``j + L − 1`` of the
    previous cycle (the seed's "steps k − p to k − p + 50"). Eq. 14 starts its
    sum at i = 0 while eq. 19 numbers the weights from 1; this reading pairs
    φ(1) with the error at the same phase. Near the end of the cycle the window
    runs into the start of the cycle; it wraps around to the start of the same
    recorded cycle (the error is periodic once learning settles, and the next
    cycle's start is not yet measured when the update is computed).

    Parameters
    ----------
    e : ndarray, shape (N, k)
        One cycle of errors.
    window : ndarray, shape (L,)
        Weights, ``L <= N``.

    Returns
    -------
    ndarray, shape (N, k)
    """
    e = np.asarray(e, float)
    window = np.asarray(window, float)
    if len(window) > len(e):
        raise ValueError("the window is longer than the cycle")
    return correlate_periodic(e, window, 0)


def correlate_periodic(x: np.ndarray, weights: np.ndarray, first: int) -> np.ndarray:
    """``out[j] = Σ_i weights[i] x[(j + first + i) mod N]`` along axis 0 of one cycle.

    The weighted sum over a window of a periodic signal, as
    ``scipy.ndimage.correlate1d(x, weights, axis=0, mode="wrap")`` with the
    window starting ``first`` samples from ``j``; in numpy, because importing
    ``scipy.ndimage`` costs more than the sums of a whole learning run.

    Parameters
    ----------
    x : ndarray, shape (N,) or (N, k)
        One cycle.
    weights : ndarray, shape (L,)
        ``L <= N``.
    first : int
        Offset of ``weights[0]`` from the output sample (0: forward-looking,
        ``−(L // 2)``: centred).

    Returns
    -------
    ndarray, same shape as ``x``
    """
    x = np.asarray(x, float)
    weights = np.asarray(weights, float)
    n = len(x)
    # One shifted copy of the cycle per weight, summed in place: gathering the
    # (N, L, k) windows first cost ten times as much (1.4 ms for N = 1600,
    # L = 41, k = 2), for the same sums in the same order.
    twice = np.concatenate([x, x])
    out = np.zeros_like(x)
    for i, w in enumerate(weights):
        start = (first + i) % n
        out += w * twice[start : start + n]
    return out
