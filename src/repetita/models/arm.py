"""Serial arms in momentum form, written once as a Hamiltonian.

Planar arms (:class:`ArmParams`, the presets of the seeds) and spatial
chains (:class:`repetita.models.chain.ChainParams`, from URDF or MJCF) are
both an :class:`Arm`: only the mass matrix, potential and kinematics differ.

The state is ``x = (q, p)`` with generalised coordinates ``q`` (rad) and
momenta ``p = M(q) q̇``. The dynamics are

    q̇ = ∂H/∂p,    ṗ = −∂H/∂q − D q̇ + G u,

with ``H(q, p) = ½ pᵀ M(q)⁻¹ p + V(q)`` (kinetic plus spring and gravity
energy), a constant diagonal damping ``D`` and a constant input gain ``G``.
So ``ẋ = f(x) + B u`` with the constant ``B = [0; G]``: the linearisation
along a cycle does not depend on the input (seed 000, eqs. 3–4).

Everything (``f``, ``∂f/∂x``, inverse dynamics, energy, kinematics) is derived
from this one definition by CasADi's automatic differentiation, so the
derivatives are exact and cannot disagree with the model.

Springs, dampers and motors act on the coordinate ``q_j`` that the arm uses:
with ``angles="absolute"`` and a parallelogram drive (the SCARA of seed 000)
motor 2 turns the absolute angle of link 2; with ``angles="relative"`` each
acts on its joint angle.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import NamedTuple

import casadi as cs
import numpy as np

from repetita.models.params import ArmParams, Link, Motor
from repetita.models.planar import hamiltonian_drift, inverse_dynamics_rhs, planar_mechanics

__all__ = [
    "Arm",
    "ArmParams",
    "Link",
    "Motor",
    "hamiltonian_drift",
    "inverse_dynamics_rhs",
    "planar_mechanics",
]


#: Points per call of a batched function (:meth:`Arm._call_buffered`).
_MAP_BLOCK = 256


@functools.lru_cache(maxsize=128)
def _serial_map(fn: cs.Function, n: int, shared: tuple[int, ...]) -> cs.Function:
    """``fn`` mapped over ``n`` points, the inputs ``shared`` the same for all.

    Kept for the process: functions shared between arms (the planar arms'
    compiled ones) are mapped once, not once per arm; each arm keeps its own
    buffers of the map.
    """
    return fn.map(fn.name(), "serial", n, list(shared), [])


class _Symbols(NamedTuple):
    """The symbols and expressions an :class:`Arm`'s CasADi functions are built from."""

    q: cs.SX
    p: cs.SX
    qd: cs.SX
    qdd: cs.SX
    u: cs.SX
    x: cs.SX
    M: cs.SX
    V: cs.SX
    D: np.ndarray
    G: np.ndarray
    ee: cs.SX
    pts: cs.SX
    qdot: cs.SX
    H: cs.SX
    dHdq: cs.SX
    f: cs.SX


class Arm:
    """An arm model: ``ẋ = f(x) + B u`` with exact derivatives.

    Parameters
    ----------
    params : ArmParams or ChainParams
        The arm's constant data: a planar arm or a spatial chain. An uncertain
        or perturbed arm is ``Arm(dataclasses.replace(params, ...))``, never a
        separate code path.

    Notes
    -----
    Array methods accept one point (``q`` of shape (n,)) or a batch (shape
    (N, n)) and return arrays with the matching leading dimension.
    """

    def __init__(self, params):
        self.params = params
        self.n = params.n
        self.nx = 2 * params.n
        self.m = getattr(params, "m", params.n)
        self._maps: dict[tuple[int, int], cs.Function] = {}
        self._fast_A: cs.Function | None = None
        self._theta = None  # the numbers of a planar arm, see _planar_batch
        self._build()

    def __repr__(self) -> str:
        return f"Arm({self.params.name!r}, n={self.n}, input={self.params.input_kind})"

    @property
    def spatial(self) -> bool:
        """True for a chain read from a URDF/MJCF file (3-D tip), False for a planar arm."""
        return self._spatial

    @property
    def task_dim(self) -> int:
        """Coordinates of the tip point: 2 for a planar arm, 3 for a spatial chain."""
        return 3 if self._spatial else 2

    # -- construction ------------------------------------------------------------------
    def _planar_terms(self, q):
        """Mass matrix, potential, damping, gain, tip and link points of a planar arm."""
        P = self.params
        M, V, ee, pts = planar_mechanics(P, q)
        damping = [lk.damping + (lk.motor.back_emf_damping if lk.motor else 0.0) for lk in P.links]
        gain = [lk.motor.voltage_gain if lk.motor else 1.0 for lk in P.links]
        return M, V, np.diag(damping), np.diag(gain), ee, pts

    def _build(self):
        """The Hamiltonian and ``f``; every CasADi function is built on first use.

        An arm that only runs a plant never needs its ``∂f/∂x`` or inverse
        dynamics, and each function costs 0.1–0.5 ms to build: the
        ``cs_*`` functions below are cached properties over these symbols.
        """
        from repetita.models.chain import ChainParams, chain_terms, ldl_solve

        P, n, m = self.params, self.n, self.m
        q = cs.SX.sym("q", n)
        p = cs.SX.sym("p", n)
        qd = cs.SX.sym("qd", n)
        qdd = cs.SX.sym("qdd", n)
        u = cs.SX.sym("u", m)
        x = cs.vertcat(q, p)

        spatial = self._spatial = isinstance(P, ChainParams)
        tip_rotation = None
        if spatial:
            terms = chain_terms(P, q)
            M, V, ee, pts = terms.M, terms.V, terms.tip, terms.points
            D, G = P.damping_matrix, P.input_matrix
            # A symbolic LDLᵀ keeps the graph of q̇ = M⁻¹ p small (n³/6 products).
            qdot = ldl_solve(M, p)
            tip_rotation = terms.tip_rotation
        else:
            M, V, D, G, ee, pts = self._planar_terms(q)
            qdot = cs.solve(M, p)

        H, dHdq, f = hamiltonian_drift(p, qdot, V, q, lambda v: D @ v)

        self.D = D
        self.G = G
        self.B = np.vstack([np.zeros((n, m)), G])
        self._sym = _Symbols(q, p, qd, qdd, u, x, M, V, D, G, ee, pts, qdot, H, dHdq, f)
        self._tip_rotation = tip_rotation

    @functools.cached_property
    def cs_f(self) -> cs.Function:
        """``x ↦ f(x)``, the drift of ``ẋ = f(x) + B u``."""
        s = self._sym
        return cs.Function("f", [s.x], [s.f], ["x"], ["f"])

    @functools.cached_property
    def cs_dynamics(self) -> cs.Function:
        """``(x, u) ↦ ẋ = f(x) + B u``."""
        s = self._sym
        return cs.Function("xdot", [s.x, s.u], [self._xdot])

    @functools.cached_property
    def _xdot(self):
        s = self._sym
        return s.f + cs.vertcat(cs.SX.zeros(self.n), s.G @ s.u)

    @functools.cached_property
    def cs_acceleration(self) -> cs.Function:
        """``(x, u) ↦ q̈``: ``d/dt(M⁻¹ p)`` along ``ẋ = f + B u``."""
        s = self._sym
        return cs.Function("qdd", [s.x, s.u], [cs.jtimes(s.qdot, s.x, self._xdot)])

    @functools.cached_property
    def cs_A(self) -> cs.Function:
        """``x ↦ A(x) = ∂f/∂x``, dense (for the buffered batch call)."""
        s = self._sym
        if self._spatial:
            A = cs.densify(self._chain_jacobian(s.q, s.p, s.M, s.V, s.qdot))
        else:
            # Merging its common subexpressions (cs.cse) took longer than it
            # saved on a run of repetitive control.
            A = cs.densify(cs.jacobian(s.f, s.x))
        return cs.Function("A", [s.x], [A], ["x"], ["A"])

    @functools.cached_property
    def cs_mass(self) -> cs.Function:
        """``q ↦ M(q)``."""
        return cs.Function("M", [self._sym.q], [self._sym.M])

    @functools.cached_property
    def cs_momentum(self) -> cs.Function:
        """``(q, q̇) ↦ p = M(q) q̇``."""
        s = self._sym
        return cs.Function("p", [s.q, s.qd], [s.M @ s.qd])

    @functools.cached_property
    def cs_velocity(self) -> cs.Function:
        """``(q, p) ↦ q̇ = M(q)⁻¹ p``."""
        s = self._sym
        return cs.Function("qd", [s.q, s.p], [s.qdot])

    @functools.cached_property
    def cs_inverse_dynamics(self) -> cs.Function:
        """``(q, q̇, q̈) ↦ u``: ``ṗ = (∂(M q̇)/∂q) q̇ + M q̈``, then ``G u`` solved for ``u``."""
        s = self._sym
        rhs = inverse_dynamics_rhs(s.M, s.dHdq, s.q, s.p, s.qd, s.qdd, lambda v: s.D @ v)
        if s.G.shape[0] == s.G.shape[1]:
            u_inv = cs.solve(cs.DM(s.G), rhs)
        else:
            # Under-actuated: the least-squares input; the passive rows are the
            # motion's consistency condition, not met by every q(t).
            u_inv = cs.DM(np.linalg.pinv(s.G)) @ rhs
        return cs.Function("u", [s.q, s.qd, s.qdd], [u_inv])

    @functools.cached_property
    def cs_energy(self) -> cs.Function:
        """``x ↦ H(q, p)``."""
        return cs.Function("H", [self._sym.x], [self._sym.H])

    @functools.cached_property
    def cs_end_effector(self) -> cs.Function:
        """``q ↦`` the end-effector position."""
        return cs.Function("ee", [self._sym.q], [self._sym.ee])

    @functools.cached_property
    def cs_task_jacobian(self) -> cs.Function:
        """``q ↦ ∂(end effector)/∂q``."""
        s = self._sym
        return cs.Function("J", [s.q], [cs.jacobian(s.ee, s.q)])

    @functools.cached_property
    def cs_points(self) -> cs.Function:
        """``q ↦`` base, joints and end effector."""
        return cs.Function("points", [self._sym.q], [self._sym.pts])

    @functools.cached_property
    def cs_tip_rotation(self) -> cs.Function:
        """``q ↦`` the tip frame's rotation (spatial chains only)."""
        if self._tip_rotation is None:
            raise AttributeError("cs_tip_rotation is defined for spatial chains")
        return cs.Function("R", [self._sym.q], [self._tip_rotation])

    def _chain_jacobian(self, q, p, M, V, qdot):
        """``∂f/∂x`` of a chain from the second derivatives of its Lagrangian.

        With ``ℒ(q, v) = T(q, v) − V(q)``, ``−∂H/∂q = ∂ℒ/∂q`` at ``v = q̇`` and
        ``M = ∂²T/∂v²``. Writing ``K = ∂²T/∂v∂q`` (``K[i, k] = ∂(M v)_i/∂q_k``)
        and ``W = M⁻¹ K``, the chain rule gives

            ∂f/∂x = [[−W, M⁻¹], [ℒ_qq − KᵀW + D W, (Kᵀ − D) M⁻¹]],

        the same exact derivative as differentiating ``f`` through ``M⁻¹``, but
        with the second derivatives taken of the O(n) kinetic energy instead
        of the O(n³) solve: for the Panda 11 200 operations instead of 81 300.
        """
        from repetita.models.chain import chain_terms, ldl_solve

        n, D = self.n, self.params.damping_matrix
        v = cs.SX.sym("v", n)
        terms = chain_terms(self.params, q, v)
        lag = terms.T - V
        Lqq, _ = cs.hessian(lag, q)
        K = cs.jacobian(cs.gradient(terms.T, v), q)
        Minv = ldl_solve(M, cs.DM.eye(n))
        W = Minv @ K
        top = cs.horzcat(-W, Minv)
        bottom = cs.horzcat(Lqq - K.T @ W + D @ W, (K.T - D) @ Minv)
        A = cs.vertcat(top, bottom)
        return cs.substitute(A, v, qdot)

    # -- batched evaluation -------------------------------------------------------------
    def _call(self, fn: cs.Function, *args):
        """Evaluate ``fn`` on one point or on a batch along the first axis."""
        arrs = [np.asarray(a, dtype=float) for a in args]
        if arrs[0].ndim == 1:
            out = fn(*arrs)
            return np.array(out.full()).squeeze(axis=-1) if out.size2() == 1 else out.full()
        N = arrs[0].shape[0]
        if fn.sparsity_out(0).is_dense() and all(
            a.ndim == 2 and a.shape[0] == N and fn.size_in(i) == (a.shape[1], 1)
            for i, a in enumerate(arrs)
        ):
            out = self._call_buffered(fn, *arrs)
            return out[:, :, 0] if out.shape[2] == 1 else out
        key = (id(fn), N)
        mapped = self._maps.get(key)
        if mapped is None:
            mapped = fn.map(N, "serial")
            self._maps[key] = mapped
        out = mapped(*[a.T for a in arrs]).full()  # (rows, cols*N)
        rows, cols = fn.size_out(0)
        if cols == 1:
            return out.T.copy()
        return out.reshape(rows, N, cols).transpose(1, 0, 2).copy()

    # -- public API -------------------------------------------------------------------------
    def f(self, x) -> np.ndarray:
        """Drift ``f(x) = (∂H/∂p, −∂H/∂q − D q̇)`` of ``ẋ = f(x) + B u``.

        Parameters
        ----------
        x : array_like, shape (2n,) or (N, 2n)
            State ``(q, p)``: rad and kg m²/s.

        Returns
        -------
        ndarray, shape (2n,) or (N, 2n)
        """
        return self._call(self.cs_f, x)

    def dynamics(self, x, u) -> np.ndarray:
        """``ẋ = f(x) + B u`` (seed 000, eq. 3 in momentum form).

        Parameters
        ----------
        x : array_like, shape (2n,) or (N, 2n)
            State ``(q, p)``.
        u : array_like, shape (m,) or (N, m)
            Input, V (motors) or Nm (torque input).

        Returns
        -------
        ndarray, shape (2n,) or (N, 2n)
        """
        return self._call(self.cs_dynamics, x, u)

    def acceleration(self, x, u) -> np.ndarray:
        """Joint accelerations ``q̈ = d/dt(M(q)⁻¹ p)`` along ``ẋ = f(x) + B u``.

        Parameters
        ----------
        x : array_like, shape (2n,) or (N, 2n)
            State ``(q, p)``.
        u : array_like, shape (m,) or (N, m)
            Input, V or Nm.

        Returns
        -------
        ndarray, shape (n,) or (N, n)
            rad/s².
        """
        return self._call(self.cs_acceleration, x, u)

    def jacobian(self, x) -> np.ndarray:
        """Exact ``A(x) = ∂f/∂x`` by automatic differentiation (seed 000, eq. 4).

        ``B`` is constant, so this is also the Jacobian of the full dynamics.

        Parameters
        ----------
        x : array_like, shape (2n,) or (N, 2n)
            State ``(q, p)``.

        Returns
        -------
        ndarray, shape (2n, 2n) or (N, 2n, 2n)
        """
        x = np.asarray(x, dtype=float)
        if x.ndim == 2:
            # In place through the buffer API: 1.7x faster than through DM
            # for the planar arms too (1600 states of the seed cycle).
            if self._spatial:
                return self._call_buffered(self._compiled_A(), x)
            fast = self._planar_batch("A", x)
            if fast is not None:
                return self._call_buffered(fast[0], x, fast[1])
            return self._call_buffered(self.cs_A, x)
        return self._call(self.cs_A, x)

    def _planar_batch(self, kind: str, first):
        """``(function, θ)`` of :mod:`repetita.models.planar_compiled` for a batch, or None.

        The compiled function ``kind`` that the planar arms of this structure
        share, and this arm's numbers, for a batch ``first`` (N, k) only (one
        point is not worth a call through a map); None for a chain or
        without a compiler.
        """
        if self._spatial or np.ndim(first) != 2:
            return None
        from repetita.models.planar_compiled import planar_function, planar_numbers

        fn = planar_function(kind, self.n, self.params.angles)
        if fn is None:
            return None
        if self._theta is None:
            self._theta = planar_numbers(self.params)
        return fn, self._theta

    def _call_buffered(self, fn: cs.Function, *args: np.ndarray) -> np.ndarray:
        """Batched ``fn`` with one dense (r, c) output, through CasADi's buffer API.

        The mapped function reads each (N, k) argument in place (its memory is
        CasADi's column-major (k, N)) and writes straight into an (N, c, r)
        array, which avoids two conversions through ``DM`` that otherwise
        cost four times the evaluation. A 1-D argument is passed to every
        point. Returns the (N, r, c) view of it.
        """
        N = args[0].shape[0]
        rows, cols = fn.size_out(0)
        # Kept referenced until the evaluation: CasADi holds only the pointers.
        ins = [np.ascontiguousarray(a, dtype=float) for a in args]
        # A 1-D argument is the same for every point (a planar arm's numbers).
        shared = [i for i, a in enumerate(ins) if a.ndim == 1]
        out = np.empty((N, cols, rows))
        # Blocks of _MAP_BLOCK points through one map, and one map for the
        # rest: building a map costs about 0.3 µs per point, as much as
        # evaluating a small arm's function there, and each new arm (the
        # plant's, an identified one) would build one per batch size it meets.
        for start in range(0, N, _MAP_BLOCK):
            stop = min(start + _MAP_BLOCK, N)
            key = (id(fn), start - stop)
            entry = self._maps.get(key)
            if entry is None:
                entry = _serial_map(fn, stop - start, tuple(shared)).buffer()
                self._maps[key] = entry
            buf, evaluate = entry
            for i, a in enumerate(ins):
                buf.set_arg(i, memoryview(a if i in shared else a[start:stop]))
            buf.set_res(0, memoryview(out[start:stop]))
            evaluate()
        return out.transpose(0, 2, 1)

    def _compiled_A(self) -> cs.Function:
        """``cs_A`` compiled to C and cached on disk (see :mod:`repetita.models.compiled`).

        Only chains use it: their ``∂f/∂x`` dominates an analysis, while the
        planar presets are already fast interpreted. Falls back to ``cs_A``.
        """
        if self._fast_A is None:
            from repetita.models.compiled import compiled_function

            fast = compiled_function(self.cs_A)
            self._fast_A = self.cs_A if fast is None else fast
        return self._fast_A

    def mass_matrix(self, q) -> np.ndarray:
        """Inertia matrix ``M(q)``, kg m².

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.

        Returns
        -------
        ndarray, shape (n, n) or (N, n, n)
        """
        q = np.asarray(q, float)
        # _call drops a one-column output's last axis, which for a one-joint arm
        # is the matrix's own.
        return np.asarray(self._call(self.cs_mass, q)).reshape((*q.shape[:-1], self.n, self.n))

    def momentum(self, q, qd) -> np.ndarray:
        """Momenta ``p = M(q) q̇``, kg m²/s.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.
        qd : array_like, shape (n,) or (N, n)
            Joint velocities, rad/s.

        Returns
        -------
        ndarray, shape (n,) or (N, n)
        """
        fast = self._planar_batch("momentum", q)
        if fast is not None:
            return self._call_buffered(fast[0], q, qd, fast[1])[:, :, 0]
        return self._call(self.cs_momentum, q, qd)

    def velocity(self, q, p) -> np.ndarray:
        """Joint velocities ``q̇ = M(q)⁻¹ p = ∂H/∂p``, rad/s.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.
        p : array_like, shape (n,) or (N, n)
            Momenta, kg m²/s.

        Returns
        -------
        ndarray, shape (n,) or (N, n)
        """
        return self._call(self.cs_velocity, q, p)

    def state(self, q, qd) -> np.ndarray:
        """The state ``x = (q, p)`` from positions and velocities.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.
        qd : array_like, shape (n,) or (N, n)
            Joint velocities, rad/s.

        Returns
        -------
        ndarray, shape (2n,) or (N, 2n)
        """
        q = np.asarray(q, float)
        return np.concatenate([q, self.momentum(q, qd)], axis=-1)

    def split(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities ``(q, q̇)`` from states ``x``.

        Parameters
        ----------
        x : array_like, shape (2n,) or (N, 2n)
            State ``(q, p)``.

        Returns
        -------
        q, qd : ndarray, shape (n,) or (N, n)
            rad and rad/s.
        """
        x = np.asarray(x, float)
        q, p = x[..., : self.n], x[..., self.n :]
        return q, self.velocity(q, p)

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """The input ``u`` that gives ``q̈`` at ``(q, q̇)``.

        Solves ``G u = ṗ + ∂H/∂q + D q̇`` with ``ṗ = (∂(M q̇)/∂q) q̇ + M q̈``.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.
        qd : array_like, shape (n,) or (N, n)
            Joint velocities, rad/s.
        qdd : array_like, shape (n,) or (N, n)
            Joint accelerations, rad/s².

        Returns
        -------
        ndarray, shape (m,) or (N, m)
            V (motors) or Nm (torque input).
        """
        fast = self._planar_batch("input_torque", q)
        if fast is not None:
            # G is diagonal for a planar arm: the arm's own function divides by
            # it last, as here.
            torque = self._call_buffered(fast[0], q, qd, qdd, fast[1])[:, :, 0]
            return torque / np.diag(self.G)
        return self._call(self.cs_inverse_dynamics, q, qd, qdd)

    def energy(self, x) -> np.ndarray | float:
        """Hamiltonian ``H(q, p) = ½ pᵀ M(q)⁻¹ p + V(q)``, J.

        Parameters
        ----------
        x : array_like, shape (2n,) or (N, 2n)
            State ``(q, p)``.

        Returns
        -------
        float or ndarray, shape (N,)
        """
        out = self._call(self.cs_energy, x)
        return float(out) if np.ndim(out) == 0 else np.asarray(out).reshape(-1)

    def end_effector(self, q) -> np.ndarray:
        """End-effector position: in the plane (planar arm) or in space (chain), m.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.

        Returns
        -------
        ndarray, shape (d,) or (N, d)
            ``d = 2`` for a planar arm, 3 for a spatial chain (its tip point).
        """
        return self._call(self.cs_end_effector, q)

    def task_jacobian(self, q) -> np.ndarray:
        """Task Jacobian ``∂(end effector)/∂q``, m/rad.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.

        Returns
        -------
        ndarray, shape (d, n) or (N, d, n)
            ``d = 2`` planar, 3 spatial.
        """
        return self._call(self.cs_task_jacobian, q)

    def payload_sensitivity(self, j: int) -> cs.Function:
        """``Δ(x) = ∂A/∂δ`` at ``δ = 0`` for a point mass ``δ`` at body ``j``'s centre of mass.

        A point mass at the centre of mass adds ``δ J_cᵀ J_c`` to ``M(q)`` and
        ``−δ g·c(q)`` to the potential, leaving the body's centre and inertia
        where they are, so ``Arm(params.with_body(j, mass=m + δ))`` is the
        perturbed arm. ``A`` is not affine in a mass (it enters through
        ``M⁻¹``): this is the exact first-order term, by CasADi, of the
        Hamiltonian with the payload. Spatial chains only.

        Parameters
        ----------
        j : int
            Body (and joint) index, 0-based.

        Returns
        -------
        casadi.Function
            ``x`` (2n,) → ``Δ`` (2n, 2n), in units of ``A`` per kg.
        """
        from repetita.models.chain import chain_terms, ldl_solve

        if not self._spatial:
            raise TypeError("payload uncertainty is defined for spatial chains")
        n = self.n
        q, p, d = cs.SX.sym("q", n), cs.SX.sym("p", n), cs.SX.sym("d")
        x = cs.vertcat(q, p)
        terms = chain_terms(self.params, q)
        c = terms.coms[j, :].T
        Jc = cs.jacobian(c, q)
        M = terms.M + d * (Jc.T @ Jc)
        V = terms.V - d * cs.dot(cs.DM(self.params.gravity), c)
        qdot = ldl_solve(M, p)
        H = 0.5 * cs.dot(p, qdot) + V
        f = cs.vertcat(qdot, -cs.gradient(H, q) - self.D @ qdot)
        A = cs.jacobian(f, x)
        dA = cs.substitute(cs.jacobian(cs.vec(A), d), d, 0)
        return cs.Function("dA_dm", [x], [cs.densify(cs.reshape(dA, self.nx, self.nx))])

    def tip_rotation(self, q) -> np.ndarray:
        """Orientation of the tip frame in the world (spatial chains only).

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Model coordinates.

        Returns
        -------
        ndarray, shape (3, 3) or (N, 3, 3)
        """
        if not self._spatial:
            raise TypeError("tip_rotation is defined for spatial chains, not planar arms")
        return self._call(self.cs_tip_rotation, q)

    def link_points(self, q) -> np.ndarray:
        """Base, joints and end effector, m.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint coordinates, rad.

        Returns
        -------
        ndarray, shape (n+1, 2) or (N, n+1, 2)
            For a planar arm. A spatial chain gives (n+2, 3): the world origin,
            the n joint origins and the tip.
        """
        return self._call(self.cs_points, q)

    def with_params(self, **changes) -> Arm:
        """A new arm with ``dataclasses.replace(self.params, **changes)``.

        Parameters
        ----------
        **changes
            Fields of :class:`ArmParams` (``links``, ``gravity``, ``angles``,
            ``name``) or of :class:`~repetita.models.chain.ChainParams` to
            replace; an unknown field raises :class:`TypeError`.

        Returns
        -------
        Arm
        """
        return Arm(dataclasses.replace(self.params, **changes))
