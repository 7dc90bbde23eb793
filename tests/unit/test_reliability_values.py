"""Values that once printed nonsense: loop settings, report sentences, Floquet verdicts near 1.

Each class has a property test over any float, so that a value nobody tried
cannot bring the nonsense back (issue 23: "shrinks to about nan %",
"spectral radius 1 < 1", a bandwidth of 1e100 blamed on "joint dampings").
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.fuzzing import examples

from repetita.plants.ilc_params import LOOP_SETTINGS, loop_setting_problem


@settings(max_examples=examples(80), deadline=None)
@given(
    name=st.sampled_from(sorted(LOOP_SETTINGS)),
    value=st.one_of(st.floats(), st.integers(-(10**400), 10**400)),
)
def test_a_loop_setting_is_accepted_exactly_within_its_range(name, value):
    largest = LOOP_SETTINGS[name][0]
    inside = not (isinstance(value, float) and math.isnan(value)) and 0 < value <= largest
    problem = loop_setting_problem(name, value)
    assert (problem is None) == inside, (value, problem)
    if problem is not None:
        assert "\n" not in problem and "nan" not in problem.replace(repr(value), "")


@settings(max_examples=examples(80), deadline=None)
@given(rho=st.floats())
def test_a_report_sentence_on_the_spectral_radius_never_prints_nonsense(rho):
    from repetita.report.build import _rho_sentence

    text = _rho_sentence(rho)
    valid = math.isfinite(rho) and rho >= 0
    if not valid:
        assert "no valid spectral radius" in text
        return
    assert "nan" not in text and "inf" not in text
    # A percentage that reads 100 % while the sentence says it shrinks is the
    # rounding the sentence must avoid; so is "1 < 1".
    assert "shrinks to about 100 %" not in text
    assert "ρ = 1 < 1" not in text
    assert ("Yes" in text) == (rho < 1)


def test_a_neutral_oscillator_over_a_long_period_is_undecided_not_stable():
    # |μ| = 1 exactly; over 1e6 s the product's round-off gave 1 − 8.3e-11, which
    # was reported as "open-loop stable".
    from repetita.floquet import PeriodicSystem, floquet

    A = np.array([[0.0, 1.0], [-1.0, 0.0]])
    system = PeriodicSystem(1e6, lambda t: np.broadcast_to(A, (np.size(t), 2, 2)), 2)
    result = floquet(system)
    assert not result.stable
    assert result.message.startswith("undecided"), result.message
    assert result.error_estimate >= abs(result.spectral_radius - 1.0)


def test_a_damped_cycle_far_from_one_keeps_its_verdict():
    # The round-off margin must not swallow a clear verdict.
    from repetita.floquet import PeriodicSystem, floquet

    A = np.array([[0.0, 1.0], [-1.0, -0.5]])
    system = PeriodicSystem(3.0, lambda t: np.broadcast_to(A, (np.size(t), 2, 2)), 2)
    result = floquet(system)
    assert result.stable and result.message.startswith("open-loop stable")


def test_a_learning_run_that_blows_up_at_once_says_so():
    # Before: "RMS error nan is more than 10x the best inf".
    from repetita.trials import run_learning

    class BlownUp:
        def initial_feedforward(self):
            return np.zeros((3, 1))

        def run(self, ff, index=0):
            from repetita.plants.protocol import Trial

            t = np.arange(3.0)
            nan = np.full((3, 1), np.nan)
            return Trial(index, t, ff, nan, nan, np.zeros((3, 1)), nan, {})

    class Law:
        def update(self, trial):
            return trial.feedforward

    hist = run_learning(BlownUp(), Law(), 3, progress=False)
    assert not hist.success
    assert "the simulation blew up" in hist.message and "inf" not in hist.message


def test_inverse_kinematics_of_a_chain_with_unbounded_joints_warns_nothing():
    # -inf + inf of a continuous joint's limits made numpy print a RuntimeWarning.
    from pathlib import Path

    from repetita.models.ik import inverse_kinematics
    from repetita.models.loader import load_arm

    pytest.importorskip("pinocchio")
    arm = load_arm(Path(__file__).parents[1] / "data" / "spatial4.xml")
    tip = arm.end_effector(np.full(arm.n, 0.1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = inverse_kinematics(arm, tip)
    assert np.linalg.norm(arm.end_effector(q) - tip) <= 1e-9  # the solver's own acceptance
