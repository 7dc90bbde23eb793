"""Unit tests of the Cartesian feedback of seed 002 (eqs. 18, 24, 33–34)."""

import numpy as np
import pytest

from repetita.models import deluca3r
from repetita.paths import task_rotation
from repetita.plants.cartesian import (
    CartesianGains,
    SingularityAvoidance,
    feedback_function,
    joint_damping_matrix,
    manipulability,
    manipulability_function,
)


@pytest.fixture(scope="module")
def arm():
    return deluca3r()


def test_kd_is_eq24():
    # Eq. 24 written out for D = (30, 30, 20) of eq. 29.
    D1, D2, D3 = 30.0, 30.0, 20.0
    expected = np.array([[D1 + D2, -D2, 0], [-D2, D2 + D3, -D3], [0, -D3, D3]])
    assert np.allclose(joint_damping_matrix((D1, D2, D3)), expected, atol=1e-12)
    assert np.allclose(CartesianGains().KD, expected, atol=1e-12)


def test_kd_is_relative_damping_in_absolute_angles():
    # Power balance: θ̇ᵀ diag(D) θ̇ = q̇ᵀ K_D q̇ with θ = T⁻¹ q (eq. 20).
    rng = np.random.default_rng(1)
    qd = rng.normal(size=3)
    th = np.linalg.solve(np.tril(np.ones((3, 3))), qd)
    D = np.array([1.0, 2.0, 3.0])
    assert np.isclose(qd @ joint_damping_matrix(D) @ qd, th @ (D * th), rtol=1e-12)


def test_rotation_maps_tangent_to_first_axis():
    phi = np.array([0.3, 2.5])
    R = task_rotation(phi)
    t = np.stack([np.cos(phi), np.sin(phi)], -1)
    assert np.allclose(np.einsum("kij,kj->ki", R, t), [[1, 0], [1, 0]], atol=1e-14)
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(2), atol=1e-14)


def test_manipulability_and_gradient(arm):
    q = np.array([0.2, 1.0, -0.4])
    H, g = (np.asarray(o).ravel() for o in manipulability_function(arm)(q))
    assert np.isclose(H[0], manipulability(arm, q), rtol=1e-12)
    # Central differences of H: truncation O(h²) with h = 1e-6 gives ~1e-9 relative.
    h = 1e-6
    fd = [
        (manipulability(arm, q + h * e) - manipulability(arm, q - h * e)) / (2 * h)
        for e in np.eye(3)
    ]
    assert np.allclose(g, fd, rtol=1e-6, atol=1e-9)
    # All links parallel: J has rank 1, H = 0 (the singularity of §5).
    assert manipulability(arm, np.array([0.7, 0.7 + np.pi, 0.7])) < 1e-12


def test_feedback_law_terms(arm):
    g = CartesianGains()
    law = feedback_function(arm, g)
    q = np.array([-np.pi / 2, 0.0, np.pi / 2])
    x = np.concatenate([q, np.zeros(3)])
    p = arm.end_effector(q)
    J = arm.task_jacobian(q)
    phi = 0.8
    R = task_rotation(np.array([phi]))[0]
    v = np.array([3.0, -2.0])
    # At rest on the reference, u = Jᵀ Rᵀ v (eq. 18 with e = ė = 0).
    u = np.asarray(law(x, p, np.zeros(2), phi, v)[0]).ravel()
    assert np.allclose(u, J.T @ R.T @ v, atol=1e-12)
    # A position error alone: u = Jᵀ Rᵀ K_P R e, and u' = K_P R e.
    e = np.array([0.01, 0.02])
    out = law(x, p + e, np.zeros(2), phi, np.zeros(2))
    assert np.allclose(np.asarray(out[1]).ravel(), np.diag(g.kp) @ R @ e, atol=1e-12)
    assert np.allclose(np.asarray(out[0]).ravel(), J.T @ R.T @ np.diag(g.kp) @ R @ e, atol=1e-12)


def test_avoidance_adds_gain_grad_log_h(arm):
    q = np.array([0.1, 0.9, 2.0])
    x = np.concatenate([q, np.zeros(3)])
    p = arm.end_effector(q)
    base = feedback_function(arm, CartesianGains())
    avoid = feedback_function(arm, CartesianGains(), SingularityAvoidance(0.025))
    args = (x, p, np.zeros(2), 0.0, np.zeros(2))
    du = np.asarray(avoid(*args)[0] - base(*args)[0]).ravel()
    # Eq. 34: K_S ∇H = (0.025 / H) ∇H; ∇H by central differences as above.
    h = 1e-6
    grad = [
        (manipulability(arm, q + h * e) - manipulability(arm, q - h * e)) / (2 * h)
        for e in np.eye(3)
    ]
    assert np.allclose(du, 0.025 / manipulability(arm, q) * np.array(grad), rtol=1e-6)


def test_gains_validation():
    with pytest.raises(ValueError):
        CartesianGains(kp=(0.0, 1.0))
    with pytest.raises(ValueError):
        CartesianGains(damping=(1.0, -1.0, 1.0))
