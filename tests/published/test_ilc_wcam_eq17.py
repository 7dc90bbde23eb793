"""Seed 002, eqs. 16–17 and Fig. 2: the WCAM weights solved from the conditions."""

import numpy as np

from repetita.ilc.filters import WCAMCondition, solve_wcam, wcam_cam, wcam_eq16, wcam_order1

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


def test_eq17_filter_is_eq27_filter_squared():
    # Eq. 27's W(1) is cos²(ωTc/2) and eq. 17's W(2) is cos⁴(ωTc/2) (expand cos⁴ by
    # the double-angle formula: 3/8 + cos(x)/2 + cos(2x)/8 = 1.875/5 + 2·1.25/5 cos x
    # + 2·0.3125/5 cos 2x). This is why the outer filter of eq. 19 matters: eq. 17 as
    # the outer filter with β̂ = W(1) would put W(1)³ on the memory. Exact up to
    # rounding.
    w = np.linspace(0, 2 * np.pi / DT, 501)
    assert np.allclose(wcam_eq16().response(w, DT), np.cos(w * DT / 2) ** 4, atol=1e-14)
    assert np.allclose(wcam_order1().response(w, DT) ** 2, np.cos(w * DT / 2) ** 4, atol=1e-14)
