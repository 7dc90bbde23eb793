"""Unit tests of the design's task files, kinematics, move profiles and spectral stand-in."""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest
from scipy.linalg import expm

from repetita.design.joint_space import JointSpaceMoves
from repetita.design.spectral import expm_sx, magnus4_step, spectral_surrogate, surrogate_value
from repetita.design.task import default_task, inverse_kinematics, load_task
from repetita.errors import InputError
from repetita.models.presets import scara_params


def test_default_task_is_seed_section_3_2():
    # Seed 000, §3.2: pick (0.4, 0.1), place (-0.2, -1.2) rad, 0.2 s dwell, 1.4 s moves,
    # a 3.2 s cycle; §3.3: |u| <= 5 V, stiffness bounds 0.3 and 1.0 Nm/rad.
    task = default_task()
    np.testing.assert_array_equal(task.q, [[0.4, 0.1], [-0.2, -1.2]])
    assert [w.dwell for w in task.waypoints] == [0.2, 0.2]
    assert [w.move for w in task.waypoints] == [1.4, 1.4]
    assert task.period == pytest.approx(3.2, abs=1e-12)
    assert task.input_bound == (5.0, 5.0)
    np.testing.assert_array_equal(task.uncertainty.bounds, [0.3, 1.0])
    kinds = [s[0] for s in task.segments()]
    assert kinds == ["dwell", "move", "dwell", "move"]


@pytest.mark.parametrize("elbow", ["positive", "negative"])
def test_inverse_kinematics_reaches_the_point(elbow):
    # Independent check: the arm's own forward kinematics (CasADi graph of the model).
    from repetita.models import scara

    arm = scara()
    xy = np.array([0.45, -0.35])
    q = inverse_kinematics(arm.params, xy, elbow)
    np.testing.assert_allclose(arm.end_effector(q), xy, atol=1e-12)  # rounding only
    rel = q[1] - q[0]  # q2 is absolute on the SCARA
    assert np.sign(np.sin(rel)) == (1 if elbow == "positive" else -1)


def test_inverse_kinematics_of_seed_waypoints_round_trips():
    from repetita.models import scara

    arm = scara()
    for q in ([0.4, 0.1], [-0.2, -1.2]):
        xy = arm.end_effector(np.array(q))
        np.testing.assert_allclose(inverse_kinematics(arm.params, xy, "negative"), q, atol=1e-12)


def test_inverse_kinematics_rejects_unreachable_points():
    with pytest.raises(InputError, match="out of reach"):
        inverse_kinematics(scara_params(), [2.0, 0.0], "positive")
    with pytest.raises(InputError, match="elbow"):
        inverse_kinematics(scara_params(), [0.5, 0.0], "up")


def _write(tmp_path, text):
    path = tmp_path / "task.toml"
    path.write_text(text, encoding="utf-8")
    return path


CARTESIAN = """
model = "scara"
input_bound = [5.0, 4.0]
[[waypoints]]
name = "a"
xy = [0.45, -0.35]
elbow = "negative"
dwell = 0.1
move = 1.0
[[waypoints]]
q = [0.4, 0.1]
dwell = 0.0
move = 1.2
[design]
parametrization = "pwl"
pieces = 12
"""


def test_cartesian_task_file(tmp_path):
    task = load_task(_write(tmp_path, CARTESIAN))
    from repetita.models import scara

    np.testing.assert_allclose(scara().end_effector(task.q[0]), [0.45, -0.35], atol=1e-12)
    assert task.input_bound == (5.0, 4.0)
    assert task.period == pytest.approx(2.3)
    # A zero dwell leaves no rest interval.
    assert [s[0] for s in task.segments()] == ["dwell", "move", "move"]
    assert task.design.parametrization == "pwl" and task.design.pieces == 12


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("input_bound = [5.0, 4.0]", None),
        ("input_bound = [5.0, 4.0]\ncolour = 1", "unknown key 'colour'"),
        ('input_bound = "x"', "expected a number"),
        ("input_bound = -1.0", "must be positive"),
        ("input_bound = [5.0, 4.0]\ntarget_spectral_radius = 1.5", "must lie in"),
    ],
)
def test_task_file_errors(tmp_path, change, message):
    text = CARTESIAN.replace("input_bound = [5.0, 4.0]", change)
    if message is None:
        load_task(_write(tmp_path, text))
        return
    with pytest.raises(InputError, match=message):
        load_task(_write(tmp_path, text))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('xy = [0.45, -0.35]\nelbow = "negative"', "xy = [0.45, -0.35]", "needs 'elbow'"),
        ("q = [0.4, 0.1]", "q = [0.4, 0.1]\nxy = [0.1, 0.2]", "exactly one of"),
        ("q = [0.4, 0.1]", "q = [0.4]", "list of 2 numbers"),
        ("move = 1.2", "move = 0.0", "must be > 0"),
        ('parametrization = "pwl"', 'parametrization = "spline"', "parametrization must be"),
        ("pieces = 12", "pieces = 0", "positive integer"),
        ("pieces = 12", "pieces = 12\nsteps_per_move = 0", "steps_per_move must be a positive"),
        ("pieces = 12", "pieces = 12\nsteps_per_move = 2.5", "steps_per_move must be a positive"),
        ("pieces = 12", "pieces = 12\nsteps_per_move = 1001", "over the limit of 1000"),
    ],
)
def test_waypoint_and_design_errors(tmp_path, old, new, message):
    with pytest.raises(InputError, match=message):
        load_task(_write(tmp_path, CARTESIAN.replace(old, new)))


def test_moves_rest_at_both_ends_for_any_coefficients():
    # The bump s^3 (1-s)^3 has zero value, slope and curvature at s = 0, 1: the
    # rest constraints of parametrisation (b) hold exactly for every theta.
    task = default_task()
    par = JointSpaceMoves(task, coefficients=5)
    theta = np.random.default_rng(3).normal(0, 0.3, par.n_params)
    ends = [t0 for _, t0, d, _, _ in task.segments()] + [task.period - 1e-13]
    q, qd, qdd = par.joint_at(theta, ends)
    np.testing.assert_allclose(q, task.q[[0, 0, 1, 1, 0]], atol=1e-14)  # rounding only
    np.testing.assert_allclose(qd, 0.0, atol=1e-13)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-12)


def test_move_velocity_is_the_derivative_of_position():
    # Independent check of the symbolic derivatives: central differences of q(t).
    task = default_task()
    par = JointSpaceMoves(task, coefficients=4)
    theta = np.random.default_rng(4).normal(0, 0.2, par.n_params)
    t = np.linspace(0.25, 1.55, 7)
    h = 1e-5
    q_p, qd_p, _ = par.joint_at(theta, t + h)
    q_m, qd_m, _ = par.joint_at(theta, t - h)
    _, qd, qdd = par.joint_at(theta, t)
    # Central differences err by O(h^2 q''') ~ 1e-9 with h = 1e-5 s; rounding adds 1e-11/h.
    np.testing.assert_allclose((q_p - q_m) / (2 * h), qd, atol=1e-6)
    np.testing.assert_allclose((qd_p - qd_m) / (2 * h), qdd, atol=1e-5)


def test_zero_coefficients_give_the_quintic_cycle():
    # With theta = 0 the moves are the minimum-jerk quintics of repetita.cycles.rest_to_rest,
    # a separate implementation.
    from repetita.cycles import seed_cycle

    task = default_task()
    par = JointSpaceMoves(task)
    ref = seed_cycle()
    q, qd, qdd = par.joint_at(par.initial_guess(), ref.t)
    np.testing.assert_allclose(q, ref.q, atol=1e-12)
    np.testing.assert_allclose(qd, ref.qd, atol=1e-12)
    np.testing.assert_allclose(qdd, ref.qdd, atol=1e-10)


def test_expm_sx_matches_scipy():
    rng = np.random.default_rng(5)
    X = rng.normal(0, 0.7, (4, 4))
    E = cs.Function("e", [], [expm_sx(cs.DM(X))])()["o0"].full()
    # Taylor 8 after three halvings: truncation ~ (|X|/8)^9 / 9! < 1e-12 here.
    np.testing.assert_allclose(E, expm(X), rtol=1e-11, atol=1e-12)


def test_magnus_step_is_exact_for_constant_A():
    # For constant A the commutator vanishes: the step is expm(h A) exactly.
    A = np.random.default_rng(6).normal(0, 3.0, (4, 4))
    h = 0.03
    E = cs.Function("e", [], [magnus4_step(cs.DM(A), cs.DM(A), h)])()["o0"].full()
    np.testing.assert_allclose(E, expm(h * A), rtol=1e-11, atol=1e-13)


def test_surrogate_bounds_the_spectral_radius_and_converges():
    # Gelfand: rho <= ||P^k||^(1/k) for every k, with equality as k -> infinity.
    rng = np.random.default_rng(7)
    for _ in range(5):
        P = rng.normal(0, 0.4, (4, 4))
        rho = max(abs(np.linalg.eigvals(P)))
        values = [surrogate_value(P, s) for s in (2, 4, 8)]
        assert all(v >= rho * (1 - 1e-12) for v in values)
        # k = 256 leaves a factor (cond(V) sqrt(n))^(1/256) ~ 1.02 at most here.
        assert values[-1] == pytest.approx(rho, rel=0.03)
        J = cs.Function("j", [], [spectral_surrogate(cs.DM(P), 4)])()["o0"]
        assert float(np.exp(float(J))) == pytest.approx(values[1], rel=1e-12)


def test_resolved_task_round_trips(tmp_path):
    # The resolved settings written next to every result load back to the same task.
    import tomli_w

    from repetita.writers.design import _toml_safe

    task = default_task()
    path = tmp_path / "resolved.toml"
    path.write_text(tomli_w.dumps(_toml_safe(task.to_mapping())), encoding="utf-8")
    again = load_task(path)
    assert again.params == task.params
    assert again.waypoints == task.waypoints
    assert again.input_bound == task.input_bound
    assert again.design == task.design
    assert again.uncertainty == task.uncertainty
    assert again.target_spectral_radius == task.target_spectral_radius


def test_task_payload_mass_bounds(tmp_path):
    text = CARTESIAN.replace(
        "[design]", "[payload]\nmass = 0.2\nmass_bounds = [0.1, 0.4]\n[design]"
    )
    pu = load_task(_write(tmp_path, text)).uncertainty.payload
    assert pu.payload.mass == 0.2 and pu.mass_bounds == (0.1, 0.4)
    assert pu.bound == pytest.approx(0.2)  # the box m₀ ± b covers both bounds
    for table, message in (
        ("mass = 0.2", "mass_bounds"),
        ("mass = 0.2\nmass_bounds = [0.3, 0.4]", "lo <= mass <= hi"),
        ("mass_bounds = [0.0, 0.4]", "'mass' is missing"),
        ("mass = 0.2\nmass_bounds = [0.0, 0.4]\ncolour = 1", "unknown key 'colour'"),
    ):
        bad = CARTESIAN.replace("[design]", f"[payload]\n{table}\n[design]")
        with pytest.raises(InputError, match=message):
            load_task(_write(tmp_path, bad))
    robust = text.replace(
        'parametrization = "pwl"', 'parametrization = "pwl"\nobjective = "robust"'
    )
    with pytest.raises(InputError, match="needs stiffness parameters next to the"):
        load_task(_write(tmp_path, robust))


def test_steps_per_move_comes_from_the_task_file(tmp_path):
    """The [design] key sets the Magnus steps of the optimisation; the resolved task keeps it."""
    text = CARTESIAN.replace('parametrization = "pwl"', 'parametrization = "joint"')
    task = load_task(
        _write(tmp_path, text.replace("pieces = 12", "pieces = 12\nsteps_per_move = 12"))
    )
    par = JointSpaceMoves(task, coefficients=2)
    assert task.design.steps_per_move == 12 and par.steps == 12
    # Two moves of 12 steps each and one exact exponential per dwell.
    dwells = sum(kind == "dwell" for kind, *_ in task.segments())
    assert len(par.transition_steps(np.zeros(par.n_params))) == 2 * 12 + dwells
    assert task.to_mapping()["design"]["steps_per_move"] == 12
    assert load_task(_write(tmp_path, text)).design.steps_per_move == 30  # the default
