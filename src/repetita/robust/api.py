"""One call to certify a cycle or a periodic system and audit the certificate.

:func:`certify` runs one of the three methods (``"paper"``, ``"lyapunov"``,
``"optimized"``) and, by default, the audit. A certified ``ε_x`` at or above
the audit's ``eps_unstable`` makes the result **unsound** (CLI exit status 3).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from repetita.floquet import floquet
from repetita.robust.audit import AuditResult, audit
from repetita.robust.certificate import Certificate, lyapunov_certificate, paper_certificate
from repetita.robust.montecarlo import MonteCarloResult, monte_carlo
from repetita.robust.optimize import optimized_certificate, q_at
from repetita.robust.system import UncertainSystem, certificate_grid
from repetita.robust.verify import refined_step, verified_certificate

__all__ = [
    "METHODS",
    "RobustnessResult",
    "certify",
    "default_friction",
    "monte_carlo_audit",
    "monte_carlo_problem",
]

#: The certificate methods, default last.
METHODS = ("paper", "lyapunov", "optimized")


@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """A certificate together with its audit.

    Attributes
    ----------
    certificate : Certificate
    audit : AuditResult or None
        None when the audit was switched off.
    spectral_radius : float
        Of the nominal monodromy.
    sound : bool or None
        ``eps_x < eps_unstable`` (True if the audit found no unstable system);
        None without an audit.
    labels : tuple of str
        The uncertain parameters.
    bounds : ndarray, shape (m,)
    success : bool
        A certificate was found (``eps_x > 0``) and it is not refuted.
    message : str
    monte_carlo : MonteCarloResult or None
        Open-loop runs of sampled nonlinear plants at the certified ε_x
        (:func:`monte_carlo_audit`); None when not run.
    """

    certificate: Certificate
    audit: AuditResult | None
    spectral_radius: float
    sound: bool | None
    labels: tuple[str, ...]
    bounds: np.ndarray
    success: bool
    message: str
    monte_carlo: MonteCarloResult | None = None

    @property
    def eps_x(self) -> float:
        """The certified ε (fraction of the bounds)."""
        return self.certificate.eps_x

    @property
    def method(self) -> str:
        """The certificate method."""
        return self.certificate.method

    def bracket(self) -> dict:
        """``ε_x ≤ true margin ≤ ε_unstable``: what the certificate and the audit prove.

        Returns
        -------
        dict
            ``lower`` (ε_x), ``upper`` (the audit's ``eps_unstable``, None when
            it found no unstable system or did not run), ``ratio`` (lower /
            upper, None without an upper end) and ``found_by``.
        """
        eu = None if self.audit is None else self.audit.eps_unstable
        ratio = None if eu is None or not eu > 0 else float(self.eps_x / eu)
        how = "" if self.audit is None else self.audit.found_by
        return {"lower": float(self.eps_x), "upper": eu, "ratio": ratio, "found_by": how}

    def to_dict(self) -> dict:
        """The JSON form: ``eps_x``, ``method``, ``bracket``, ``audit``, ``sound``, …"""
        a = None if self.audit is None else self.audit.to_dict()
        info = {
            k: v
            for k, v in self.certificate.info.items()
            if k
            in (
                "rank",
                "tol",
                "eps_y",
                "segments",
                "iterations",
                "eps_start",
                "eps_sampled",
                "eps_refined",
                "sampling_margin",
            )
        }
        return {
            "eps_x": self.eps_x,
            "method": self.method,
            "bracket": self.bracket(),
            "audit": a,
            "sound": self.sound,
            "spectral_radius": self.spectral_radius,
            "t_min": self.certificate.t_min,
            "parameters": [
                {"name": n, "bound": float(b), "certified": float(b * self.eps_x)}
                for n, b in zip(self.labels, self.bounds)
            ],
            "details": info,
            "message": self.message,
            "monte_carlo": None if self.monte_carlo is None else self.monte_carlo.to_dict(),
        }

    def _repr_html_(self) -> str:
        """A short table and ε̄(t) with the audit, for notebooks."""
        from repetita.report.notebook import notebook_html

        eu = None if self.audit is None else self.audit.eps_unstable
        return notebook_html(
            self,
            f"Robustness certificate ({self.method})",
            [
                ("certified ε_x", f"{self.eps_x:.6g}"),
                ("audit: first unstable ε", "none found" if eu is None else f"{eu:.6g}"),
                ("sound", {True: "yes", False: "NO", None: "not audited"}[self.sound]),
                ("spectral radius ρ", f"{self.spectral_radius:.6g}"),
            ],
        )

    def plot(self, ax=None):
        """``ε̄(t)`` with ``ε_x``, the time where it is reached and the audit's ``eps_unstable``.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.robust import eps_bar_plot

        return eps_bar_plot(self, ax=ax)


def certify(
    target,
    uncertainty=None,
    method: str = "optimized",
    *,
    run_audit: bool = True,
    tol: float = 1e-8,
    segments: int = 6,
    eps_max: float = 10.0,
    n_random: int = 16,
    seed: int = 0,
    max_step: float | None = None,
    progress=None,
    verify: bool = True,
) -> RobustnessResult:
    """Certify robust stability of a cycle or a periodic system, and audit it.

    Parameters
    ----------
    target : Cycle or UncertainSystem
    uncertainty : Uncertainty, optional
        Required for a cycle; ignored for an :class:`UncertainSystem`.
    method : {"paper", "lyapunov", "optimized"}
    run_audit : bool
        Run the Floquet audit (default).
    tol : float
        Singular-value tolerance of the reduction (``paper`` only).
    segments : int
        Time segments of ``Q(t)`` (``optimized`` only).
    eps_max : float
        Largest ε the audit tries; raised to ``2 ε_x`` so that it covers the claim.
    n_random : int
        Random systems in the audit.
    seed : int
        Seed of the random systems.
    max_step : float, optional
        Largest time step of the sample grid and of the audit, s.
    progress : callable, optional
        ``progress(done, n_random)`` while the audit tests its random systems
        (see :func:`~repetita.robust.audit.audit`).
    verify : bool
        Re-check the certificate on the grid with its steps halved and take
        off the change (:func:`~repetita.robust.verify.verified_certificate`),
        the margin for the time sampling of C4; default on.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    if isinstance(target, UncertainSystem):
        usys = target
    else:
        if uncertainty is None:
            raise ValueError("a cycle needs an uncertainty")
        usys = UncertainSystem.from_cycle(target, uncertainty)
    cert = _certificate(usys, method, max_step, tol, segments)
    if verify:
        fine = _certificate(usys, method, refined_step(usys, max_step), tol, segments, cert)
        cert = verified_certificate(cert, fine)
    result_audit = None
    sound = None
    if run_audit:
        limit = eps_max
        if np.isfinite(cert.eps_x):
            limit = max(eps_max, 2.0 * cert.eps_x)
        result_audit = audit(
            usys,
            eps_max=limit,
            n_random=n_random,
            seed=seed,
            max_step=max_step,
            progress=progress,
        )
        rho = result_audit.spectral_radius
        eu = result_audit.eps_unstable
        # Nothing certified (ε_x = 0, e.g. an unstable nominal cycle) claims nothing.
        sound = bool(eu is None or cert.eps_x < eu or not cert.success)
    else:
        rho = floquet(usys.system, max_step=max_step).spectral_radius
    success = bool(cert.success and sound is not False)
    msg = cert.message
    if sound is False:
        msg = (
            f"UNSOUND: certified eps_x = {cert.eps_x:.4g} but an unstable system exists at "
            f"eps = {result_audit.eps_unstable:.4g}"
        )
    elif result_audit is not None and not result_audit.success:
        msg = f"no certificate: {result_audit.message}"
    elif result_audit is not None:
        msg += f"; audit: {result_audit.message}"
    return RobustnessResult(
        cert, result_audit, float(rho), sound, usys.labels, np.asarray(usys.bounds), success, msg
    )


def _certificate(usys, method, max_step, tol, segments, coarse=None) -> Certificate:
    """One method on the grid of ``max_step``; with ``coarse``, that certificate's ``Q(t)``."""
    if method == "paper":
        return paper_certificate(certificate_grid(usys, max_step, want="Phi"), tol=tol)
    grid = certificate_grid(usys, max_step)
    if method == "lyapunov":
        return lyapunov_certificate(grid)
    if coarse is None:
        return optimized_certificate(grid, segments=segments)
    if "Q_nodes" not in coarse.info:  # no certificate found: nothing to re-check
        return coarse
    return lyapunov_certificate(grid, q_at(coarse.info["Q_nodes"], grid.t, usys.period))


def default_friction(arm) -> tuple[float, ...]:
    """Coulomb friction per joint of the plant ``repetita learn rc`` simulates, Nm.

    The compiled SCARA plant's (:class:`~repetita.plants.rc_params.ScaraPlantParams`)
    for a two-joint arm, none for any other (no simulated plant states one).

    Parameters
    ----------
    arm : Arm

    Returns
    -------
    tuple of float, length n
    """
    if arm.n == 2:
        from repetita.plants.rc_params import ScaraPlantParams

        return tuple(ScaraPlantParams().coulomb)
    return (0.0,) * arm.n


def monte_carlo_problem(uncertainty) -> str | None:
    """Why the Monte Carlo cannot sample this uncertainty, or None when it can.

    Its plants take extra joint stiffness and damping; a ``matrix`` entry has
    no plant, and payloads (``[payload]``, ``mass``) are not sampled.

    Parameters
    ----------
    uncertainty : Uncertainty or None

    Returns
    -------
    str or None
    """
    if uncertainty is None:
        return None
    other = sorted({p.kind for p in uncertainty.parameters} - {"stiffness", "damping"})
    if getattr(uncertainty, "payload", None) is not None:
        other.append("[payload]")
    if other:
        return f"the Monte Carlo samples stiffness and damping only, not {', '.join(other)}"
    return None


def monte_carlo_audit(
    result: RobustnessResult,
    cycle,
    uncertainty,
    n_samples: int = 200,
    *,
    eps: float | None = None,
    seed: int = 0,
    cycles: int = 10,
    tol: float = 1e-3,
    friction=None,
    knock_q: float = 0.01,
    sampling: str = "uniform",
) -> RobustnessResult:
    """The certificate with a Monte Carlo of the nonlinear plant at its ε_x.

    Draws ``n_samples`` plants from the certified box ``δ ∈ [−ε_x b, ε_x b]``
    and initial knocks, runs each open-loop with Coulomb friction and the
    matched feedforward (:func:`~repetita.robust.montecarlo.monte_carlo`), and
    reports the fraction back within ``tol`` of pick and place next to the
    linear certificate (issue: the linearisation of seed 000 §2.3 says nothing
    about friction or about knocks outside the linear regime).

    Parameters
    ----------
    result : RobustnessResult
        Of :func:`certify` on ``cycle`` and ``uncertainty``.
    cycle : Cycle
    uncertainty : Uncertainty
        Stiffness and damping parameters (a ``matrix`` entry has no plant).
    n_samples : int
        Plants drawn.
    eps : float, optional
        Box size instead of the certified ε_x (e.g. beyond the audit's
        ``eps_unstable``), as a fraction of the bounds.
    seed : int
        Seed of the draws.
    cycles : int
        Open-loop cycles per plant.
    tol : float
        Distance from the desired pick and place counted as recovered, m.
    friction : sequence of float, optional
        Coulomb friction per joint, Nm; default :func:`default_friction`.
    knock_q : float
        Initial joint offsets drawn uniformly in ``[−knock_q, knock_q]``, rad.
    sampling : {"uniform", "vertices"}

    Returns
    -------
    RobustnessResult
        ``result`` with :attr:`~RobustnessResult.monte_carlo` set; its
        ``eps_x`` is the certificate's.
    """
    problem = monte_carlo_problem(uncertainty)
    if problem:
        raise ValueError(problem)
    if friction is None:
        friction = default_friction(cycle.arm)
    eps_x = result.eps_x
    if eps is None:
        if not np.isfinite(eps_x):
            raise ValueError("the certified eps_x is not finite: give eps for the Monte Carlo")
        eps = eps_x
    mc = monte_carlo(
        cycle,
        uncertainty,
        eps,
        n_samples=n_samples,
        seed=seed,
        cycles=cycles,
        tol=tol,
        friction=friction,
        knock_q=knock_q,
        sampling=sampling,
        eps_x=eps_x,
    )
    return dataclasses.replace(result, monte_carlo=mc)
