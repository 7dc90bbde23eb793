"""Reproductions of seed 002 (De Luca & Mataloni), §5: examples 1-3.

Fig. 6 (example 1, straight line eq. 31), Figs. 9-13 (effort transfer, torques),
Figs. 14-16 (example 2, parabola eq. 32) and Figs. 17-18 (singularity
avoidance, eqs. 33-34), all with the data of eqs. 28-30 and T_c = 0.025 s.
"""

import numpy as np
import pytest

from repetita.ilc.run import run_ilc
from repetita.models import deluca3r, motor_torques
from repetita.paths import parabola_path, singular_path, straight_path, task_rotation
from repetita.plants.cartesian import SingularityAvoidance
from repetita.plants.model_ilc import RedundantArmPlant


@pytest.fixture(scope="module")
def arm():
    return deluca3r()


@pytest.fixture(scope="module")
def example1(arm):
    return run_ilc(RedundantArmPlant(arm, straight_path()), "deluca", 10)


@pytest.fixture(scope="module")
def example2(arm):
    return run_ilc(RedundantArmPlant(arm, parabola_path()), "deluca", 10)


@pytest.fixture(scope="module")
def singular_runs(arm):
    off = run_ilc(RedundantArmPlant(arm, singular_path()), "deluca", 10)
    on = run_ilc(
        RedundantArmPlant(arm, singular_path(), avoidance=SingularityAvoidance()), "deluca", 10
    )
    return off, on


def test_fig6_tangential_and_normal_rms_fall_every_trial(example1):
    # Fig. 6: both RMS components decrease from trial to trial (no oscillation, the
    # point of the WCAM filtering in §3.2).
    assert example1.history.success  # ran every trial, never stopped for diverging
    for series in (example1.rms_error, example1.rms_tangential, example1.rms_normal):
        assert np.all(np.diff(series) < 0)


#: Trial 10 / trial 1 of the RMS error with eqs. 19, 27-30 as printed (docs/ilc.md,
#: "Readings examined"): 0.070 straight line, 0.138 parabola; four digits measured.
EQ30_TEN_TRIALS = {"straight": 0.0702, "parabola": 0.1382}


def _ten_trial_bound(result, name):
    # The ratio is deterministic and its integration converged: 4 or 16 RK substeps
    # per sample instead of 8 move it by less than 1e-5. The readings of the seed
    # examined in docs/ilc.md differ by 3 % and more (0.070 with W(1) as outer filter,
    # 0.072 with eq. 17's, 0.074 with eq. 17 for both), so a band of 1.5 % around
    # the measured figure tells the readings apart and keeps a margin of 1000 over
    # the integration error; halving eq. 30's k_α gives 0.279 / 0.373.
    assert result.final_over_initial == pytest.approx(EQ30_TEN_TRIALS[name], rel=0.015)


def test_fig6_eq30_as_printed_reaches_0070_in_ten_trials(example1):
    _ten_trial_bound(example1, "straight")


def test_fig14_eq30_as_printed_reaches_0138_in_ten_trials(example2):
    _ten_trial_bound(example2, "parabola")


@pytest.mark.xfail(
    strict=True,
    reason="Fig. 6 shows two orders of magnitude in ~10 trials; with eqs. 19, 27-30 as "
    "printed the simulation reaches 0.070 (trial 10 / trial 1; tangential 0.050, normal "
    "0.161) and levels off near 0.014; no reading of the text examined in docs/ilc.md "
    "('Readings examined') reaches 0.01",
)
def test_fig6_two_orders_of_magnitude_in_ten_trials(example1):
    assert example1.final_over_initial <= 0.01


def test_figs9_to_12_effort_moves_from_feedback_to_feedforward(example1):
    # Figs. 9-12: the feedback force u' shrinks and the learned v grows trial by trial.
    fb = [np.sqrt(np.mean(tr.feedback**2)) for tr in example1.history.trials]
    ff = [np.sqrt(np.mean(tr.feedforward**2)) for tr in example1.history.trials]
    assert np.all(np.diff(fb) < 0) and np.all(np.diff(ff) > 0)


def test_fig13_torques_are_transposed_generalised_forces(example1):
    # Fig. 13 plots u_θ = Tᵀ u (eq. 20): θ = T⁻¹ q, so u_θ · θ̇ = u · q̇ (same power).
    tr = example1.history.trials[-1]
    u, qd = tr.extras["u"], tr.extras["qd"]
    th_dot = np.linalg.solve(np.tril(np.ones((3, 3))), qd.T).T
    tau = tr.extras["torques"]
    assert np.allclose(tau, motor_torques(u))
    assert np.allclose(np.sum(tau * th_dot, 1), np.sum(u * qd, 1), atol=1e-9)


def test_fig14_parabola_error_falls_every_trial(example2):
    assert example2.history.success  # ran every trial, never stopped for diverging
    assert np.all(np.diff(example2.rms_error) < 0)


@pytest.mark.xfail(
    strict=True,
    reason="§5 says ten trials reduce the parabola's error to zero; the simulation with "
    "eqs. 19, 27-30 reaches 0.138 of trial 1 (tangential 0.076, normal 0.295), levelling "
    "off near 0.046, see docs/ilc.md ('Readings examined')",
)
def test_fig14_two_orders_of_magnitude_in_ten_trials(example2):
    assert example2.final_over_initial <= 0.01


def test_fig16_cartesian_forces_of_the_tenth_trial(example2):
    # §5 on Fig. 16: "an initial push in the x-direction, followed by a much steeper
    # increase in the y-direction ... with the lowering of the desired speed ... the
    # force needed is reduced". Forces in world axes: Rᵀ (v + u').
    tr = example2.history.trials[-1]
    R = task_rotation(tr.extras["tangent_angle"])
    F = np.einsum("kji,kj->ki", R, tr.u)
    kx, ky = np.argmax(np.abs(F[:, 0])), np.argmax(np.abs(F[:, 1]))
    assert kx < ky
    assert np.abs(F[:, 1]).max() > 2 * np.abs(F[:, 0]).max()
    assert np.linalg.norm(F[-1]) < 0.5 * np.linalg.norm(F, axis=1).max()


def _measures(result):
    H = np.concatenate([tr.extras["manipulability"] for tr in result.history.trials])
    qd = np.concatenate([tr.extras["qd"] for tr in result.history.trials])
    return H.min(), np.abs(qd).max()


def test_figs17_18_avoidance_raises_the_minimum_manipulability(arm, singular_runs):
    # Eq. 33 pushes along ∇H; over all ten trials the smallest H(q) must be larger
    # with it than without it. With eq. 34's numerator 0.025 the rise is 0.2 %
    # (0.09356 to 0.09373), which says little; with numerator 10 (not the seed's
    # datum, docs/ilc.md) it was measured at 44 % (0.0936 to 0.1345), so a rise below
    # 30 % means the term no longer climbs ∇H.
    off, on = singular_runs
    h_off, _ = _measures(off)
    h_on, _ = _measures(on)
    assert h_on > h_off
    strong = run_ilc(
        RedundantArmPlant(arm, singular_path(), avoidance=SingularityAvoidance(10.0)), "deluca", 10
    )
    h_strong, _ = _measures(strong)
    assert h_strong > 1.3 * h_off


@pytest.mark.xfail(
    strict=True,
    reason="Fig. 17 shows a collapse of manipulability without avoidance; in this simulation "
    "min H is 0.0936 (off) vs 0.0937 (on), the peak joint speed 0.71 rad/s in both; over "
    "30 trials min H rises to 0.125, and 0.5 s or 0.7 s timings do not collapse either",
)
def test_fig17_manipulability_collapses_without_avoidance(singular_runs):
    off, on = singular_runs
    (h_off, w_off), (h_on, w_on) = _measures(off), _measures(on)
    assert h_off < 0.5 * h_on and w_off > 2 * w_on
