"""The lifted cycle map by chunks of samples against the plain sample-by-sample recursion."""

import numpy as np
import pytest

from repetita.rc.lifted import _basis_support, _hat_basis, _hat_support, lifted_cycle
from repetita.rc.lifted_chunks import chunked_lift


def _plain_lift(Phi, Gamma, basis, n):
    """``[G | O]`` (N, n, n_w + nx) and ``[Γ_N | Φ_N]`` by Z_{k+1} = Φ_k Z_k + [Γ_k U_k | 0]."""
    n_samples, nx, _ = Phi.shape
    m = Gamma.shape[2]
    n_w = basis.shape[1] * m
    Z = np.zeros((nx, n_w + nx))
    Z[:, n_w:] = np.eye(nx)
    rows = np.empty((n_samples, n, n_w + nx))
    for k in range(n_samples):
        rows[k] = Z[:n]
        U = np.zeros((m, n_w))
        for i in range(m):
            U[i, i::m] = basis[k]  # input i on knot j is column j m + i
        Z = Phi[k] @ Z
        Z[:, :n_w] += Gamma[k] @ U
    return rows, Z


def _random_steps(rng, n_samples, nx, m):
    # Steps near the identity, as a sampled stable arm's: products over a
    # cycle stay of order one, so round-off is relative to entries of order one.
    Phi = np.eye(nx) + 0.02 * rng.standard_normal((n_samples, nx, nx))
    Phi *= 0.999
    Gamma = 0.01 * rng.standard_normal((n_samples, nx, m))
    return Phi, Gamma


@pytest.mark.parametrize(
    "n_samples, spacing, chunk",
    [(200, 10, 64), (203, 7, 16), (97, 5, 1), (60, 4, 200), (45, 30, 8)],
)
def test_chunked_lift_matches_the_plain_recursion(n_samples, spacing, chunk):
    """Dense map, end state, Gram matrix and transposed products, uneven chunks and hats.

    Cases: whole and partial last chunks, a chunk of one sample, one chunk
    longer than the cycle, and hats that wrap around the end (and a circle
    shorter than two spacings, where every hat has weight almost everywhere).
    """
    rng = np.random.default_rng(n_samples + chunk)
    nx, m, n = 4, 2, 2
    Phi, Gamma = _random_steps(rng, n_samples, nx, m)
    basis = _hat_basis(n_samples, spacing)
    ref, ref_end = _plain_lift(Phi, Gamma, basis, n)
    lift, end = chunked_lift(Phi, Gamma, basis, n, chunk, support=_hat_support(n_samples, spacing))
    # The same sums of products of order-one factors in another order: a few
    # hundred ulps at most over a cycle of 200 steps.
    tol = 1e-13
    np.testing.assert_allclose(lift.dense(), ref, rtol=0, atol=tol * np.abs(ref).max())
    np.testing.assert_allclose(end, ref_end, rtol=0, atol=tol * np.abs(ref_end).max())
    flat = ref.reshape(n_samples * n, -1)
    gram = flat.T @ flat
    np.testing.assert_allclose(lift.gram(), gram, rtol=0, atol=tol * np.abs(gram).max())
    y = rng.standard_normal(n_samples * n - 3)  # rows past the end count as zero
    ref_y = flat[: len(y)].T @ y
    np.testing.assert_allclose(lift.rmatmul(y), ref_y, rtol=0, atol=tol * np.abs(ref_y).max())
    Y = rng.standard_normal((n_samples * n, 3))
    ref_Y = flat.T @ Y
    np.testing.assert_allclose(lift.rmatmul(Y), ref_Y, rtol=0, atol=tol * np.abs(ref_Y).max())
    # Keeping the first samples only is the dense map with the other rows zero.
    kept = n_samples - 2
    part = flat.copy()
    part[kept * n :] = 0.0
    np.testing.assert_allclose(
        lift.first_rows(kept).gram(), part.T @ part, rtol=0, atol=tol * np.abs(gram).max()
    )


@pytest.mark.parametrize("n_samples, spacing", [(1600, 10), (1601, 7), (50, 3), (45, 30)])
def test_hat_support_is_the_nonzero_pattern(n_samples, spacing):
    """The hats' support in the order of np.nonzero, or None where the hats are dense."""
    support = _hat_support(n_samples, spacing)
    basis = _hat_basis(n_samples, spacing)
    if n_samples < 2 * spacing:
        assert support is None
        return
    rows, knots = np.nonzero(basis)
    np.testing.assert_array_equal(support[0], rows)
    np.testing.assert_array_equal(support[1], knots)


def test_basis_support_is_np_nonzero_also_for_other_bases():
    """The hats' own pattern where it is the basis's, np.nonzero where it is not."""
    basis = _hat_basis(1600, 10)
    other = basis.copy()
    other[5, 100] = 0.1  # a weight outside every hat
    for b, spacing in ((basis, 10), (other, 10), (basis, 9)):
        rows, knots = _basis_support(b, spacing)
        ref_rows, ref_knots = np.nonzero(b)
        np.testing.assert_array_equal(rows, ref_rows)
        np.testing.assert_array_equal(knots, ref_knots)


def test_lifted_cycle_matches_the_plain_recursion(seed_cycle):
    """The seed cycle's G, O, monodromy and Γ_N against the recursion on its own steps."""
    lifted = lifted_cycle(seed_cycle, 0.002)
    n = lifted.O.shape[1]
    ref, ref_end = _plain_lift(lifted.Phi, lifted.Gamma, lifted.basis, n)
    n_w = lifted.G.shape[2]
    # ‖Φ_k‖ ≤ ~1 over one cycle of 1600 steps (test_rc_model_update.py): a few
    # hundred ulps of the largest response.
    for got, want in (
        (lifted.G, ref[:, :, :n_w]),
        (lifted.O, ref[:, :, n_w:]),
        (lifted.Gamma_N, ref_end[:, :n_w]),
        (lifted.monodromy, ref_end[:, n_w:]),
    ):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
