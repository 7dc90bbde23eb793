"""Robustness on a spatial chain: the uncertainty matrices and a certificate with its audit.

The arm is the 4-joint MJCF test arm (a skew hinge, a slide, two hinges) with
springs and dampers on every joint, on a rest-to-rest cycle.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from repetita.cycles import rest_to_rest
from repetita.models import Arm
from repetita.models.robot_files import chain_from_file
from repetita.robust.api import certify
from repetita.robust.uncertainty import UncertainParameter, Uncertainty

DATA = Path(__file__).resolve().parent.parent / "data"
SPRINGS = {
    "hinge_skew": {"stiffness": 20.0, "damping": 2.0},
    "slide": {"stiffness": 200.0, "damping": 10.0},
    "hinge_x": {"stiffness": 5.0, "damping": 0.3},
    "hinge_y": {"stiffness": 2.0, "damping": 0.1},
}
UNCERTAINTY = Uncertainty(
    (
        UncertainParameter("stiffness", 2.0, joint=0),
        UncertainParameter("damping", 0.05, joint=3),
        UncertainParameter("stiffness", 20.0, joint=1),
    )
)


@pytest.fixture(scope="module")
def cycle():
    params = chain_from_file(DATA / "spatial4.xml", tip="tool", joints=SPRINGS, gravity=(0, 0, 0))
    arm = Arm(params)
    return rest_to_rest(arm, [np.zeros(4), np.array([0.5, 0.05, -0.4, 0.6])], dwell=0.1, move=0.5)


def test_uncertainty_matrices_are_the_change_of_the_exact_jacobian(cycle):
    """The chain is affine in stiffness and damping: Δ_j = (A(k + δ) − A(k)) / δ exactly."""
    arm = cycle.arm
    x = cycle.x[::50]
    Delta = UNCERTAINTY.delta_function(arm)(x)
    A0 = arm.jacobian(x)
    for i, p in enumerate(UNCERTAINTY.parameters):
        joint = arm.params.joints[p.joint]
        field = p.kind
        moved = Arm(arm.params.with_joint(p.joint, **{field: getattr(joint, field) + 0.5}))
        diff = (moved.jacobian(x) - A0) / 0.5
        # Affine in the parameter: only round-off of A (~1e-15 of its size) remains.
        assert np.max(np.abs(diff - Delta[i])) < 1e-9 * np.max(np.abs(A0))


@pytest.mark.parametrize("method", ["paper", "lyapunov"])
def test_certificate_on_a_spatial_chain_is_confirmed_by_its_audit(cycle, method):
    result = certify(cycle, UNCERTAINTY, method=method, n_random=4)
    assert result.certificate.success
    assert result.certificate.eps_x > 0
    # The audit found no unstable system below the certified ε_x.
    assert result.sound
    assert result.audit.eps_unstable is None or result.certificate.eps_x < result.audit.eps_unstable


def test_payload_matrix_is_the_derivative_of_the_exact_jacobian(cycle):
    """Δ of a payload on body 3 against a central difference of A in that body's mass."""
    arm = cycle.arm
    unc = Uncertainty((UncertainParameter("mass", 0.2, joint=3),))
    x = cycle.x[::50]
    Delta = unc.delta_function(arm)(x)[0]
    m, h = arm.params.bodies[3].mass, 1e-4
    plus = Arm(arm.params.with_body(3, mass=m + h)).jacobian(x)
    minus = Arm(arm.params.with_body(3, mass=m - h)).jacobian(x)
    fd = (plus - minus) / (2 * h)
    # Central difference: O(h²) ≈ 1e-8 truncation relative to ∂²A/∂m²; round-off ~1e-12.
    assert np.max(np.abs(fd - Delta)) < 1e-6 * np.max(np.abs(Delta))


def test_certificate_with_a_payload_is_confirmed_by_its_audit(cycle):
    unc = Uncertainty((*UNCERTAINTY.parameters, UncertainParameter("mass", 0.2, joint=3)))
    result = certify(cycle, unc, method="paper", n_random=4)
    assert result.certificate.success and result.certificate.eps_x > 0
    assert result.sound
