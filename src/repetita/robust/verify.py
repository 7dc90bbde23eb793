"""A margin for the time sampling of C4: the certificate re-checked on a finer grid.

C4 is checked at the samples ``t_k`` only, and ``M(t_k)`` comes from a
quadrature of the periodic Lyapunov equation on the same grid. Both errors
are ``O(h²)``, and an optimiser that maximises the sampled bound finds them:
on the designed seed cycle with ``--stiffness 1=0.8``, where the exact margin
is ε = 2 (joint 1's net stiffness reaches zero), the sampled bound of the
optimised ``M(t)`` is 2.0000029.

The certificate's ``Q(t)`` (or, for Algorithm 1, its construction) is defined
at every time, so the same certificate can be evaluated on the grid with
every step halved: ``ε_{h/2}``, a check that the optimiser never saw. If the
sampled bound converges with order ``p ≥ 1``, the error left in ``ε_{h/2}`` is
``|ε_h − ε_{h/2}| / (2^p − 1) ≤ |ε_h − ε_{h/2}|``, so

    ε_x = min(ε_h, ε_{h/2}) − |ε_h − ε_{h/2}|

is below the bound of the continuous-time certificate. It is an a-posteriori
estimate (it assumes the asymptotic regime, which the tests check at the
exactly known boundaries), not interval arithmetic. On the example above
``ε_{h/2}`` = 1.999943 and the certified ε_x = 1.999883.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from repetita.robust.certificate import Certificate

__all__ = ["refined_step", "verified_certificate"]


def refined_step(usys, max_step: float | None) -> float:
    """Half the certificate grid's largest step, s (``period / 1000`` by default).

    Parameters
    ----------
    usys : UncertainSystem
    max_step : float or None
        The certificate's ``max_step`` (None: that of :func:`repetita.floquet.time_grid`).

    Returns
    -------
    float
    """
    from repetita.floquet import _default_max_step

    h = _default_max_step(usys.period) if max_step is None else float(max_step)
    return 0.5 * h


def verified_certificate(coarse: Certificate, fine: Certificate) -> Certificate:
    """The certificate on the fine grid, less the change between the two grids.

    Parameters
    ----------
    coarse : Certificate
        As optimised, on the grid of step ``h``.
    fine : Certificate
        The same ``M(t)`` construction evaluated on the grid of step ``h/2``.

    Returns
    -------
    Certificate
        ``fine`` with ``eps_x = max(0, min(ε_h, ε_{h/2}) − |ε_h − ε_{h/2}|)``,
        the method of ``coarse``, and in ``info`` the coarse ``info`` with
        ``eps_sampled`` (ε_h), ``eps_refined`` (ε_{h/2}) and
        ``sampling_margin`` (what was taken off).
    """
    e1, e2 = float(coarse.eps_x), float(fine.eps_x)
    info = dict(coarse.info)
    if not (np.isfinite(e1) and np.isfinite(e2)):
        eps = min(e1, e2)
        margin = 0.0
    else:
        margin = abs(e1 - e2)
        eps = max(0.0, min(e1, e2) - margin)
    info.update(eps_sampled=e1, eps_refined=e2, sampling_margin=margin)
    success = bool(coarse.success and fine.success and eps > 0)
    if success:
        msg = (
            f"certified eps_x = {eps:.6g} (sampled {e1:.6g}, on the grid halved {e2:.6g}; "
            f"smallest at t = {fine.t_min:.4g} s)"
        )
    else:
        msg = fine.message if not fine.success else coarse.message
    return dataclasses.replace(
        fine, method=coarse.method, eps_x=eps, success=success, message=msg, info=info
    )
