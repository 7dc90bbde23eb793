"""Certificates and the audit against a margin known in closed form.

A constant system ``ẋ = (A₀ + (s₁δ₁ + s₂δ₂) E) x`` with ``A₀ = diag(−1, −2)``
and ``E = e₁e₁ᵀ``: its monodromy over a period T is ``expm(A T)``, with the
spectral radius ``exp((−1 + s·δ) T)``. It is unstable exactly when
``s₁δ₁ + s₂δ₂ ≥ 1``. Over the box ``|δ_j| ≤ ε b_j`` the largest ``s·δ`` is
``ε (b₁ + b₂)``, reached at the one vertex ``δ = ε (s₁b₁, s₂b₂)``: the true
margin is ``ε* = 1/(b₁ + b₂)`` whatever the signs ``s``, and each of the four
sign patterns puts the destabilising vertex at another corner of the box. A
certificate (a lower bound on ε*) or an audit (an upper bound) that leaves
out a corner, or one of each ± pair, is wrong for one of them.
"""

from __future__ import annotations

import numpy as np
import pytest

from repetita.floquet import PeriodicSystem
from repetita.robust.audit import audit
from repetita.robust.certificate import lyapunov_certificate, paper_certificate
from repetita.robust.optimize import optimized_certificate
from repetita.robust.system import UncertainSystem, certificate_grid

PERIOD = 1.0
BOUNDS = np.array([1.0, 0.5])
MARGIN = 1.0 / BOUNDS.sum()
SIGNS = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]


def _system(signs) -> UncertainSystem:
    A0 = np.diag([-1.0, -2.0])
    E = np.zeros((2, 2))
    E[0, 0] = 1.0

    def A_fn(t):
        return np.broadcast_to(A0, (len(t), 2, 2)).copy()

    def delta_fn(t):
        return np.stack([np.broadcast_to(s * E, (len(t), 2, 2)) for s in signs])

    return UncertainSystem(PeriodicSystem(PERIOD, A_fn, 2), delta_fn, BOUNDS, ("d1", "d2"))


@pytest.mark.parametrize("signs", SIGNS, ids=["++", "+-", "-+", "--"])
def test_audit_finds_the_destabilising_vertex(signs):
    found = audit(_system(signs), eps_max=2.0, n_random=4, seed=0)
    # The audit brackets the crossing to rtol = 1e-3 and reports an unstable ε; the
    # monodromy of a constant A is one exact exponential, so nothing else errs.
    assert found.eps_unstable >= MARGIN * (1 - 1e-9)
    assert found.eps_unstable <= MARGIN * (1 + 1.5e-3)
    # ... and it names the corner: δ = ε* (s₁b₁, s₂b₂).
    np.testing.assert_allclose(found.worst_delta / found.eps_unstable, np.multiply(signs, BOUNDS))


@pytest.mark.parametrize("signs", SIGNS, ids=["++", "+-", "-+", "--"])
def test_certificates_are_sound_and_tight(signs):
    usys = _system(signs)
    grid = certificate_grid(usys)
    certs = {
        "lyapunov": lyapunov_certificate(grid),
        "optimized": optimized_certificate(grid, segments=2),
        "paper": paper_certificate(certificate_grid(usys, want="Phi")),
    }
    for name, cert in certs.items():
        assert cert.success, (name, cert.message)
        # Sound: never above the true margin. The periodic Lyapunov matrix comes from
        # a trapezoidal integral on steps of T/500, which errs by O(h²) ≈ 1e-6
        # relative; 1e-4 allows that and nothing a missing corner could give (there
        # the certificate is unbounded or, for a corner of the wrong sign, 3 ε*).
        assert cert.eps_x <= MARGIN * (1 + 1e-4), (name, cert.eps_x)
    # With Q = I the Lyapunov matrix is diag(1/2, 1/4) and C4 reads ε (b₁ + b₂) < 1:
    # the certificate is the margin itself, so it may not be loose either.
    assert certs["lyapunov"].eps_x == pytest.approx(MARGIN, rel=1e-4)
    assert certs["optimized"].eps_x >= certs["lyapunov"].eps_x * (1 - 1e-9)
