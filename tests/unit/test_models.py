"""Arm models: presets against the equations they come from, and model files."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.models import load_arm, motor_torques
from repetita.models.presets import deluca3r_params, scara_params


def test_deluca3r_mass_matrix_equals_eq21_entry_by_entry(deluca_arm):
    """Seed 002, eq. 21 with data (28), written out by hand here."""
    m, l, d, inertia = 10.0, 0.5, 0.25, 0.2083
    rng = np.random.default_rng(1)
    for q in rng.uniform(-np.pi, np.pi, (10, 3)):
        q1, q2, q3 = q
        b11 = inertia + m * d**2 + 2 * m * l**2
        b12 = (m * d + m * l) * l * np.cos(q2 - q1)
        b13 = m * d * l * np.cos(q3 - q1)
        b22 = inertia + m * d**2 + m * l**2
        b23 = m * d * l * np.cos(q3 - q2)
        b33 = inertia + m * d**2
        expected = np.array([[b11, b12, b13], [b12, b22, b23], [b13, b23, b33]])
        # Both are a handful of floating-point operations: round-off only.
        np.testing.assert_allclose(deluca_arm.mass_matrix(q), expected, rtol=1e-13, atol=1e-13)


def test_deluca3r_velocity_terms_match_eq22(deluca_arm):
    """Seed 002, eq. 22: h(q, q̇) from the inverse dynamics with q̈ = 0."""
    m, l, d = 10.0, 0.5, 0.25
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 3)
        qd = rng.normal(size=3)
        s21, s31, s32 = np.sin(q[1] - q[0]), np.sin(q[2] - q[0]), np.sin(q[2] - q[1])
        h = np.array(
            [
                -(m * d + m * l) * l * s21 * qd[1] ** 2 - m * d * l * s31 * qd[2] ** 2,
                (m * d + m * l) * l * s21 * qd[0] ** 2 - m * d * l * s32 * qd[2] ** 2,
                m * d * l * s31 * qd[0] ** 2 + m * d * l * s32 * qd[1] ** 2,
            ]
        )
        np.testing.assert_allclose(deluca_arm.inverse_dynamics(q, qd, np.zeros(3)), h, atol=1e-12)


def test_deluca3r_task_jacobian_is_eq23(deluca_arm):
    q = np.array([0.3, -0.7, 1.9])
    expected = 0.5 * np.array([-np.sin(q), np.cos(q)])
    np.testing.assert_allclose(deluca_arm.task_jacobian(q), expected, atol=1e-15)


def test_scara_mass_matrix_is_the_design_formula(scara_arm):
    """DESIGN.md's M(q) for the SCARA with absolute q2 (Table 1 data)."""
    J1, J2, m1, m2, l1, lg1, lg2 = 0.0233, 0.0871, 0.809, 1.599, 0.410, 0.070, 0.325
    q = np.array([0.4, -1.2])
    c = np.cos(q[1] - q[0])
    expected = np.array(
        [[J1 + m1 * lg1**2 + m2 * l1**2, m2 * l1 * lg2 * c], [m2 * l1 * lg2 * c, J2 + m2 * lg2**2]]
    )
    np.testing.assert_allclose(scara_arm.mass_matrix(q), expected, rtol=1e-14)


def _without_table_damping(arm):
    """The same arm with each motor's damping left to its data, D = kt² g² / R."""
    import dataclasses

    from repetita.models.arm import Arm

    params = arm.params
    for j, link in enumerate(params.links):
        params = params.with_link(j, motor=dataclasses.replace(link.motor, damping=None))
    return Arm(params)


@pytest.mark.parametrize("table", [True, False], ids=["table-1-damping", "motor-data-damping"])
@pytest.mark.parametrize("joint", [0, 1])
def test_scara_motor_turns_at_its_back_emf_speed(scara_arm, joint, table):
    """A DC motor driven at U with no load turns where its back-EMF meets U.

    Motor side, ω_m = U / k_e with k_e = k_t = 25.9 mV s/rad (RE30 data sheet,
    seed 000 Table 1); at the joint ω = U / (k_t g). There the arm's generalised
    force on that joint, G u − D q̇ (the spring relaxed, M(q) independent of the
    joint's own angle for this velocity), must vanish: the model's gain G and its
    damping D, both from the model, against the motor's own speed constant.
    With Table 1's μ the tolerance is 1 % (μ is kt² g² / R rounded: μ₂ = 0.56 for
    0.556); with the damping left to the motor data the balance is exact, so
    only round-off of a few products remains.
    """
    arm = scara_arm if table else _without_table_damping(scara_arm)
    tol = 0.01 if table else 1e-12
    gear = (82.5, 22.5)[joint]
    U = 12.0
    omega = U / (25.9e-3 * gear)
    q = np.array([lk.rest_angle for lk in arm.params.links])
    qd = np.zeros(2)
    qd[joint] = omega
    u = np.zeros(2)
    u[joint] = U
    pdot = arm.dynamics(arm.state(q, qd), u)[2 + joint]
    drive = np.diag(arm.G)[joint] * U
    assert abs(pdot) <= tol * drive
    # And at half that speed the motor still accelerates the joint by half its drive.
    qd[joint] = 0.5 * omega
    pdot_half = arm.dynamics(arm.state(q, qd), u)[2 + joint]
    assert pdot_half == pytest.approx(0.5 * drive, rel=2 * tol)


def test_scara_spring_holds_dwell_with_constant_voltage(scara_arm):
    """At rest at q1 the spring torque k1 q1 is balanced by G1 u1; joint 2 needs none."""
    u = scara_arm.inverse_dynamics([0.4, 0.1], [0, 0], [0, 0])
    np.testing.assert_allclose(u, [1.6 * 0.4 / (25.9e-3 * 82.5 / 0.611), 0.0], atol=1e-14)


def test_momentum_round_trip_and_end_effector(scara_arm):
    q, qd = np.array([0.2, -0.5]), np.array([0.7, -1.1])
    p = scara_arm.momentum(q, qd)
    np.testing.assert_allclose(p, scara_arm.mass_matrix(q) @ qd, rtol=1e-14)
    np.testing.assert_allclose(scara_arm.velocity(q, p), qd, rtol=1e-13)
    ee = scara_arm.end_effector(q)
    np.testing.assert_allclose(
        ee, [0.41 * np.cos(0.2) + 0.45 * np.cos(-0.5), 0.41 * np.sin(0.2) + 0.45 * np.sin(-0.5)]
    )


def test_batch_evaluation_matches_pointwise(scara_arm):
    rng = np.random.default_rng(3)
    x = rng.normal(size=(7, 4))
    A = scara_arm.jacobian(x)
    assert A.shape == (7, 4, 4)
    for k in range(7):
        np.testing.assert_array_equal(A[k], scara_arm.jacobian(x[k]))


def test_motor_torques_is_T_transpose():
    u = np.array([1.0, 2.0, 3.0])
    # u_θ = Tᵀ u with T lower-triangular ones (eq. 20): u_θ,i = Σ_{k≥i} u_k.
    np.testing.assert_allclose(motor_torques(u), [6.0, 5.0, 3.0])


def test_relative_angles_give_the_same_physics():
    """The SCARA in relative angles: same energy for the same physical motion."""
    import dataclasses

    from repetita.models.arm import Arm

    absolute = Arm(scara_params())
    relative = Arm(dataclasses.replace(scara_params(), angles="relative"))
    q_abs, qd_abs = np.array([0.4, -0.3]), np.array([0.5, 1.0])
    q_rel = np.array([q_abs[0], q_abs[1] - q_abs[0]])
    qd_rel = np.array([qd_abs[0], qd_abs[1] - qd_abs[0]])
    e_abs = absolute.energy(absolute.state(q_abs, qd_abs))
    e_rel = relative.energy(relative.state(q_rel, qd_rel))
    np.testing.assert_allclose(e_abs, e_rel, rtol=1e-13)
    np.testing.assert_allclose(
        absolute.end_effector(q_abs), relative.end_effector(q_rel), atol=1e-15
    )


def test_model_toml_round_trip(tmp_path):
    import tomli_w

    from repetita.models.loader import params_to_mapping

    path = tmp_path / "arm.toml"
    path.write_text(tomli_w.dumps(params_to_mapping(deluca3r_params())))
    arm = load_arm(path)
    assert arm.params == deluca3r_params()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            'name = "x"\nfoo = 1\n[[links]]\nmass=1\nlength=1\ncom=0.5\ninertia=0.1\n',
            "unknown key 'foo'",
        ),
        ("[[links]]\nmass=1\nlength=1\ncom=0.5\n", "key 'inertia' is missing"),
        ("[[links]]\nmass=1\nlength=1\ncom=0.5\ninertia=0.1\nspring=2\n", "unknown key 'spring'"),
        ("[[links]]\nmass=-1\nlength=1\ncom=0.5\ninertia=0.1\n", "mass"),
        ("[[links]]\nmass=1\nlength=1\ncom=0.5\ninertia=0.1\nmotor={kt=1}\n", "motor"),
        ("links = 3\n", "non-empty array"),
    ],
)
def test_bad_model_files_name_the_problem(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        load_arm(path)


def test_unknown_preset():
    with pytest.raises(InputError, match="unknown model 'puma'"):
        load_arm("puma")
