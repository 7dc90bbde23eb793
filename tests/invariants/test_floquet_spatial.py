"""Floquet multipliers of a Panda cycle against MuJoCo's own one-period flow.

The cycle is a rest-to-rest move of the Panda with the joint springs and
dampers of the bundled overlay (``repetita/data/robots/panda.toml``), driven by
its inverse-dynamics torques. repetita's multipliers come from
:func:`repetita.floquet.floquet` (exact ``∂f/∂x`` of the chain along the cycle).
The reference is the monodromy matrix of MuJoCo's flow, by central finite
differences of one period of ``mujoco.rollout`` from 2·14 perturbed starts:
MuJoCo's RK4 at 0.5 ms with the torque of each step taken at its midpoint, the
springs and dampers as MuJoCo's joint stiffness and damping. Multipliers do
not depend on the state coordinates ((q, p) here, (q, q̇) there), so the two
spectral radii must agree.

Accuracy of the reference: the midpoint torque makes the forcing second-order
in the step (the RK4 error is far smaller); halving the step from 0.5 ms to
0.25 ms changed MuJoCo's ρ by 5e-9 relative, and the central difference at
h = 1e-5 or 1e-6 by 1e-8. It sits 4.5e-8 below repetita's converged ρ (at
0.125 ms Magnus steps, which halving changes by 1e-11). repetita's default grid
refines until its Richardson estimate of ρ's error is at most 1e-7 of ρ
(:func:`repetita.floquet.floquet`): on the Panda it stops at 2 ms steps, 3.9e-8
from converged, and 6e-9 from MuJoCo. The test asks for 1e-7, the default
accuracy, which a fixed grid of period/500 (5.9e-7 here) misses.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")

from mujoco import rollout  # noqa: E402
from mujoco_models import mujoco_model  # noqa: E402  (this folder, put on sys.path by pytest)

from repetita.cycles import rest_to_rest  # noqa: E402
from repetita.floquet import floquet  # noqa: E402
from repetita.models import Arm, load_params  # noqa: E402
from repetita.models.robot_data import bundled_robot, example_robot_dir  # noqa: E402

pytestmark = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)

HOME = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785])
AWAY = HOME + np.array([0.6, 0.3, 0.2, 0.3, -0.3, -0.3, 0.4])


def panda_cycle():
    """The rest-to-rest Panda cycle of this test and of benchmarks/bench_spatial.py."""
    arm = Arm(load_params(bundled_robot("panda.toml")))
    return rest_to_rest(arm, [HOME, AWAY], dwell=0.2, move=0.8)


def mujoco_monodromy(cycle, dt=5e-4, h=1e-5, model=None, gain=None):
    """Monodromy of MuJoCo's flow in (qpos, qvel), by central differences.

    ``model`` defaults to the Panda's; ``gain`` (n, m) turns the cycle's input
    into joint torques (motors), default the identity (torque input).
    """
    params = cycle.arm.params
    if model is None:
        model = mujoco_model(
            params.source,
            "urdf",
            params,
            locked=("panda_finger_joint1", "panda_finger_joint2"),
            passive=True,
        )
    model.opt.timestep = dt
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    data = mujoco.MjData(model)
    steps = round(cycle.period / dt)
    t_mid = (np.arange(steps) + 0.5) * dt
    # The input of the motion that the analysis linearises along: inverse dynamics
    # of the cycle's C² joint interpolant at each step's midpoint. (The cycle's
    # own input samples, linearly interpolated, differ from it by dt²/8 · ü, which
    # moved the reference's ρ by 2e-7 on a designed UR10 cycle of 1 ms samples.)
    torque = cycle.arm.inverse_dynamics(*cycle.joint_at(t_mid))  # u: torque or voltage
    if gain is not None:
        torque = torque @ np.asarray(gain).T
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(model, spec)
    n = model.nv
    q0, qd0 = cycle.q[0], cycle.joint_at(np.array([0.0]))[1][0]
    starts = []
    for sign in (1.0, -1.0):
        for j in range(2 * n):
            e = np.zeros(2 * n)
            e[j] = sign * h
            data.qpos[:] = q0 + e[:n]
            data.qvel[:] = qd0 + e[n:]
            data.time = 0.0
            state = np.empty(size)
            mujoco.mj_getState(model, data, state, spec)
            starts.append(state)
    states, _ = rollout.rollout(
        model,
        data,
        np.array(starts),
        torque[None],
        control_spec=mujoco.mjtState.mjSTATE_QFRC_APPLIED,
    )
    final = states[:, -1, 1 : 1 + 2 * n]  # after time: qpos, qvel
    return (final[: 2 * n] - final[2 * n :]).T / (2 * h)


def test_panda_multipliers_against_mujoco_flow():
    cycle = panda_cycle()
    result = floquet(cycle)
    rho = result.spectral_radius
    mono = mujoco_monodromy(cycle)
    rho_mj = float(np.max(np.abs(np.linalg.eigvals(mono))))
    assert 0 < rho < 1
    assert rho == pytest.approx(rho_mj, rel=1e-7)
    assert result.error_estimate <= 1e-7 * rho
    # The first grid alone (period/500) is the figure of issue 19: 5.9e-7 off.
    coarse = floquet(cycle, max_step=cycle.period / 500).spectral_radius
    assert coarse != pytest.approx(rho_mj, rel=1e-7)


def test_ur10_with_motors_and_light_wrists_against_mujoco_flow():
    """A second arm: motors with back-EMF, reflected rotors, wrists of 0.02-0.5 Nms/rad."""
    arm = Arm(load_params(bundled_robot("ur10.toml")))
    rest = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    away = rest + np.array([0.5, 0.2, -0.3, 0.3, 0.4, -0.5])
    cycle = rest_to_rest(arm, [rest, away], dwell=0.2, move=0.6)
    rho = floquet(cycle).spectral_radius
    params = arm.params
    model = mujoco_model(params.source, "urdf", params, passive=True)
    # The motor's voltage acts through its gain: MuJoCo takes the joint torque G u.
    rho_mj = float(
        np.max(np.abs(np.linalg.eigvals(mujoco_monodromy(cycle, model=model, gain=arm.G))))
    )
    assert 0 < rho < 1
    # The same reference as the Panda's, the same default accuracy.
    assert rho == pytest.approx(rho_mj, rel=1e-7)


def test_panda_recovery_prediction_matches_the_nonlinear_flow():
    """The open-loop recovery of a knocked Panda: prediction against RK4 of the full model."""
    from repetita.cycles import pick_place_times
    from repetita.recovery import predict_recovery
    from repetita.simulate import simulate_fixed_step

    c = panda_cycle()
    K, size = 3, 1e-4
    d = size * np.r_[np.linspace(1.0, -1.0, 7), np.zeros(7)]
    tp = pick_place_times(c)
    checks = np.concatenate([k * c.period + tp for k in range(K)])
    grid = np.union1d(
        np.concatenate([k * c.period + c.t for k in range(K)] + [[K * c.period]]), checks
    )
    idx = np.searchsorted(grid, checks)

    def gripper(x0):
        sim = simulate_fixed_step(c.arm, x0, c.input_at, grid)
        return c.arm.end_effector(sim.x[idx, :7]).reshape(K, len(tp), 3)

    ref = gripper(c.arm.state(c.q[0], c.qd[0]))
    sim = np.linalg.norm(gripper(c.arm.state(c.q[0] + d[:7], c.qd[0])) - ref, axis=2)
    pred = predict_recovery(c, d, cycles=K)
    rel = np.max(np.abs(sim - pred.deviation) / pred.deviation)
    # The second-order term separates them (measured 1.5e-5 relative at |Δq| = 1e-4);
    # 10·|Δq| leaves room while a wrong Φ, Jacobian or time would be off by far more.
    assert rel < 10 * size, rel
