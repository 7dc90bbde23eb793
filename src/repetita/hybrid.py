"""A cycle that picks a payload and places it: two modes, Floquet across the switches.

The arm carries nothing from the place to the pick and a payload from the
pick to the place (:class:`~repetita.models.mjcf_export.Payload` at the tip of
the last link). With the payload the last link is the rigid union of both
(:func:`payload_arm`, the parallel-axis theorem); the two modes are two
:class:`~repetita.models.Arm` of the same kinematics.

Both switches happen in a dwell, at a fixed time, with the arm at rest. The
velocity is continuous across a switch (a gripper closing on a part at rest,
as the MuJoCo plant switches the payload's mass), so in the momentum
coordinates of the model the state jumps by ``p⁺ = M⁺(q) M⁻(q)⁻¹ p``; at rest
``p = 0``, the orbit does not jump, and the linearised jump is
``J = [[I, 0], [∂(M⁺ M⁻⁻¹ p)/∂q, M⁺ M⁻⁻¹]]`` with the lower-left block zero at
``p = 0``. In velocity coordinates it is the identity: an at-rest switch needs
no jump map.

A switch may also be given *during motion* (``switches``: the samples of the
pick and the place), velocity still continuous (a part caught at the
gripper's own speed, as MuJoCo switches a body's mass). The orbit's momentum
then jumps, ``p⁺ = M⁺(q) M⁻(q)⁻¹ p ≠ p``, and ``J`` has its full lower-left
block. The switch is *time-triggered* (at a fixed sample), so ``J`` is the
whole saltation matrix: the general saltation matrix of a switching surface
``h(x, t) = 0`` is ``J + (f⁺ − J f⁻) ∇ₓhᵀ / (∂h/∂t + ∇ₓh · f⁻)``, and with
``h = t − t_s`` its correction vanishes because ``∇ₓh = 0``. A
state-triggered switch (the gripper closing when the tip reaches a point)
would need that correction; it is not handled here.

The input is held over each sample (the 500 Hz controller), so the periodic
orbit is that of the sampled system. It is found by Newton shooting on the
hybrid one-period map; each mode's stretch is a compiled RK4 sweep with the
variational equation ``Φ̇ = A(t) Φ`` (exact ``A`` by CasADi), and the
monodromy is ``Φ₃ J_place Φ₂ J_pick Φ₁``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as cs
import numpy as np

from repetita.cycles import Cycle, samples_per_period
from repetita.errors import ConvergenceError
from repetita.models.arm import Arm, ArmParams
from repetita.models.mjcf_export import Payload
from repetita.simulate import rk4_sweep

__all__ = [
    "HybridFloquetResult",
    "finite_difference_monodromy",
    "held_mask",
    "hybrid_feedforward",
    "hybrid_floquet",
    "payload_arm",
]


def payload_arm(params: ArmParams, payload: Payload) -> ArmParams:
    """The arm with the payload merged into its last link (parallel-axis theorem).

    Parameters
    ----------
    params : ArmParams
    payload : Payload
        Mass, inertia about its centre, and centre in the tip frame.

    Returns
    -------
    ArmParams
        The last link's mass, centre of mass and inertia about it include the
        payload. A centre off the link's axis (``com[1] ≠ 0``) is not a
        planar link of this model and is refused.
    """
    if payload.com[1] != 0.0:
        raise ValueError("a payload off the last link's axis (com[1] != 0) is not supported")
    lk = params.links[-1]
    xp = lk.length + payload.com[0]
    m = lk.mass + payload.mass
    c = (lk.mass * lk.com + payload.mass * xp) / m
    inertia = (
        lk.inertia + lk.mass * (lk.com - c) ** 2 + payload.inertia + payload.mass * (xp - c) ** 2
    )
    merged = params.with_link(params.n - 1, mass=m, com=c, inertia=inertia)
    return dataclasses.replace(merged, name=f"{params.name}+payload")


def hybrid_feedforward(
    cycle: Cycle, payload: Payload, dt: float, *, switches: tuple[int, int] | None = None
) -> np.ndarray:
    """The held input of the cycle with the payload: each mode's inverse dynamics, (N, m).

    The nominal input of :meth:`Cycle.zoh_input` (mid-sample inverse
    dynamics) on the arm without the payload outside ``[pick, place)`` and on
    :func:`payload_arm` inside. At the switches the arm rests, so the two
    agree there (no gravity term changes in a horizontal plane).

    Parameters
    ----------
    cycle : Cycle
        The desired cycle, on the arm without payload.
    payload : Payload
    dt : float
        Sample time, s.
    switches : (int, int), optional
        Samples of the pick and the place; default the samples nearest
        :func:`~repetita.cycles.pick_place_times` (in the dwells).

    Returns
    -------
    ndarray, shape (N, m)
    """
    n_samples = round(cycle.period / dt)
    t = np.arange(n_samples) * dt
    loaded = Arm(payload_arm(cycle.arm.params, payload))
    c = cycle
    loaded_cycle = Cycle(loaded, c.period, c.t, c.q, c.qd, c.qdd, c.u, c.rest, c.kind, c.input_hold)
    u = cycle.zoh_input(t, dt)
    a, b = _check_switches(cycle, dt, n_samples, switches)
    held = held_mask(a, b, n_samples)
    u[held] = loaded_cycle.zoh_input(t[held], dt)
    return u


def _check_switches(cycle, dt, n_samples, switches) -> tuple[int, int]:
    if switches is None:
        from repetita.cycle_samples import pick_place_indices

        return pick_place_indices(cycle, np.arange(n_samples) * dt)
    a, b = switches
    for k in (a, b):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < n_samples:
            raise ValueError(f"switch samples must be integers in [0, {n_samples}), got {k!r}")
    return int(a), int(b)


def held_mask(a: int, b: int, n: int) -> np.ndarray:
    """Samples of a cycle during which the gripper holds the payload.

    Parameters
    ----------
    a, b : int
        Pick and place samples; ``a > b`` wraps round the end of the cycle.
    n : int
        Samples per cycle.

    Returns
    -------
    ndarray of bool, shape (n,)
        True from sample ``a`` up to, not including, sample ``b``.
    """
    k = np.arange(n)
    return (k >= a) & (k < b) if a <= b else (k >= a) | (k < b)


@dataclass(frozen=True)
class HybridFloquetResult:
    """The periodic orbit and monodromy of a pick-and-place cycle with a payload.

    Attributes
    ----------
    x0 : ndarray, shape (2n,)
        Start of the periodic orbit, ``(q, p)`` of the arm without payload.
    monodromy : ndarray, shape (2n, 2n)
        ``Φ₃ J_place Φ₂ J_pick Φ₁`` in the coordinates ``(q, p)`` at t = 0.
    multipliers : ndarray, shape (2n,)
        Its eigenvalues, largest modulus first.
    spectral_radius : float
    jumps : tuple of ndarray
        The linearised jumps at the pick and the place, (2n, 2n) each.
    success : bool
        Shooting converged and the orbit is open-loop stable.
    message : str
    """

    x0: np.ndarray
    monodromy: np.ndarray
    multipliers: np.ndarray
    spectral_radius: float
    jumps: tuple
    success: bool
    message: str

    def plot(self, ax=None):
        """The multipliers in the complex plane with the unit circle; returns the figure.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(4, 4))
        th = np.linspace(0, 2 * np.pi, 200)
        ax.plot(np.cos(th), np.sin(th), "k", lw=0.8)
        ax.plot(self.multipliers.real, self.multipliers.imag, "o")
        ax.set(aspect="equal", xlabel="Re μ", ylabel="Im μ", title="multipliers with payload")
        return ax.figure


def _jump_function(before: Arm, after: Arm) -> cs.Function:
    n = before.n
    x = cs.SX.sym("x", 2 * n)
    q, p = x[:n], x[n:]
    xp = cs.vertcat(q, after.cs_mass(q) @ cs.solve(before.cs_mass(q), p))
    return cs.Function("jump", [x], [xp, cs.jacobian(xp, x)])


def hybrid_floquet(
    cycle: Cycle,
    payload: Payload,
    dt: float = 0.002,
    *,
    substeps: int = 2,
    feedforward: np.ndarray | None = None,
    tol: float = 1e-13,
    max_iter: int = 20,
    switches: tuple[int, int] | None = None,
) -> HybridFloquetResult:
    """Floquet analysis across the payload switches of a sampled cycle (module docstring).

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the arm without payload; the payload is held from
        the pick sample to the place sample (the samples nearest
        :func:`~repetita.cycles.pick_place_times`).
    payload : Payload
    dt : float
        Sample time of the held input, s.
    substeps : int
        RK4 steps per sample.
    feedforward : ndarray, shape (N, m), optional
        The held input; default :func:`hybrid_feedforward` (with the same ``switches``).
    tol : float
        Newton tolerance on ``‖x(T) − x(0)‖∞``.
    max_iter : int
    switches : (int, int), optional
        Samples of the pick and the place (the payload is held in
        ``[pick, place)``), at rest or during motion (module docstring);
        default the samples nearest :func:`~repetita.cycles.pick_place_times`.

    Returns
    -------
    HybridFloquetResult

    Raises
    ------
    ConvergenceError
        When shooting does not converge.
    """
    n_samples = samples_per_period(cycle.period, dt)
    bare = cycle.arm
    loaded = Arm(payload_arm(bare.params, payload))
    a, b = _check_switches(cycle, dt, n_samples, switches)
    if feedforward is None:
        feedforward = hybrid_feedforward(cycle, payload, dt, switches=(a, b))
    u = np.asarray(feedforward, float)
    if u.shape != (n_samples, bare.m):
        raise ValueError(f"feedforward must have shape ({n_samples}, {bare.m})")
    if a >= b:
        raise ValueError("the hybrid cycle needs the pick before the place within the period")
    pick, place = _jump_function(bare, loaded), _jump_function(loaded, bare)
    segments = [(bare, 0, a), (loaded, a, b), (bare, b, n_samples)]
    nx = bare.nx
    h = dt / substeps

    def par(k0, k1):
        uu = np.repeat(u[k0:k1], substeps, axis=0)
        return np.hstack([np.full((len(uu), 1), h), uu, uu, uu]).T

    pars = [par(k0, k1) for _, k0, k1 in segments]
    sweeps = [rk4_sweep(arm, p.shape[1], with_phi=True) for (arm, _, _), p in zip(segments, pars)]

    def period_map(x0):
        x, mono, jumps = np.asarray(x0, float), np.eye(nx), []
        for i, (sweep, p) in enumerate(zip(sweeps, pars)):
            y = sweep(np.concatenate([x, np.eye(nx).ravel(order="F")]), p).full()[:, -1]
            x, Phi = y[:nx], y[nx:].reshape(nx, nx, order="F")
            mono = Phi @ mono
            if i < 2:
                x_new, J = (pick if i == 0 else place)(x)
                x, J = np.asarray(x_new).ravel(), np.asarray(J)
                jumps.append(J)
                mono = J @ mono
        return x, mono, tuple(jumps)

    q0, qd0, _ = cycle.joint_at(np.array([0.0]))
    x0 = bare.state(q0[0], qd0[0])
    residual = np.inf
    for _ in range(max_iter):
        xT, mono, jumps = period_map(x0)
        F = xT - x0
        residual = float(np.max(np.abs(F)))
        if residual < tol:
            break
        x0 = x0 - np.linalg.solve(mono - np.eye(nx), F)
    if not residual < tol:
        raise ConvergenceError(f"hybrid shooting did not converge: residual {residual:.3g}")
    mu = np.linalg.eigvals(mono)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    rho = float(np.abs(mu[0]))
    stable = rho < 1.0
    msg = (
        f"{'open-loop stable' if stable else 'not open-loop stable'} with the payload: "
        f"spectral radius {rho:.6g}"
    )
    return HybridFloquetResult(x0, mono, mu, rho, jumps, stable, msg)


def finite_difference_monodromy(
    period_map, x0, *, eps: float = 1e-6, tol: float = 1e-13, max_iter: int = 6
):
    """Periodic orbit and monodromy of any one-period map, by central differences.

    Newton on ``P(x) − x`` with the finite-difference Jacobian; for checking
    an analysis against a simulator that gives no derivatives (MuJoCo).

    Parameters
    ----------
    period_map : callable
        ``P(x)``: the state one period after starting at ``x`` (shape (d,)).
    x0 : array_like, shape (d,)
        First guess.
    eps : float
        Difference step (truncation ε², round-off 1e-16/ε).
    tol : float
        Newton tolerance on ``‖P(x) − x‖∞``.
    max_iter : int

    Returns
    -------
    (ndarray, ndarray)
        The fixed point ``x*`` (d,) and ``∂P/∂x`` there (d, d).

    Raises
    ------
    ConvergenceError
        When Newton does not converge.
    """
    x = np.asarray(x0, float).copy()
    d = x.size
    for _ in range(max_iter):
        F = period_map(x) - x
        J = np.empty((d, d))
        for i in range(d):
            e = np.zeros(d)
            e[i] = eps
            J[:, i] = (period_map(x + e) - period_map(x - e)) / (2 * eps)
        if np.max(np.abs(F)) < tol:
            return x, J
        x = x - np.linalg.solve(J - np.eye(d), F)
    raise ConvergenceError("finite-difference shooting did not converge")
