"""Seed 002, eqs. 16–17 and Fig. 2: the WCAM weights solved from the conditions."""

import numpy as np

from repetita.learning.filters import WCAMCondition, solve_wcam, wcam_cam, wcam_eq16

DT = 0.025


def test_eq17_weights_from_eq16_conditions():
    # Eq. 16: W(0) = 1, W(jω_c/2) = 0, d²W/dω²(ω_c/2) = 0 -> eq. 17.
    f = solve_wcam(
        2,
        [WCAMCondition(0.0, 1.0), WCAMCondition(0.5, 0.0), WCAMCondition(0.5, 0.0, derivative=2)],
    )
    # The seed prints four significant digits, which are exact binary fractions.
    assert np.allclose(f.weights, (1.875, 1.25, 0.3125), atol=1e-12)
    assert f == wcam_eq16()


def test_eq17_filter_never_inverts_sign():
    # "With these coefficients, the transfer function W(2) is always positive" (§3.2);
    # the unweighted CAM of Fig. 2 (dashed) does go negative.
    w = np.linspace(0, 2 * np.pi / DT, 4001)
    assert wcam_eq16().response(w, DT).min() >= -1e-12
    assert wcam_cam(2).response(w, DT).min() < -0.1
