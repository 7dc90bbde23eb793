"""The searching audit: the smallest box with an unstable system, by local optimisation.

Sampling (the vertex ladder and random points of :func:`~repetita.robust.audit.audit`)
only tests the systems it draws. The search maximises the spectral radius over
the box instead. With ``δ = ε (d ⊙ b)``, ``d ∈ [−1, 1]^m``:

1. at the smallest unstable ε known so far (the sampling's, or ``eps_max``),
   maximise ``ρ(ε d ⊙ b)`` over ``d`` in the box by L-BFGS-B
   (``scipy.optimize.minimize``) with the exact gradient of
   :meth:`~repetita.robust.sensitivity.BoxMonodromy.rho_grad`, from each start;
2. if the best ``d*`` has ``ρ > 1``, the ray ``α ε d*`` crosses ``ρ = 1`` at some
   ``α < 1`` (Brent's method), so a smaller box ``α ε ‖d*‖∞`` already holds an
   unstable system; repeat from there until a round gains less than ``rtol``.

The starts are the sampling's worst point and the vertices that went unstable
first (or, if sampling found nothing, those with the largest ρ at ``eps_max``).
So the search is never worse than the sampling: it starts where sampling ended
and only ever lowers ε. Each ε it reports is that of a system whose monodromy
was computed and found unstable; it is a local search, and finding nothing
below the sampling's answer proves nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.robust.sensitivity import BoxMonodromy

__all__ = ["SearchResult", "search_unstable", "vertex_starts"]


@dataclass(frozen=True)
class SearchResult:
    """What the search found.

    Attributes
    ----------
    eps_unstable : float or None
        Smallest ε of a system found unstable (None: none in the box at ``eps_max``).
    delta : ndarray, shape (m,), or None
        That system's δ, physical units.
    rho : float or None
        Its spectral radius (≥ 1).
    found_by : str
        How: ``"sampling"`` when the search did not improve on it, otherwise the
        start of the local search that did and its rounds.
    evaluations : int
        Monodromies computed by the search.
    rounds : int
        Maximise-then-shrink rounds.
    """

    eps_unstable: float | None
    delta: np.ndarray | None
    rho: float | None
    found_by: str
    evaluations: int
    rounds: int

    def to_dict(self) -> dict:
        """The JSON form."""
        return {
            "eps_unstable": self.eps_unstable,
            "delta": None if self.delta is None else [float(v) for v in self.delta],
            "rho": self.rho,
            "found_by": self.found_by,
            "evaluations": self.evaluations,
            "rounds": self.rounds,
        }


def _signs_label(d) -> str:
    return "(" + ",".join("+" if v > 0 else "−" for v in np.sign(d)) + ")"


def _ray_crossing(bm, direction, rtol):
    """Smallest computed ``α ∈ (0, 1]`` with ``ρ(α direction) ≥ 1``, given ``ρ(direction) ≥ 1``."""
    from scipy.optimize import brentq

    found = [1.0]

    def g(alpha):
        r = bm.rho(alpha * direction)
        if r >= 1.0:
            found.append(alpha)
        return min(r, 1e6) - 1.0

    try:
        brentq(g, 0.0, 1.0, xtol=0.25 * rtol, rtol=1e-12, maxiter=60)
    except ValueError:  # ρ(0) ≥ 1 cannot happen for a stable nominal; keep α = 1
        pass
    return min(found)


def search_unstable(
    usys,
    starts,
    eps_start: float | None,
    eps_max: float,
    *,
    max_step: float | None = None,
    rtol: float = 1e-4,
    ray_rtol: float = 1e-9,
    max_rounds: int = 12,
    max_iter: int = 30,
    n_starts: int = 4,
    monodromy: BoxMonodromy | None = None,
) -> SearchResult:
    """Search the box for the smallest ε with an unstable constant-δ system.

    Parameters
    ----------
    usys : UncertainSystem
    starts : sequence of (ndarray (m,), str)
        Start points ``d`` in box coordinates (``δ = ε d ⊙ b``, ``‖d‖∞ ≤ 1``) with
        a label each, best first; the first ``n_starts`` are used.
    eps_start : float or None
        The smallest unstable ε known (the sampling's); None searches at ``eps_max``.
    eps_max : float
        The box searched when ``eps_start`` is None.
    max_step : float, optional
        Integration step, s (as the sampling's).
    rtol : float
        Stop when a round lowers ε by less than this fraction.
    ray_rtol : float
        Width of the bracket of each ray crossing, as a fraction of the ray
        (fine: an exactly known margin is resolved to it, and Brent's method
        makes it cheap).
    max_rounds : int
        Largest number of maximise-then-shrink rounds.
    max_iter : int
        L-BFGS-B iterations per start and round.
    n_starts : int
        Starts used in the first round (later rounds restart from the best point).
    monodromy : BoxMonodromy, optional
        Reuse precomputed nodes.

    Returns
    -------
    SearchResult
    """
    from scipy.optimize import minimize

    bm = monodromy if monodromy is not None else BoxMonodromy(usys, max_step)
    b = np.asarray(usys.bounds, float)
    m = len(b)
    count0 = bm.evaluations
    eps = float(eps_start) if eps_start is not None else float(eps_max)
    best_eps = eps_start
    best_delta, best_rho, found_by = None, None, "sampling"
    pool = [(np.clip(np.asarray(d, float), -1.0, 1.0), lab) for d, lab in starts][:n_starts]
    rounds = 0
    while rounds < max_rounds:
        rounds += 1
        scale = eps * b

        def f(d, scale=scale):
            r, g = bm.rho_grad(d * scale)
            if not np.isfinite(r):
                return 1e6, np.zeros(m)
            return -r, -g * scale

        top = None
        for d0, lab in pool:
            res = minimize(
                f, d0, jac=True, method="L-BFGS-B", bounds=[(-1.0, 1.0)] * m,
                options={"maxiter": max_iter},
            )  # fmt: skip
            r = -float(res.fun)
            if top is None or r > top[0]:
                top = (r, np.asarray(res.x), lab)
        if top is None or not top[0] > 1.0:
            break  # no unstable system in this box from these starts
        r, d, lab = top
        alpha = _ray_crossing(bm, d * scale, ray_rtol)
        new_eps = alpha * eps * float(np.max(np.abs(d)))
        delta = alpha * d * scale
        if best_eps is None or new_eps < best_eps:
            best_eps, best_delta = new_eps, delta
            best_rho = bm.rho(delta)
            found_by = f"local search (L-BFGS-B on ρ and its gradient) from {lab}"
        gain = (eps - new_eps) / eps
        eps = new_eps
        dn = delta / (eps * b)
        pool = [(np.clip(dn, -1.0, 1.0), lab)]
        if gain < rtol:
            break
    if best_delta is not None:
        found_by += f", {rounds} round{'s' if rounds != 1 else ''}"
    return SearchResult(
        None if best_eps is None else float(best_eps),
        best_delta,
        best_rho,
        found_by,
        bm.evaluations - count0,
        rounds,
    )


def vertex_starts(signs, vertex_eps, n: int):
    """The ``n`` vertices that went unstable first, as search starts ``(d, label)``.

    Parameters
    ----------
    signs : ndarray, shape (V, m)
    vertex_eps : ndarray, shape (V,)
        The sampling's threshold per vertex (``inf`` when stable).
    n : int

    Returns
    -------
    list of (ndarray, str)
    """
    order = np.argsort(vertex_eps, kind="stable")[:n]
    return [(signs[i].astype(float), f"vertex {_signs_label(signs[i])}") for i in order]
