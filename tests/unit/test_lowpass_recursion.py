"""The low-pass filter's compiled recursion is lfilter's, block by block."""

import numpy as np
import pytest
from scipy import signal

from repetita.signals.lowpass import _BLOCK, LowPass, butterworth


@pytest.mark.parametrize("order, cutoff", [(1, 0.3), (2, 0.2), (4, 0.05)])
def test_run_is_lfilter_to_the_bit_and_keeps_the_callers_state(order, cutoff):
    """The transposed direct form II of lfilter, sample by sample: the same sums.

    Lengths below, at and across the compiled block, each from the state the
    last one left; the state passed in is not written to.
    """
    b, a = butterworth(order, cutoff)
    filt = LowPass(b, a)
    rng = np.random.default_rng(order)
    x = rng.standard_normal((3 * _BLOCK + 7, 2))
    state = filt.steady_state(x[0])
    ref_state = state.copy()
    start = 0
    for length in (1, _BLOCK, _BLOCK + 1, _BLOCK + 5):
        block = x[start : start + length]
        before = state.copy()
        y, new_state = filt.run(block, state)
        np.testing.assert_array_equal(state, before)
        y_ref, ref_state = signal.lfilter(b, a, block, axis=0, zi=ref_state)
        np.testing.assert_array_equal(y, y_ref)
        np.testing.assert_array_equal(new_state, ref_state)
        state = new_state
        start += length
