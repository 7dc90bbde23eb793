"""The lifted trial map in state-space form and norm-optimal ILC on it by a Riccati
sweep, against the dense lifted matrix (issue 23: ILC memory linear in the path)."""

import numpy as np
import pytest
from scipy.linalg import cho_factor, cho_solve

from repetita.ilc.laws import NormOptimalLearner
from repetita.ilc.lifted import LiftedTrialMap, RiccatiNormOptimal, lifted_trial_map
from repetita.models import deluca3r
from repetita.paths import straight_line, straight_path
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.plants.protocol import Trial

EPS = np.finfo(float).eps


def _random_map(N, nx, d, seed=0) -> LiftedTrialMap:
    # A stable random time-varying system: spectral norm of A_k below 0.95.
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(N - 1, nx, nx))
    A *= 0.95 / np.linalg.norm(A, ord=2, axis=(1, 2))[:, None, None]
    return LiftedTrialMap(
        A,
        rng.normal(size=(N - 1, nx, d)),
        rng.normal(size=(N - 1, nx, d)),
        rng.normal(size=(N, d, nx)),
    )


def _dense_by_columns(G: LiftedTrialMap) -> np.ndarray:
    """The dense matrix, one unit input at a time through the forward pass."""
    n = G.size
    return np.column_stack([G.apply(np.eye(n)[j]).ravel() for j in range(n)])


@pytest.fixture(scope="module")
def plant():
    return RedundantArmPlant(deluca3r(), straight_path())


@pytest.mark.parametrize("d", [2, 3])
def test_riccati_update_is_the_least_squares_solution(d):
    # Independent: min ‖√q (e − G Δv)‖² + ‖√r Δv‖² by lstsq on the stacked
    # system, G formed column by column. The problem is well conditioned
    # (q = 2, r = 0.3 on O(1) entries), so both agree to a few hundred eps.
    G = _random_map(N=17, nx=4, d=d, seed=d)
    dense = _dense_by_columns(G)
    e = np.random.default_rng(9).normal(size=(17, d))
    q, r = 2.0, 0.3
    dv = RiccatiNormOptimal(G, q, r).solve(e)
    A = np.vstack([np.sqrt(q) * dense, np.sqrt(r) * np.eye(G.size)])
    b = np.concatenate([np.sqrt(q) * e.ravel(), np.zeros(G.size)])
    ref = np.linalg.lstsq(A, b, rcond=None)[0]
    assert np.abs(dv.ravel() - ref).max() < 1e3 * EPS * np.abs(ref).max()


def test_forward_and_adjoint_passes_are_transposes():
    # ⟨G v, w⟩ = ⟨v, Gᵀ w⟩ for random v, w: the adjoint pass is the transpose of
    # the forward pass, to the round-off of sums of O(1) terms.
    G = _random_map(N=23, nx=5, d=3, seed=4)
    rng = np.random.default_rng(1)
    v, w = rng.normal(size=(2, 23, 3))
    lhs, rhs = np.sum(G.apply(v) * w), np.sum(v * G.apply_transpose(w))
    assert abs(lhs - rhs) < 1e3 * EPS * np.abs(G.apply(v)).sum() * np.abs(w).max()


def test_state_space_map_is_the_plants_dense_lifted_jacobian(plant):
    # The plant's dense chaining of the same sensitivities (checked against finite
    # differences in tests/invariants/test_ilc_simulation.py) and the forward and
    # adjoint passes: the same sums in another order, so round-off (1e-12 of the
    # largest entry) is all that separates them.
    G = lifted_trial_map(plant)
    dense = -plant.lifted_jacobian()
    e = plant.run(plant.initial_feedforward()).extras["task_error"]
    scale = np.abs(dense).max() * np.abs(e).sum()
    assert np.abs(G.apply(e).ravel() - dense @ e.ravel()).max() < 1e-12 * scale
    assert np.abs(G.apply_transpose(e).ravel() - dense.T @ e.ravel()).max() < 1e-12 * scale


@pytest.mark.parametrize("effort", [1e-8, 1e-6])
def test_norm_optimal_update_is_unchanged_against_the_dense_form(plant, effort):
    # The update of run_ilc's norm-optimal law (r = 1e-8) on the seed's example 1,
    # against the dense Cholesky solve it replaced. Both solve the same SPD system
    # q GᵀG + r I stably, so they differ by round-off amplified by its condition
    # number κ (1e3 at r = 1e-8, 11 at r = 1e-6): the bound is 10 κ eps relative,
    # measured 0.6 κ eps and 0.1 κ eps.
    e = plant.run(plant.initial_feedforward()).extras["task_error"]
    dense = -plant.lifted_jacobian()
    H = dense.T @ dense + effort * np.eye(dense.shape[0])
    ref = cho_solve(cho_factor(H), dense.T @ e.ravel())
    kappa = np.linalg.cond(H)
    zero = np.zeros_like(e)
    trial = Trial(0, plant.t, zero, zero, zero, zero, extras={"task_error": e})
    for G in (lifted_trial_map(plant), dense):
        dv = NormOptimalLearner(G, weight=1.0, effort=effort).update(trial)
        assert np.abs(dv.ravel() - ref).max() < 10 * kappa * EPS * np.abs(ref).max()


def test_norm_optimal_law_of_a_long_trial_holds_no_dense_matrix():
    # Example 1's line slowed to 10 s: 401 samples, d = 2. The dense G alone is
    # (802)² × 8 B = 5.1 MB, and the dense law held G, GᵀG and its factor (15 MB);
    # the state-space law keeps O(N (nx + d)²), about 0.2 MB, plus the trial it
    # linearises along. A quarter of G is far above the one and far below the other.
    import tracemalloc

    from repetita.ilc.run import make_learner

    path = straight_path()
    slow = straight_line(path.position([0.0])[0], path.position([1.0])[0], 10.0, 0.2, q0=path.q0)
    plant = RedundantArmPlant(deluca3r(), slow)
    dense_bytes = (plant.task_dim * plant.t.size) ** 2 * 8
    tracemalloc.start()
    try:
        law = make_learner("norm-optimal", plant)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert isinstance(law.G, LiftedTrialMap)
    assert peak < dense_bytes / 4


def test_lifted_map_shapes_are_checked():
    G = _random_map(N=5, nx=2, d=2)
    with pytest.raises(ValueError, match="do not fit"):
        LiftedTrialMap(G.A[:-1], G.B0, G.B1, G.C)
