"""Cartesian ILC of seed 002 in 3-D: spatial paths on n-joint chains.

The spatial law, plant and lifted model are the planar ones generalised; the
3R arm of seed 002 written as a spatial chain, tracking the same circle in
the plane z = 0, must give the planar trial exactly. The Panda learns a
circle in a tilted plane to 1/100 of trial 1's RMS error within 10 trials.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.ilc.run import run_ilc
from repetita.models import Arm, deluca3r, load_params
from repetita.models.chain import chain_from_planar
from repetita.models.robot_data import bundled_robot, example_robot_dir
from repetita.paths import circle3d_path, circle_path, rest_configuration
from repetita.plants.cartesian import (
    CartesianGains,
    SingularityAvoidance,
    default_gains,
    manipulability_function,
)
from repetita.plants.model_ilc import RedundantArmPlant

needs_panda = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)


@pytest.fixture(scope="module")
def planar_and_spatial():
    """The 3R arm as planar preset and as spatial chain, on the same circle."""
    planar = deluca3r()
    chain = Arm(chain_from_planar(planar.params))
    p2 = circle_path()
    p3 = circle3d_path(center=(0.6, 0.4, 0.0), radius=0.2, normal=(0.0, 0.0, 1.0), duration=1.0)
    q0 = rest_configuration(planar, p2.position(np.array([0.0]))[0])
    g2 = CartesianGains()
    g3 = CartesianGains(kp=(200.0,) * 3, kv=(40.0,) * 3, damping=g2.damping)
    return RedundantArmPlant(planar, p2, g2, q0), RedundantArmPlant(chain, p3, g3, q0)


def test_spatial_law_on_the_planar_arm_is_the_planar_law(planar_and_spatial):
    # The chain's z row of J is zero and its frame's binormal is z, so the spatial law
    # (3 rows, K_D = Sᵀ D S from the chain's coordinate map) must reproduce the planar
    # law of eq. 18 (K_D of eq. 24): same states under the same random feedforward.
    # 1e-12: both are the same RK4 steps on expressions that differ only in rounding.
    P2, P3 = planar_and_spatial
    v = np.random.default_rng(0).normal(0.0, 5.0, (P2.t.size, 2))
    t2 = P2.run(v)
    t3 = P3.run(np.column_stack([v, np.zeros(P2.t.size)]))
    assert np.max(np.abs(t2.extras["q"] - t3.extras["q"])) < 1e-12
    assert np.max(np.abs(t3.y[:, :2] - t2.y)) < 1e-12 and np.max(np.abs(t3.y[:, 2])) == 0.0
    # Task-frame forces and errors: rows tangent and normal agree, binormal error is 0.
    assert np.allclose(t3.feedback[:, :2], t2.feedback, rtol=0, atol=1e-9)
    assert np.allclose(t3.extras["path_error"][:, :2], t2.extras["path_error"], atol=1e-12)
    assert np.allclose(t3.extras["torques"], t2.extras["torques"], atol=1e-9)


def test_spatial_lifted_model_contains_the_planar_one(planar_and_spatial):
    # The lifted Jacobian of the spatial trial restricted to the in-plane rows and
    # columns is the planar one (the plane decouples from z: J's z row is zero).
    # 1e-15 m/N against entries of about 3e-4 m/N: rounding only.
    P2, P3 = planar_and_spatial
    G2, G3 = P2.lifted_jacobian(), P3.lifted_jacobian()
    N = P2.t.size
    G3p = G3.reshape(N, 3, N, 3)[:, :2, :, :2].reshape(2 * N, 2 * N)
    assert np.max(np.abs(G3p - G2)) < 1e-15
    assert np.max(np.abs(G2)) > 1e-4  # not trivially zero


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    return Arm(load_params(bundled_robot("panda.toml")))


@needs_panda
def test_manipulability_gradient_on_the_panda_is_the_derivative(panda):
    # H = sqrt(det J Jᵀ) with 3 rows of the tip Jacobian; CasADi's exact ∇H against a
    # central difference (step 1e-6 rad: error ~ 1e-12 relative, tolerance 1e-6).
    f = manipulability_function(panda)
    q = np.array([0.1, -0.4, 0.2, -2.1, 0.3, 1.6, 0.7])
    H, g = (np.asarray(o).ravel() for o in f(q))
    h = 1e-6
    fd = np.array([(float(f(q + h * e)[0]) - float(f(q - h * e)[0])) / (2 * h) for e in np.eye(7)])
    assert H[0] > 0.01
    assert np.allclose(g, fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())


@needs_panda
def test_panda_learns_a_tilted_circle_to_one_hundredth_in_ten_trials(panda):
    # Target of the 3-D run: RMS error at most 1/100 of trial 1 within 10 trials, with
    # norm-optimal ILC on the model's lifted matrix (the plant is the model), the
    # redundancy resolved by the joint damping and the avoidance term of eqs. 33-34.
    path = circle3d_path()
    q0 = rest_configuration(panda, path.position(np.array([0.0]))[0])
    plant = RedundantArmPlant(
        panda, path, default_gains(panda), q0, avoidance=SingularityAvoidance()
    )
    res = run_ilc(plant, "norm-optimal", 10)
    assert res.success
    assert res.rms_error[0] > 0.01  # trial 1 is off the path by centimetres
    hit = res.trials_to(0.01)
    assert hit is not None and hit <= 10, res.rms_error / res.rms_error[0]
    assert res.rms_binormal is not None and res.rms_binormal[-1] < 0.01 * res.rms_binormal[0]
