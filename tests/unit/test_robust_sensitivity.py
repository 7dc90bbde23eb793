"""ρ(δ) and its gradient from the monodromy's eigenvectors, against Floquet and differences."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.floquet import PeriodicSystem, floquet
from repetita.robust import SEED_UNCERTAINTY, UncertainSystem
from repetita.robust.sensitivity import BoxMonodromy


def _mathieu_two():
    # ẍ + 0.2 ẋ + (1 + 0.4 cos t + δ₁) x = 0 with a second uncertain entry δ₂ on
    # the damping: two parameters, time-varying A, complex multipliers.
    def A(t):
        t = np.atleast_1d(t)
        out = np.zeros((len(t), 2, 2))
        out[:, 0, 1] = 1.0
        out[:, 1, 0] = -(1.0 + 0.4 * np.cos(t))
        out[:, 1, 1] = -0.2
        return out

    D = np.array([[[0.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [0.0, -1.0]]])

    def delta_fn(t):
        return np.broadcast_to(D[:, None], (2, len(np.atleast_1d(t)), 2, 2)).copy()

    return UncertainSystem(PeriodicSystem(2 * np.pi, A, 2), delta_fn, np.ones(2), ("k", "c"))


@pytest.fixture(scope="module")
def scara_usys(seed_cycle):
    return UncertainSystem.from_cycle(seed_cycle, SEED_UNCERTAINTY)


def _central(bm, delta, h):
    g = []
    for j in range(len(delta)):
        e = np.zeros(len(delta))
        e[j] = h
        g.append((bm.rho(delta + e) - bm.rho(delta - e)) / (2 * h))
    return np.array(g)


@pytest.mark.parametrize("delta", [[0.3, 0.05], [-0.4, -0.1]])
def test_mathieu_gradient_matches_finite_differences(delta):
    usys = _mathieu_two()
    bm = BoxMonodromy(usys)
    delta = np.array(delta)
    r, g = bm.rho_grad(delta)
    # The same monodromy as the Floquet analysis: the same steps, round-off apart.
    assert r == pytest.approx(floquet(usys.perturbed(delta)).spectral_radius, rel=1e-12)
    # Central differences with h = 1e-5 are accurate to ~h² ρ''' ≈ 1e-10 plus
    # round-off 1e-16/h ≈ 1e-11; 1e-7 relative leaves room for both.
    np.testing.assert_allclose(g, _central(bm, delta, 1e-5), rtol=1e-7, atol=1e-9)


def test_scara_gradient_matches_finite_differences(scara_usys):
    bm = BoxMonodromy(scara_usys)
    delta = np.array([-0.02, -0.05])  # inside the seed box, ρ ≈ 0.82
    r, g = bm.rho_grad(delta)
    # The same grid as the box's monodromy (the default first grid, period / 500): the
    # two then agree to round-off, while floquet's own default would refine it further.
    same_grid = floquet(scara_usys.perturbed(delta), max_step=scara_usys.period / 500)
    assert r == pytest.approx(same_grid.spectral_radius, rel=1e-12)
    # Negative joint-2 stiffness is the dangerous direction (seed 000 §5.2): ρ falls as δ₂ grows.
    assert g[1] < 0
    # h = 1e-6 Nm/rad against ρ'' of order 10: truncation ~1e-11, round-off ~1e-10.
    np.testing.assert_allclose(g, _central(bm, delta, 1e-6), rtol=1e-6, atol=1e-8)
