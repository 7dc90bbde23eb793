"""Spatial chains: parameters, the two mass-matrix algorithms, the structured ∂f/∂x, the cache."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as cs
import numpy as np
import pytest

from repetita.models import Arm, Body, ChainJoint, ChainParams, Motor, chain_from_planar
from repetita.models.chain import chain_terms, ldl_solve
from repetita.models.check import check_arm
from repetita.models.presets import deluca3r_params, scara_params

DATA = Path(__file__).resolve().parent.parent / "data"


def _rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def spatial_chain(**changes) -> ChainParams:
    """Four joints written in code: skew axes, a slide, rotated placements, full inertias."""
    rng = np.random.default_rng(4)
    joints, bodies = [], []
    kinds = ["revolute", "prismatic", "revolute", "revolute"]
    for i, kind in enumerate(kinds):
        joints.append(
            ChainJoint(
                name=f"j{i}",
                kind=kind,
                axis=tuple(rng.normal(size=3)),
                rotation=_rot(rng.normal(size=3), rng.uniform(0, 2)),
                translation=tuple(rng.uniform(-0.3, 0.3, 3)),
                stiffness=float(rng.uniform(1, 10)),
                rest=float(rng.uniform(-0.3, 0.3)),
                damping=float(rng.uniform(0.1, 1)),
            )
        )
        L = rng.normal(size=(3, 3))
        bodies.append(
            Body(
                mass=float(rng.uniform(0.5, 2)),
                com=tuple(rng.uniform(-0.1, 0.1, 3)),
                inertia=0.01 * (L @ L.T) + 1e-3 * np.eye(3),
            )
        )
    params = ChainParams(
        joints=tuple(joints),
        bodies=tuple(bodies),
        gravity=(0.5, -1.0, -9.81),
        tip_translation=(0.1, 0.0, 0.05),
        name="spatial",
    )
    return dataclasses.replace(params, **changes)


def test_ldl_solve_matches_numpy():
    rng = np.random.default_rng(0)
    L = rng.normal(size=(6, 6))
    A = L @ L.T + 6 * np.eye(6)
    B = rng.normal(size=(6, 3))
    Ms = cs.SX.sym("M", 6, 6)
    Bs = cs.SX.sym("B", 6, 3)
    fn = cs.Function("s", [Ms, Bs], [ldl_solve(Ms, Bs)])
    # Both are backward-stable factorisations of a matrix of condition ~10.
    assert np.allclose(np.array(fn(A, B)), np.linalg.solve(A, B), rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("coords", [None, "absolute"])
def test_kinetic_energy_hessian_is_the_crba_mass_matrix(coords):
    """Two algorithms for M: ∂²T/∂v² of the velocity recursion and the CRBA."""
    params = spatial_chain()
    if coords:
        S = np.eye(4) - np.eye(4, k=-1) + 0.3 * np.eye(4, k=1)
        params = dataclasses.replace(params, coordinates=S)
    q, v = cs.SX.sym("q", 4), cs.SX.sym("v", 4)
    terms = chain_terms(params, q, v)
    fn = cs.Function("d", [q, v], [cs.hessian(terms.T, v)[0], terms.M])
    rng = np.random.default_rng(1)
    for _ in range(5):
        Mh, Mc = (np.array(m) for m in fn(rng.normal(size=4), rng.normal(size=4)))
        # Same quantity by different operation orders: round-off only.
        assert np.max(np.abs(Mh - Mc)) < 1e-13 * np.max(np.abs(Mc))


def test_structured_jacobian_equals_automatic_differentiation_of_f():
    params = spatial_chain(coordinates=np.eye(4) - np.eye(4, k=-1))
    params = params.with_joint(3, actuated=False)
    arm = Arm(params)
    xs = cs.SX.sym("x", arm.nx)
    ad = cs.Function("A", [xs], [cs.jacobian(arm.cs_f(xs), xs)])
    rng = np.random.default_rng(2)
    x = rng.normal(size=(8, arm.nx))
    A = arm.jacobian(x)
    for k in range(len(x)):
        ref = np.array(ad(x[k]))
        # The chain rule applied by hand or by CasADi: round-off only.
        assert np.max(np.abs(A[k] - ref)) < 1e-12 * np.max(np.abs(ref))
        assert np.array_equal(arm.jacobian(x[k]), np.array(arm.cs_A(x[k])))
    assert arm.B.shape == (8, 3) and arm.m == 3


def test_compiled_and_interpreted_jacobians_agree(tmp_path, monkeypatch):
    monkeypatch.setenv("REPETITA_CACHE", str(tmp_path))
    arm = Arm(spatial_chain())
    x = np.random.default_rng(3).normal(size=(20, arm.nx))
    A = arm.jacobian(x)
    ref = arm._call(arm.cs_A, x)
    # Same expression graph in C and in CasADi's virtual machine.
    assert np.max(np.abs(A - ref)) < 1e-13 * np.max(np.abs(ref))
    if arm._fast_A is not arm.cs_A:  # a compiler was found
        assert len(list(tmp_path.glob("A-*.so"))) == 1
        again = Arm(spatial_chain())
        again.jacobian(x)
        assert len(list(tmp_path.glob("A-*.so"))) == 1  # the cached library was reused
    monkeypatch.setenv("REPETITA_COMPILE", "0")
    plain = Arm(spatial_chain())
    assert plain._compiled_A() is plain.cs_A


@pytest.mark.parametrize("make", [scara_params, deluca3r_params])
def test_planar_presets_are_special_chains(make):
    preset = Arm(make())
    chain = Arm(chain_from_planar(make()))
    rng = np.random.default_rng(5)
    q, qd = rng.uniform(-3, 3, (10, preset.n)), rng.normal(size=(10, preset.n))
    x = preset.state(q, qd)
    # Same dynamics written two ways: round-off only.
    for a, b in [
        (chain.mass_matrix(q), preset.mass_matrix(q)),
        (chain.f(x), preset.f(x)),
        (chain.jacobian(x), preset.jacobian(x)),
        (chain.inverse_dynamics(q, qd, qd), preset.inverse_dynamics(q, qd, qd)),
        (chain.end_effector(q)[:, :2], preset.end_effector(q)),
    ]:
        assert np.max(np.abs(a - b)) < 1e-12 * max(1.0, np.max(np.abs(b)))


def test_conformance_check_on_a_spatial_chain_with_a_passive_joint():
    report = check_arm(Arm(spatial_chain().with_joint(2, actuated=False)))
    assert report.success, report.message
    names = [i.name for i in report.items]
    assert "inverse_dynamics_vs_simulation" not in names  # no input reproduces every q(t)


def test_digest_follows_every_parameter():
    base = spatial_chain()
    assert base.digest() == spatial_chain().digest()
    assert base.with_body(1, mass=3.0).digest() != base.digest()
    assert base.with_joint(0, stiffness=0.5).digest() != base.digest()
    assert dataclasses.replace(base, source="elsewhere.urdf").digest() == base.digest()


def test_invalid_chain_parameters():
    good = spatial_chain()
    with pytest.raises(ValueError, match="proper rotation"):
        ChainJoint(name="j", rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="axis must not be zero"):
        ChainJoint(name="j", axis=(0, 0, 0))
    with pytest.raises(ValueError, match="symmetric"):
        Body(mass=1.0, inertia=[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="one body per joint"):
        dataclasses.replace(good, bodies=good.bodies[:2])
    with pytest.raises(ValueError, match="invertible"):
        dataclasses.replace(good, coordinates=np.zeros((4, 4)))
    motor = Motor(kt=0.02, gear=50, resistance=1)
    with pytest.raises(ValueError, match="every actuated joint has a motor"):
        good.with_joint(0, motor=motor)


def test_design_task_naming_a_robot_overlay_round_trips(tmp_path):
    """A task whose model is an overlay writes it back as that file; it reloads the same chain."""
    pytest.importorskip("pinocchio")
    import tomli_w

    from repetita.design.task import load_task
    from repetita.models.robot_data import bundled_robot

    task_file = tmp_path / "task.toml"
    task_file.write_text(
        f'model = "{bundled_robot("scara.toml")}"\ninput_bound = [10.0, 10.0]\n'
        "[[waypoints]]\nq = [0.0, 0.5]\ndwell = 0.2\nmove = 1.4\n"
        "[[waypoints]]\nq = [1.0, 1.5]\ndwell = 0.2\nmove = 1.4\n"
    )
    task = load_task(task_file)
    assert isinstance(task.params, ChainParams)
    resolved = tmp_path / "resolved.toml"
    resolved.write_text(tomli_w.dumps(task.to_mapping()))
    again = load_task(resolved)
    assert again.params.digest() == task.params.digest()
