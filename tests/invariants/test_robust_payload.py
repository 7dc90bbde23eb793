"""The payload mass as an uncertainty, against the hybrid Floquet analysis."""

import numpy as np
import pytest

from repetita.cycles import seed_cycle
from repetita.floquet import PeriodicSystem, floquet
from repetita.hybrid import hybrid_floquet
from repetita.models.mjcf_export import Payload
from repetita.robust import SEED_UNCERTAINTY, UncertainSystem, certify
from repetita.robust.system import payload_uncertain_system
from repetita.robust.uncertainty import PayloadUncertainty


@pytest.fixture(scope="module")
def cycle():
    return seed_cycle()


def test_without_payload_velocity_coordinates_keep_the_multipliers(cycle):
    # (q, p) ↦ (q, q̇) is a periodic change of coordinates: the multipliers of
    # the velocity-coordinate system equal those of the momentum form, with
    # and without stiffness offsets. 1e-7: the adaptive Floquet integration
    # (measured agreement 1e-8).
    usys = payload_uncertain_system(cycle, Payload(0.0), (0.0, 0.4), SEED_UNCERTAINTY)
    ref = UncertainSystem.from_cycle(cycle, SEED_UNCERTAINTY)
    assert usys.labels == ("stiffness[1]", "stiffness[2]", "payload_mass")
    for d in ([0.0, 0.0], [0.1, 0.3], [-0.2, 0.8]):
        rho = floquet(usys.perturbed([*d, 0.0])).spectral_radius
        np.testing.assert_allclose(rho, floquet(ref.perturbed(d)).spectral_radius, rtol=1e-7)
    rho0 = floquet(PeriodicSystem.from_cycle(cycle)).spectral_radius
    np.testing.assert_allclose(floquet(usys.system).spectral_radius, rho0, rtol=1e-7)


def test_nominal_matches_the_hybrid_floquet_of_the_sampled_cycle(cycle):
    # The continuous-time system with the payload against the sampled hybrid
    # map (jumps at pick and place, 500 Hz hold): they differ by the O(dt²)
    # of the hold, measured 2.4e-7 at 2 ms and 6.4e-8 at 1 ms (×3.7 for half
    # the step). 1e-6 relative covers 2 ms with margin; the error must shrink.
    rho = floquet(payload_uncertain_system(cycle, Payload(0.2), (0.0, 0.4)).system).spectral_radius
    err = [
        abs(hybrid_floquet(cycle, Payload(0.2), dt).spectral_radius - rho) for dt in (2e-3, 1e-3)
    ]
    assert err[0] < 1e-6 * rho and err[1] < 0.5 * err[0]


def test_payload_delta_is_the_derivative_of_the_hybrid_multiplier(cycle):
    # dρ/dm of the affine model A + δ Δ against central differences of
    # hybrid_floquet in the payload mass (measured −0.036851 and −0.036853 /kg):
    # 1e-3 relative covers the hold's O(dt²) and the O(h²) of both differences.
    us = payload_uncertain_system(cycle, Payload(0.2), (0.0, 0.4))
    h = 0.01
    lin = [floquet(us.perturbed([s * h])).spectral_radius for s in (1, -1)]
    hyb = [hybrid_floquet(cycle, Payload(0.2 + s * h)).spectral_radius for s in (1, -1)]
    slope = (lin[0] - lin[1]) / (2 * h)
    assert abs(slope) > 1e-3  # the payload does move the multiplier
    np.testing.assert_allclose(slope, (hyb[0] - hyb[1]) / (2 * h), rtol=1e-3)


def test_certificate_and_audit_take_the_payload_like_stiffness(cycle):
    us = payload_uncertain_system(cycle, Payload(0.2), (0.0, 0.4), SEED_UNCERTAINTY)
    r = certify(us, n_random=4)
    assert r.sound and r.success and r.labels[-1] == "payload_mass"
    assert r.bounds[-1] == 0.2 and 0 < r.eps_x < r.audit.eps_unstable
    # The audit's unstable system is one the Floquet multipliers confirm.
    assert floquet(us.perturbed(r.audit.worst_delta)).spectral_radius >= 1 - 1e-9


def test_bad_payload_bounds(cycle):
    assert PayloadUncertainty(Payload(0.2), (0.1, 0.5)).bound == pytest.approx(0.3)
    with pytest.raises(ValueError, match="mass_bounds"):
        PayloadUncertainty(Payload(0.2), (0.3, 0.5))
    from repetita.robust import UncertainParameter, Uncertainty

    matrix = Uncertainty((UncertainParameter("matrix", 1.0, row=2, col=0),))
    with pytest.raises(ValueError, match="'matrix' parameter"):
        payload_uncertain_system(cycle, Payload(0.2), (0.0, 0.4), matrix)


def test_switches_during_motion_need_no_jump_in_velocity_coordinates(cycle):
    # Velocity continuous across a switch in motion: in (q, q̇) only A_v
    # changes, and the multipliers equal the sampled hybrid map's, whose
    # momentum jumps with its saltation matrix. Measured 9.5e-9 apart at 2 ms
    # (the adaptive Floquet integration's level); 1e-6 relative as at rest.
    load = Payload(0.2, inertia=1e-4, com=(0.02, 0.0))
    us = payload_uncertain_system(cycle, load, (0.0, 0.4), switch_times=(0.8, 2.4))
    rho = floquet(us.system).spectral_radius
    hyb = hybrid_floquet(cycle, load, switches=(400, 1200)).spectral_radius
    assert abs(rho - hyb) < 1e-6 * hyb
