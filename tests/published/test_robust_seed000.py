"""Seed 000 §2.3 (Algorithm 1) on the §3.2 pick-and-place task with the §3.3 uncertainty.

The seed reports ε_x = 0.038 for its own optimised cycle, which is not published;
our seed cycle is the quintic rest-to-rest version of the same task, so the
number is not comparable. What is checked is what the seed states about the
method and the model: the near-singular Φ(T) (§2.3: "one or more of the
singular values … are nearly zero"), negative stiffness on joint 2 as the
destabilising direction (§5.2), and every certificate against the audit.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.robust.audit import audit
from repetita.robust.certificate import lyapunov_certificate, paper_certificate
from repetita.robust.optimize import optimized_certificate
from repetita.robust.system import UncertainSystem, certificate_grid
from repetita.robust.uncertainty import SEED_UNCERTAINTY


@pytest.fixture(scope="module")
def usys(seed_cycle):
    return UncertainSystem.from_cycle(seed_cycle, SEED_UNCERTAINTY)


@pytest.fixture(scope="module")
def scara_audit(usys):
    return audit(usys, eps_max=50.0, n_random=8, seed=0)


@pytest.fixture(scope="module")
def phi_grid(usys):
    return certificate_grid(usys, want="Phi")


def test_monodromy_is_near_singular(phi_grid):
    # §2.3: voltage control makes some singular values of Φ(T) nearly zero.
    sv = np.linalg.svd(phi_grid.Phi[-1], compute_uv=False)
    assert sv[-1] < 1e-12
    assert sv[0] > 0.1


def test_negative_joint2_stiffness_destabilises(scara_audit):
    # §5.2: "adding any negative spring stiffness to the second joint would make that
    # joint unstable by itself"; the audit's worst system has δ₂ < 0.
    assert scara_audit.eps_unstable is not None
    assert scara_audit.worst_delta[1] < 0


def test_optimized_is_sound_and_close_to_the_audit(usys, scara_audit):
    cert = optimized_certificate(certificate_grid(usys))
    eu = scara_audit.eps_unstable
    assert cert.eps_x < eu  # sound
    assert cert.eps_x >= 0.85 * eu  # the target


def test_lyapunov_is_sound(usys, scara_audit):
    cert = lyapunov_certificate(certificate_grid(usys))
    assert 0 < cert.eps_x < scara_audit.eps_unstable


def test_paper_reduction_can_be_unsound(phi_grid, scara_audit):
    # Dropping only the ~1e-19 direction keeps the test sound on this cycle; dropping
    # the 1e-3 direction too (tol = 1e-2) certifies far beyond the ε at which a
    # vertex system is unstable (DESIGN.md: "more than 30×" on a pick-and-place cycle).
    eu = scara_audit.eps_unstable
    fine = paper_certificate(phi_grid, tol=1e-8)
    coarse = paper_certificate(phi_grid, tol=1e-2)
    assert fine.info["rank"] == 3 and coarse.info["rank"] == 2
    assert 0 < fine.eps_x < eu
    assert coarse.eps_x > 10 * eu
