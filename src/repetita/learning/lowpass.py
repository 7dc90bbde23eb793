"""A digital Butterworth low-pass filter run block by block, in numpy alone.

The velocity estimate of the simulated encoders (:mod:`repetita.learning.sensors`)
filters one cycle of differenced angles at a time and carries the filter state
on to the next cycle. ``scipy.signal`` does this (``butter``, ``lfilter`` with
``zi``), but importing it takes longer than a whole ``learn rc`` run of 40
cycles (about 0.4 s by ``python -X importtime``, against 0.2 s), so the same
filter is written here on its state-space form, and tests check it against
``scipy.signal.butter``, ``lfilter`` and ``lfilter_zi``.

A block of L samples is a linear map of the input and the start state: a
causal convolution with the impulse response (done by FFT) plus the free
response, and a final state. The matrices of that map are computed once per
block length.
"""

from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["LowPass", "butterworth"]


def butterworth(order: int, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients ``(b, a)`` of a digital Butterworth low-pass, as ``scipy.signal.butter``.

    The analog prototype's poles ``−exp(iπ m / 2N)``, ``m = −N+1, −N+3, …, N−1``,
    are scaled to the pre-warped cut-off and mapped by the bilinear transform;
    all N zeros land at ``z = −1``.

    Parameters
    ----------
    order : int
        N ≥ 1.
    cutoff : float
        Cut-off as a fraction of the Nyquist frequency, in (0, 1).

    Returns
    -------
    b, a : ndarray, shape (N + 1,)
        Numerator and denominator in powers of ``z⁻¹``, ``a[0] = 1``.
    """
    if order < 1 or not 0 < cutoff < 1:
        raise ValueError("a Butterworth filter needs order >= 1 and 0 < cutoff < 1")
    # Sample rate 2 (Nyquist 1), so that the bilinear transform is s = 4 (z − 1)/(z + 1).
    warped = 4.0 * math.tan(math.pi * cutoff / 2.0)
    m = np.arange(-order + 1, order, 2)
    poles = warped * -np.exp(1j * np.pi * m / (2 * order))
    z_poles = (4.0 + poles) / (4.0 - poles)
    gain = warped**order / np.real(np.prod(4.0 - poles))
    b = gain * np.real(np.poly(-np.ones(order)))
    a = np.real(np.poly(z_poles))
    return b, a


class LowPass:
    """The filter ``b(z⁻¹)/a(z⁻¹)`` applied to consecutive blocks of a multichannel signal.

    The state is that of the transposed direct form II, the one of
    ``scipy.signal.lfilter``'s ``zi``: ``y_k = b₀ x_k + z₀``, and after each
    sample ``z_i ← b_{i+1} x_k + z_{i+1} − a_{i+1} y_k``.

    Parameters
    ----------
    b, a : array_like, shape (p + 1,)
        Coefficients in powers of ``z⁻¹`` (``a[0] ≠ 0``); a stable filter.
    """

    def __init__(self, b, a):
        b = np.asarray(b, float)
        a = np.asarray(a, float)
        if len(b) != len(a) or len(a) < 2 or a[0] == 0:
            raise ValueError("b and a must have the same length >= 2 and a[0] != 0")
        b, a = b / a[0], a / a[0]
        self._coefficients = (tuple(b), tuple(a))
        self.A, self.B, self.D = _state_space(b, a)
        self.order = len(a) - 1

    def steady_state(self, x) -> np.ndarray:
        """The state after a constant input ``x`` for ever, (p, k); ``lfilter_zi`` times ``x``.

        Parameters
        ----------
        x : array_like, shape (k,)
            The constant input of each channel.

        Returns
        -------
        ndarray, shape (p, k)
        """
        zi = np.linalg.solve(np.eye(self.order) - self.A, self.B)
        return np.multiply.outer(zi, np.asarray(x, float))

    def _block(self, length: int):
        """Impulse response spectrum, free response, and final-state maps of one block."""
        return _block_maps(*self._coefficients, length)

    def run(self, x: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Filter one block along axis 0, starting from ``state``.

        Parameters
        ----------
        x : ndarray, shape (L, k)
            Input samples of ``k`` channels.
        state : ndarray, shape (p, k)
            Filter state before the block (zero: at rest).

        Returns
        -------
        y : ndarray, shape (L, k)
        state : ndarray, shape (p, k)
            The state after the block, for the next one.
        """
        x = np.asarray(x, float)
        length = len(x)
        if length == 0:
            return x.copy(), np.array(state, float)
        spectrum, n_fft, free, a_pow, into_state = self._block(length)
        # Each channel's samples contiguous: numpy's transforms and products
        # along a last axis of k = 2 channels run slower (the same arithmetic).
        spec_x = np.fft.rfft(np.ascontiguousarray(x.T), n_fft, axis=1)
        spec_x *= spectrum
        y = np.fft.irfft(spec_x, n_fft, axis=1)[:, :length].T + free @ state
        return y, a_pow @ state + into_state.T @ x


def _state_space(b: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``(A, B, D)`` of the transposed direct form II of ``b/a`` (``a[0] = 1``)."""
    p = len(a) - 1
    # z_k = A z_{k−1} + B x_k, y_k = C z_{k−1} + D x_k.
    A = np.zeros((p, p))
    A[:, 0] = -a[1:]
    A[:-1, 1:] += np.eye(p - 1)
    return A, b[1:] - a[1:] * b[0], float(b[0])


@functools.lru_cache(maxsize=8)
def _block_maps(b: tuple, a: tuple, length: int) -> tuple:
    """The maps of :meth:`LowPass.run` for blocks of ``length`` samples (read-only arrays).

    A pure function of the coefficients, kept for the process: every plant
    has its own sensors and filter, and a new plant of the same settings
    would otherwise spend 2.5 ms on the powers of ``A`` for 1600 samples.
    """
    A, B, D = _state_space(np.array(b), np.array(a))
    p = len(a) - 1
    # powers[k] = A^k, k = 0 … L, one product per sample as the recursion
    # itself runs: squaring instead lost three digits on a 4th-order
    # filter at 0.05 Nyquist, whose companion matrix is far from normal.
    powers = np.empty((length + 1, p, p))
    powers[0] = np.eye(p)
    for k in range(length):
        np.matmul(A, powers[k], out=powers[k + 1])
    free = powers[:length, 0, :]  # C A^k: output k of the start state, (L, p)
    h = np.empty(length)
    h[0] = D
    h[1:] = powers[: length - 1, 0, :] @ B
    n_fft = 1 << (2 * length - 1).bit_length()
    into_state = powers[length - 1 :: -1] @ B  # A^{L−1−j} B, (L, p)
    maps = (np.fft.rfft(h, n_fft), free, powers[length], into_state)
    for m in maps:
        m.setflags(write=False)
    return maps[0], n_fft, *maps[1:]
