"""The linearised loop of eq. 26 and the designed filters on spatial arms (d = 3).

Checks of the d-coordinate loop against two independent references: the
state-space linearisation of the full closed loop (momentum-form dynamics and
the law of eq. 18) by CasADi's automatic differentiation, on the Panda with
its springs, gravity and joint damping; and the planar loop of the seed, as
the in-plane block of the 3R arm written as a spatial chain. Then the
designed filters on the Panda: condition (10) on the full 3×3 W(jω), by the
independent ``convergence_analysis``, and a learning run.
"""

from __future__ import annotations

import dataclasses

import casadi as cs
import numpy as np
import pytest

from repetita.ilc.convergence import convergence_analysis
from repetita.ilc.filter_design import design_for_plant
from repetita.ilc.loop import frame_matrix, linearised_loop
from repetita.ilc.run import run_ilc
from repetita.models import Arm, deluca3r, load_params
from repetita.models.chain import chain_from_planar
from repetita.models.robot_data import bundled_robot, example_robot_dir
from repetita.paths import circle3d_path, rest_configuration
from repetita.plants.cartesian import CartesianGains, default_gains, feedback_function
from repetita.plants.model_ilc import RedundantArmPlant

needs_panda = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    return Arm(load_params(bundled_robot("panda.toml")))


@pytest.fixture(scope="module")
def panda_plant(panda):
    path = circle3d_path()
    q0 = rest_configuration(panda, path.position(np.array([0.0]))[0])
    return RedundantArmPlant(panda, path, default_gains(panda), q0)


def _state_space_W(arm, gains, q, phi, omega):
    """``C (jωI − A)⁻¹ (B_p + jω B_v)`` of the closed loop, by automatic differentiation.

    Independent of :class:`LinearisedLoop`: the Jacobians of ``ẋ = f(x) + B u(x, p_d, ṗ_d)``
    with the compiled law and the arm's momentum-form dynamics (springs, gravity and
    damping inside ``f``), at rest at ``q`` with ``p_d = p(q)`` and no feedforward.
    """
    n, d = arm.n, len(gains.kp)
    law = feedback_function(arm, gains)
    x = cs.SX.sym("x", 2 * n)
    pd = cs.SX.sym("pd", d)
    vd = cs.SX.sym("vd", d)
    xdot = arm.cs_dynamics(x, law(x, pd, vd, phi, cs.DM.zeros(d))[0])
    jac = cs.Function(
        "j", [x, pd, vd], [cs.jacobian(xdot, x), cs.jacobian(xdot, pd), cs.jacobian(xdot, vd)]
    )
    xbar = np.concatenate([q, np.zeros(n)])
    A, Bp, Bv = (np.asarray(m) for m in jac(xbar, arm.end_effector(q), np.zeros(d)))
    C = np.hstack([arm.task_jacobian(q), np.zeros((d, n))])
    return np.stack(
        [C @ np.linalg.solve(1j * w * np.eye(2 * n) - A, Bp + 1j * w * Bv) for w in omega]
    )


@needs_panda
@pytest.mark.parametrize("rotate", [True, False])
def test_spatial_loop_matches_the_state_space_linearisation(panda, panda_plant, rotate):
    # The Panda away from its spring equilibrium, in the path's frame at a sample
    # part-way round the circle (a general rotation): W(jω) of the 3×n loop with the
    # arm's ∂²V/∂q² and damping against the automatic linearisation. 1e-9: two
    # evaluations of the same linear map, differing in rounding of 14×14 solves.
    gains = default_gains(panda, rotate=rotate)
    q = panda_plant.q0 + np.array([0.1, -0.2, 0.15, 0.3, -0.2, 0.1, 0.25])
    phi = panda_plant.phi_ref[17]
    omega = np.array([0.05, 1.0, 7.0, 40.0, 120.0])
    loop = linearised_loop(panda, gains, q, phi)
    ref = _state_space_W(panda, gains, q, phi, omega)
    assert loop.W(omega).shape == (5, 3, 3)
    assert np.allclose(loop.W(omega), ref, rtol=1e-9, atol=1e-12)
    # The arm's own springs and gravity matter here: without them the loop is not this.
    bare = dataclasses.replace(loop, stiffness=None)
    assert np.max(np.abs(bare.W(omega[:1]) - ref[:1])) > 1e-3


def test_in_plane_block_of_the_chain_is_the_planar_loop():
    # The 3R arm of seed 002 as a spatial chain in the plane z = 0: with the frame
    # rows (t, n, z) the in-plane 2×2 block of the 3×3 task-frame W must be the
    # planar eq. 26 with tangent angle φ, and the binormal row and column zero (J's z
    # row is zero). 1e-12: the same formula, evaluated in two coordinate systems.
    planar = deluca3r()
    chain = Arm(chain_from_planar(planar.params))
    q = np.array([0.3, 1.2, 2.4])
    phi = 0.7
    R3 = np.eye(3)
    R3[:2, :2] = frame_matrix(phi, 2)
    g2 = CartesianGains()
    g3 = CartesianGains(kp=(200.0,) * 3, kv=(40.0,) * 3, damping=g2.damping)
    omega = np.array([0.05, 1.0, 7.0, 40.0, 120.0])
    W2 = linearised_loop(planar, g2, q, phi).W_task(omega)
    W3 = linearised_loop(chain, g3, q, R3).W_task(omega)
    assert np.allclose(W3[:, :2, :2], W2, rtol=0, atol=1e-12)
    assert np.max(np.abs(W3[:, 2, :])) == 0.0 and np.max(np.abs(W3[:, :2, 2])) == 0.0
    assert np.max(np.abs(W2)) > 0.1  # not trivially zero


def test_frame_matrix_rejects_what_is_not_a_rotation():
    with pytest.raises(ValueError, match="not a rotation"):
        frame_matrix(np.arange(9.0), 3)
    with pytest.raises(ValueError, match="one tangent angle"):
        frame_matrix(np.eye(3), 2)


@pytest.fixture(scope="module")
def panda_design(panda_plant):
    return design_for_plant(panda_plant)


@needs_panda
def test_panda_design_meets_condition_10_on_the_full_3x3_loop(panda, panda_plant, panda_design):
    # The designer imposes condition (10) on the diagonal w_jj; the independent
    # convergence_analysis evaluates the implemented learner on the full 3×3 W(jω)
    # (spectral radius of F(β̂I − diag(α̂)W)) on loops along the path, including
    # samples between the design's linearisation points (every 4th).
    d = panda_design
    assert d.success, d.message
    assert len(d.alpha) == 3 and d.names == ("tangential", "normal", "binormal")
    learner = d.learner()
    q = panda.split(panda_plant.simulate(panda_plant.initial_feedforward()))[0]
    for k in (0, 6, 22, 41, 63, 79):
        loop = linearised_loop(panda, panda_plant.gains, q[k], panda_plant.phi_ref[k])
        an = convergence_analysis(loop, learner, panda_plant.dt, names=d.names)
        assert an.success, (k, an.message)
        assert an.max_filtered.shape == (3,)
    # The seed's α̂ of eq. 30 does worse in the band than the designed one.
    assert np.all(d.band_contraction < d.reference_band_contraction)


@needs_panda
def test_panda_learns_the_tilted_circle_with_designed_filters(panda_plant, panda_design):
    # Measured: trial 10 / trial 1 = 0.0031 (docs/ilc.md), below the seed's two
    # orders of magnitude; eq. 30's α̂ reaches 0.070 on the same run.
    res = run_ilc(panda_plant, "deluca-designed", 10, learner=panda_design.learner())
    assert res.success
    assert res.rms_error[0] > 0.01
    assert res.final_over_initial < 0.01, res.rms_error / res.rms_error[0]
    assert np.all(np.diff(res.rms_error) < 0)  # every trial improves on the last
    conv = res.convergence()
    assert conv is not None and conv["condition_10"] and conv["analysis"].w.shape[1] == 3
