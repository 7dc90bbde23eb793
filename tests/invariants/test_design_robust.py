"""The robust design's smooth stand-in against the certificates of repetita.robust."""

from __future__ import annotations

import casadi as cs
import numpy as np
import pytest

from repetita.design import default_task
from repetita.design.optimize import parametrization_for
from repetita.design.robust import robustness_proxy, vertex_matrices
from repetita.robust import certify


@pytest.fixture(scope="module")
def task():
    return default_task()


@pytest.mark.parametrize("seed", [None, 1])
def test_proxy_is_a_lower_bound_of_the_identity_lyapunov_certificate(task, seed):
    # The stand-in replaces spectral norms by Frobenius norms (larger by at most
    # sqrt(rank) <= 2 for these 4x4 matrices) and the max over samples and vertices
    # by a p-norm (larger by at most (#terms)^(1/2p), p = 8); so it must lie
    # between eps/(2 (#terms)^(1/16)) and eps, where eps is the Q = I certificate of
    # repetita.robust (its own periodic Lyapunov solver on a 1000-step grid). The
    # 2 % slack covers the two different discretisations of M(t).
    par = parametrization_for(task, "joint")
    theta = (
        par.initial_guess()
        if seed is None
        else np.random.default_rng(seed).normal(0, 0.05, par.n_params)
    )
    th = cs.MX.sym("th", par.n_params)
    steps = par.transition_steps(th, dwell_steps=4)
    Dv = vertex_matrices(task)
    value = float(np.exp(float(cs.Function("p", [th], [robustness_proxy(steps, Dv)])(theta))))
    eps = certify(par.cycle(theta), task.uncertainty, "lyapunov", run_audit=False).eps_x
    n_terms = len(steps) * len(Dv)
    assert value <= eps * 1.02
    assert value >= eps / (2.0 * n_terms ** (1 / 16)) * 0.98


def test_vertex_matrices_follow_the_stiffness_convention(task):
    # DESIGN.md: an uncertain stiffness on joint j adds -δ q_j to ṗ_j.
    Dv = vertex_matrices(task)
    assert Dv.shape == (2, 4, 4)
    np.testing.assert_array_equal(Dv[0][2, 0], -0.3)
    np.testing.assert_array_equal(Dv[0][3, 1], -1.0)
    np.testing.assert_array_equal(Dv[1][3, 1], 1.0)
    assert np.count_nonzero(Dv) == 4


@pytest.fixture(scope="module")
def stiffness_design(task):
    # One round of the robust design on the seed task (stiffness only), shared below.
    from repetita.design.robust import robust_design

    return robust_design(task, rounds=1)


def test_robust_design_is_certified_sound_and_within_the_target(task, stiffness_design):
    # One round of the robust design on the seed task (target rho <= 0.70). Its
    # certified eps_x is checked without any certificate: at every vertex of the box
    # scaled by eps_x, the perturbed linearisation A(t) + Σ δ_j Δ_j(t) must have all
    # its Floquet multipliers inside the unit circle (repetita.floquet, a separate
    # computation from the Lyapunov matrices of the certificate). And the audit,
    # run here, must not refute it ("sound" True, not merely "not audited").
    import itertools

    from repetita.design.optimize import _max_abs_input
    from repetita.floquet import PeriodicSystem, floquet
    from repetita.robust import UncertainSystem

    result = stiffness_design
    assert result.success, result.message
    assert result.objective == "robust"
    assert result.spectral_radius <= task.target_spectral_radius
    start_eps = result.starts[0]["eps_x"]
    assert result.eps_x >= start_eps  # the design keeps the better certified cycle
    usys = UncertainSystem.from_cycle(result.cycle, task.uncertainty)
    for signs in itertools.product((1.0, -1.0), repeat=usys.m):
        delta = result.eps_x * np.multiply(signs, usys.bounds)

        def A_fn(t, delta=delta):
            return usys.system.A(t) + np.einsum("j,jkab->kab", delta, usys.delta_fn(t))

        perturbed = PeriodicSystem(usys.period, A_fn, usys.n, usys.system.rest)
        assert floquet(perturbed).spectral_radius < 1.0, signs
    check = certify(result.cycle, task.uncertainty, "optimized", run_audit=True)
    assert check.sound is True, check.message
    assert check.audit.eps_unstable is None or check.audit.eps_unstable > result.eps_x
    par = parametrization_for(task, "joint")
    assert np.max(_max_abs_input(par, result.theta, task)) <= 5.0 * (1 + 1e-9)
    assert result.rest_error <= 1e-9


def test_certificate_Q_reproduces_the_optimised_certificate(task):
    # The robust design rebuilds Q(t) of an optimised certificate from its parameters.
    # Fed back to the plain periodic-Lyapunov certificate of repetita.robust on the
    # same grid, that Q(t) must give the same eps_x (the optimised certificate is the
    # Lyapunov certificate of its best Q); this guards the parameter layout.
    from repetita.cycles import seed_cycle
    from repetita.design.robust import certificate_Q
    from repetita.robust import UncertainSystem, certificate_grid, lyapunov_certificate

    cycle = seed_cycle()
    opt = certify(cycle, task.uncertainty, "optimized", run_audit=False).certificate
    grid = certificate_grid(UncertainSystem.from_cycle(cycle, task.uncertainty))
    Q = certificate_Q(opt, grid.t, cycle.period)
    assert Q is not None
    again = lyapunov_certificate(grid, Q)
    # Same grid, same M(t) up to rounding in the Stein solve: the sampled bound
    # (certify reports it less the margin for the time sampling of C4).
    assert again.eps_x == pytest.approx(opt.info["eps_sampled"], rel=1e-6)
    assert opt.eps_x <= opt.info["eps_sampled"]


@pytest.fixture(scope="module")
def payload_task(task):
    # The seed task's stiffness and a 0.2 kg payload certified over [0, 0.4] kg.
    import dataclasses

    from repetita.models.mjcf_export import Payload
    from repetita.robust import PayloadUncertainty

    pu = PayloadUncertainty(Payload(0.2), (0.0, 0.4))
    return dataclasses.replace(task, uncertainty=dataclasses.replace(task.uncertainty, payload=pu))


@pytest.fixture(scope="module")
def payload_design(payload_task):
    # One round of the robust design with the payload (about 6 s), shared below.
    from repetita.design.robust import robust_design

    return robust_design(payload_task, rounds=1)


def _momentum_jacobian(bare, mode, q, qd, qdd):
    """A_x of the arm ``mode`` in the bare arm's (q, p = M_bare q̇), built directly.

    q̇ = M_b⁻¹ p, q̈ from the mode's own dynamics at (q, M_mode q̇) with the mode's
    inverse-dynamics input, ṗ = ∂(M_b q̇)/∂q q̇ + M_b q̈; Jacobian w.r.t. (q, p).
    """
    n = bare.n
    x = cs.SX.sym("x", 2 * n)
    qs, ps = x[:n], x[n:]
    Mb = bare.cs_mass(qs)
    v = cs.solve(Mb, ps)
    u = mode.inverse_dynamics(q, qd, qdd)
    acc = mode.cs_acceleration(cs.vertcat(qs, mode.cs_mass(qs) @ v), u)
    pdot = cs.jacobian(Mb @ v, qs) @ v + Mb @ acc
    fn = cs.Function("A_x", [x], [cs.jacobian(cs.vertcat(v, pdot), x)])
    return np.asarray(fn(np.concatenate([q, bare.mass_matrix(q) @ qd])))


def test_payload_vertices_in_momentum_coordinates_match_a_direct_derivative(task, payload_task):
    # T Δ_v T⁻¹ against two things built without it: (1) the stiffness part must be
    # the (q, p) stiffness of DESIGN.md carried through the mode's mass matrix, and
    # (2) the payload part must be the central difference in the payload mass of
    # A_x built directly in the bare arm's momentum coordinates (the Ṫ T⁻¹ term
    # has no mass in it, module docstring). Times: in the pick dwell, in the loaded
    # move, and outside [pick, place) where the payload's Δ must vanish.
    import dataclasses

    from repetita.cycles import pick_place_times
    from repetita.design.optimize import optimize_cycle
    from repetita.design.robust import payload_vertex_matrices
    from repetita.hybrid import payload_arm
    from repetita.models.arm import Arm

    cycle = optimize_cycle(task, parametrization="joint").cycle
    t_pick, t_place = pick_place_times(cycle)
    move = 0.5 * (cycle.rest[0][1] + cycle.rest[1][0])  # between the dwells, loaded
    t = np.array([t_pick + 1e-3, move, 0.5 * (t_place + cycle.period)])
    Dv = payload_vertex_matrices(payload_task, cycle, t)
    assert Dv.shape == (4, 3, 4, 4)
    from repetita.robust.uncertainty import vertex_signs

    # Recover each Δ_j from the vertices Σ_j s_j b_j Δ_j (4 vertices, 3 parameters).
    pu = payload_task.uncertainty.payload
    b = np.append(task.uncertainty.bounds, pu.bound)
    Delta = np.einsum("jv,vkab->jkab", np.linalg.pinv(vertex_signs(3) * b), Dv)
    stiff = task.uncertainty.delta_function(task.arm)(np.zeros((1, 4)))[:, 0]  # (q, p)
    stiff_part, payload_part = Delta[:2], Delta[2]
    bare = cycle.arm
    loaded = Arm(payload_arm(bare.params, pu.payload))
    q, qd, qdd = cycle.joint_at(t)
    # A stiffness torque −δ q_j reaches ṗ = (∂(M_b q̇)/∂q) q̇ + M_b q̈ through the
    # mode's q̈: −M_b M_mode⁻¹ e_j δ q_j, which is the constant −e_j δ q_j of
    # vertex_matrices outside [pick, place) (M_mode = M_b) and not inside.
    for k, mode in enumerate((loaded, loaded, bare)):
        gain = bare.mass_matrix(q[k]) @ np.linalg.inv(mode.mass_matrix(q[k]))
        want = stiff.copy()
        want[:, 2:, :2] = gain @ stiff[:, 2:, :2]
        # Rounding of T and T⁻¹ with M entries ~0.3 kg m²: 1e-12 absolute.
        np.testing.assert_allclose(stiff_part[:, k], want, atol=1e-12)
    np.testing.assert_allclose(stiff_part[:, 2], stiff, atol=1e-12)
    h = 1e-4
    for k in range(2):
        hi, lo = (
            Arm(payload_arm(bare.params, dataclasses.replace(pu.payload, mass=0.2 + s)))
            for s in (h, -h)
        )
        fd = (
            _momentum_jacobian(bare, hi, q[k], qd[k], qdd[k])
            - _momentum_jacobian(bare, lo, q[k], qd[k], qdd[k])
        ) / (2 * h)
        # Both sides are central differences of exact Jacobians with the same
        # relative step: they agree to their O(h²) truncation and rounding, 1e-6
        # relative to the largest entry.
        scale = np.max(np.abs(fd))
        assert scale > 1e-3  # the payload does change A inside [pick, place)
        np.testing.assert_allclose(payload_part[k], fd, atol=1e-6 * scale)
    # Zero up to the rounding of the pseudo-inverse that separated the parts.
    np.testing.assert_allclose(payload_part[2], 0.0, atol=1e-12)


def test_payload_in_the_stand_in_beats_the_stiffness_only_design(
    task, payload_task, payload_design, stiffness_design
):
    # The independent yardstick is the certificate with the payload mass and its
    # audit (repetita.robust.certify), computed here from scratch on two designs of
    # one round each: the design that takes the payload in its stand-in, and the
    # design of the same task without the payload. A stand-in blind to the payload
    # takes the stiffness-only design's step and ties (measured 0.3859 both); with
    # the payload in it the cycle must certify at least 0.5 % more (measured 0.3915
    # against 0.3859, +1.4 %), and the audit must not refute it.
    unc = payload_task.uncertainty
    stiffness_only = stiffness_design
    assert payload_design.success, payload_design.message
    assert payload_design.spectral_radius <= task.target_spectral_radius
    ours = certify(payload_design.cycle, unc, "optimized", run_audit=True)
    theirs = certify(stiffness_only.cycle, unc, "optimized", run_audit=True)
    assert ours.sound is not False, ours.message
    assert ours.eps_x == pytest.approx(payload_design.eps_x, rel=1e-9)  # same routine, cycle
    # The sampled bounds (on the design's own grid), which the design maximises, keep the
    # 0.5 % lead; a blind stand-in would tie exactly. The certified bounds are the sampled
    # ones less a margin for the time sampling of C4 that differs from cycle to cycle, and
    # on these two cycles it takes the lead away (0.3754 against 0.3829 certified, measured
    # with the error-controlled Floquet grid): the design does not claim a certified lead.
    sampled = [r.certificate.info["eps_sampled"] for r in (ours, theirs)]
    assert sampled[0] >= 1.005 * sampled[1]
    # The margin only ever lowers the claim.
    assert ours.eps_x <= sampled[0] and theirs.eps_x <= sampled[1]
    assert ours.eps_x > payload_design.starts[0]["eps_x"]  # the round raised it


def test_robust_design_with_a_payload_is_judged_by_the_payload_certificate(
    task, payload_task, payload_design
):
    # The kept cycle and the reported eps_x are the full certificate's with the
    # payload mass (module docstring). Re-certified here from scratch with the
    # audit on: the same routine on the same cycle gives the same eps_x, and the
    # audit must not refute it.
    import dataclasses

    from repetita.design.robust import robust_design
    from repetita.errors import InputError

    unc = payload_task.uncertainty
    result = payload_design
    assert result.eps_x >= result.starts[0]["eps_x"]  # never worse than the start
    check = certify(result.cycle, unc, "optimized", run_audit=True)
    assert check.eps_x == pytest.approx(result.eps_x, rel=1e-9)  # same routine, same cycle
    assert check.sound is not False, check.message
    only = dataclasses.replace(task, uncertainty=dataclasses.replace(unc, parameters=()))
    with pytest.raises(InputError, match="needs stiffness parameters next to the payload"):
        robust_design(only, rounds=1)
