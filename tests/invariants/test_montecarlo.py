"""The Monte Carlo of perturbed plants against the Floquet analysis and the audit."""

import numpy as np
import pytest

from repetita.cycles import seed_cycle
from repetita.floquet import PeriodicSystem, floquet
from repetita.robust import SEED_UNCERTAINTY, certify
from repetita.robust.montecarlo import monte_carlo


@pytest.fixture(scope="module")
def cycle():
    return seed_cycle()


@pytest.fixture(scope="module")
def robust(cycle):
    return certify(cycle, SEED_UNCERTAINTY, "optimized", run_audit=True)


def test_zero_box_every_plant_is_the_nominal_run(cycle):
    # With ε = 0 and no knock, every sample is the nominal plant: the same
    # compiled step on the same state, so the runs agree to the last bit.
    nominal = monte_carlo(cycle, None, 0.0, n_samples=1, cycles=3)
    mc = monte_carlo(cycle, SEED_UNCERTAINTY, 0.0, n_samples=5, cycles=3, batch=2)
    np.testing.assert_array_equal(mc.gripper, np.repeat(nominal.gripper, 5, axis=0))
    assert mc.fraction_recovered == 1.0 and np.all(mc.recover_cycles == 0)
    # The held input follows the cycle to O(dt²): the nominal gripper is within
    # 10 µm of the desired pick and place (measured 1.6e-6 m).
    assert nominal.deviation.max() < 1e-5


def test_small_knock_decays_at_the_floquet_spectral_radius(cycle):
    # A knock of 1e-5 rad stays in the linear regime; its gripper deviation
    # after k cycles falls like ρᵏ once the second multiplier's share has died out.
    rho = floquet(PeriodicSystem.from_cycle(cycle)).spectral_radius
    nominal = monte_carlo(cycle, None, 0.0, n_samples=1, cycles=25)
    knocked = monte_carlo(cycle, None, 0.0, n_samples=2, cycles=25, knock_q=1e-5, seed=3)
    d = np.linalg.norm(knocked.gripper - nominal.gripper, axis=-1).max(axis=-1)
    ratio = d[:, -1] / d[:, -2]
    # 1 %: the zero-order hold at 2 ms moves ρ by O(dt²) and after 25 cycles
    # the next multiplier's contribution is small (measured 5e-5 relative).
    np.testing.assert_allclose(ratio, rho, rtol=1e-2)


def test_the_audits_unstable_vertex_does_not_recover(cycle, robust):
    # The audit's unstable system at 1.5 × its ε: the plant there, knocked by
    # 1 mrad, drifts away; the mirror vertex and the same vertex at half the
    # certified ε settle within 1 mm. Only the audit's δ is shared: the
    # simulation is nonlinear, with the matched feedforward.
    a = robust.audit
    assert a.eps_unstable is not None and robust.eps_x < a.eps_unstable
    unit = a.worst_delta / a.eps_unstable
    deltas = [1.5 * a.eps_unstable * unit, -1.5 * a.eps_unstable * unit, 0.5 * robust.eps_x * unit]
    mc = monte_carlo(cycle, SEED_UNCERTAINTY, deltas=deltas, cycles=20, knock_q=1e-3)
    assert list(mc.settled) == [False, True, True]
    assert mc.final_change[0] > 1e-3


def test_inside_the_certificate_every_sampled_plant_settles(cycle, robust):
    mc = monte_carlo(
        cycle,
        SEED_UNCERTAINTY,
        robust.eps_x,
        n_samples=40,
        cycles=10,
        knock_q=0.01,
        friction=(0.18, 0.05),
        eps_x=robust.eps_x,
    )
    assert mc.fraction_settled == 1.0
    assert mc.to_dict()["eps_x"] == robust.eps_x
    fig = mc.plot()
    assert "ε_x" in fig.axes[0].get_title()


def test_bad_arguments(cycle):
    with pytest.raises(ValueError, match="sampling"):
        monte_carlo(cycle, SEED_UNCERTAINTY, 0.1, sampling="corners")
    with pytest.raises(ValueError, match="whole number"):
        monte_carlo(cycle, SEED_UNCERTAINTY, 0.1, dt=0.003)
    with pytest.raises(ValueError, match="feedforward"):
        monte_carlo(cycle, SEED_UNCERTAINTY, 0.1, feedforward="learned")


def test_audit_monte_carlo_settles_exactly_where_the_floquet_multipliers_say(cycle, robust):
    # Vertices at 1.5 × the audit's first unstable ε: whether a nonlinear plant
    # with friction and a 10 mrad knock settles is decided independently by the
    # Floquet multipliers of its linearised system (ρ ≈ 1.26 or ≈ 0.5 at the
    # four vertices of the seed cycle): 30 cycles at ρ = 1.26 grow a knock ~1000×.
    from repetita.robust import UncertainSystem, monte_carlo_audit

    eps = 1.5 * robust.audit.eps_unstable
    out = monte_carlo_audit(
        robust, cycle, SEED_UNCERTAINTY, 16, eps=eps, sampling="vertices", cycles=30, seed=1
    )
    mc = out.monte_carlo
    usys = UncertainSystem.from_cycle(cycle, SEED_UNCERTAINTY)
    rho = np.array([floquet(usys.perturbed(d)).spectral_radius for d in mc.deltas])
    assert np.any(rho > 1) and np.any(rho < 1)  # both kinds of vertex were drawn
    assert list(mc.settled) == list(rho < 1)
    assert mc.friction == (0.18, 0.05)  # the compiled SCARA plant's friction, by default
    d = out.to_dict()["monte_carlo"]
    assert d["eps"] == eps and d["eps_x"] == robust.eps_x
    assert d["fraction_settled"] == float(np.mean(rho < 1))


def test_audit_monte_carlo_at_zero_box_every_knocked_plant_recovers(cycle, robust):
    # ε = 0: every plant is the nominal arm with friction and a knock; the
    # nominal cycle is stable (ρ ≈ 0.62) and the linear recovery prediction
    # from a 10 mrad knock is a few cycles, so all recover within 10.
    from repetita.robust import monte_carlo_audit

    mc = monte_carlo_audit(robust, cycle, SEED_UNCERTAINTY, 20, eps=0.0).monte_carlo
    assert np.all(mc.deltas == 0) and mc.fraction_recovered == 1.0
    assert mc.knocks[:, :2].max() > 5e-3  # the knocks were drawn, ±10 mrad
