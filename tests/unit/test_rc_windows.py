"""The parabolic window of seed 000 (eq. 19) and its forward-looking use (eq. 14)."""

import numpy as np
import pytest

from repetita.signals.windows import apply_window, parabolic_window


def test_rc_window_small_case_by_hand():
    # L = 5: −(i−1)(i−5) for i = 1..5 is 0, 3, 4, 3, 0; the sum is 10.
    np.testing.assert_allclose(parabolic_window(5), [0.0, 0.3, 0.4, 0.3, 0.0], rtol=0, atol=1e-15)


def test_rc_window_seed_length_sums_to_one_and_is_symmetric():
    w = parabolic_window(50)
    assert w.shape == (50,)
    assert w[0] == 0.0 and w[-1] == 0.0
    # Exact in exact arithmetic; 1e-14 covers rounding of 50 additions.
    assert abs(w.sum() - 1.0) < 1e-14
    np.testing.assert_allclose(w, w[::-1], atol=1e-16)
    # The largest weight sits at the middle, i = 25 and 26: 600 / Σ −(i−1)(i−50).
    i = np.arange(1, 51)
    assert w.max() == pytest.approx(600 / np.sum(-(i - 1) * (i - 50)), rel=1e-13)


@pytest.mark.parametrize("length", [6, 7, 50])
def test_rc_apply_window_matches_direct_sum(length):
    rng = np.random.default_rng(3)
    e = rng.normal(size=(137, 3))
    # A window with no symmetry, so an off-by-one shift would show.
    w = rng.uniform(size=length)
    direct = np.zeros_like(e)
    for j in range(137):
        for i in range(1, length + 1):
            direct[j] += w[i - 1] * e[(j + i - 1) % 137]
    np.testing.assert_allclose(apply_window(e, w), direct, atol=1e-14)


def test_rc_apply_window_keeps_constants_and_rejects_long_window():
    e = np.full((60, 2), 2.5)
    np.testing.assert_allclose(apply_window(e, parabolic_window(50)), e, rtol=1e-14)
    with pytest.raises(ValueError):
        apply_window(np.zeros((10, 1)), parabolic_window(20))
