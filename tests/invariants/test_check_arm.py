"""The conformance check over every preset, and proof that it can fail."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from repetita.models.arm import Arm
from repetita.models.check import check_arm
from repetita.models.presets import PRESETS, scara_params


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_conforms(name):
    report = check_arm(Arm(PRESETS[name]()))
    assert report.success, report.message


def test_vertical_relative_arm_with_springs_conforms():
    params = dataclasses.replace(scara_params(), gravity=9.81, angles="relative")
    params = params.with_link(1, stiffness=0.7, rest_angle=0.3, damping=0.05)
    report = check_arm(Arm(params))
    assert report.success, report.message


class _WrongJacobian(Arm):
    def jacobian(self, x):
        return super().jacobian(x) + 1e-4


class _WrongInverseDynamics(Arm):
    def inverse_dynamics(self, q, qd, qdd):
        return super().inverse_dynamics(q, qd, qdd) * 1.001


def test_check_detects_a_wrong_jacobian():
    report = check_arm(_WrongJacobian(scara_params()))
    assert not report["jacobian_vs_finite_differences"].passed
    assert report["energy_conservation"].passed


def test_check_detects_wrong_inverse_dynamics():
    report = check_arm(_WrongInverseDynamics(scara_params()))
    assert not report["inverse_dynamics_vs_simulation"].passed
    assert report.message.startswith("failed")


def test_energy_decays_with_damping_only(scara_arm):
    """With damping and no input, H is non-increasing (dissipation)."""
    from repetita.simulate import simulate

    x0 = scara_arm.state([0.5, -0.4], [1.0, -2.0])
    t = np.linspace(0, 1, 101)
    sim = simulate(scara_arm, x0, lambda tt: np.zeros((np.size(tt), 2)), t)
    H = scara_arm.energy(sim.x)
    # Allow integration round-off (1e-12 J) on a monotone decay.
    assert np.all(np.diff(H) <= 1e-12)
    assert H[-1] < 0.5 * H[0]
