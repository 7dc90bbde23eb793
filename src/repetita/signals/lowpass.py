"""A digital Butterworth low-pass filter run block by block, without scipy.

The velocity estimate of the simulated encoders (:mod:`repetita.plants.sensors`)
filters one cycle of differenced angles at a time and carries the filter state
on to the next cycle. ``scipy.signal`` does this (``butter``, ``lfilter`` with
``zi``), but importing it takes longer than a whole ``learn rc`` run of 40
cycles (about 0.4 s by ``python -X importtime``, against 0.2 s), so the same
filter is written here, and tests check it against ``scipy.signal.butter``,
``lfilter`` and ``lfilter_zi``.

The filter runs ``lfilter``'s own recursion (the transposed direct form II),
sample by sample, as a CasADi ``mapaccum`` over blocks of
:data:`_BLOCK` samples compiled to C once per filter
(:mod:`repetita.models.compiled`): 40 µs for a cycle of 1600 samples of two
channels, against 95 µs for the FFT convolution this module used before, and
the same numbers as ``lfilter`` to the bit (``tests/unit/test_lowpass_recursion.py``).
Without a compiler the recursion runs in CasADi's virtual machine, about ten
times slower.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np

__all__ = ["LowPass", "butterworth"]

#: Samples per call of the compiled recursion (:meth:`LowPass.run`).
_BLOCK = 400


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
        # Python floats: a numpy scalar times a CasADi symbol is not a symbol.
        self._coefficients = (tuple(map(float, b)), tuple(map(float, a)))
        self.A, self.B, self.D = _state_space(b, a)
        self.order = len(a) - 1
        self._buffers: dict[int, tuple] = {}  # per number of channels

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
        state = np.asarray(state, float)
        length, k = x.shape
        if length == 0:
            return x.copy(), state.copy()
        if k not in self._buffers:
            self._buffers[k] = _block_function(*self._coefficients, k).buffer()
        buf, evaluate = self._buffers[k]
        p = self.order
        # CasADi's column-major (p, k) state and (k, samples) signals are the
        # row-major (k, p) and (samples, k) arrays here.
        z = state.T.flatten()  # a copy: it is overwritten block by block
        xs = np.zeros((_BLOCK, k))
        states = np.empty((_BLOCK, p * k))
        ys = np.empty((_BLOCK, k))
        y = np.empty((length, k))
        buf.set_arg(0, memoryview(z))
        buf.set_arg(1, memoryview(xs))
        buf.set_res(0, memoryview(states))
        buf.set_res(1, memoryview(ys))
        for start in range(0, length, _BLOCK):
            stop = min(start + _BLOCK, length)
            xs[: stop - start] = x[start:stop]
            xs[stop - start :] = 0.0  # past the end: its outputs are dropped
            evaluate()
            y[start:stop] = ys[: stop - start]
            z[:] = states[stop - start - 1]  # the state after the last sample kept
        return y, z.reshape(k, p).T.copy()


def _state_space(b: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``(A, B, D)`` of the transposed direct form II of ``b/a`` (``a[0] = 1``)."""
    p = len(a) - 1
    # z_k = A z_{k−1} + B x_k, y_k = C z_{k−1} + D x_k.
    A = np.zeros((p, p))
    A[:, 0] = -a[1:]
    A[:-1, 1:] += np.eye(p - 1)
    return A, b[1:] - a[1:] * b[0], float(b[0])


def _block_function(b: tuple, a: tuple, channels: int):
    """The recursion over :data:`_BLOCK` samples of ``channels`` channels, compiled.

    ``(z, x) ↦ (states, y)``: from the state ``z`` (p·k), the inputs ``x``
    (k, B) give the outputs (k, B) and the state after every sample (p·k, B);
    one sample is ``y = b₀ x + z₀``, ``z_i ← b_{i+1} x + z_{i+1} − a_{i+1} y``.
    """
    from repetita.models.compiled import cache_dir

    settings = tuple(os.environ.get(v) for v in ("REPETITA_COMPILE", "CC"))
    return _compiled_block(b, a, int(channels), settings, str(cache_dir()))


@functools.lru_cache(maxsize=8)
def _compiled_block(b: tuple, a: tuple, channels: int, *_settings):
    """:func:`_block_function` kept per filter and settings (``_settings`` only key it)."""
    import casadi as cs

    from repetita.models.compiled import compiled_function

    p = len(a) - 1
    z = cs.SX.sym("z", p * channels)
    x = cs.SX.sym("x", channels)
    outputs, states = [], []
    for c in range(channels):
        zc = z[c * p : (c + 1) * p]
        y = b[0] * x[c] + zc[0]
        outputs.append(y)
        for i in range(p):
            following = zc[i + 1] if i + 1 < p else 0.0
            states.append(b[i + 1] * x[c] + following - a[i + 1] * y)
    step = cs.Function("lowpass_step", [z, x], [cs.vertcat(*states), cs.vertcat(*outputs)])
    block = step.mapaccum(f"lowpass{p}_{channels}", _BLOCK)
    fast = compiled_function(block)
    return block if fast is None else fast
