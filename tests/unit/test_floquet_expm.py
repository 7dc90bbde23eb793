"""The batched exponential against scipy's expm."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from repetita.floquet import expm_batch


def test_expm_batch_matches_scipy_small_and_large_norms():
    rng = np.random.default_rng(0)
    for scale in (1e-3, 0.05, 0.4, 3.0, 40.0):
        omega = rng.normal(size=(50, 4, 4)) * scale
        ref = np.stack([expm(o) for o in omega])
        # Both are accurate to a few ulps of ‖e^Ω‖ (times the squaring count for
        # the large norms, where squaring amplifies round-off).
        np.testing.assert_allclose(
            expm_batch(omega), ref, rtol=1e-11, atol=1e-13 * np.abs(ref).max()
        )


def test_expm_batch_of_nilpotent_and_rotation():
    N = np.array([[0.0, 1.0], [0.0, 0.0]])
    np.testing.assert_allclose(expm_batch(N[None] * 0.3)[0], [[1, 0.3], [0, 1]], atol=1e-16)
    th = 0.37
    R = expm_batch(np.array([[[0.0, -th], [th, 0.0]]]))[0]
    np.testing.assert_allclose(R, [[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]], atol=1e-16)
