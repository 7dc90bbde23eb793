"""The model law's lifted map and update against dense, step-by-step computations."""

import numpy as np
import pytest

from repetita.plants.protocol import Trial
from repetita.rc.lifted import _hat_basis, lifted_cycle
from repetita.rc.model_law import ModelRC, ModelRCSettings

DT = 0.002


@pytest.fixture(scope="module")
def lifted(seed_cycle):
    return lifted_cycle(seed_cycle, DT)


def test_hat_basis_is_the_normalised_periodic_hats():
    """Against hats built column by column from min(|k − c|, N − |k − c|), rows summing to one."""
    for n_samples, spacing in ((1600, 10), (1601, 7), (50, 3)):
        basis = _hat_basis(n_samples, spacing)
        k = np.arange(n_samples)
        cols = []
        for c in range(0, n_samples, spacing):
            d = np.abs(k - c)
            cols.append(np.maximum(1.0 - np.minimum(d, n_samples - d) / spacing, 0.0))
        ref = np.column_stack(cols)
        ref /= ref.sum(axis=1, keepdims=True)
        # Exact up to the last bit of the division.
        np.testing.assert_allclose(basis, ref, rtol=0, atol=1e-15)
        np.testing.assert_allclose(basis.sum(axis=1), 1.0, rtol=0, atol=1e-15)
        if n_samples % spacing == 0:
            assert np.all(np.count_nonzero(basis, axis=1) <= 2)


def test_lifted_map_matches_a_step_by_step_simulation(lifted):
    """G w and O x0 against the recursion x_{k+1} = Φ_k x_k + Γ_k u_k run for one input."""
    rng = np.random.default_rng(3)
    N, n, n_w = lifted.G.shape
    m = lifted.Gamma.shape[2]
    w = rng.standard_normal(n_w)
    x0 = rng.standard_normal(lifted.Phi.shape[1])
    u = lifted.basis @ w.reshape(-1, m)  # (N, m): input i on knot j is w[j m + i]
    x = x0.copy()
    y = np.empty((N, n))
    for k in range(N):
        y[k] = x[:n]
        x = lifted.Phi[k] @ x + lifted.Gamma[k] @ u[k]
    lifted_y = lifted.G @ w + lifted.O @ x0
    # The same products summed in another order; ‖Φ_k‖ ≤ ~1 over one cycle, so
    # round-off stays a few hundred ulps of the largest response.
    np.testing.assert_allclose(lifted_y, y, rtol=0, atol=1e-12 * np.abs(y).max())
    np.testing.assert_allclose(
        lifted.monodromy @ x0 + lifted.Gamma_N @ w, x, rtol=0, atol=1e-12 * np.abs(x).max()
    )


def _dense_step(lifted, settings, dq, step_next):
    """The update δw of ModelRC with its gain formed explicitly, by LU (np.linalg.solve)."""
    valid = lifted.G.shape[0] - settings.delay
    n = lifted.G.shape[1]
    G = lifted.G[:valid].reshape(valid * n, -1)
    O = lifted.O[:valid].reshape(valid * n, -1)
    S = np.linalg.inv(np.eye(len(lifted.monodromy)) - lifted.monodromy)
    Gs, Os = G + O @ S @ lifted.Gamma_N, O @ S
    H = Gs.T @ Gs
    lam = settings.regularisation * np.mean(np.diag(H))
    K = np.linalg.solve(H + lam * np.eye(len(H)), Gs.T)
    return -settings.gain * (K @ dq + K @ Os @ step_next), G, O


def test_model_update_matches_the_dense_norm_optimal_gain(seed_cycle, lifted):
    """Two updates of ModelRC (first cycle, then a later one) against the dense gain."""
    settings = ModelRCSettings(delay=1, identify_after=())
    learner = ModelRC(seed_cycle, DT, settings, lifted=lifted)
    N, n, _ = lifted.G.shape
    m = lifted.Gamma.shape[2]
    t = np.arange(N) * DT
    q_ref = lifted.x_ref[:N, :n]
    rng = np.random.default_rng(7)
    ff = rng.standard_normal((N, m))
    # A smooth periodic deviation of a few mrad, as after the first cycles.
    wave = 1e-3 * np.column_stack([np.sin(2 * np.pi * t / t[-1]), np.cos(4 * np.pi * t / t[-1])])

    def trial(index, dev, feedforward):
        q = np.roll(q_ref + dev, settings.delay, axis=0)  # the sensor delay the learner undoes
        return Trial(index, t, feedforward, np.zeros_like(feedforward), q, q_ref, None, {})

    first = learner.update(trial(0, wave, ff))
    dq1 = wave[: N - settings.delay].reshape(-1)
    # The first cycle's start-state change comes from boundary fits: take the
    # learner's own (its fit is not what is tested here) by undoing the solve.
    dw1 = np.linalg.lstsq(lifted.basis, first - ff, rcond=None)[0].reshape(-1)

    second_dev = 0.5 * wave + 2e-4 * rng.standard_normal(wave.shape)
    second = learner.update(trial(1, second_dev, first))
    dw2 = np.linalg.lstsq(lifted.basis, second - first, rcond=None)[0].reshape(-1)

    dq2 = second_dev[: N - settings.delay].reshape(-1)
    _, G, O = _dense_step(lifted, settings, dq2, np.zeros(len(lifted.monodromy)))
    step_now = np.linalg.pinv(O) @ (dq2 - dq1 - G @ dw1)
    step_next = lifted.monodromy @ step_now + lifted.Gamma_N @ dw1
    dense, _, _ = _dense_step(lifted, settings, dq2, step_next)
    # H + λI has a condition number of 1.5e5 here (bound: 1 + n_w/regularisation
    # = 1.6e5): an inverse through Cholesky and an LU solve may differ by
    # cond · eps ≈ 3e-11 of the result; measured 1.6e-11. 1e-10 keeps a margin.
    err = np.abs(dw2 - dense).max() / np.abs(dense).max()
    assert err < 1e-10, err
    assert np.abs(dense).max() > 0
