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


def test_robust_design_is_certified_sound_and_within_the_target(task):
    # One round of the robust design on the seed task (target rho <= 0.70). The
    # returned cycle is re-certified from scratch with the audit switched on: the
    # audit's Floquet multipliers of vertex and random systems must not refute it.
    from repetita.design.optimize import _max_abs_input
    from repetita.design.robust import robust_design

    result = robust_design(task, rounds=1)
    assert result.success, result.message
    assert result.objective == "robust"
    assert result.spectral_radius <= task.target_spectral_radius
    start_eps = result.starts[0]["eps_x"]
    assert result.eps_x >= start_eps  # the design keeps the better certified cycle
    check = certify(result.cycle, task.uncertainty, "optimized", run_audit=True)
    assert check.eps_x == pytest.approx(result.eps_x, rel=1e-9)  # same routine, same cycle
    assert check.sound is not False, check.message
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
    # Same grid, same M(t) up to rounding in the Stein solve.
    assert again.eps_x == pytest.approx(opt.eps_x, rel=1e-6)


def test_robust_design_with_a_payload_is_judged_by_the_payload_certificate(task):
    # Stiffness of the seed task and a 0.2 kg payload in [0, 0.4] kg. The
    # stand-in sees the stiffness only; the kept cycle and the reported eps_x
    # are the full certificate's with the payload mass (module docstring).
    # Re-certified here from scratch with the audit on: the same routine on the
    # same cycle gives the same eps_x, and the audit must not refute it.
    import dataclasses

    from repetita.design.robust import robust_design
    from repetita.errors import InputError
    from repetita.models.mjcf_export import Payload
    from repetita.robust import PayloadUncertainty

    pu = PayloadUncertainty(Payload(0.2), (0.0, 0.4))
    unc = dataclasses.replace(task.uncertainty, payload=pu)
    loaded = dataclasses.replace(task, uncertainty=unc)
    result = robust_design(loaded, rounds=1)
    assert result.success, result.message
    assert result.spectral_radius <= task.target_spectral_radius
    assert result.eps_x >= result.starts[0]["eps_x"]  # never worse than the start
    check = certify(result.cycle, unc, "optimized", run_audit=True)
    assert check.eps_x >= result.eps_x * (1 - 1e-9)
    assert check.sound is not False, check.message
    # The payload is in the figure: without it the same cycle certifies more
    # (measured 0.393 against 0.386).
    bare = certify(result.cycle, task.uncertainty, "optimized", run_audit=False)
    assert bare.eps_x > result.eps_x * 1.001
    only = dataclasses.replace(task, uncertainty=dataclasses.replace(unc, parameters=()))
    with pytest.raises(InputError, match="stiffness or matrix parameters"):
        robust_design(only, rounds=1)
