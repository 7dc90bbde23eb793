"""The SDP step of the optimised certificate: direct Clarabel form against cvxpy."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.robust.lmi import SlotProblem, svec_rows
from repetita.robust.optimize import _Family, _tight_triples
from repetita.robust.system import UncertainSystem, certificate_grid


def test_svec_inner_product():
    rng = np.random.default_rng(0)
    X, Y = (a + a.T for a in rng.standard_normal((2, 4, 4)))
    idx, w = svec_rows(4)
    assert (w * X.ravel()[idx]) @ (w * Y.ravel()[idx]) == pytest.approx(np.trace(X @ Y))


@pytest.fixture(scope="module")
def family():
    # A 2-state periodic system with a time-varying Δ: small enough for cvxpy.
    t = np.linspace(0, 1.0, 50, endpoint=False)
    A = np.zeros((50, 2, 2))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -(4.0 + 2.0 * np.sin(2 * np.pi * t))
    A[:, 1, 1] = -0.5
    D = np.zeros((1, 50, 2, 2))
    D[0, :, 1, 0] = -1.0 - 0.5 * np.cos(2 * np.pi * t)
    us = UncertainSystem.from_arrays(t, A, 1.0, D, [1.0])
    return _Family(certificate_grid(us, max_step=0.01), segments=3)


@pytest.mark.parametrize("scaled", [False, True])
def test_clarabel_form_matches_cvxpy(family, scaled):
    theta = family.identity_theta()
    eps_bar, plus, minus, _ = family.evaluate(theta)
    slots = _tight_triples(plus, minus, 12)
    Qs, Ss = family.slot_data(slots)
    scale = None
    if scaled:
        scale = np.concatenate(
            [(Qs @ theta).reshape(-1, 2, 2), (family.segment_maps @ theta).reshape(-1, 2, 2)]
        )
    args = (family.n, family.P, family.segment_maps, family.trace_row, family.trace_row @ theta)
    e0 = 1.05 * eps_bar.min()
    out = {}
    for backend in ("clarabel", "cvxpy"):
        problem = SlotProblem(*args, backend=backend)
        out[backend] = problem.solve(e0, Qs, Ss, theta, 1.0, scale)
    # Same convex problem, same solver: optimal margins agree to the solver tolerance.
    assert out["clarabel"][1] == pytest.approx(out["cvxpy"][1], rel=1e-5, abs=1e-7)
    # And the margin is what it claims on the slots.
    th, tau = out["clarabel"]
    C = (Qs - e0 * Ss) @ th
    B = np.broadcast_to(np.eye(2), (len(C), 2, 2)) if scale is None else scale[: len(C)]
    for Cl, Bl in zip(C.reshape(-1, 2, 2), B):
        assert np.linalg.eigvalsh(0.5 * (Cl + Cl.T) - tau * Bl).min() > -1e-7
