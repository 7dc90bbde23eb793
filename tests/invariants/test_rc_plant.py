"""The simulated SCARA against independent computations."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from repetita.cycles import PeriodicInput
from repetita.floquet import floquet
from repetita.plants.model_rc import ScaraPlant, _split_link
from repetita.plants.rc_params import FlexibleLink, ScaraPlantParams
from repetita.rc.lifted import lifted_cycle


@pytest.fixture(scope="module")
def lifted(seed_cycle):
    return lifted_cycle(seed_cycle, 0.002)


@pytest.fixture(scope="module")
def nominal_plant(seed_cycle):
    return ScaraPlant(seed_cycle, ScaraPlantParams.nominal())


def test_rc_plant_matches_adaptive_integration(nominal_plant, seed_cycle):
    """Compiled RK4 cycle against scipy DOP853 with the same zero-order-hold input."""
    plant = nominal_plant
    plant.reset()
    ff = plant.initial_feedforward()
    X = plant.simulate(ff)
    arm = seed_cycle.arm
    hold = PeriodicInput(plant.t, ff, seed_cycle.period, hold="zoh")
    x = X[0]
    ref = [x]
    K = 400  # the first 0.8 s: the dwell and the start of the move
    for k in range(K):
        uk = hold(plant.t[k] + 1e-9)[0]
        sol = solve_ivp(
            lambda t, y, uk=uk: arm.cs_dynamics(y, uk).full().ravel(),
            (0, plant.dt),
            x,
            method="DOP853",
            rtol=1e-11,
            atol=1e-13,
        )
        x = sol.y[:, -1]
        ref.append(x)
    # RK4 with 1 ms steps: local error ~ (25/s · 1 ms)^5 relative; 1e-8 is ample.
    np.testing.assert_allclose(X[: K + 1], np.array(ref), atol=1e-8)


def test_rc_nominal_plant_follows_the_cycle(nominal_plant):
    """No mismatch, ideal sensors: the nominal input tracks the cycle to O(dt²) of the hold."""
    plant = nominal_plant
    plant.reset()
    trial = plant.run(plant.initial_feedforward())
    # Mid-sample inverse-dynamics input under a 2 ms hold: error of order
    # dt² · (jerk-driven acceleration change), far below 0.1 mm.
    assert (
        np.max(np.linalg.norm(trial.extras["end_effector"] - plant.reference_end_effector, axis=1))
        < 1e-4
    )


def test_rc_extra_stiffness_static_equilibrium(seed_cycle):
    """Constant voltages: the plant settles where the springs balance the motor torques."""
    p = ScaraPlantParams.nominal(extra_stiffness=(0.3, 1.0), gain_scale=(0.9, 1.1))
    plant = ScaraPlant(seed_cycle, p)
    u = np.array([0.2, -0.3])
    ff = np.tile(u, (plant.N, 1))
    for _ in range(12):  # 38 s: the slowest mode (about 0.25 /s) has died out
        trial = plant.run(ff)
    arm = seed_cycle.arm
    G = np.diag(arm.G) * np.array(p.gain_scale)
    k = np.array([arm.params.links[0].stiffness + 0.3, 1.0])
    np.testing.assert_allclose(trial.extras["q"][-1], G * u / k, rtol=1e-4)


def test_rc_flexible_split_keeps_mass_properties(seed_cycle):
    link = seed_cycle.arm.params.links[1]
    a, b = _split_link(link, 0.5)
    assert a.mass + b.mass == pytest.approx(link.mass, rel=1e-14)
    assert a.mass * a.com + b.mass * (a.length + b.com) == pytest.approx(
        link.mass * link.com, rel=1e-13
    )
    j = a.inertia + a.mass * a.com**2 + b.inertia + b.mass * (a.length + b.com) ** 2
    assert j == pytest.approx(link.inertia + link.mass * link.com**2, rel=1e-13)


def test_rc_stiff_flexible_link_approaches_rigid(seed_cycle, monkeypatch):
    """A very stiff hinge behaves like the rigid link (independent 3-body model)."""
    # The 3-body cycle takes longer to compile than to run once in the VM.
    monkeypatch.setenv("REPETITA_NO_COMPILE", "1")
    rigid = ScaraPlant(seed_cycle, ScaraPlantParams.nominal())
    flex = ScaraPlant(
        seed_cycle,
        ScaraPlantParams.nominal(
            flexible=FlexibleLink(frequency=60.0, damping_ratio=0.5), substeps=8
        ),
    )
    ff = rigid.initial_feedforward()
    a, b = rigid.run(ff), flex.run(ff)
    dev = np.max(np.linalg.norm(a.extras["end_effector"] - b.extras["end_effector"], axis=1))
    # A 60 Hz hinge deflects by (acceleration torque)/k_b ~ 1e-4 rad: below 0.5 mm.
    assert dev < 5e-4


def test_rc_lifted_monodromy_is_floquet(seed_cycle, lifted):
    """The product of the lifted step matrices is the Floquet monodromy (other grid)."""
    mono = floquet(seed_cycle).monodromy
    # Magnus-4 on 2 ms and on 3.2 ms steps: both converged far below 1e-7.
    np.testing.assert_allclose(lifted.monodromy, mono, atol=1e-7)


def test_rc_lifted_input_response_matches_simulation(lifted, nominal_plant):
    """Column of the lifted map G against a finite-difference nonlinear simulation."""
    plant = nominal_plant
    ff = plant.initial_feedforward()
    col = 2 * 60 + 1  # knot 60 (1.2 s, moving), input 2
    eps = 1e-3
    du = np.zeros_like(ff)
    du[:, 1] = lifted.basis[:, 60]
    plant.reset()
    base = plant.simulate(ff)[:-1, :2]
    plant.reset()
    bumped = plant.simulate(ff + eps * du)[:-1, :2]
    fd = (bumped - base) / eps
    scale = np.max(np.abs(lifted.G[:, :, col]))
    # Linearisation error O(eps) relative and the nominal cycle vs its ZOH
    # sampled version: 1 % of the largest response.
    np.testing.assert_allclose(fd, lifted.G[:, :, col], atol=1e-2 * scale)
