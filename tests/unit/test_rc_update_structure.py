"""The model law's structured gains (causal bands of G, triangular inverse) against dense forms."""

import numpy as np
import pytest

from repetita.rc.lifted import _causal_bands, _lower_inverse, lifted_cycle
from repetita.rc.model_law import ModelRC, ModelRCSettings

DT = 0.002


@pytest.fixture(scope="module")
def lifted(seed_cycle):
    return lifted_cycle(seed_cycle, DT)


def test_lower_inverse_against_numpy():
    """By halves against ``np.linalg.inv``, on odd sizes that split unevenly."""
    rng = np.random.default_rng(5)
    for n, leaf in ((1, 4), (37, 4), (200, 16), (320, 64)):
        L = np.tril(rng.standard_normal((n, n))) + n * np.eye(n)
        inv = _lower_inverse(L, leaf)
        assert np.all(np.triu(inv, 1) == 0.0)
        # L is diagonally dominant (condition number below 3): a few ulps of
        # round-off per entry, from the different order of the sums.
        np.testing.assert_allclose(inv, np.linalg.inv(L), rtol=0, atol=1e-14)
        np.testing.assert_allclose(inv @ L, np.eye(n), rtol=0, atol=1e-13)


def test_g_is_zero_outside_its_causal_bands(lifted):
    """Every entry right of a band's columns is exactly zero: no sample moves before its knot."""
    N, n, n_w = lifted.G.shape
    m = n_w // lifted.basis.shape[1]
    for valid in (N, N - 3):
        G = lifted.G[:valid].reshape(valid * n, n_w)
        bands = _causal_bands(lifted.basis, n, valid, m)
        assert bands[0][0] == 0 and bands[-1][1] == valid * n
        assert all(a[1] == b[0] for a, b in zip(bands[:-1], bands[1:]))
        for r0, r1, c in bands:
            assert np.all(G[r0:r1, c:] == 0.0)
        # The bands do skip work: about half of G is the zero upper part.
        read = sum((r1 - r0) * c for r0, r1, c in bands)
        assert read < 0.6 * G.size


@pytest.mark.parametrize("horizon", ["next", "periodic", "both"])
def test_gains_and_update_against_the_stacked_matrix(seed_cycle, lifted, horizon):
    """The banded gains and Gsᵀ δq against the stacked Gs of each horizon, formed densely."""
    s = ModelRCSettings(horizon=horizon)
    rc = ModelRC(seed_cycle, DT, s, lifted=lifted)
    N, n, n_w = lifted.G.shape
    valid = N - s.delay
    G = lifted.G[:valid].reshape(valid * n, n_w)
    O = lifted.O[:valid].reshape(valid * n, -1)
    S = np.linalg.inv(np.eye(len(lifted.monodromy)) - lifted.monodromy)
    G_per, O_per = G + O @ S @ lifted.Gamma_N, O @ S
    Gs, Os = {
        "next": (G, O),
        "periodic": (G_per, O_per),
        "both": (np.vstack([G, G_per]), np.vstack([O, O_per])),
    }[horizon]
    H = Gs.T @ Gs
    lam = s.regularisation * float(np.mean(np.diag(H)))
    normal_inv = np.linalg.inv(H + lam * np.eye(n_w))
    # λ bounds the condition number of H + λI by 1 + n_w / regularisation
    # (1.6e5): the two inverses may differ by that many ulps, relative.
    scale = np.abs(normal_inv).max()
    np.testing.assert_allclose(rc._normal_inv, normal_inv, rtol=0, atol=1e-10 * scale)
    # Products of well-scaled factors: sums in another order, a few ulps.
    np.testing.assert_allclose(rc._GsO, Gs.T @ Os, rtol=0, atol=1e-13 * np.abs(Gs.T @ Os).max())
    O_pinv_G = np.linalg.pinv(O) @ G
    np.testing.assert_allclose(rc._O_pinv_G, O_pinv_G, rtol=0, atol=1e-13 * np.abs(O_pinv_G).max())
    dq = np.random.default_rng(7).standard_normal(valid * n)
    ref = Gs.T @ np.tile(dq, 2 if horizon == "both" else 1)
    rhs = rc._stacked_transpose(dq)
    np.testing.assert_allclose(rhs, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
