"""The seed-000 learning law, eqs. 13–18, and α of §3.4 on hand-made trials."""

import numpy as np
import pytest

from repetita.plants.protocol import Trial
from repetita.rc.seed_law import SeedRC, SeedRCGains

DT = 0.002
N = 1600


def _trial(index, error, ff):
    t = np.arange(N) * DT
    y_ref = np.zeros((N, 4))
    return Trial(index, t, ff, np.zeros_like(ff), y_ref - error, y_ref)


def test_rc_alpha_falls_linearly_to_zero_at_300_s():
    law = SeedRC(DT)
    a0 = law.alpha(0, N)
    assert a0[0] == 1.0
    # Cycle 47 starts at 47 · 3.2 s = 150.4 s: α = 1 − 150.4/300.
    assert law.alpha(47, N)[0] == pytest.approx(1 - 150.4 / 300, rel=1e-12)
    assert np.all(law.alpha(94, N) == 0.0)  # 300.8 s and later
    assert np.all(np.diff(np.concatenate([law.alpha(k, N) for k in range(3)])) < 0)


def test_rc_seed_update_for_a_constant_error_is_alpha_p_e():
    # A constant error passes the unit-sum window unchanged: Δu = α P e (eq. 14).
    law = SeedRC(DT)
    e = np.array([0.01, -0.02, 0.03, 0.04])
    ff = np.ones((N, 2))
    nxt = law.update(_trial(0, np.tile(e, (N, 1)), ff))
    P = np.array([[1.5, 0, 0.3, 0], [0, 0.6, 0, 0.4]])  # Table 2
    alpha = 1 - (N + np.arange(N)) * DT / 300.0
    np.testing.assert_allclose(nxt, ff + alpha[:, None] * (P @ e), rtol=1e-12)


def test_rc_seed_d_term_acts_on_the_change_of_error():
    # Eq. 15: the second update adds σ D (e_c − e_{c−1}); with D22 = 0.4 V/rad only.
    law = SeedRC(DT, SeedRCGains(P=np.zeros((2, 4))))
    ff = np.zeros((N, 2))
    e1 = np.tile([0.0, 0.01, 0.0, 0.0], (N, 1))
    e2 = np.tile([0.0, 0.03, 0.0, 0.0], (N, 1))
    first = law.update(_trial(0, e1, ff))
    np.testing.assert_array_equal(first, ff)  # no earlier cycle: no D term
    second = law.update(_trial(1, e2, ff))
    alpha = 1 - (2 * N + np.arange(N)) * DT / 300.0
    np.testing.assert_allclose(second[:, 1], alpha * 0.4 * 0.02, rtol=1e-12)
    np.testing.assert_allclose(second[:, 0], 0.0, atol=1e-15)
