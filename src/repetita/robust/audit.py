"""An audit of robustness certificates by Floquet analysis of systems in the box.

A certificate says that every system ``A(t) + Σ_j δ_j Δ_j(t)`` with
``|δ_j| ≤ ε_x b_j`` is stable (even with time-varying δ). The audit looks for
a counter-example with constant δ, which is the case that matters for a model
error, using only the monodromy of the full system
(:func:`repetita.floquet.floquet`, no reduction, no Lyapunov function), so it
cannot be fooled by the certificate's assumptions:

* every vertex ``δ = ε (s ⊙ b)``, ``s ∈ {±1}^m``, at growing ε on a geometric
  ladder up to ``eps_max``, then a root search between the last stable rung
  and the first unstable one (Brent's method);
* random points ``δ = ε (d ⊙ b)``, ``d`` uniform in ``[−1, 1]^m`` (seeded), each
  tested at the smallest unstable ε found so far (or ``eps_max``) and, if
  unstable there, located by the same ladder and bisection.

Then, by default, the search of :mod:`~repetita.robust.search` maximises ρ
over the box by local optimisation from the sampling's worst points and
lowers ε where it finds ρ > 1.

``eps_unstable`` is the smallest ε at which an unstable system was found, by
either (``None`` if none up to ``eps_max``); ``eps_unstable_sampled`` is the
sampling's alone. A certified ``ε_x ≥ eps_unstable`` is a bug in the
certificate: it is reported as unsound. Every certificate is then bracketed,
``ε_x ≤ true margin ≤ eps_unstable``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from repetita.floquet import floquet
from repetita.robust.search import SearchResult, search_unstable, vertex_starts
from repetita.robust.sensitivity import BoxMonodromy
from repetita.robust.system import UncertainSystem

__all__ = ["AuditResult", "audit"]


@dataclass(frozen=True, eq=False)
class AuditResult:
    """What the audit found.

    Attributes
    ----------
    eps_unstable : float or None
        Smallest ε with an unstable system found (sampling or search), or None
        up to ``eps_max``.
    systems_checked : int
        Number of monodromy matrices computed.
    eps_max : float
        Largest ε tried.
    worst_delta : ndarray, shape (m,), or None
        The δ (physical units) of the unstable system at ``eps_unstable``.
    vertex_eps : ndarray, shape (2^m,)
        Instability threshold along each vertex ray that went unstable first
        (``inf`` for the others: stable up to the rung where the search stopped).
    vertex_signs : ndarray, shape (2^m, m)
    spectral_radius : float
        Of the nominal system.
    success : bool
        The nominal system is stable (otherwise there is nothing to audit).
    message : str
    eps_unstable_sampled : float or None
        The sampling's own smallest unstable ε.
    search : SearchResult or None
        The local search (None when switched off or the nominal is unstable).
    found_by : str
        How the system at ``eps_unstable`` was found: ``"vertex ladder"``,
        ``"random point"`` or the search's start and rounds.
    """

    eps_unstable: float | None
    systems_checked: int
    eps_max: float
    worst_delta: np.ndarray | None
    vertex_eps: np.ndarray
    vertex_signs: np.ndarray
    spectral_radius: float
    success: bool
    message: str
    eps_unstable_sampled: float | None = None
    search: SearchResult | None = None
    found_by: str = ""

    def to_dict(self) -> dict:
        """The JSON summary."""
        return {
            "eps_unstable": self.eps_unstable,
            "eps_unstable_sampled": self.eps_unstable_sampled,
            "found_by": self.found_by,
            "systems_checked": self.systems_checked,
            "eps_max": self.eps_max,
            "worst_delta": self.worst_delta,
            "search": None if self.search is None else self.search.to_dict(),
        }


class _Counter:
    """ρ of constant-δ systems, counted: the monodromy of ``floquet`` on the same grid."""

    def __init__(self, usys: UncertainSystem, max_step):
        self.bm = BoxMonodromy(usys, max_step)
        self.count = 0

    def rho(self, delta) -> float:
        self.count += 1
        return self.bm.rho(delta)


def _refine(c: _Counter, direction, lo, hi, rtol) -> float:
    """Narrow ``[lo, hi]`` (stable at lo, unstable at hi) along a ray to ``rtol``.

    Brent's method on ``ρ(ε) − 1``; the value returned is always an ε whose
    system was computed and found unstable, never an interpolated guess.
    """
    from scipy.optimize import brentq  # imported here: scipy.optimize is slow to import

    found = [hi]

    def g(eps):
        r = c.rho(eps * direction)
        if r >= 1.0:
            found.append(eps)
        return min(r, 1e6) - 1.0

    if hi - lo > rtol * hi:
        try:
            brentq(g, lo, hi, xtol=0.25 * rtol * hi, rtol=1e-12, maxiter=50)
        except ValueError:  # no sign change visible: keep the rung
            pass
    return min(found)


def audit(
    usys: UncertainSystem,
    eps_max: float = 10.0,
    n_random: int = 16,
    seed: int = 0,
    rtol: float = 1e-3,
    eps_min: float = 1e-3,
    ratio: float = 1.25,
    max_step: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    search: bool = True,
    n_starts: int = 4,
) -> AuditResult:
    """Search the ε-scaled box for unstable constant-δ systems.

    All vertices are tested rung by rung on the ladder ``eps_min · ratio^i``
    (then ``eps_max``); at the first rung with an unstable vertex, each
    unstable vertex is refined between the rung below and this one. Random
    points are then tested at the smallest unstable ε so far (or ``eps_max``)
    and refined the same way when unstable there. A fine ladder matters:
    stability along a ray need not be monotone (a Mathieu equation has
    instability tongues), and a coarse ladder can step over a tongue.

    Parameters
    ----------
    usys : UncertainSystem
    eps_max : float
        Largest ε tried (fraction of the bounds).
    n_random : int
        Number of random points of the box.
    seed : int
        Seed of the random points.
    rtol : float
        Relative width of the final bracket of the root search.
    eps_min, ratio : float
        The ladder.
    max_step : float, optional
        Integration step of the Floquet analysis, s.
    progress : callable, optional
        ``progress(done, n_random)`` as the random points are tested (about a
        thousand calls in all, however many points).
    search : bool
        Then maximise ρ over the box by local optimisation
        (:func:`~repetita.robust.search.search_unstable`).
    n_starts : int
        Starts of the search: the sampling's worst point, then the vertices
        that went unstable first (or those with the largest ρ at ``eps_max``).

    Returns
    -------
    AuditResult
    """
    c = _Counter(usys, max_step)
    m, b = usys.m, np.asarray(usys.bounds, float)
    signs = np.array(np.meshgrid(*([[1.0, -1.0]] * m), indexing="ij")).reshape(m, -1).T
    rho0 = c.rho(np.zeros(m))
    vertex_eps = np.full(len(signs), np.inf)
    if not rho0 < 1.0:
        msg = f"the nominal system is not stable (spectral radius {rho0:.4g})"
        return AuditResult(
            0.0, c.count, eps_max, np.zeros(m), np.zeros(len(signs)), signs, rho0, False, msg
        )
    n_rungs = max(int(np.floor(np.log(eps_max / eps_min) / np.log(ratio) + 1e-9)), 0)
    ladder = [eps_min * ratio**i for i in range(n_rungs + 1)]
    if ladder[-1] < eps_max:
        ladder.append(eps_max)
    ladder = np.array(ladder)
    lo = 0.0
    for eps in ladder:
        unstable = [i for i, s in enumerate(signs) if c.rho(eps * s * b) >= 1.0]
        if unstable:
            for i in unstable:
                vertex_eps[i] = _refine(c, signs[i] * b, lo, eps, rtol)
            break
        lo = eps
    best = float(np.min(vertex_eps))
    worst = signs[int(np.argmin(vertex_eps))] * b * best if np.isfinite(best) else None
    found_by = "vertex ladder"
    rng = np.random.default_rng(seed)
    every = max(1, n_random // 1000)
    for k, d in enumerate(rng.uniform(-1.0, 1.0, size=(n_random, m))):
        if progress is not None and k % every == 0:
            progress(k, n_random)
        top = best if np.isfinite(best) else float(ladder[-1])
        if c.rho(top * d * b) < 1.0:
            continue
        below = ladder[ladder < top]
        eps_d, lo_d = top, 0.0
        for eps in below:  # the first unstable rung on this ray
            if c.rho(eps * d * b) >= 1.0:
                eps_d = eps
                break
            lo_d = eps
        eps_d = _refine(c, d * b, lo_d, eps_d, rtol)
        if eps_d < best:
            best, worst, found_by = eps_d, d * b * eps_d, "random point"
    if progress is not None:
        progress(n_random, n_random)
    sampled = float(best) if np.isfinite(best) else None
    result = None
    if search:
        top = best if np.isfinite(best) else float(ladder[-1])
        starts = []
        if worst is not None:
            starts.append((worst / (b * best), f"the sampling's worst point ({found_by})"))
        if np.isfinite(best):
            starts += vertex_starts(signs, vertex_eps, n_starts)
        else:  # nothing unstable: the vertices with the largest ρ at eps_max
            rho_v = np.array([c.rho(top * s * b) for s in signs])
            starts += vertex_starts(signs, -rho_v, n_starts)
        count = c.bm.evaluations
        result = search_unstable(
            usys, starts, sampled, top, rtol=0.1 * rtol, n_starts=n_starts, monodromy=c.bm
        )
        c.count += c.bm.evaluations - count
        if result.delta is not None and (sampled is None or result.eps_unstable < sampled):
            # The reported system, re-checked by the Floquet analysis itself.
            if floquet(usys.perturbed(result.delta), max_step=max_step).spectral_radius >= 1.0:
                best, worst, found_by = result.eps_unstable, result.delta, result.found_by
    found = bool(np.isfinite(best))
    if found:
        msg = f"unstable system found at eps = {best:.6g} by {found_by} ({c.count} systems checked)"
    else:
        msg = f"no unstable system up to eps = {eps_max:.4g} ({c.count} systems checked)"
    return AuditResult(
        best if found else None,
        c.count,
        float(eps_max),
        worst,
        vertex_eps,
        signs,
        rho0,
        True,
        msg,
        sampled,
        result,
        found_by if found else "",
    )
