"""Uncertain parameters that enter the linearisation affinely (seed 000, eq. 5).

The uncertain system along a cycle is

    ẋ̄ = (A(t) + Σ_j δ_j Δ_j(t)) x̄,    δ_j ∈ [−ε b_j, ε b_j],

with known matrices ``Δ_j(t)`` and bounds ``b_j``; ``ε`` is the robustness
measure that the certificates bound from below and the audit from above.

Three kinds of parameter are built from an :class:`~repetita.models.Arm`:

* ``stiffness`` on joint j: an extra spring ``−δ_j q_j`` in ``ṗ_j``, so
  ``Δ_j`` has a single −1 in row ``p_j``, column ``q_j`` (DESIGN.md), Nm/rad;
* ``damping`` on joint j: an extra viscous torque ``−δ_j q̇_j = −δ_j (M(q)⁻¹p)_j``
  in ``ṗ_j``. Its linearisation is the row ``−∂(M⁻¹p)_j/∂x``: it depends on the
  state, through ``p`` and also through ``q`` (the inertia changes along the
  cycle), so it is taken from the arm's CasADi velocity map, Nms/rad;
* ``mass`` on body j (spatial chains): a payload ``δ_j`` kg at the centre
  of mass of the body that moves with joint j. ``A`` is not affine in a mass
  (it enters through ``M⁻¹``), so ``Δ_j(x) = ∂A/∂δ`` at ``δ = 0``, the exact
  first-order term (:meth:`repetita.models.Arm.payload_sensitivity`); the
  certificate and the audit then hold for that first-order family;
* ``matrix``: a single +1 at a given (row, col) of ``Δ``, for users who know
  their Δ (units of ``A``).

Both arm kinds equal the change of the exact Jacobian of the perturbed arm
``Arm(params.with_link(j, stiffness=k + δ))``, because the model is affine in
stiffness and damping; ``tests/invariants`` checks that.

TOML form (joint, row and col are 1-based)::

    [[parameters]]
    kind = "stiffness"
    joint = 1
    bound = 0.3

    [[parameters]]
    kind = "matrix"
    row = 3
    col = 1
    bound = 0.5

    [payload]                 # optional: the payload mass between pick and place
    mass = 0.2                # nominal, kg
    mass_bounds = [0.0, 0.4]  # certified range, kg
    inertia = 0.0             # optional, kg m² about its centre
    com = [0.0, 0.0]          # optional, m in the tip frame

A payload is not a Δ of the arm's own linearisation: it is active only from
the pick to the place, and its Δ comes from the hybrid cycle
(:mod:`repetita.robust.payload`, which
:meth:`~repetita.robust.UncertainSystem.from_cycle` calls when the
uncertainty has one). With a payload the ``[[parameters]]`` may be left out.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import casadi as cs
import numpy as np

from repetita.config import check_keys, load_toml, require_finite
from repetita.errors import InputError
from repetita.io import VALUE_BOUND

__all__ = [
    "SEED_UNCERTAINTY",
    "PayloadUncertainty",
    "UncertainParameter",
    "Uncertainty",
    "load_uncertainty",
    "parse_joint_bound",
    "payload_uncertainty_from_mapping",
    "uncertainty_from_mapping",
    "vertex_signs",
]

Kind = Literal["stiffness", "damping", "mass", "matrix"]
_KINDS = ("stiffness", "damping", "mass", "matrix")


@dataclass(frozen=True)
class UncertainParameter:
    """One uncertain parameter ``δ_j ∈ [−ε b_j, ε b_j]``.

    Attributes
    ----------
    kind : {"stiffness", "damping", "mass", "matrix"}
    bound : float
        ``b_j > 0``, in the parameter's unit (Nm/rad, Nms/rad, kg, or that of ``A``).
    joint : int
        0-based joint index (stiffness, damping; mass: the body of that joint).
    row, col : int
        0-based entry of ``Δ`` (matrix).
    """

    kind: Kind
    bound: float
    joint: int = -1
    row: int = -1
    col: int = -1

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"unknown uncertainty kind {self.kind!r} (known: {', '.join(_KINDS)})")
        if not np.isfinite(self.bound) or not 0 < self.bound <= VALUE_BOUND:
            raise ValueError(
                f"bound must be a positive number up to {VALUE_BOUND:g}, got {float(self.bound):g}"
            )
        if self.kind == "matrix":
            if self.row < 0 or self.col < 0:
                raise ValueError("a matrix entry needs row and col")
        elif self.joint < 0:
            raise ValueError(f"a {self.kind} uncertainty needs a joint")

    def label(self) -> str:
        """Short name for tables, 1-based as in files: ``stiffness[1]``, ``A[3,1]``."""
        if self.kind == "matrix":
            return f"A[{self.row + 1},{self.col + 1}]"
        return f"{self.kind}[{self.joint + 1}]"


@dataclass(frozen=True)
class PayloadUncertainty:
    """A payload held from the pick to the place, its mass uncertain within bounds.

    Attributes
    ----------
    payload : Payload
        Its ``mass`` is the nominal mass ``m₀``, kg.
    mass_bounds : (float, float)
        ``(m_lo, m_hi)``, kg, with ``0 ≤ m_lo ≤ m₀ ≤ m_hi`` and ``m_lo < m_hi``.
    """

    payload: Any
    mass_bounds: tuple[float, float]

    def __post_init__(self):
        object.__setattr__(self, "mass_bounds", tuple(float(v) for v in self.mass_bounds))
        if len(self.mass_bounds) != 2:
            raise ValueError("mass_bounds needs two masses [lo, hi], kg")
        lo, hi = self.mass_bounds
        m = self.payload.mass
        if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 <= lo <= m <= hi and lo < hi):
            raise ValueError(
                f"mass_bounds must satisfy 0 <= lo <= mass <= hi with lo < hi, "
                f"got [{lo:g}, {hi:g}] around {m:g} kg"
            )

    @property
    def bound(self) -> float:
        """Half-width ``b`` of the symmetric box ``m₀ ± b`` that covers the bounds, kg."""
        lo, hi = self.mass_bounds
        return max(hi - self.payload.mass, self.payload.mass - lo)


@dataclass(frozen=True)
class Uncertainty:
    """A list of uncertain parameters (the box of seed 000, §2.3).

    Attributes
    ----------
    parameters : tuple of UncertainParameter
    payload : PayloadUncertainty, optional
        A payload mass between pick and place; :attr:`bounds` and
        :meth:`delta_function` cover only ``parameters``, the payload's Δ
        comes from the hybrid cycle (:mod:`repetita.robust.payload`).
    """

    parameters: tuple[UncertainParameter, ...]
    payload: PayloadUncertainty | None = None

    def __post_init__(self):
        object.__setattr__(self, "parameters", tuple(self.parameters))
        if not self.parameters and self.payload is None:
            raise ValueError("an uncertainty needs at least one parameter")

    @property
    def m(self) -> int:
        """Number of parameters."""
        return len(self.parameters)

    @property
    def bounds(self) -> np.ndarray:
        """``b``, shape (m,)."""
        return np.array([p.bound for p in self.parameters])

    def to_mapping(self) -> dict[str, Any]:
        """The TOML form (1-based indices), for writing resolved settings."""
        out = []
        for p in self.parameters:
            d: dict[str, Any] = {"kind": p.kind, "bound": p.bound}
            if p.kind == "matrix":
                d.update(row=p.row + 1, col=p.col + 1)
            else:
                d["joint"] = p.joint + 1
            out.append(d)
        mapping: dict[str, Any] = {"parameters": out} if out else {}
        if self.payload is not None:
            pl = self.payload.payload
            mapping["payload"] = {
                "mass": pl.mass,
                "mass_bounds": list(self.payload.mass_bounds),
                "inertia": pl.inertia,
                "com": list(pl.com),
            }
        return mapping

    def check(self, nx: int, n_joints: int | None, where: str = "uncertainty") -> None:
        """Raise :class:`InputError` if an index does not fit the system.

        ``n_joints`` is None for a system without an arm (an .npz system),
        where only ``matrix`` entries make sense.

        Parameters
        ----------
        nx : int
            State dimension of the system.
        n_joints : int or None
            Joints of the arm, None without one.
        where : str
            Location named in the message.
        """
        for p in self.parameters:
            if p.kind == "matrix":
                if p.row >= nx or p.col >= nx:
                    raise InputError(
                        f"{where}: entry ({p.row + 1},{p.col + 1}) is outside the {nx}x{nx} system"
                    )
            elif n_joints is None:
                raise InputError(f"{where}: '{p.kind}' needs an arm model; use kind = 'matrix'")
            elif p.joint >= n_joints:
                raise InputError(
                    f"{where}: joint {p.joint + 1} does not exist (the arm has {n_joints})"
                )

    def delta_function(self, arm) -> Callable[[np.ndarray], np.ndarray]:
        """``Δ(x)`` along states of ``arm``.

        Parameters
        ----------
        arm : Arm

        Returns
        -------
        callable
            ``fn(x)`` with ``x`` of shape (K, 2n) returns ``Δ`` of shape (m, K, 2n, 2n).
        """
        if self.payload is not None:
            raise ValueError("a payload's Δ comes from the hybrid cycle: use UncertainSystem")
        self.check(arm.nx, arm.n)
        n, nx = arm.n, arm.nx
        const = np.zeros((self.m, nx, nx))
        damping = []  # (parameter index, joint)
        masses = []  # (parameter index, mapped-function builder)
        for i, p in enumerate(self.parameters):
            if p.kind == "stiffness":
                const[i, n + p.joint, p.joint] = -1.0
            elif p.kind == "matrix":
                const[i, p.row, p.col] = 1.0
            elif p.kind == "mass":
                if not arm.spatial:
                    raise InputError("a 'mass' uncertainty needs a spatial chain (URDF/MJCF) model")
                masses.append((i, arm.payload_sensitivity(p.joint)))
            else:
                damping.append((i, p.joint))
        jac = None
        if damping:
            q = cs.SX.sym("q", n)
            pm = cs.SX.sym("p", n)
            qd = arm.cs_velocity(q, pm)
            rows = cs.vertcat(*[qd[j] for _, j in damping])
            jac = cs.Function("dqd_dx", [cs.vertcat(q, pm)], [cs.jacobian(rows, cs.vertcat(q, pm))])

        def fn(x):
            x = np.atleast_2d(np.asarray(x, float))
            K = x.shape[0]
            out = np.broadcast_to(const[:, None], (self.m, K, nx, nx)).copy()
            if jac is not None:
                # One mapped call for all samples: (len(damping), nx*K) -> (K, rows, nx).
                J = jac.map(K, "serial")(x.T).full()
                J = J.reshape(len(damping), K, nx).transpose(1, 0, 2)
                for r, (i, j) in enumerate(damping):
                    out[i, :, n + j, :] = -J[:, r, :]
            for i, sens in masses:
                # (nx, nx*K) column blocks, one per sample.
                D = sens.map(K, "serial")(x.T).full()
                out[i] = D.reshape(nx, K, nx).transpose(1, 0, 2)
            return out

        return fn


#: Seed 000, §3.3: stiffness on joints 1 and 2, bounds ±0.3 and ±1.0 Nm/rad.
SEED_UNCERTAINTY = Uncertainty(
    (UncertainParameter("stiffness", 0.3, joint=0), UncertainParameter("stiffness", 1.0, joint=1))
)


def _bound(value, where: str, text: bool = False) -> float:
    """A bound from a file or (``text``) an option: positive, finite and within ±VALUE_BOUND."""
    bound = require_finite(value, where, text=text)
    if not 0 < bound <= VALUE_BOUND:
        raise InputError(
            f"{where}: the bound must be positive, at most {VALUE_BOUND:g}, got {bound:g}"
        )
    return bound


def _index(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"{where}: expected a 1-based index (integer >= 1), got {value!r}")
    return value - 1


def uncertainty_from_mapping(data: Mapping[str, Any], where: str = "uncertainty") -> Uncertainty:
    """Build an :class:`Uncertainty` from its TOML form (see the module docstring).

    Parameters
    ----------
    data : mapping
        With ``parameters``, a non-empty list of tables (``kind``, ``bound``
        and ``joint`` or ``row``/``col``, 1-based).
    where : str
        Location named in error messages.

    Returns
    -------
    Uncertainty

    Raises
    ------
    InputError
        On an unknown key or kind, a missing or non-positive bound, or a bad index.
    """
    check_keys(data, {"parameters", "payload"}, where)
    payload = None
    if "payload" in data:
        payload = payload_uncertainty_from_mapping(data["payload"], f"{where} [payload]")
    items = data.get("parameters", [] if payload is not None else None)
    if not isinstance(items, list) or (not items and payload is None):
        raise InputError(f"{where}: 'parameters' must be a non-empty array of tables")
    params = []
    for i, item in enumerate(items, start=1):
        w = f"{where}: parameters[{i}]"
        if not isinstance(item, Mapping):
            raise InputError(f"{w}: must be a table")
        kind = item.get("kind")
        if kind not in _KINDS:
            raise InputError(f"{w}: kind must be one of {', '.join(_KINDS)}, got {kind!r}")
        if "bound" not in item:
            raise InputError(f"{w}: key 'bound' is missing")
        bound = _bound(item["bound"], f"{w}.bound")
        if kind == "matrix":
            check_keys(item, {"kind", "bound", "row", "col"}, w)
            for key in ("row", "col"):
                if key not in item:
                    raise InputError(f"{w}: key '{key}' is missing")
            row, col = _index(item["row"], f"{w}.row"), _index(item["col"], f"{w}.col")
            params.append(UncertainParameter(kind, bound, row=row, col=col))
        else:
            check_keys(item, {"kind", "bound", "joint"}, w)
            if "joint" not in item:
                raise InputError(f"{w}: key 'joint' is missing")
            params.append(
                UncertainParameter(kind, bound, joint=_index(item["joint"], f"{w}.joint"))
            )
    return Uncertainty(tuple(params), payload)


def payload_uncertainty_from_mapping(data: Mapping[str, Any], where: str) -> PayloadUncertainty:
    """A ``[payload]`` table (``mass``, ``mass_bounds``, optional ``inertia``, ``com``).

    Parameters
    ----------
    data : mapping
    where : str
        Location named in error messages.

    Returns
    -------
    PayloadUncertainty

    Raises
    ------
    InputError
        On an unknown or missing key or values out of range.
    """
    from repetita.config import dataclass_from_mapping
    from repetita.models.mjcf_export import Payload

    if not isinstance(data, Mapping):
        raise InputError(f"{where}: must be a table")
    data = dict(data)
    if "mass_bounds" not in data:
        raise InputError(f"{where}: key 'mass_bounds' is missing (the certified masses, kg)")
    bounds = data.pop("mass_bounds")
    if not isinstance(bounds, list) or len(bounds) != 2:
        raise InputError(f"{where}.mass_bounds: must be [lo, hi] in kg")
    bounds = tuple(require_finite(v, f"{where}.mass_bounds") for v in bounds)
    if "mass" not in data:
        raise InputError(f"{where}: key 'mass' is missing")
    payload = dataclass_from_mapping(Payload, data, where)
    try:
        return PayloadUncertainty(payload, bounds)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None


def load_uncertainty(path: str | os.PathLike) -> Uncertainty:
    """Read an uncertainty TOML file (unknown keys are errors).

    Parameters
    ----------
    path : str or path-like
        The TOML file (module docstring).

    Returns
    -------
    Uncertainty
    """
    return uncertainty_from_mapping(load_toml(path), where=str(path))


_JB = re.compile(r"^\s*(\d+)\s*=\s*(\S+)\s*$")


def parse_joint_bound(text: str, kind: Kind = "stiffness") -> UncertainParameter:
    """Parse the CLI form ``J=B`` (1-based joint, positive bound), e.g. ``1=0.3``.

    Parameters
    ----------
    text : str
        ``JOINT=BOUND``.
    kind : str
        The parameter kind (``stiffness``, ...), also the option named in errors.

    Returns
    -------
    UncertainParameter
        With the 0-based joint.

    Raises
    ------
    InputError
        On a malformed text, joint 0 or a non-positive bound.
    """
    m = _JB.match(text)
    if not m:
        raise InputError(f"--{kind} {text!r}: expected JOINT=BOUND, for example 1=0.3")
    joint = int(m.group(1))
    if joint < 1:
        raise InputError(f"--{kind} {text!r}: joints are numbered from 1")
    bound = _bound(m.group(2), f"--{kind} {text}", text=True)
    return UncertainParameter(kind, bound, joint=joint - 1)


def vertex_signs(m: int) -> np.ndarray:
    """One sign pattern per ± pair of box vertices, shape (2^(m−1), m), first entry +1.

    C4 at the vertex ``−s`` is C4 at ``s`` with the sign of the Δ-term flipped,
    so the closed-form bound handles both at once (see ``certificate.sample_eps``).

    Parameters
    ----------
    m : int
        Number of uncertain parameters, at least 1.

    Returns
    -------
    ndarray, shape (2^(m−1), m)
        Entries ±1.
    """
    if m < 1:
        raise ValueError("need at least one parameter")
    if m == 1:
        return np.ones((1, 1))
    rest = np.array(np.meshgrid(*([[1.0, -1.0]] * (m - 1)), indexing="ij")).reshape(m - 1, -1).T
    return np.hstack([np.ones((rest.shape[0], 1)), rest])
