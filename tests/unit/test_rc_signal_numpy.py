"""The numpy Butterworth filter, periodic correlation and Savitzky–Golay against scipy."""

import numpy as np
import pytest
from scipy import ndimage, signal

from repetita.signals.lowpass import LowPass, butterworth
from repetita.signals.savgol import savgol_coefficients, savgol_periodic
from repetita.signals.windows import correlate_periodic


@pytest.mark.parametrize("order", [1, 2, 3, 5, 8])
@pytest.mark.parametrize("cutoff", [0.01, 0.2, 0.5, 0.95])
def test_butterworth_matches_scipy_butter(order, cutoff):
    b, a = butterworth(order, cutoff)
    b_ref, a_ref = signal.butter(order, cutoff)
    # Same construction (prototype poles, pre-warping, bilinear map), other
    # products: both are exact to ~10 ulps of the largest coefficient.
    np.testing.assert_allclose(b, b_ref, rtol=1e-10, atol=1e-13 * np.abs(b_ref).max())
    np.testing.assert_allclose(a, a_ref, rtol=1e-10, atol=1e-13 * np.abs(a_ref).max())


def test_butterworth_rejects_bad_settings():
    for order, cutoff in ((0, 0.2), (2, 0.0), (2, 1.0)):
        with pytest.raises(ValueError):
            butterworth(order, cutoff)


@pytest.mark.parametrize("order, cutoff", [(1, 0.3), (2, 0.2), (4, 0.05)])
def test_lowpass_blocks_match_lfilter_with_state(order, cutoff):
    """Blocks of uneven length, chained through the state, against lfilter with zi."""
    b, a = signal.butter(order, cutoff)
    filt = LowPass(b, a)
    rng = np.random.default_rng(order)
    x = rng.standard_normal((3300, 3))
    np.testing.assert_allclose(
        filt.steady_state(x[0]), np.multiply.outer(signal.lfilter_zi(b, a), x[0]), atol=1e-14
    )
    state, ref_state = filt.steady_state(x[0]), np.multiply.outer(signal.lfilter_zi(b, a), x[0])
    out, ref = [], []
    for block in (x[:1600], x[1600:3200], x[3200:3201], x[3201:3290], x[3290:]):
        y, state = filt.run(block, state)
        y_ref, ref_state = signal.lfilter(b, a, block, axis=0, zi=ref_state)
        out.append(y)
        ref.append(y_ref)
    # Both round differently: measured against a long-double recursion, each
    # is within 3e-13 on these filters (‖h‖₁ ≈ 1.3, |x| < 5), so 1e-12.
    np.testing.assert_allclose(np.vstack(out), np.vstack(ref), rtol=0, atol=1e-12)
    np.testing.assert_allclose(state, ref_state, rtol=0, atol=1e-12)
    empty, same = filt.run(np.zeros((0, 3)), state)
    assert empty.shape == (0, 3)
    np.testing.assert_array_equal(same, state)


@pytest.mark.parametrize("first", [0, -3, -6])
def test_correlate_periodic_matches_ndimage(first):
    rng = np.random.default_rng(11)
    x = rng.standard_normal((97, 2))
    w = rng.uniform(size=7)  # no symmetry: a shift by one would show
    # correlate1d's window starts at j − (L // 2 + origin); 7 sums of |x| < 5.
    ref = ndimage.correlate1d(x, w, axis=0, mode="wrap", origin=-(len(w) // 2) - first)
    np.testing.assert_allclose(correlate_periodic(x, w, first), ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(correlate_periodic(x[:, 0], w, first), ref[:, 0], atol=1e-14)


def test_correlate_periodic_beyond_the_window_by_direct_sum():
    """A window that starts after the sample, and one longer than half the cycle."""
    rng = np.random.default_rng(12)
    x = rng.standard_normal(23)
    for w, first in ((rng.uniform(size=5), 4), (rng.uniform(size=15), -20)):
        ref = [sum(w[i] * x[(j + first + i) % 23] for i in range(len(w))) for j in range(23)]
        np.testing.assert_allclose(correlate_periodic(x, w, first), ref, rtol=0, atol=1e-14)


@pytest.mark.parametrize("deriv", [0, 1, 2, 3])
def test_savgol_periodic_matches_scipy_savgol_filter(deriv):
    rng = np.random.default_rng(5)
    t = np.arange(1600) * 0.002
    x = np.column_stack([np.sin(2 * np.pi * t / 3.2), np.cos(4 * np.pi * t / 3.2)])
    x += 1e-4 * rng.standard_normal(x.shape)
    ref = signal.savgol_filter(x, 41, 3, deriv=deriv, delta=0.002, axis=0, mode="wrap")
    got = savgol_periodic(x, 41, 3, deriv=deriv, delta=0.002)
    # Two least-squares solutions of the same 41 × 4 Vandermonde system (pinv
    # here, lstsq on a scaled system in scipy) summed over 41 samples: the
    # rounding scale is Σ|w| max|x|, which grows as delta^-deriv (5e5 for the
    # third derivative); measured differences are below 1e-14 of it.
    scale = np.abs(savgol_coefficients(41, 3, deriv, 0.002)).sum() * np.abs(x).max()
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * scale)


def test_savgol_coefficients_are_exact_on_cubics():
    """Cubic fits reproduce a cubic and its derivatives at the middle sample exactly."""
    t = np.arange(-4, 5) * 0.5
    y = 1.0 - 2.0 * t + 0.5 * t**2 + 0.25 * t**3
    for deriv, exact in enumerate((1.0, -2.0, 1.0, 1.5)):
        weights = savgol_coefficients(9, 3, deriv, delta=0.5)
        assert weights @ y == pytest.approx(exact, rel=1e-12, abs=1e-12)
    with pytest.raises(ValueError):
        savgol_coefficients(8, 3)
