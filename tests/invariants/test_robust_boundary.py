"""Certificates at exactly known margins, and the searching audit against a brute-force scan.

Exact margins come from a direction the uncertain system leaves alone: with
joint 1's net stiffness at zero, a constant offset of q₁ is an equilibrium of
the linearisation (the SCARA's dynamics do not depend on q₁ otherwise), so the
monodromy has the multiplier 1 exactly, and a certificate (which also covers
time-varying δ) must stay strictly below that ε.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.floquet import PeriodicSystem, floquet
from repetita.robust import SEED_UNCERTAINTY, UncertainParameter, UncertainSystem, Uncertainty
from repetita.robust.api import certify
from repetita.robust.audit import audit

#: Joint 1's spring in the SCARA model, Nm/rad (models/scara: k₁ = 1.6).
K1 = 1.6


@pytest.mark.parametrize(("bound", "margin"), [(0.5 * K1, 2.0), (K1, 1.0)])
def test_seed_certificate_stays_below_the_exact_margin(seed_cycle, bound, margin):
    unc = Uncertainty((UncertainParameter("stiffness", bound, joint=0),))
    res = certify(seed_cycle, unc)
    # The margin for the time sampling of C4 keeps the certificate below the
    # exact margin; the refined check must have found less than the sampled one.
    assert 0.999 * margin < res.eps_x < margin
    info = res.certificate.info
    assert info["eps_refined"] < info["eps_sampled"]
    # Without it, the sampled bound of the optimised M(t) claims more than exists.
    raw = certify(seed_cycle, unc, run_audit=False, verify=False)
    assert raw.eps_x > margin
    # The searching audit resolves the exact margin (its ray crossings to 1e-9).
    assert res.audit.eps_unstable == pytest.approx(margin, rel=1e-8)
    assert res.audit.eps_unstable <= res.audit.eps_unstable_sampled
    assert res.sound is True
    b = res.bracket()
    assert b["lower"] < margin <= b["upper"]


def _variable_mass_oscillator():
    # q̇ = p/m(t), ṗ = −(k + δ) q − c p/m(t), m(t) = 1 + ½ cos t: at δ = −k the
    # offset (q, p) = (1, 0) is an equilibrium, so ρ = 1 exactly, and the heavy
    # damping c = 2 keeps every net stiffness in (0, 2k] stable (the audit checks).
    def A(t):
        t = np.atleast_1d(t)
        m = 1.0 + 0.5 * np.cos(t)
        out = np.zeros((len(t), 2, 2))
        out[:, 0, 1] = 1.0 / m
        out[:, 1, 0] = -1.0
        out[:, 1, 1] = -2.0 / m
        return out

    D = np.array([[0.0, 0.0], [-1.0, 0.0]])

    def delta_fn(t):
        return np.broadcast_to(D, (1, len(np.atleast_1d(t)), 2, 2)).copy()

    return UncertainSystem(PeriodicSystem(2 * np.pi, A, 2), delta_fn, np.ones(1), ("k",))


def test_analytic_margin_on_a_coarse_grid():
    usys = _variable_mass_oscillator()
    rho = floquet(usys.perturbed([-1.0])).spectral_radius
    assert rho == pytest.approx(1.0, abs=1e-12)  # the exact boundary
    # 60 steps per period: a coarse grid, where sampling errors are largest.
    res = certify(usys, max_step=2 * np.pi / 60)
    assert res.audit.eps_unstable == pytest.approx(1.0, rel=1e-8)
    # Below the exact margin, and within 0.5 % of it (6 segments of Q(t)).
    assert 0.995 < res.eps_x < 1.0


def test_search_matches_a_dense_scan_of_the_box_boundary(seed_cycle):
    usys = UncertainSystem.from_cycle(seed_cycle, SEED_UNCERTAINTY)
    # Sampling with no random points: the search starts from the vertex ladder.
    found = audit(usys, n_random=0)
    eu = found.eps_unstable
    assert floquet(usys.perturbed(found.worst_delta)).spectral_radius >= 1.0
    assert np.max(np.abs(found.worst_delta) / usys.bounds) == pytest.approx(eu, rel=1e-9)
    # Independent check of local minimality: 400 points round the boundary of the
    # box at 0.999 ε (0.1 % below) are all stable, by the Floquet analysis alone.
    s = np.linspace(-1.0, 1.0, 101)[:-1]
    ring = np.concatenate(
        [np.c_[s, np.ones_like(s)], np.c_[np.ones_like(s), -s], np.c_[-s, -np.ones_like(s)],
         np.c_[-np.ones_like(s), s]]
    )  # fmt: skip
    rho = [floquet(usys.perturbed(0.999 * eu * d * usys.bounds)).spectral_radius for d in ring]
    assert max(rho) < 1.0
