"""A periodic linear system with an affine uncertainty, and its sample grid.

:class:`UncertainSystem` bundles the nominal ``A(t)`` (a
:class:`~repetita.floquet.PeriodicSystem`), the matrices ``Δ_j(t)`` and the
bounds ``b_j`` of seed 000, eq. 5. It is built from a cycle and an
:class:`~repetita.robust.uncertainty.Uncertainty`, or from arrays (the ``.npz``
form: ``t``, ``A``, ``period``, ``Delta`` of shape (m, n, n) or (m, N, n, n),
``bounds`` of shape (m,)).

:func:`certificate_grid` gives the time samples on which every certificate
checks constraint C4: the grid of :func:`repetita.floquet.time_grid` with the
rest intervals subdivided too (a Lyapunov matrix changes during a dwell even
though ``A`` does not), together with the step transition matrices.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from repetita.cycles import Cycle
from repetita.errors import InputError
from repetita.floquet import (
    PeriodicSystem,
    interpolate_periodic,
    step_matrices,
    time_grid,
    transition_matrices,
)
from repetita.hybrid import payload_arm
from repetita.models.arm import Arm
from repetita.models.mjcf_export import Payload
from repetita.robust.memo import _Memo
from repetita.robust.payload import (
    _held_at,
    _hybrid_A,
    _mode_jacobian,
    _mode_mass,
    _switch_times,
    _velocity_system,
    velocity_jacobian,
)
from repetita.robust.uncertainty import PayloadUncertainty

__all__ = [
    "CertificateGrid",
    "UncertainSystem",
    "certificate_grid",
    "load_uncertain_system",
    "payload_uncertain_system",
]


@dataclass(frozen=True, eq=False)
class UncertainSystem:
    """``ẋ̄ = (A(t) + Σ_j δ_j Δ_j(t)) x̄``, ``|δ_j| ≤ ε b_j`` (seed 000, eq. 5).

    Attributes
    ----------
    system : PeriodicSystem
        The nominal system ``A(t)``.
    delta_fn : callable
        ``delta_fn(t)`` with ``t`` (K,) returns ``Δ`` of shape (m, K, n, n).
    bounds : ndarray, shape (m,)
        ``b_j > 0``.
    labels : tuple of str
        One name per parameter.
    """

    system: PeriodicSystem
    delta_fn: Callable[[np.ndarray], np.ndarray]
    bounds: np.ndarray
    labels: tuple[str, ...]

    @property
    def m(self) -> int:
        """Number of uncertain parameters."""
        return len(self.bounds)

    @property
    def n(self) -> int:
        """State dimension."""
        return self.system.n

    @property
    def period(self) -> float:
        """Period, s."""
        return self.system.period

    @classmethod
    def from_cycle(cls, cycle, uncertainty) -> UncertainSystem:
        """The linearisation along ``cycle`` with the arm's ``Δ_j`` (seed 000, eqs. 4–5).

        Parameters
        ----------
        cycle : Cycle
            ``A(t) = ∂f/∂x`` along it (:meth:`PeriodicSystem.from_cycle`).
        uncertainty : Uncertainty
            Gives ``Δ_j(x(t))``, the bounds ``b_j`` and the labels. With a
            ``payload`` the system is the hybrid cycle's, in velocity
            coordinates (:func:`~repetita.robust.system.payload_uncertain_system`).

        Returns
        -------
        UncertainSystem
        """
        if getattr(uncertainty, "payload", None) is not None:
            pu = uncertainty.payload
            rest = type(uncertainty)(uncertainty.parameters) if uncertainty.parameters else None
            return payload_uncertain_system(cycle, pu.payload, pu.mass_bounds, rest)
        nominal = PeriodicSystem.from_cycle(cycle)
        delta_x = uncertainty.delta_function(cycle.arm)
        system = dataclasses.replace(nominal, A_fn=_Memo(nominal.A_fn))
        labels = tuple(p.label() for p in uncertainty.parameters)
        return cls(system, _Memo(lambda t: delta_x(cycle.state_at(t))), uncertainty.bounds, labels)

    @classmethod
    def from_arrays(cls, t, A, period, Delta, bounds, labels=None, where="system"):
        """A sampled system (linear interpolation, wrapping around), checked.

        Parameters
        ----------
        t : ndarray, shape (N,)
            Increasing sample times in [0, period), s.
        A : ndarray, shape (N, n, n)
            Nominal ``A`` at the samples, 1/s.
        period : float
            s.
        Delta : ndarray, shape (m, n, n) (constant) or (m, N, n, n) (sampled)
            ``Δ_j`` per unit of ``δ_j``.
        bounds : ndarray, shape (m,)
            ``b_j > 0``.
        labels : sequence of str, optional
            Parameter names; default ``delta[1]``, ``delta[2]``, ...
        where : str
            Location named in error messages (file name).

        Returns
        -------
        UncertainSystem

        Raises
        ------
        InputError
            On wrong shapes, non-finite values, bad times or non-positive bounds.
        """
        t = np.asarray(t, float).reshape(-1)
        A = np.asarray(A, float)
        period = float(np.asarray(period, float).reshape(-1)[0])
        Delta = np.asarray(Delta, float)
        bounds = np.asarray(bounds, float).reshape(-1)
        N = t.size
        if A.ndim != 3 or A.shape[0] != N or A.shape[1] != A.shape[2]:
            raise InputError(f"{where}: 'A' must have shape (N, n, n) with N = len(t) = {N}")
        n = A.shape[1]
        if Delta.ndim == 3:
            Delta = np.broadcast_to(Delta[:, None], (Delta.shape[0], N, *Delta.shape[1:]))
        if Delta.ndim != 4 or Delta.shape[1:] != (N, n, n):
            raise InputError(
                f"{where}: 'Delta' must have shape (m, {n}, {n}) or (m, {N}, {n}, {n})"
            )
        m = Delta.shape[0]
        if bounds.shape != (m,):
            raise InputError(f"{where}: 'bounds' must have shape ({m},)")
        for name, arr in (("t", t), ("A", A), ("Delta", Delta), ("bounds", bounds)):
            if not np.all(np.isfinite(arr)):
                raise InputError(f"{where}: '{name}' contains NaN or infinite values")
        if not np.isfinite(period) or period <= 0:
            raise InputError(f"{where}: 'period' must be positive")
        if N < 1 or t[0] != 0 or np.any(np.diff(t) <= 0) or t[-1] >= period:
            raise InputError(f"{where}: 't' must start at 0, increase, and stay below the period")
        if np.any(bounds <= 0):
            raise InputError(f"{where}: 'bounds' must be positive")
        system = PeriodicSystem.from_samples(t, A, period)
        # A may be constant on an interval where some Δ_j is not: keep only the
        # rest intervals on which every Δ_j is constant as well.
        const = np.all(Delta == np.roll(Delta, -1, axis=1), axis=(0, 2, 3))
        knots = np.append(t, period)
        rest = tuple(
            (a, b)
            for a, b in system.rest
            if all(
                const[k] for k in range(N) if knots[k] >= a - 1e-12 and knots[k + 1] <= b + 1e-12
            )
        )
        system = dataclasses.replace(system, rest=rest)
        Dm = np.ascontiguousarray(np.moveaxis(Delta, 1, 0))  # (N, m, n, n)

        def delta_fn(tq):
            return np.moveaxis(interpolate_periodic(t, Dm, period, tq), 0, 1)

        if labels is None:
            labels = tuple(f"delta[{j + 1}]" for j in range(m))
        return cls(system, delta_fn, bounds, tuple(labels))

    def perturbed(self, delta) -> PeriodicSystem:
        """The system ``A(t) + Σ_j δ_j Δ_j(t)`` for one ``δ`` (m,), not scaled by ``b``.

        Parameters
        ----------
        delta : array_like, shape (m,)
            Parameter errors ``δ_j`` in physical units (e.g. Nm/rad).

        Returns
        -------
        PeriodicSystem
        """
        delta = np.asarray(delta, float)
        A_fn, delta_fn = self.system.A_fn, self.delta_fn

        def A_fn_delta(t):
            return A_fn(t) + np.einsum("j,jkab->kab", delta, delta_fn(t))

        return dataclasses.replace(self.system, A_fn=A_fn_delta)


def load_uncertain_system(path: str | os.PathLike, uncertainty=None) -> UncertainSystem:
    """Read a generic uncertain periodic system from an ``.npz`` file.

    The file holds ``t`` (N,), ``A`` (N, n, n) and ``period`` (read and checked
    by :func:`repetita.formats.load_system_npz`), and ``Delta`` (m, n, n) or
    (m, N, n, n) with ``bounds`` (m,). Without ``Delta``, ``uncertainty`` (an
    :class:`~repetita.robust.uncertainty.Uncertainty` of ``matrix`` entries)
    gives it; giving both is an error.

    Parameters
    ----------
    path : str or path-like
        The ``.npz`` file.
    uncertainty : Uncertainty, optional
        Entries ``(row, col)`` of ``A`` that are uncertain, when the file has
        no ``Delta``; each gives ``Δ_j = e_row e_colᵀ``.

    Returns
    -------
    UncertainSystem

    Raises
    ------
    InputError
        On a bad file, or with neither or both of ``Delta`` and ``uncertainty``.
    """
    from repetita.formats import load_system_npz as read_npz

    where = str(path)
    system, extra = read_npz(path)
    t = np.asarray(extra["t"], float)
    A = np.asarray(extra["A"], float)
    has = [k in extra for k in ("Delta", "bounds")]
    if any(has) and not all(has):
        raise InputError(f"{where}: 'Delta' and 'bounds' go together")
    if all(has):
        if uncertainty is not None:
            raise InputError(f"{where}: the file has 'Delta'; do not also give an uncertainty")
        return UncertainSystem.from_arrays(
            t, A, system.period, extra["Delta"], extra["bounds"], where=where
        )
    if uncertainty is None:
        raise InputError(f"{where}: no 'Delta'/'bounds' in the file and no uncertainty given")
    uncertainty.check(A.shape[1], None, where)
    Delta = np.zeros((uncertainty.m, A.shape[1], A.shape[1]))
    for j, p in enumerate(uncertainty.parameters):
        Delta[j, p.row, p.col] = 1.0
    labels = tuple(p.label() for p in uncertainty.parameters)
    return UncertainSystem.from_arrays(
        t, A, system.period, Delta, uncertainty.bounds, labels, where=where
    )


@dataclass(frozen=True, eq=False)
class CertificateGrid:
    """Samples on which C4 is checked.

    Attributes
    ----------
    t : ndarray, shape (K+1,)
        From 0 to the period, s.
    Delta : ndarray, shape (m, K+1, n, n)
        ``Δ_j(t_k)``.
    bounds : ndarray, shape (m,)
    period : float
    steps : ndarray, shape (K, n, n), or None
        Step transition matrices ``Φ(t_{k+1}, t_k)``.
    Phi : ndarray, shape (K+1, n, n), or None
        ``Φ(t_k)`` from :func:`repetita.floquet.transition_matrices` (eq. 7).
    """

    t: np.ndarray
    Delta: np.ndarray
    bounds: np.ndarray
    period: float
    steps: np.ndarray | None = None
    Phi: np.ndarray | None = None


def certificate_grid(
    usys: UncertainSystem, max_step: float | None = None, want: str = "steps"
) -> CertificateGrid:
    """The sample grid of ``usys`` with its step matrices or its ``Φ(t_k)``.

    Parameters
    ----------
    usys : UncertainSystem
    max_step : float, optional
        Largest step, s (default that of :func:`repetita.floquet.time_grid`).
    want : {"steps", "Phi"}
        The Lyapunov-type certificates need the steps, the paper's method ``Φ``.
    """
    # Without rest intervals every interval is split into short steps; on an
    # interval where A is constant the Magnus step is the exact expm anyway.
    system = dataclasses.replace(usys.system, rest=())
    bounds = np.asarray(usys.bounds, float)
    if want == "Phi":
        t, Phi = transition_matrices(system, max_step)
        return CertificateGrid(t, usys.delta_fn(t), bounds, usys.period, Phi=Phi)
    t, constant = time_grid(system, max_step)
    steps = step_matrices(system, t, constant)
    return CertificateGrid(t, usys.delta_fn(t), bounds, usys.period, steps=steps)


def payload_uncertain_system(
    cycle: Cycle,
    payload: Payload,
    mass_bounds,
    uncertainty=None,
    *,
    step: float = 1e-4,
    switch_times=None,
) -> UncertainSystem:
    """The hybrid cycle's linearisation with the payload mass as an uncertain parameter.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the arm without payload; the payload is held in
        ``[pick, place)`` of :func:`~repetita.cycles.pick_place_times`.
    payload : Payload
        Its ``mass`` is the nominal ``m₀``, kg.
    mass_bounds : (float, float)
        Payload masses to certify, kg; the box is ``m₀ ± ε b`` with ``b`` of
        :attr:`~repetita.robust.uncertainty.PayloadUncertainty.bound`.
    uncertainty : Uncertainty, optional
        Further stiffness and damping parameters, listed before the payload.
    step : float
        Relative central-difference step of ``∂A_v/∂m``.
    switch_times : (float, float), optional
        Times of the pick and the place, s; default
        :func:`~repetita.cycles.pick_place_times` (in the dwells). A switch
        during motion with the velocity continuous is no jump in velocity
        coordinates either, only a change of ``A_v``.

    Returns
    -------
    UncertainSystem
        In velocity coordinates ``(q, q̇)``; the last parameter is
        ``payload_mass`` in kg.

    Raises
    ------
    ValueError
        For bounds that do not contain the mass, a pick not before the place,
        or ``matrix`` parameters (their entries refer to ``(q, p)``).
    """
    bound = PayloadUncertainty(payload, mass_bounds).bound
    t_pick, t_place = _switch_times(cycle, switch_times)
    params = () if uncertainty is None else uncertainty.parameters
    for p in params:
        if p.kind not in ("stiffness", "damping"):
            raise ValueError(
                f"a '{p.kind}' parameter is not carried over; give stiffness or damping"
            )
    if uncertainty is not None:
        uncertainty.check(cycle.arm.nx, cycle.arm.n)
    bare = cycle.arm
    h = step * max(payload.mass, bound)
    modes = {
        key: Arm(payload_arm(bare.params, dataclasses.replace(payload, mass=payload.mass + dm)))
        for key, dm in (("loaded", 0.0), ("plus", h), ("minus", -h))
        if payload.mass + dm >= 0.0
    }
    n, nx = bare.n, bare.nx

    def loaded_at(t):
        return _held_at(cycle, t, t_pick, t_place)

    A_fn = _hybrid_A(cycle, modes["loaded"], t_pick, t_place)
    hi = modes["plus"]
    lo = modes.get("minus", modes["loaded"])
    width = h if "minus" not in modes else 2 * h  # one-sided at m₀ = 0
    jac_hi, jac_lo = velocity_jacobian(hi), velocity_jacobian(lo)

    def delta_fn(t):
        t = np.atleast_1d(np.asarray(t, float))
        out = np.zeros((len(params) + 1, len(t), nx, nx))
        inside = loaded_at(t)
        M = _mode_mass(bare, modes["loaded"], cycle.joint_at(t)[0], inside)
        if np.any(inside):
            ti = t[inside]
            out[-1, inside] = (
                _mode_jacobian(hi, jac_hi, cycle, ti) - _mode_jacobian(lo, jac_lo, cycle, ti)
            ) / width
        Minv = np.linalg.inv(M)
        for k, p in enumerate(params):
            col = p.joint if p.kind == "stiffness" else n + p.joint
            out[k, :, n:, col] = -Minv[:, :, p.joint]
        return out

    system = _velocity_system(cycle, A_fn, t_pick, t_place)
    labels = (*(p.label() for p in params), "payload_mass")
    bounds = np.append([p.bound for p in params], bound)
    return UncertainSystem(system, _Memo(delta_fn), bounds, labels)
