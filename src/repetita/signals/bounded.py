"""Learning within an actuator's bound: the projection of an input onto ``|u_j| ≤ ū_j``, the
bounded least-squares step of the model-based laws, and where a bound is active.

A learning update that ignores the bound and leaves the plant to saturate learns an input
the actuator cannot give: the next error then says nothing about the update that was
asked for. Here the bound is part of the update instead:

* :func:`project` is the Euclidean projection onto the box, the projected update of a
  gradient-type law such as seed 000's eq. 13;
* :func:`bounded_step` solves the quadratic step of a norm-optimal law with the bound as a
  constraint on every sample of the next input (a QP, solved by Clarabel);
* :func:`active_intervals` says at which samples, and for how long, an input sits on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "ActiveInterval",
    "active_intervals",
    "bounded_step",
    "box_qp",
    "input_bound_vector",
    "project",
]

#: Relative margin by which a sample counts as on the bound: the QP solver returns values
#: within its own tolerance (1e-8 relative) of the bound, never exactly on it.
ON_BOUND_RTOL = 1e-6


def input_bound_vector(bound, m: int) -> np.ndarray | None:
    """The bound as one positive value per actuator, shape (m,), or None for none.

    Parameters
    ----------
    bound : float, sequence of float, or None
        V or Nm; a single value applies to every actuator.
    m : int
        Number of actuators.

    Returns
    -------
    ndarray, shape (m,), or None
    """
    if bound is None:
        return None
    b = np.broadcast_to(np.asarray(bound, float), (m,)).copy()
    if not np.all(b > 0):
        raise ValueError(f"the input bound must be positive, got {b}")
    return b


def project(u: np.ndarray, bound: np.ndarray | None) -> np.ndarray:
    """Euclidean projection of ``u`` (N, m) onto ``|u[:, j]| ≤ bound[j]``.

    Parameters
    ----------
    u : ndarray, shape (N, m)
    bound : ndarray, shape (m,), or None
        None returns ``u`` unchanged.

    Returns
    -------
    ndarray, shape (N, m)
    """
    if bound is None:
        return u
    return np.clip(u, -bound, bound)


def bounded_step(
    hessian: np.ndarray,
    gradient: np.ndarray,
    basis,
    u: np.ndarray,
    bound: np.ndarray,
) -> np.ndarray:
    """The step ``δw`` minimising ``½ δwᵀ H δw + gᵀ δw`` with ``|u + B δw| ≤ ū`` on every sample.

    The norm-optimal update of a lifted map ``G`` with effort weight ``λ`` is this QP with
    ``H = GᵀG + λI`` and ``g = Gᵀ e``; unconstrained its minimiser is ``−H⁻¹ g``. With the
    bound it is a convex QP with ``2 N m`` linear inequalities, solved by Clarabel (an
    interior-point solver, a dependency of the certificates, called directly): exact to
    its tolerance, no step size to tune, and its cost grows with the number of active
    samples rather than with a fixed iteration count of a projected-gradient or ADMM loop.
    ``scipy.optimize.lsq_linear`` does not fit: its bounds are on ``δw`` itself, while the
    bound here is on ``u + B δw``, a general linear map of it.

    Parameters
    ----------
    hessian : ndarray, shape (k, k)
        ``H``, symmetric positive definite.
    gradient : ndarray, shape (k,)
        ``g``.
    basis : ndarray or scipy.sparse matrix, shape (N m, k)
        ``B``: the change of the input's samples (row-major, sample by sample, each
        sample's ``m`` actuators together) per unit of ``δw``.
    u : ndarray, shape (N, m)
        The input the step is added to.
    bound : ndarray, shape (m,)
        ``ū`` per actuator.

    Returns
    -------
    ndarray, shape (k,)

    Raises
    ------
    RuntimeError
        When the solver reports no solution (``u`` infeasible far beyond any step, or a
        numerical failure).
    """
    u0 = np.asarray(u, float).reshape(-1)
    ub = np.tile(np.asarray(bound, float), len(u0) // len(bound))
    return box_qp(hessian, gradient, basis, -ub - u0, ub - u0)


def box_qp(
    hessian, gradient, rows, lower: np.ndarray, upper: np.ndarray, equality=None
) -> np.ndarray:
    """``z`` minimising ``½ zᵀ H z + gᵀ z`` subject to ``lower ≤ C z ≤ upper``, by Clarabel.

    The one QP of the bounded learning steps (:func:`bounded_step`, and the joint-torque
    projection and the bounded norm-optimal step of ILC, :mod:`repetita.ilc.bounded`).

    Parameters
    ----------
    hessian : ndarray or scipy.sparse matrix, shape (k, k)
        ``H``, symmetric positive definite.
    gradient : ndarray, shape (k,)
        ``g``.
    rows : ndarray or scipy.sparse matrix, shape (r, k)
        ``C``.
    lower, upper : ndarray, shape (r,)
        With ``lower ≤ upper``; the problem must be feasible.
    equality : (matrix, ndarray), optional
        ``(E, f)``: also ``E z = f`` (a sparse system's dynamics).

    Returns
    -------
    ndarray, shape (k,)

    Raises
    ------
    RuntimeError
        When the solver reports no solution.
    """
    import clarabel
    import scipy.sparse as sp

    H = sp.csc_matrix(hessian)
    H = (0.5 * (H + H.T)).tocsc()
    g = np.asarray(gradient, float)
    B = sp.csc_matrix(rows)
    # Clarabel's own form: min ½ zᵀPz + qᵀz with A z + s = b, s ≥ 0 (P upper triangular);
    # here A = [C; −C], b = [upper; −lower]. Called directly rather than through cvxpy,
    # whose set-up of the 2 N m rows took longer than the solve.
    A = sp.vstack([B, -B]).tocsc()
    b = np.concatenate([np.asarray(upper, float), -np.asarray(lower, float)])
    cones = [clarabel.NonnegativeConeT(len(b))]
    if equality is not None:
        E, f = sp.csc_matrix(equality[0]), np.asarray(equality[1], float)
        A = sp.vstack([E, A]).tocsc()
        b = np.concatenate([f, b])
        cones.insert(0, clarabel.ZeroConeT(len(f)))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(sp.triu(H).tocsc(), g, A, b, cones, settings)
    sol = solver.solve()
    status = str(sol.status)
    if "Solved" not in status:
        raise RuntimeError(f"the bounded learning step found no solution ({status})")
    return np.asarray(sol.x, float)


@dataclass(frozen=True)
class ActiveInterval:
    """A run of consecutive samples on which one actuator sits on its bound.

    Attributes
    ----------
    actuator : int
        0-based.
    first, last : int
        0-based first and last sample of the run.
    duration : float
        ``(last − first + 1) dt``, s.
    sign : int
        +1 on the upper bound, −1 on the lower.
    """

    actuator: int
    first: int
    last: int
    duration: float
    sign: int

    def to_dict(self) -> dict:
        """JSON keys."""
        return {
            "actuator": self.actuator + 1,
            "first_sample": self.first,
            "last_sample": self.last,
            "duration_s": self.duration,
            "side": "upper" if self.sign > 0 else "lower",
        }


def active_intervals(u: np.ndarray, bound: np.ndarray | None, dt: float) -> list[ActiveInterval]:
    """Where ``u`` (N, m) sits on its bound: runs of samples per actuator, in order.

    A sample is on the bound when ``|u| ≥ ū (1 − ON_BOUND_RTOL)``.

    Parameters
    ----------
    u : ndarray, shape (N, m)
    bound : ndarray, shape (m,), or None
    dt : float
        Sample time, s.

    Returns
    -------
    list of ActiveInterval
    """
    if bound is None:
        return []
    u = np.asarray(u, float)
    out = []
    for j in range(u.shape[1]):
        for sign in (1, -1):
            on = sign * u[:, j] >= bound[j] * (1 - ON_BOUND_RTOL)
            edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
            for a, b in zip(edges[::2], edges[1::2]):
                out.append(ActiveInterval(j, int(a), int(b - 1), float((b - a) * dt), sign))
    return sorted(out, key=lambda r: (r.first, r.actuator))
