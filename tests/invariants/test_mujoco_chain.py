"""The MuJoCo engine on spatial chains: the exported MJCF against the model, the step rule,
and the run-on and reset plants against the model engine."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from repetita.cycles import rest_to_rest
from repetita.models.arm import Arm
from repetita.models.chain import Body, ChainJoint, ChainParams, chain_from_planar
from repetita.models.presets import scara_params
from repetita.models.robot_data import bundled_robot, example_robot_dir
from repetita.plants.mjcf_chain import chain_mjcf, joint_quaternion
from repetita.plants.model_rc import ScaraPlant
from repetita.plants.mujoco_rc import MujocoScaraPlant
from repetita.plants.rc_params import ScaraPlantParams
from repetita.plants.steps import MAX_STEP, STEP_FACTOR, mode_substeps

mujoco = pytest.importorskip("mujoco")

needs_robots = pytest.mark.skipif(
    example_robot_dir() is None, reason='needs pip install "repetita[robots]"'
)


def _panda() -> Arm:
    from repetita.models.loader import load_arm

    return Arm(load_arm(str(bundled_robot("panda.toml"))).params)


def _terms(arm: Arm, xml: str, q, qd, u):
    """(M, bias, q̈) on the model coordinates from the model and from MuJoCo."""
    P = arm.params
    S = P.coordinate_map
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.ctrl[:] = S @ q, S @ qd, u
    mujoco.mj_forward(m, d)
    Mth = np.zeros((P.n, P.n))
    mujoco.mj_fullM(m, d, Mth)
    M_mj = S.T @ Mth @ S
    # Generalised forces on q are Sᵀ times those on θ (θ = S q).
    bias_mj = S.T @ (d.qfrc_passive - d.qfrc_bias)
    qdd_mj = np.linalg.solve(S, d.qacc)
    x = arm.state(q, qd)
    M = np.asarray(arm.mass_matrix(q), float)
    qdd = np.asarray(arm.acceleration(x, u), float).ravel()
    qdd0 = np.asarray(arm.acceleration(x, np.zeros_like(u)), float).ravel()
    return (M, M @ qdd0, qdd), (M_mj, bias_mj, qdd_mj)


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


ARMS = {
    # voltage-driven, absolute coordinates: springs, dampers (back-EMF) and motors on tendons
    "scara-chain": lambda: Arm(chain_from_planar(scara_params())),
    "panda": _panda,
}


@pytest.mark.parametrize("key", ARMS)
def test_mjcf_matches_the_model_in_mass_bias_and_forward_dynamics(key):
    if key == "panda" and example_robot_dir() is None:
        pytest.skip('needs pip install "repetita[robots]"')
    arm = ARMS[key]()
    xml = chain_mjcf(arm.params, timestep=1e-3)
    rng = np.random.default_rng(7)
    for _ in range(4):
        q = rng.uniform(-1.0, 1.0, arm.n)
        qd = rng.uniform(-1.0, 1.0, arm.n)
        u = rng.uniform(-1.0, 1.0, arm.m)
        model, mj = _terms(arm, xml, q, qd, u)
        # Same numbers, two algorithms (CRBA/RNEA in MuJoCo, the Hamiltonian here):
        # they agree to round-off; 1e-10 is the bound, 1e4 × the measured 1e-14.
        for a, b in zip(mj, model, strict=True):
            assert _rel(a, b) < 1e-10


def test_armature_adds_to_the_mass_matrix_on_its_coordinate():
    # With θ = S q (absolute angles), armature a on coordinate q_j adds a to M_q[j, j].
    arm = Arm(chain_from_planar(scara_params()))
    q = np.array([0.3, 1.1])
    a = np.array([0.02, 0.005])
    m0 = _terms(arm, chain_mjcf(arm.params, timestep=1e-3), q, q * 0, np.zeros(2))[1][0]
    m1 = _terms(arm, chain_mjcf(arm.params, timestep=1e-3, armature=a), q, q * 0, np.zeros(2))[1][0]
    assert np.allclose(m1 - m0, np.diag(a), rtol=0, atol=1e-12)  # round-off of M's entries


def test_quaternion_of_a_rotation():
    rng = np.random.default_rng(3)
    for _ in range(20):
        A = rng.normal(size=(3, 3))
        Q, _ = np.linalg.qr(A)
        Q *= np.sign(np.linalg.det(Q))
        quat = joint_quaternion(Q)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, quat)
        assert np.allclose(R.reshape(3, 3), Q, atol=1e-12)


def _spring_joint(k: float, J: float) -> Arm:
    """One hinge about z with a spring k and a body of inertia J about the axis."""
    joint = ChainJoint("j", axis=(0.0, 0.0, 1.0), stiffness=k)
    body = Body(mass=1.0, inertia=((J, 0, 0), (0, J, 0), (0, 0, J)))
    return Arm(ChainParams(joints=(joint,), bodies=(body,)))


def test_substeps_follow_the_fastest_mode():
    # Undamped spring-inertia: eigenvalues ±i√(k/J), so |λ|max = √(k/J) exactly.
    dt = 0.002
    for k, J in ((10.0, 1.0), (20.0, 2e-4), (500.0, 1e-5)):
        lam = np.sqrt(k / J)
        # The seed plant's two steps per 2 ms sample at the least (MAX_STEP, 1 ms).
        expect = max(round(dt / MAX_STEP), int(np.ceil(dt * lam / STEP_FACTOR)))
        assert mode_substeps(_spring_joint(k, J), np.zeros(2), dt) == expect
        # At 1 kHz control the step is capped at MAX_STEP, not doubled: one step per
        # sample where the fastest mode allows it (10 N m/rad on 1 kg m²: |λ| = 3.2/s).
        one_khz = max(1, int(np.ceil(1e-3 * lam / STEP_FACTOR)))
        assert mode_substeps(_spring_joint(k, J), np.zeros(2), 1e-3) == one_khz
    assert mode_substeps(_spring_joint(10.0, 1.0), np.zeros(2), 1e-3) == 1
    # and a 5 ms sample takes five steps of MAX_STEP at least
    assert mode_substeps(_spring_joint(10.0, 1.0), np.zeros(2), 5e-3) == 5
    # a stiff wrist needs many more steps than the seed's two
    assert mode_substeps(_spring_joint(500.0, 1e-5), np.zeros(2), dt) > 10 * round(dt / MAX_STEP)


def _nominal(n, **changes):
    return ScaraPlantParams.nominal(
        extra_stiffness=(0.0,),
        damping_scale=(1.0,),
        gain_scale=(1.0,),
        coulomb=(0.0,),
        mass_scale=(1.0,),
        inertia_scale=(1.0,),
        armature=(0.0,),
        **changes,
    ).for_joints(n)


def test_run_on_chain_plant_agrees_with_the_model_engine():
    """The SCARA as a spatial chain (absolute coordinates, voltage motors): with no
    mismatch both engines integrate the same ODE, so their difference over a cycle
    is the integration error and falls ~16× when the RK4 step halves."""
    arm = Arm(chain_from_planar(scara_params()))
    cycle = rest_to_rest(arm, [[0.3, 1.2], [1.0, 2.0]], dwell=0.2, move=0.6, dt=0.002)
    diffs = []
    for substeps in (2, 4):
        p = _nominal(2, substeps=substeps)
        compiled = ScaraPlant(cycle, p)
        mj = MujocoScaraPlant(cycle, dataclasses.replace(p, engine="mujoco", integrator="RK4"))
        ff = compiled.initial_feedforward()
        X = compiled.simulate(ff)
        a = np.hstack([X[:, :2], compiled.model.arm.velocity(X[:, :2], X[:, 2:])])
        diffs.append(np.abs(a - mj.simulate(ff)).max())
    # Absolute size: RK4 at h = 1 ms on this slow arm (|λ|max ≈ 60/s) is accurate to
    # about 1e-9 over a cycle; 1e-6 leaves room and still catches any modelling error
    # (a missing spring or a motor on the wrong coordinate moves the arm by > 1e-2).
    assert diffs[0] < 1e-6
    # Fourth order in h: ≥ 8 (not 16) allows for round-off in the smaller difference.
    assert diffs[0] / diffs[1] > 8


def test_run_on_chain_plant_chooses_its_step(monkeypatch):
    arm = Arm(chain_from_planar(scara_params()))
    cycle = rest_to_rest(arm, [[0.3, 1.2], [1.0, 2.0]], dwell=0.2, move=0.6, dt=0.002)
    p = dataclasses.replace(_nominal(2), engine="mujoco")
    plant = MujocoScaraPlant(cycle, p)
    assert plant.substeps == mode_substeps(plant_arm_of(cycle, p), cycle_start(plant), p.dt)
    stated = MujocoScaraPlant(cycle, dataclasses.replace(p, substeps=7))
    assert stated.substeps == 7


def plant_arm_of(cycle, p):
    from repetita.plants.model_rc import _mismatched_chain

    return Arm(_mismatched_chain(cycle.arm.params, p)[0])


def cycle_start(plant):
    return plant.reference[0]


@needs_robots
def test_mujoco_ilc_plant_on_a_chain_tracks_like_the_model():
    """On the Panda with no mismatch the MuJoCo ILC plant (digital feedback at its
    chosen rate) and the compiled one (continuous feedback) give the same first trial
    up to the discretisation of the feedback: a few per cent of the error itself."""
    from repetita.paths import circle3d_path
    from repetita.plants.cartesian import default_gains
    from repetita.plants.factory import make_ilc_plant
    from repetita.plants.ilc_params import ILCPlantParams

    arm = _panda()
    path = circle3d_path()
    gains = default_gains(arm)
    compiled = make_ilc_plant(arm, path, gains, params=ILCPlantParams())
    mj = make_ilc_plant(arm, path, gains, params=ILCPlantParams(engine="mujoco"))
    assert mj.substeps >= 25
    a = compiled.run(compiled.initial_feedforward())
    b = mj.run(mj.initial_feedforward())
    err_a = a.y - a.y_ref
    err_b = b.y - b.y_ref
    # The feedback held over 1/substeps of a sample against continuous: first order
    # in the step, measured 1–3 % of the RMS error; 10 % catches a wrong model.
    assert np.sqrt(np.mean((err_a - err_b) ** 2)) < 0.1 * np.sqrt(np.mean(err_a**2))


def test_mjcf_actuators_are_named_as_not_used(tmp_path):
    from types import SimpleNamespace

    from repetita.plants.mjcf_chain import actuator_note

    xml = tmp_path / "arm.xml"
    xml.write_text(
        "<mujoco><worldbody><body><joint name='a'/><geom size='0.1'/></body></worldbody>"
        "<actuator><position name='servo1' joint='a'/><motor joint='a'/></actuator></mujoco>"
    )
    note = actuator_note(SimpleNamespace(source=str(xml)))
    assert note.startswith(f"{xml}: its 2 actuators (servo1, motor) are not used")
    assert "\n" not in note
    bare = tmp_path / "bare.xml"
    bare.write_text("<mujoco><worldbody/></mujoco>")
    assert actuator_note(SimpleNamespace(source=str(bare))) is None
    assert actuator_note(SimpleNamespace(source="arm.urdf")) is None


def test_mjcf_armature_is_kept(tmp_path):
    """A joint's armature in the user's MJCF reaches the plant's mass matrix (the model
    of the file without it, on this branch, sees it as mismatch)."""
    from repetita.models.robot_files import chain_from_file

    xml = tmp_path / "arm.xml"
    xml.write_text(
        """<mujoco><worldbody>
        <body name="l1"><joint name="a" axis="0 0 1" armature="0.1"/>
          <inertial pos="0.2 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
          <body name="l2" pos="0.4 0 0"><joint name="b" axis="0 0 1" armature="0.02"/>
            <inertial pos="0.15 0 0" mass="0.5" diaginertia="0.004 0.004 0.004"/>
            <site name="tip" pos="0.3 0 0"/>
          </body>
        </body></worldbody></mujoco>"""
    )
    params = chain_from_file(xml, tip="tip", gravity=(0.0, 0.0, 0.0))
    arm = Arm(params)
    q = np.array([0.2, -0.7])
    _, mj = _terms(arm, chain_mjcf(params, timestep=1e-3), q, q * 0, np.zeros(arm.m))
    M_model = np.asarray(arm.mass_matrix(q), float)
    carried = np.array([getattr(j, "armature", 0.0) for j in params.joints])
    # What the model already carries is not added twice; the rest comes from the file.
    assert np.allclose(mj[0] - M_model, np.diag([0.1, 0.02] - carried), rtol=0, atol=1e-12)
