"""Savitzky–Golay smoothing and derivatives of one cycle of a periodic signal.

The least-squares polynomial through the ``window`` samples around each
sample, evaluated (or differentiated) at its middle, as
``scipy.signal.savgol_filter(..., mode="wrap")``. It is written here on
:func:`repetita.signals.windows.correlate_periodic` because importing
``scipy.signal`` takes longer than the whole ``learn rc`` run that needs it
(the mismatch identification of :mod:`repetita.rc.model_law`); a test
checks it against scipy.
"""

from __future__ import annotations

import math

import numpy as np

from repetita.signals.windows import correlate_periodic

__all__ = ["savgol_coefficients", "savgol_periodic"]


def savgol_coefficients(window: int, order: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """Weights of the ``deriv``-th derivative at the middle of a ``window``-sample fit.

    Parameters
    ----------
    window : int
        Odd number of samples, more than ``order``.
    order : int
        Polynomial order.
    deriv : int
        Derivative order, 0 … ``order``.
    delta : float
        Sample spacing (s for derivatives in units per second).

    Returns
    -------
    ndarray, shape (window,)
        ``weights[i]`` multiplies the sample ``i − window // 2`` places away.
    """
    if window % 2 != 1 or window <= order or not 0 <= deriv <= order:
        raise ValueError("need an odd window longer than the order, and deriv <= order")
    half = window // 2
    offsets = np.arange(-half, half + 1, dtype=float)
    vander = np.vander(offsets, order + 1, increasing=True)
    # Row `deriv` of the pseudo-inverse maps the samples to the fit's coefficient
    # of t^deriv; the derivative at t = 0 is deriv! times it.
    return np.linalg.pinv(vander)[deriv] * math.factorial(deriv) / delta**deriv


def savgol_periodic(
    x: np.ndarray, window: int, order: int, deriv: int = 0, delta: float = 1.0
) -> np.ndarray:
    """Savitzky–Golay filter along axis 0 of one cycle, wrapping around at the ends.

    Parameters
    ----------
    x : ndarray, shape (N,) or (N, k)
        One period of samples, ``N >= window``.
    window, order, deriv, delta
        As :func:`savgol_coefficients`.

    Returns
    -------
    ndarray, same shape as ``x``
        The smoothed signal (``deriv = 0``) or its derivative, per ``delta``.
    """
    weights = savgol_coefficients(window, order, deriv, delta)
    return correlate_periodic(x, weights, -(window // 2))
