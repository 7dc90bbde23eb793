"""Robust open-loop stability: certificates of seed 000 §2.3 and their audit.

* :mod:`~repetita.robust.uncertainty` — uncertain parameters and their ``Δ_j``;
* :mod:`~repetita.robust.system` — a periodic system with its uncertainty;
* :mod:`~repetita.robust.certificate` — Algorithm 1 (``paper``) and the
  periodic Lyapunov certificate (``lyapunov``);
* :mod:`~repetita.robust.optimize` — the optimised certificate (``optimized``);
* :mod:`~repetita.robust.audit` — Floquet multipliers of systems in the box;
* :mod:`~repetita.robust.api` — :func:`certify`, all of it in one call;
* :mod:`~repetita.robust.montecarlo` — sampled perturbed plants simulated open-loop;
* :mod:`~repetita.robust.payload` — the payload mass between pick and place as
  an uncertain parameter of the hybrid cycle.
"""

from repetita.robust.api import (
    METHODS,
    RobustnessResult,
    certify,
    default_friction,
    monte_carlo_audit,
)
from repetita.robust.audit import AuditResult, audit
from repetita.robust.certificate import (
    Certificate,
    lyapunov_certificate,
    paper_certificate,
    periodic_lyapunov,
    sample_eps,
)
from repetita.robust.montecarlo import MonteCarloResult, monte_carlo
from repetita.robust.optimize import optimized_certificate
from repetita.robust.system import (
    CertificateGrid,
    UncertainSystem,
    certificate_grid,
    load_uncertain_system,
    payload_uncertain_system,
)
from repetita.robust.uncertainty import (
    SEED_UNCERTAINTY,
    PayloadUncertainty,
    UncertainParameter,
    Uncertainty,
    load_uncertainty,
)

__all__ = [
    "METHODS",
    "SEED_UNCERTAINTY",
    "AuditResult",
    "Certificate",
    "CertificateGrid",
    "MonteCarloResult",
    "PayloadUncertainty",
    "RobustnessResult",
    "UncertainParameter",
    "UncertainSystem",
    "Uncertainty",
    "audit",
    "certificate_grid",
    "certify",
    "default_friction",
    "load_uncertain_system",
    "load_uncertainty",
    "lyapunov_certificate",
    "monte_carlo",
    "monte_carlo_audit",
    "optimized_certificate",
    "paper_certificate",
    "payload_uncertain_system",
    "periodic_lyapunov",
    "sample_eps",
]
