"""Unit tests of the ILC learners (seed 002 eq. 19; P, PD and norm-optimal ILC)."""

import numpy as np
import pytest

from repetita.ilc.filters import LeadLag, WCAMFilter, wcam_eq16
from repetita.ilc.laws import DeLucaLearner, NormOptimalLearner, PDLearner, PLearner
from repetita.plants.protocol import Learner, Trial

DT = 0.025


def _trial(ff, fb, y=None, y_ref=None, extras=None):
    N = ff.shape[0]
    t = DT * np.arange(N)
    y = np.zeros_like(ff) if y is None else y
    y_ref = np.zeros_like(ff) if y_ref is None else y_ref
    return Trial(0, t, ff, fb, y, y_ref, extras=extras or {})


@pytest.mark.parametrize("learner", [DeLucaLearner(), PLearner(), PDLearner()])
def test_learners_follow_the_protocol(learner):
    # The Learner protocol: update(trial) gives the next feedforward, (N, m) in the
    # unit of the trial's; a converged trial (no error, no feedback, a constant
    # feedforward) is a fixed point of every law, and a trial with an error is not.
    assert isinstance(learner, Learner)
    N = 41
    v = np.tile([4.0, -1.5], (N, 1))
    zero = np.zeros_like(v)
    converged = _trial(v, zero, extras={"task_error": zero, "task_error_rate": zero})
    np.testing.assert_allclose(learner.update(converged), v, atol=1e-12)
    rng = np.random.default_rng(5)
    e = rng.normal(size=(N, 2))
    off = _trial(v, 200.0 * e, extras={"task_error": e, "task_error_rate": e})
    out = learner.update(off)
    assert out.shape == v.shape and np.all(np.isfinite(out))
    assert np.abs(out - v).max() > 1e-3


def test_deluca_keeps_a_converged_feedforward():
    # u' = 0 and a constant v: β̂, W(n) have unit DC gain and the padding holds the
    # ends, so eq. 19 returns v unchanged (to rounding).
    v = np.tile([4.0, -1.5], (41, 1))
    out = DeLucaLearner().update(_trial(v, np.zeros_like(v)))
    assert np.allclose(out, v, atol=1e-12)


def _tustin_lead_lag(w, k, tau_z, tau_p, lead, dt):
    """Eq. 27's α̂ = e^{sΔ} k (1 + s τ_z)/(1 + s τ_p) discretised by Tustin, at ω (rad/s)."""
    z = np.exp(1j * w * dt)
    s = (2.0 / dt) * (z - 1) / (z + 1)
    return z ** round(lead / dt) * k * (1 + s * tau_z) / (1 + s * tau_p)


def test_deluca_update_is_the_eq19_composition():
    # Eq. 19, v_k = W(1)[α̂ u' + β̂ v_{k-1}], with the seed's numbers typed in from
    # eqs. 27 and 30, not read from the module: k_α = 0.5, τ_z = 0.1 s, τ_p = 0.0083 s,
    # Δ = T_c = 0.025 s, and β̂ = W(1) = 1/2 + cos(ω T_c)/2. On long sinusoids (u' at
    # one frequency, v_{k-1} at another) the interior equals the product of the
    # frequency responses: the update is linear and time invariant.
    N, w1, w2 = 800, 15.0, 40.0
    t = DT * np.arange(N)
    up = np.column_stack([np.cos(w1 * t), 2 * np.cos(w1 * t)])
    v_prev = np.column_stack([np.sin(w2 * t), -np.sin(w2 * t)])
    out = DeLucaLearner().update(_trial(v_prev, up))
    W1 = lambda w: 0.5 + 0.5 * np.cos(w * DT)  # noqa: E731
    r = W1(w1) * _tustin_lead_lag(w1, 0.5, 0.1, 0.0083, 0.025, DT)
    memory = W1(w2) ** 2
    expect = np.abs(r) * np.cos(w1 * t + np.angle(r)) + memory * np.sin(w2 * t)
    sl = slice(100, -10)  # lead-lag start transient and the padded end cut off
    # The start transient decays with the Tustin pole (1 - c_p)/(1 + c_p) = -0.20, c_p =
    # 2 τ_p / T_c: 0.2^100 is far below round-off, which is the 1e-10 allowed.
    np.testing.assert_allclose(out[sl, 0], expect[sl], atol=1e-10)
    expect2 = 2 * np.abs(r) * np.cos(w1 * t + np.angle(r)) - memory * np.sin(w2 * t)
    np.testing.assert_allclose(out[sl, 1], expect2[sl], atol=1e-10)


def test_deluca_update_with_the_eq17_outer_filter():
    # The outer filter as an option: W of eqs. 16-17 outside, β̂ = W(1) inside.
    N, w = 800, 15.0
    t = DT * np.arange(N)
    up = np.column_stack([np.cos(w * t), 2 * np.cos(w * t)])
    out = DeLucaLearner(smoothing=wcam_eq16()).update(_trial(np.zeros_like(up), up))
    r = wcam_eq16().response(w, DT) * LeadLag().response(w, DT)
    expect = np.abs(r) * np.cos(w * t + np.angle(r))
    sl = slice(100, -10)
    np.testing.assert_allclose(out[sl, 0], expect[sl], atol=1e-10)
    np.testing.assert_allclose(out[sl, 1], 2 * expect[sl], atol=1e-10)


def test_deluca_default_filters_are_eq27_w1_for_both():
    # Eq. 19 names the outer filter and β̂ by one symbol W(n); eq. 27 sets β̂ = W(1)
    # = 1/2 + (e^{-sTc} + e^{sTc})/4, i.e. weights (1.5, 0.75) in eq. 13's convention.
    lr = DeLucaLearner()
    assert lr.beta == WCAMFilter((1.5, 0.75))
    assert lr.smoothing == WCAMFilter((1.5, 0.75))


def test_p_and_pd_updates():
    N = 20
    rng = np.random.default_rng(3)
    e = rng.normal(size=(N, 2))
    ed = rng.normal(size=(N, 2))
    v = rng.normal(size=(N, 2))
    tr = _trial(v, np.zeros_like(v), extras={"task_error": e, "task_error_rate": ed})
    out = PLearner(gain=(2.0, 3.0), lead=1).update(tr)
    shifted = np.vstack([e[1:], e[-1:]])
    assert np.allclose(out, v + np.array([2.0, 3.0]) * shifted)
    out = PDLearner(kp=2.0, kd=0.5, lead=0).update(tr)
    assert np.allclose(out, v + 2.0 * e + 0.5 * ed)


def test_error_falls_back_to_world_error():
    v = np.zeros((5, 2))
    y_ref = np.ones((5, 2))
    out = PLearner(gain=1.0, lead=0).update(_trial(v, v, y=np.zeros((5, 2)), y_ref=y_ref))
    assert np.allclose(out, 1.0)


def _lifted_plant(N=15, m=2, seed=0):
    # A causal, strictly proper lifted plant: block lower-triangular Markov parameters.
    rng = np.random.default_rng(seed)
    G = np.zeros((N * m, N * m))
    for k in range(1, N):
        blk = rng.normal(size=(m, m)) * 0.7**k
        for i in range(k, N):
            G[i * m : (i + 1) * m, (i - k) * m : (i - k + 1) * m] = blk
    G += 1e-2 * np.eye(N * m)  # a direct term keeps G invertible
    return G


def test_norm_optimal_step_is_the_least_squares_solution():
    G = _lifted_plant()
    N = G.shape[0] // 2
    rng = np.random.default_rng(5)
    e = rng.normal(size=(N, 2))
    q, r = 2.0, 0.3
    L = NormOptimalLearner(G, weight=q, effort=r)
    dv = L.update(_trial(np.zeros((N, 2)), np.zeros((N, 2)), extras={"task_error": e}))
    # Independent: min ‖√q (e − G Δv)‖² + ‖√r Δv‖² by lstsq on the stacked system.
    A = np.vstack([np.sqrt(q) * G, np.sqrt(r) * np.eye(G.shape[0])])
    b = np.concatenate([np.sqrt(q) * e.ravel(), np.zeros(G.shape[0])])
    ref = np.linalg.lstsq(A, b, rcond=None)[0]
    assert np.allclose(dv.ravel(), ref, rtol=1e-9, atol=1e-12)


def test_norm_optimal_converges_monotonically_on_its_model():
    # Amann et al. (1996): on the exact lifted model the error norm never grows.
    G = _lifted_plant(seed=2)
    N = G.shape[0] // 2
    r_ref = np.random.default_rng(7).normal(size=N * 2)
    L = NormOptimalLearner(G, weight=1.0, effort=1e-3)
    v = np.zeros((N, 2))
    norms = []
    for _ in range(15):
        e = (r_ref - G @ v.ravel()).reshape(N, 2)
        norms.append(np.linalg.norm(e))
        v = L.update(_trial(v, np.zeros_like(v), extras={"task_error": e}))
    assert np.all(np.diff(norms) <= 1e-12)
    # Closed form: with G = U S Vᵀ each left-singular component of e shrinks by
    # r / (q s² + r) per trial.
    U, S, _ = np.linalg.svd(G)
    factor = 1e-3 / (S**2 + 1e-3)
    e15 = U @ (factor**15 * (U.T @ r_ref))
    assert np.isclose(np.linalg.norm(e), np.linalg.norm(U @ (factor**14 * (U.T @ r_ref))))
    assert np.linalg.norm(r_ref - G @ v.ravel()) == pytest.approx(np.linalg.norm(e15), rel=1e-8)


def test_norm_optimal_validates():
    with pytest.raises(ValueError):
        NormOptimalLearner(np.zeros((3, 2)))
    with pytest.raises(ValueError):
        NormOptimalLearner(np.eye(4), effort=0.0)
