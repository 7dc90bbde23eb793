"""Unit tests of the learning filters of seed 002 (WCAM eqs. 13–17, lead-lag eq. 27)."""

import numpy as np
import pytest
from scipy import signal

from repetita.ilc.filters import (
    LeadLag,
    WCAMCondition,
    WCAMFilter,
    solve_wcam,
    wcam_cam,
    wcam_eq16,
    wcam_order1,
)

DT = 0.025


def test_order1_is_the_closed_form_of_eq27():
    # Eq. 27: W(1)(jω) = 1/2 + (e^{-jωT} + e^{jωT})/4 = 1/2 + cos(ωT)/2, analytic.
    w = np.linspace(0, np.pi / DT, 50)
    assert np.allclose(wcam_order1().response(w, DT), 0.5 + 0.5 * np.cos(w * DT), atol=1e-14)


def test_fig2_zero_filter_meets_its_conditions():
    # Fig. 2, continuous line: W(0) = 1 and zeros at ω_c/3 and ω_c/2 (eq. 15).
    f = solve_wcam(2, [WCAMCondition(0, 1), WCAMCondition(1 / 3), WCAMCondition(0.5)])
    wc = 2 * np.pi / DT
    assert np.allclose(f.response([0, wc / 3, wc / 2], DT), [1, 0, 0], atol=1e-12)


def test_unweighted_cam_is_the_mean():
    # The CAM of order n averages 2n+1 samples with equal weight (eq. 13 with a_i = 1).
    assert np.allclose(wcam_cam(3).taps, np.full(7, 1 / 7))


@pytest.mark.parametrize("filt", [wcam_order1(), wcam_eq16(), wcam_cam(2)])
def test_time_domain_filter_has_the_eq14_response(filt):
    # Filtering a sampled cosine must scale it by the real W(jω) of eq. 14 away from
    # the record ends (zero phase); the ends use padding, so they are cut off.
    # Only rounding error remains: 1e-12.
    k = np.arange(400)
    for w in (3.0, 40.0, 100.0):
        x = np.cos(w * DT * k)
        y = filt.apply(x)
        inner = slice(10, -10)
        assert np.allclose(y[inner], filt.response(w, DT) * x[inner], atol=1e-12)


def test_padding_keeps_constants():
    x = np.full((9, 2), 3.5)
    assert np.allclose(wcam_eq16().apply(x), x, atol=1e-14)


def test_first_derivative_at_nyquist_does_not_determine_weights():
    # d/dω of every cosine term vanishes at ω_c/2, so such a condition is singular.
    with pytest.raises(ValueError, match="singular"):
        solve_wcam(1, [WCAMCondition(0, 1), WCAMCondition(0.5, 0.0, derivative=1)])


def test_wrong_number_of_conditions():
    with pytest.raises(ValueError):
        solve_wcam(2, [WCAMCondition(0, 1)])
    with pytest.raises(ValueError):
        WCAMFilter((1.0, float("nan")))


def test_lead_lag_discrete_matches_continuous_at_low_frequency():
    # Tustin warps frequency by O((ωT)²): below 5 rad/s (ωT ≤ 0.125) the rational
    # part agrees with the analytic k(1+sτz)/(1+sτp) to 1 %; the shift of one
    # sample equals e^{jωΔ} exactly because Δ = T_c.
    a = LeadLag()
    w = np.linspace(0.1, 5.0, 30)
    assert np.allclose(a.response(w, DT), a.response(w), rtol=1e-2)
    assert a.shift(DT) == 1


def test_lead_lag_tustin_matches_scipy():
    # Independent discretisation: scipy's bilinear cont2discrete of the same k(1+sτz)/(1+sτp),
    # and scipy's lfilter for the recursion (started at rest at the first sample).
    a = LeadLag()
    b_ref, a_ref, _ = signal.cont2discrete(
        ([a.gain * a.tau_z, a.gain], [a.tau_p, 1.0]), DT, "bilinear"
    )
    b_, a_ = a.discrete(DT)
    assert np.allclose(b_, np.ravel(b_ref), rtol=1e-12) and np.allclose(
        a_, np.ravel(a_ref), rtol=1e-12
    )
    x = np.random.default_rng(4).normal(size=(50, 2))
    zi = signal.lfilter_zi(b_, a_)
    y = signal.lfilter(b_, a_, x, axis=0, zi=np.multiply.outer(zi, x[0]))[0]
    assert np.allclose(a.apply(x, DT), np.vstack([y[1:], y[-1:]]), atol=1e-12)


def test_lead_lag_apply_matches_its_response():
    # Steady state of the filtered sinusoid = discrete response × input (the shift is
    # a pure advance). Independent check: scipy.signal.freqz of the same (b, a).
    a = LeadLag()
    b_, a_ = a.discrete(DT)
    w = 20.0
    _, h = signal.freqz(b_, a_, worN=[w * DT])
    assert np.isclose(h[0] * np.exp(1j * w * DT), a.response(w, DT), rtol=1e-12)
    k = np.arange(600)
    x = np.cos(w * DT * k)
    y = a.apply(x, DT)
    r = a.response(w, DT)
    expect = np.abs(r) * np.cos(w * DT * k + np.angle(r))
    # The pole at z = -0.2 forgets the start within a few samples; keep the middle.
    assert np.allclose(y[100:-5], expect[100:-5], atol=1e-10)


def test_lead_lag_rejects_bad_parameters():
    with pytest.raises(ValueError):
        LeadLag(tau_p=0.0)
    with pytest.raises(ValueError):
        LeadLag(lead=-1.0)


def test_lead_lag_zoh_is_step_invariant():
    # The ZOH equivalent reproduces the continuous step response at the samples
    # exactly: k[1 + (τz/τp − 1) e^{−t/τp}] (analytic). Rounding-level tolerance.
    a = LeadLag(discretisation="zoh")
    b_, a_ = a.discrete(DT)
    k = np.arange(12)
    y = signal.lfilter(b_, a_, np.ones(k.size))
    expect = a.gain * (1 + (a.tau_z / a.tau_p - 1) * np.exp(-k * DT / a.tau_p))
    assert np.allclose(y, expect, atol=1e-12)


def test_lead_lag_backward_difference_coefficients():
    # s = (1 − z⁻¹)/T in k(1 + sτz)/(1 + sτp), solved by hand; all methods keep the
    # DC gain k.
    a = LeadLag(discretisation="backward_diff")
    cz, cp = a.tau_z / DT, a.tau_p / DT
    b_, a_ = a.discrete(DT)
    assert np.allclose(b_, a.gain * np.array([1 + cz, -cz]) / (1 + cp), rtol=1e-12)
    assert np.allclose(a_, [1.0, -cp / (1 + cp)], rtol=1e-12)
    for m in ("bilinear", "zoh", "foh", "backward_diff"):
        assert np.isclose(LeadLag(discretisation=m).response(1e-9, DT), a.gain, rtol=1e-6)
    with pytest.raises(ValueError, match="discretisation"):
        LeadLag(discretisation="euler")


def test_flat_wcam_response_is_the_analytic_polynomial():
    from repetita.ilc.filters import wcam_flat, wcam_order1

    dt = 0.025
    om = np.linspace(0.0, np.pi / dt, 201)
    c = np.cos(om * dt)
    # n = 2: W = (3 − cos ωT)(1 + cos ωT)/4, written out by hand; 1e-14 is round-off.
    np.testing.assert_allclose(wcam_flat(2).response(om, dt), (3 - c) * (1 + c) / 4, atol=1e-14)
    np.testing.assert_allclose(wcam_flat(2).weights, (3.125, 1.25, -0.3125), rtol=1e-14)
    # n = 1 is eq. 27's W(1).
    np.testing.assert_allclose(wcam_flat(1).weights, wcam_order1().weights, rtol=1e-14)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_flat_wcam_forgets_to_order_2n(n):
    from repetita.ilc.filters import wcam_flat

    dt = 0.025
    f = wcam_flat(n)
    om = np.array([2.0, 1.0])
    forget = 1 - f.response(om, dt)
    # 1 − W = O(ω^{2n}): halving ω divides it by 2^{2n}; the next term changes
    # the ratio by O((ωT)²) ≈ 0.3 % at 2 rad/s, so 2 % is ample.
    assert forget[0] / forget[1] == pytest.approx(2 ** (2 * n), rel=0.02)
    full = np.linspace(0, np.pi / dt, 400)
    resp = f.response(full, dt)
    assert np.all(np.diff(resp) <= 1e-12) and resp.min() >= -1e-12


def test_flat_wcam_rejects_order_zero():
    from repetita.ilc.filters import wcam_flat

    with pytest.raises(ValueError, match="order n >= 1"):
        wcam_flat(0)


def test_trial_factors_against_a_hand_computed_2x2_loop():
    from repetita.ilc.filters import trial_factors

    # One frequency, W = [[a, b], [c, d]] with coupling; the 2×2 eigenvalues of
    # F(βI − diag(α)W) come from the trace and determinant, written out here.
    a, b, c, d = 0.8 - 0.3j, 0.2j, -0.1, 0.6 + 0.1j
    alpha = np.array([[0.9 + 0.2j, 1.1 - 0.1j]])
    beta, F = np.array([0.97]), np.array([0.94])
    W = np.array([[[a, b], [c, d]]])
    con, filt, spec = trial_factors(alpha, beta, F, W)
    np.testing.assert_allclose(con[0], [beta[0] - alpha[0, 0] * a, beta[0] - alpha[0, 1] * d])
    np.testing.assert_allclose(filt, F[0] * con)
    M = F[0] * np.array(
        [
            [beta[0] - alpha[0, 0] * a, -alpha[0, 0] * b],
            [-alpha[0, 1] * c, beta[0] - alpha[0, 1] * d],
        ]
    )
    tr, det = M[0, 0] + M[1, 1], M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    disc = np.sqrt(tr * tr - 4 * det)
    expected = max(abs((tr + disc) / 2), abs((tr - disc) / 2))
    # Closed-form roots against LAPACK: round-off only.
    assert spec[0] == pytest.approx(expected, rel=1e-12)
    # Several loops along a leading axis give one result per loop.
    _, filt2, spec2 = trial_factors(alpha, beta, F, np.stack([W, W]))
    assert filt2.shape == (2, 1, 2) and spec2.shape == (2, 1)
    np.testing.assert_allclose(spec2[1], spec)
