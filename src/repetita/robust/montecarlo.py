"""Monte Carlo check of a cycle: sampled perturbed plants, simulated open-loop.

A certificate (seed 000, §2.3) speaks of the linearisation in a box of
parameters. This module asks the nonlinear question directly: draw plants
from the box ``δ_j ∈ [−ε b_j, ε b_j]`` of an :class:`~repetita.robust.Uncertainty`
(stiffness and damping of the joints), optionally add Coulomb friction and a
knock of the initial state, run each with the cycle's feedforward for a
number of cycles with no feedback, and see whether the gripper comes back
within a tolerance of the desired pick and place.

The feedforward is by default *matched*: the cycle's input plus what cancels
each plant's extra torques along the cycle, i.e. the input a repetitive
controller converges to on that plant (seed 000 §2.4). Each plant would then
run on the cycle itself, and its linearisation there is exactly the system
``A(t) + Σ δ_k Δ_k(t)`` that the certificate and the audit speak of, so the
Monte Carlo is the nonlinear counterpart of the audit. With
``feedforward="nominal"`` every plant gets the cycle's own input instead and
runs on an orbit of its own.

The perturbed plant is the cycle's arm with the extra joint torques

    τ_j = −δ_k (q_j − q_j⁰)        (stiffness δ_k on joint j, spring rest q_j⁰)
    τ_j = −δ_k q̇_j                 (damping δ_k on joint j)
    τ_j = −c_j tanh(q̇_j / v_c)      (Coulomb friction, smoothed as in the SCARA plant)

added to ``ṗ``; their linearisation is exactly the ``Δ_k`` of
:meth:`~repetita.robust.Uncertainty.delta_function`. The input is held over
each sample as a 500 Hz controller holds it (``Cycle.zoh_input``), and the
integrator is the compiled zero-order-hold RK4 of the simulated SCARA
(:mod:`repetita.plants.model_rc`), mapped over a batch of samples so that
thousands of plants cost one compiled call per cycle.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as cs
import numpy as np

from repetita.cycles import Cycle, samples_per_period
from repetita.recovery import _check_tol, cycles_to_recover

__all__ = ["MonteCarloResult", "monte_carlo"]

SAMPLINGS = ("uniform", "vertices")
FEEDFORWARDS = ("matched", "nominal")


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Open-loop runs of sampled perturbed plants.

    Attributes
    ----------
    success : bool
        The simulation ran (a plant that blows up is a sample that does not
        recover, not a failure of the check).
    message : str
    eps : float
        Size of the box, as a fraction of the uncertainty's bounds.
    labels : tuple of str
        Names of the uncertain parameters.
    deltas : ndarray, shape (S, m)
        The sampled parameter offsets, in their units (Nm/rad, Nms/rad).
    knocks : ndarray, shape (S, 2n)
        Initial-state offsets ``(Δq, Δq̇)``, rad and rad/s.
    gripper : ndarray, shape (S, cycles, 2, 2)
        Gripper position at the pick and the place in every cycle, m.
    deviation : ndarray, shape (S, cycles, 2)
        Distance of the gripper from the desired pick and place, m (inf once
        a plant's state is non-finite).
    recover_cycles : ndarray of int, shape (S,)
        Cycles before the gripper is within ``tol`` of the desired pick and
        place for good (0: from the first cycle), −1 when it is not by the
        last cycle.
    settle_cycles : ndarray of int, shape (S,)
        Cycles before the gripper moves less than ``tol`` from one cycle to
        the next at pick and place for good, −1 when it still does at the
        last cycle: the plant has settled into a periodic motion of its own,
        which is what the certificate promises (a perturbed plant has its own
        orbit, offset from the nominal one by the perturbation).
    tol : float
        m.
    cycles : int
    eps_x : float or None
        The certified ε_x of the cycle, when given, for comparison.
    elapsed_s : float
        Wall time of the simulation, s.
    friction : tuple of float
        Coulomb friction per joint on every plant, Nm.
    knock_q, knock_qd : float
        Half-widths of the uniform initial-state offsets, rad and rad/s.
    sampling : str
        ``"uniform"`` in the box or ``"vertices"``.
    """

    success: bool
    message: str
    eps: float
    labels: tuple[str, ...]
    deltas: np.ndarray
    knocks: np.ndarray
    gripper: np.ndarray
    deviation: np.ndarray
    recover_cycles: np.ndarray
    settle_cycles: np.ndarray
    tol: float
    cycles: int
    eps_x: float | None = None
    elapsed_s: float = 0.0
    friction: tuple[float, ...] = ()
    knock_q: float = 0.0
    knock_qd: float = 0.0
    sampling: str = "uniform"

    @property
    def n_samples(self) -> int:
        """Number of sampled plants."""
        return len(self.recover_cycles)

    @property
    def recovered(self) -> np.ndarray:
        """Which samples come back within ``tol`` at pick and place, (S,) bool."""
        return self.recover_cycles >= 0

    @property
    def fraction_recovered(self) -> float:
        """Fraction of the samples that recover."""
        return float(np.mean(self.recovered)) if self.n_samples else float("nan")

    @property
    def settled(self) -> np.ndarray:
        """Which samples settle into a periodic motion within ``tol``, (S,) bool."""
        return self.settle_cycles >= 0

    @property
    def fraction_settled(self) -> float:
        """Fraction of the samples that settle into a periodic motion."""
        return float(np.mean(self.settled)) if self.n_samples else float("nan")

    @property
    def blown_up(self) -> int:
        """Number of samples whose state became non-finite."""
        return int(np.sum(~np.all(np.isfinite(self.deviation), axis=(1, 2))))

    @property
    def final_change(self) -> np.ndarray:
        """Gripper movement between the last two cycles at pick and place, (S,), m.

        Small when the plant settled into a periodic motion (open-loop stable)
        even if that motion is offset from the desired one.
        """
        if self.cycles < 2:
            return np.full(self.n_samples, np.nan)
        d = self.gripper[:, -1] - self.gripper[:, -2]
        return np.max(np.linalg.norm(d, axis=-1), axis=-1)

    def to_dict(self) -> dict:
        """Figures in SI units with the unit in the key (no per-sample arrays)."""
        rec = self.recover_cycles[self.recovered]
        final = self.deviation[:, -1, :].max(axis=1)
        return {
            "success": self.success,
            "message": self.message,
            "eps": self.eps,
            "eps_x": self.eps_x,
            "n_samples": self.n_samples,
            "cycles": self.cycles,
            "tol_m": self.tol,
            "fraction_recovered": self.fraction_recovered,
            "fraction_settled": self.fraction_settled,
            "blown_up": self.blown_up,
            "median_cycles_to_recover": float(np.median(rec)) if len(rec) else None,
            "max_cycles_to_recover": int(rec.max()) if len(rec) else None,
            "worst_final_error_m": float(np.max(final)) if self.n_samples else None,
            "labels": list(self.labels),
            "sampling": self.sampling,
            "friction_nm": [float(c) for c in self.friction],
            "knock_q_rad": self.knock_q,
            "knock_qd_rad_s": self.knock_qd,
            "elapsed_s": self.elapsed_s,
        }

    def plot(self, ax=None):
        """Histogram of the cycles to recover; the last bar counts those that do not.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots._common import figure_axes

        fig, ax = figure_axes(ax)
        x = np.arange(self.cycles + 1)
        for shift, cyc, label, color in (
            (-0.2, self.recover_cycles, "back at pick and place", "C0"),
            (0.2, self.settle_cycles, "settled (periodic)", "C2"),
        ):
            k = np.where(cyc >= 0, cyc, self.cycles)
            ax.bar(
                x + shift, np.bincount(k, minlength=self.cycles + 1), 0.4, label=label, color=color
            )
        ax.set_xticks(x)
        ax.set_xticklabels([str(i) for i in range(self.cycles)] + ["never"])
        ax.set_xlabel(f"cycles to come within {1e3 * self.tol:g} mm")
        ax.set_ylabel("plants")
        ax.legend()
        title = (
            f"ε = {self.eps:.3g}: {100 * self.fraction_recovered:.1f} % recover, "
            f"{100 * self.fraction_settled:.1f} % settle"
        )
        if self.eps_x is not None:
            title += f" (certified ε_x = {self.eps_x:.3g})"
        ax.set_title(title)
        return fig


def _perturbed_dynamics(arm, uncertainty, friction, friction_velocity, matched):
    """``(z, w) → ż`` of the perturbed arm and the parameter labels.

    ``z = (x, θ)`` carries the parameter offsets ``θ`` in the state (``θ̇ = 0``),
    so that the one-state RK4 step of the SCARA plant serves; ``w = (u, q_r, q̇_r)``
    is the held input and the reference at the middle of the sample. With
    ``matched`` the input also cancels the extra torques along the reference.
    """
    n, nx = arm.n, arm.nx
    params = () if uncertainty is None else uncertainty.parameters
    for p in params:
        if p.kind == "matrix":
            raise ValueError("a Monte Carlo plant takes stiffness and damping, not matrix entries")
        if p.joint >= n:
            raise ValueError(f"joint {p.joint + 1} does not exist (the arm has {n})")
    theta = cs.SX.sym("theta", len(params))

    def torques(q, qd):
        tau = [cs.SX(0)] * n
        for k, p in enumerate(params):
            j = p.joint
            if p.kind == "stiffness":
                tau[j] = tau[j] - theta[k] * (q[j] - arm.params.links[j].rest_angle)
            else:
                tau[j] = tau[j] - theta[k] * qd[j]
        for j, c in enumerate(friction):
            if c:
                tau[j] = tau[j] - c * cs.tanh(qd[j] / friction_velocity)
        return cs.vertcat(*tau)

    x = cs.SX.sym("x", nx)
    w = cs.SX.sym("w", arm.m + 2 * n)
    u, q_r, qd_r = w[: arm.m], w[arm.m : arm.m + n], w[arm.m + n :]
    tau = torques(x[:n], arm.cs_velocity(x[:n], x[n:]))
    if matched:
        tau = tau - torques(q_r, qd_r)
    xdot = arm.cs_dynamics(x, u) + cs.vertcat(cs.SX.zeros(n), tau)
    z = cs.vertcat(x, theta)
    zdot = cs.vertcat(xdot, cs.SX.zeros(len(params)))
    labels = tuple(p.label() for p in params)
    return cs.Function("mc_xdot", [z, w], [zdot]), len(params), labels


def _batch_function(cycle, xdot, nz, N, idx, dt, substeps, batch):
    """One cycle of ``batch`` plants: ``(Z₀ (nz, B), W (m + 2n, N)) → (Z_N, gripper (4, B))``."""
    from repetita.plants.model_rc import _rk4_step, compile_function

    step = _rk4_step(xdot, nz, dt, substeps)
    arm = cycle.arm
    z0 = cs.MX.sym("z0", nz)
    U = cs.MX.sym("U", arm.m + 2 * arm.n, N)
    Z = step.mapaccum("mc_cycle_map", N)(z0, U)
    states = cs.horzcat(z0, Z[:, :-1])
    ee = [arm.cs_end_effector(states[: arm.n, i]) for i in idx]
    one = cs.Function("mc_cycle", [z0, U], [Z[:, -1], cs.vertcat(*ee)])
    batched = one.map(batch, "serial")
    zb = cs.MX.sym("zb", nz, batch)
    out = batched(zb, cs.repmat(U, 1, batch))
    fn = cs.Function("mc_batch", [zb, U], list(out))
    return compile_function(fn)


def _first_within(dev: np.ndarray, tol: float) -> np.ndarray:
    """:func:`~repetita.recovery.cycles_to_recover` of each sample, −1 for None."""
    if dev.shape[1] == 0:
        return np.full(len(dev), -1)
    return np.array([-1 if (c := cycles_to_recover(d, tol)) is None else c for d in dev])


def monte_carlo(
    cycle: Cycle,
    uncertainty=None,
    eps: float = 1.0,
    *,
    n_samples: int = 1000,
    seed: int = 0,
    cycles: int = 10,
    tol: float = 1e-3,
    friction=None,
    friction_velocity: float = 0.01,
    knock_q: float = 0.0,
    knock_qd: float = 0.0,
    sampling: str = "uniform",
    feedforward: str = "matched",
    dt: float = 0.002,
    substeps: int = 2,
    batch: int = 500,
    eps_x: float | None = None,
    deltas=None,
) -> MonteCarloResult:
    """Simulate sampled perturbed plants open-loop with the cycle's feedforward.

    Parameters
    ----------
    cycle : Cycle
        The nominal cycle; its arm is the nominal plant and its input the feedforward.
    uncertainty : Uncertainty, optional
        Stiffness and damping parameters with bounds ``b`` (seed 000 §2.3);
        None samples no parameters (only knocks and friction).
    eps : float
        Box size: ``δ ∈ [−ε b, ε b]``.
    n_samples : int
        Number of plants ``S``.
    seed : int
        Seed of the random draws (parameters first, then knocks).
    cycles : int
        Open-loop cycles simulated per plant.
    tol : float
        Gripper distance from the desired pick and place counted as recovered, m.
    friction : sequence of float, optional
        Coulomb friction per joint, Nm, the same on every plant.
    friction_velocity : float
        Velocity scale of the ``tanh`` smoothing of the friction, rad/s.
    knock_q, knock_qd : float
        Initial-state offsets drawn uniformly in ``[−a, a]`` per joint, rad and rad/s.
    sampling : {"uniform", "vertices"}
        Uniform in the box, or its vertices ``δ = ±ε b`` with random signs.
    feedforward : {"matched", "nominal"}
        ``"matched"``: each plant's input also cancels its extra torques along
        the cycle, as a perfectly learned feedforward does, so that the plant
        would run on the cycle itself and its linearisation there is the
        ``A + Σ δ_k Δ_k`` of the certificate and the audit. ``"nominal"``: the
        cycle's own input on every plant; the plant then runs on an orbit of its
        own, which on the seed SCARA lies centimetres to decimetres away (joint 2
        has no spring of its own, so an added one pulls it towards its rest angle).
    dt : float
        Sample time of the held input, s; the period must be a whole number of samples.
    substeps : int
        RK4 steps per sample.
    batch : int
        Plants per compiled call.
    eps_x : float, optional
        The cycle's certified ε_x, carried into the result for comparison.
    deltas : array_like, shape (S, m), optional
        Given parameter offsets (physical units) instead of drawn ones, e.g. an
        audit's unstable system; ``n_samples`` is then ``S`` and ``eps`` only a label.

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    ValueError
        For invalid sizes, a period that is not a whole number of samples, or
        a ``matrix`` uncertainty (no nonlinear plant corresponds to it).
    """
    started = time.perf_counter()
    if sampling not in SAMPLINGS:
        raise ValueError(f"sampling must be one of {', '.join(SAMPLINGS)}, not {sampling!r}")
    for name, value in (("n_samples", n_samples), ("cycles", cycles), ("batch", batch)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    if not (np.isfinite(eps) and eps >= 0):
        raise ValueError(f"eps must be a non-negative number, got {eps!r}")
    tol = _check_tol(tol)
    if knock_q < 0 or knock_qd < 0 or not friction_velocity > 0:
        raise ValueError("knock_q and knock_qd must be >= 0 and friction_velocity > 0")
    arm = cycle.arm
    n = arm.n
    fr = np.zeros(n) if friction is None else np.asarray(friction, float)
    if fr.shape != (n,) or np.any(fr < 0) or not np.all(np.isfinite(fr)):
        raise ValueError(f"friction needs {n} non-negative values, Nm")
    N = samples_per_period(cycle.period, dt)

    if feedforward not in FEEDFORWARDS:
        raise ValueError(
            f"feedforward must be one of {', '.join(FEEDFORWARDS)}, not {feedforward!r}"
        )
    matched = feedforward == "matched"
    xdot, m, labels = _perturbed_dynamics(arm, uncertainty, tuple(fr), friction_velocity, matched)
    rng = np.random.default_rng(seed)
    bounds = np.zeros(0) if uncertainty is None else uncertainty.bounds
    if deltas is None:
        draw = rng.uniform(-1.0, 1.0, (n_samples, m))
        if sampling == "vertices":
            draw = np.where(draw < 0, -1.0, 1.0)
        deltas = eps * bounds * draw
    else:
        deltas = np.atleast_2d(np.asarray(deltas, float))
        if deltas.shape[1] != m or not np.all(np.isfinite(deltas)):
            raise ValueError(f"deltas must be finite, shape (S, {m})")
        n_samples = len(deltas)
    knocks = np.hstack(
        [
            rng.uniform(-1.0, 1.0, (n_samples, n)) * knock_q,
            rng.uniform(-1.0, 1.0, (n_samples, n)) * knock_qd,
        ]
    )

    from repetita.cycle_samples import pick_place_indices

    t = np.arange(N) * dt
    q_mid, qd_mid, _ = cycle.joint_at(t + 0.5 * dt)
    U = np.ascontiguousarray(np.hstack([cycle.zoh_input(t, dt), q_mid, qd_mid]).T)
    idx = pick_place_indices(cycle, t)
    q_ref, _, _ = cycle.joint_at(t[list(idx)])
    ref = arm.end_effector(q_ref)  # (2 points, 2)
    q0, qd0 = cycle.q[0], cycle.qd[0]
    x0 = arm.state(q0[None] + knocks[:, :n], qd0[None] + knocks[:, n:])
    Z = np.hstack([np.atleast_2d(x0), deltas]).T  # (nz, S)

    B = min(batch, n_samples)
    fn, _ = _batch_function(cycle, xdot, arm.nx + m, N, idx, dt, substeps, B)
    S = n_samples
    pad = (-S) % B
    Z = np.hstack([Z, np.repeat(Z[:, -1:], pad, axis=1)])
    gripper = np.empty((S + pad, cycles, 2, 2))
    with np.errstate(invalid="ignore", over="ignore"):
        for k in range(cycles):
            for b0 in range(0, S + pad, B):
                z_end, ee = fn(Z[:, b0 : b0 + B], U)
                Z[:, b0 : b0 + B] = np.asarray(z_end)
                gripper[b0 : b0 + B, k] = np.asarray(ee).T.reshape(B, 2, 2)
    gripper = gripper[:S]
    with np.errstate(invalid="ignore"):
        dev = np.linalg.norm(gripper - ref[None, None], axis=-1)
    dev = np.where(np.isfinite(dev), dev, np.inf)
    rec = _first_within(dev, tol)
    # Movement from one cycle to the next; settling in cycle k means the change
    # from k−1 to k and every later one is within the tolerance.
    with np.errstate(invalid="ignore"):
        change = np.linalg.norm(np.diff(gripper, axis=1), axis=-1)
    change = np.where(np.isfinite(change), change, np.inf)
    settle = _first_within(change, tol)
    settle = np.where(settle >= 0, settle + 1, -1)
    res = MonteCarloResult(
        success=True,
        message="",
        eps=float(eps),
        labels=labels,
        deltas=deltas,
        knocks=knocks,
        gripper=gripper,
        deviation=dev,
        recover_cycles=rec,
        settle_cycles=settle,
        tol=float(tol),
        cycles=int(cycles),
        eps_x=None if eps_x is None else float(eps_x),
        elapsed_s=time.perf_counter() - started,
        friction=tuple(float(c) for c in fr),
        knock_q=float(knock_q),
        knock_qd=float(knock_qd),
        sampling=sampling,
    )
    msg = (
        f"{100 * res.fraction_recovered:.1f} % of {S} plants at eps = {eps:.3g} back within "
        f"{1e3 * tol:g} mm of pick and place in {cycles} cycles, "
        f"{100 * res.fraction_settled:.1f} % settled into a periodic motion"
    )
    if res.blown_up:
        msg += f"; {res.blown_up} blew up"
    object.__setattr__(res, "message", msg)
    return res
