"""The design's symbolic matrix exponential against scipy's ``expm``, on stiff exponents too."""

from __future__ import annotations

import math

import casadi as cs
import numpy as np
import pytest
from scipy.linalg import expm

from repetita.design.spectral import expm_sx, squarings_for, taylor_radius
from repetita.models import Arm
from repetita.models.chain import Body, ChainJoint, ChainParams


def _stiff_arm() -> Arm:
    """Two links in a vertical plane: a heavy shoulder and a light wrist with a stiff damper.

    The wrist's 2e-5 kg m² against 0.5 Nms/rad is a mode at about 2.5e4 1/s, as a
    real wrist with a motor's back-EMF has; the shoulder's is near 1/s.
    """
    joints = (
        ChainJoint("shoulder", axis=(0, 1, 0), stiffness=300.0, damping=5.0),
        ChainJoint("wrist", axis=(0, 1, 0), translation=(0.6, 0, 0), stiffness=1.0, damping=0.5),
    )
    bodies = (
        Body(3.0, (0.3, 0, 0), np.diag([0.01, 0.1, 0.1])),
        Body(0.02, (0.01, 0, 0), np.diag([1e-5, 2e-5, 2e-5])),
    )
    return Arm(ChainParams(joints, bodies, gravity=(0, 0, -9.81)))


def _exponents():
    arm = _stiff_arm()
    rng = np.random.default_rng(5)
    x = arm.state(rng.uniform(-1, 1, (4, 2)), rng.normal(0, 2, (4, 2)))
    # h A of a design step (a 1 s move in 30 steps) and of shorter ones.
    return [h * A for A in arm.jacobian(x) for h in (1 / 30, 1e-3, 1e-5)]


@pytest.mark.parametrize("k", range(12))
def test_expm_sx_matches_scipy_on_a_stiff_arms_steps(k):
    X = _exponents()[k]
    E = np.array(expm_sx(X))
    ref = expm(X)
    # Both are backward stable to round-off u, and the exponential's relative
    # condition number is at least ‖X‖ (Higham, Functions of Matrices, 2008, §10.2):
    # each carries a forward error of order ‖X‖ u. 100 ‖X‖ u leaves room for the
    # squarings (16 for the stiffest step, whose difference is 5.7e-12 of the norm).
    u = np.finfo(float).eps / 2
    norm = np.abs(X).sum(axis=0).max()
    assert np.max(np.abs(E - ref)) <= 100 * u * max(1.0, norm) * np.max(np.abs(ref))


def test_the_steps_reach_norms_where_few_squarings_fail():
    """The old fixed 3 squarings: ‖hA‖ in the hundreds makes the Taylor step explode."""
    X = max(_exponents(), key=lambda a: np.abs(a).sum(axis=0).max())
    norm = np.abs(X).sum(axis=0).max()
    assert norm > 300
    few = np.array(expm_sx(X, squarings=3))
    assert not np.max(np.abs(few - expm(X))) <= 1e-3 * np.max(np.abs(expm(X)))
    assert squarings_for(norm) >= 13


def test_a_symbolic_exponent_takes_its_squarings_from_a_bound():
    X = _exponents()[0]
    S = cs.SX.sym("X", *X.shape)
    bound = float(np.abs(X).sum(axis=0).max())
    f = cs.Function("e", [S], [expm_sx(S, bound)])
    np.testing.assert_array_equal(np.array(f(X)), np.array(expm_sx(X)))
    with pytest.raises(ValueError, match="needs norm_bound"):
        expm_sx(S)


def test_taylor_radius_keeps_the_truncation_at_the_tolerance():
    """At ‖Y‖ = θ_m the neglected tail of the Taylor series is the tolerance times ‖Y‖."""
    tol = 1e-10  # far above round-off, so the tail is measurable in double precision
    for m in (6, 8, 12):
        theta = taylor_radius(m, tol)
        tail = sum(theta**i / math.factorial(i) for i in range(m + 1, m + 30))
        # Leading term θ^{m+1}/(m+1)! = tol θ exactly; the rest adds under 10 %.
        assert tol * theta <= tail <= 1.1 * tol * theta
