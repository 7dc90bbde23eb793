"""Conformance check that any arm model must pass.

:func:`check_arm` tests the properties every mechanical model has, whatever
its parameters, against computations that do not share code with the model's
derivatives: finite differences, an adaptive integrator and the energy
balance. The test suite runs it over every preset.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from repetita.models.arm import Arm, ArmParams

__all__ = ["CHECKS", "CheckItem", "ConformanceReport", "check_arm"]


@dataclass(frozen=True)
class CheckItem:
    """One check: its measured value against its bound.

    Attributes
    ----------
    name : str
    value : float
        The measured figure (see :func:`check_arm` for each).
    bound : float
        The figure it must reach.
    at_least : bool
        True when the value must be at least the bound, False (the default)
        when at most.
    detail : str
        A note for display (units, the horizon of a simulation).
    """

    name: str
    value: float
    bound: float
    at_least: bool = False
    detail: str = ""

    @property
    def passed(self) -> bool:
        """The value is finite and on the right side of the bound."""
        if not np.isfinite(self.value):
            return False
        return bool(self.value >= self.bound if self.at_least else self.value <= self.bound)

    @property
    def relation(self) -> str:
        """``"≥"`` or ``"≤"``: how the value must compare with the bound."""
        return "≥" if self.at_least else "≤"


@dataclass(frozen=True)
class ConformanceReport:
    """Result of :func:`check_arm`."""

    arm_name: str
    items: tuple[CheckItem, ...]

    @property
    def success(self) -> bool:
        """Every check passed."""
        return all(item.passed for item in self.items)

    @property
    def message(self) -> str:
        """``"all checks passed"`` or the names of the failed checks."""
        failed = [i.name for i in self.items if not i.passed]
        return "all checks passed" if not failed else "failed: " + ", ".join(failed)

    def __getitem__(self, name: str) -> CheckItem:
        for item in self.items:
            if item.name == name:
                return item
        raise KeyError(name)


def _undamped(params: ArmParams) -> ArmParams:
    if hasattr(params, "undamped"):
        return params.undamped()
    links = []
    for lk in params.links:
        motor = None if lk.motor is None else dataclasses.replace(lk.motor, damping=0.0)
        links.append(dataclasses.replace(lk, damping=0.0, motor=motor))
    return dataclasses.replace(params, links=tuple(links))


def _random_states(arm: Arm, rng, k: int):
    q = rng.uniform(-np.pi, np.pi, (k, arm.n))
    qd = rng.normal(0.0, 1.0, (k, arm.n))
    return q, qd, arm.state(q, qd)


#: The checks of :func:`check_arm`, in order, for progress displays.
CHECKS = (
    "mass_matrix_symmetric",
    "mass_matrix_positive",
    "jacobian_vs_finite_differences",
    "energy_balance",
    "energy_conservation",
    "inverse_dynamics_vs_simulation",
)

#: Largest ``|λ|`` of ``∂f/∂x`` (1/s) that the explicit DOP853 integrates.
#: Its stability region reaches about 6/|λ| in the step, which for faster
#: modes (a light wrist with real damping, a motor's back-EMF: 1e3–1e6 1/s)
#: holds the step below the few ms that rtol 1e-11 needs on the smooth test
#: motion; Radau IIA with the exact Jacobian is A-stable and takes those
#: steps. On the xArm7 with motors the check took 12 s with the switch at
#: 6e3 1/s and 4.7 s at 1e3 1/s.
_EXPLICIT_RATE = 1.0e3


def _simulate(arm: Arm, x0, u_of, t, rate: float):
    """Adaptive simulation at rtol 1e-11: explicit, or implicit for a stiff arm."""
    from repetita.simulate import simulate

    if rate <= _EXPLICIT_RATE:
        return simulate(arm, x0, u_of, t, rtol=1e-11, atol=1e-12)
    return simulate(arm, x0, u_of, t, rtol=1e-11, atol=1e-12, method="Radau")


def _fastest_rate(arm: Arm, x) -> float:
    """Largest ``|λ|`` of ``∂f/∂x`` over the states ``x`` (N, 2n), 1/s."""
    return float(np.max(np.abs(np.linalg.eigvals(arm.jacobian(np.atleast_2d(x))))))


def _input_interpolant(arm: Arm, joint, horizon: float):
    """The inverse-dynamics input of ``joint(t)`` as a Chebyshev interpolant on ``[0, horizon]``.

    The integrator asks for the input thousands of times; one batched call of
    :meth:`Arm.inverse_dynamics` at Chebyshev points and barycentric
    interpolation between them cost a fraction of that. The input of a sum of
    sines is analytic, so the interpolant converges geometrically; the node
    count doubles until it matches the inverse dynamics at the midpoints to
    1e-13 of the input's size, far below what the check can see (1e-7 rad).
    """
    from scipy.interpolate import BarycentricInterpolator

    for nodes in (32, 64, 128, 256, 512):
        k = np.arange(nodes + 1)
        t = 0.5 * horizon * (1.0 - np.cos(np.pi * k / nodes))
        u = np.asarray(arm.inverse_dynamics(*joint(t)), float).reshape(len(t), arm.m)
        interp = BarycentricInterpolator(t, u)
        mid = 0.5 * (t[1:] + t[:-1])
        exact = np.asarray(arm.inverse_dynamics(*joint(mid)), float).reshape(len(mid), arm.m)
        if np.max(np.abs(interp(mid) - exact)) <= 1e-13 * max(1.0, float(np.max(np.abs(u)))):
            break
    return lambda tt: interp(np.atleast_1d(np.asarray(tt, float))).reshape(-1, arm.m)


def check_arm(
    arm: Arm, *, seed: int = 0, samples: int = 20, progress: Callable[[str], None] | None = None
) -> ConformanceReport:
    """Check an arm model against independent computations.

    Parameters
    ----------
    arm : Arm
        The model to check (any preset or a loaded TOML model).
    seed : int
        Seed of the random states, inputs and test trajectory.
    samples : int
        Number of random states for the pointwise checks.
    progress : callable, optional
        Called with each check's name (:data:`CHECKS`) before it runs.

    Returns
    -------
    ConformanceReport
        One :class:`CheckItem` per check below; ``success`` if all pass.

    Checks
    ------
    mass_matrix_symmetric
        Largest ``|M − Mᵀ|`` relative to the largest entry, at random ``q``: at most 1e-12.
    mass_matrix_positive
        Smallest eigenvalue of ``M(q)`` relative to the largest, at random ``q``:
        at least 1e-12 (positive definite beyond round-off).
    jacobian_vs_finite_differences
        Exact ``∂f/∂x`` against central differences (relative error).
    energy_balance
        ``dH/dt = −q̇ᵀ D q̇ + q̇ᵀ G u`` along ``f + B u`` at random points.
    energy_conservation
        With all damping removed and no input, ``H`` stays constant along an
        adaptive simulation of 1 s (relative drift).
    inverse_dynamics_vs_simulation
        The input from inverse dynamics for a smooth ``q(t)`` reproduces
        ``q(t)`` in simulation (largest error over 1 s, rad; over ``7/λ`` s
        when the motion's linearisation grows faster than ``λ = 7/s``).
        Omitted for an arm with passive joints.

    Notes
    -----
    The simulations switch from DOP853 to Radau IIA when ``∂f/∂x`` has modes
    faster than 1e3 1/s, so a stiff arm (motors with back-EMF and light
    rotors) is checked in seconds, not minutes.
    """

    def step(name):
        if progress is not None:
            progress(name)

    rng = np.random.default_rng(seed)
    items = []
    q, qd, x = _random_states(arm, rng, samples)
    step(CHECKS[0])
    M = arm.mass_matrix(q)
    asym = float(np.max(np.abs(M - np.swapaxes(M, 1, 2))) / np.max(np.abs(M)))
    # Round-off only: the matrix is built as a sum of JᵀJ terms.
    items.append(CheckItem("mass_matrix_symmetric", asym, 1e-12))
    step(CHECKS[1])
    eig = np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, 1, 2)))
    ratio = float(np.min(eig[:, 0] / eig[:, -1]))
    # Positive definite beyond round-off: eigenvalues within 1e-12 of the
    # largest cannot be told from zero once M is factorised.
    items.append(
        CheckItem(
            "mass_matrix_positive",
            ratio,
            1e-12,
            at_least=True,
            detail=f"smallest eigenvalue {float(np.min(eig[:, 0])):.3g}",
        )
    )

    step(CHECKS[2])
    A = arm.jacobian(x)
    h = 1e-6
    worst = 0.0
    for k in range(samples):
        # All 2·nx perturbed states of this point in one batched call.
        E = h * np.eye(arm.nx)
        F = arm.f(np.vstack([x[k] + E, x[k] - E]))
        fd = (F[: arm.nx] - F[arm.nx :]).T / (2 * h)
        worst = max(worst, float(np.max(np.abs(fd - A[k])) / max(1.0, np.max(np.abs(A[k])))))
    # Central differences with h = 1e-6 carry O(h²) ≈ 1e-12 truncation and
    # O(eps/h) ≈ 1e-10 round-off; 1e-7 leaves margin and still catches any
    # wrong term (those show up at order 1).
    items.append(CheckItem("jacobian_vs_finite_differences", worst, 1e-7))

    step(CHECKS[3])
    u = rng.normal(0.0, 1.0, (samples, arm.m))
    xdot = arm.dynamics(x, u)
    eps = 1e-7
    dH = (arm.energy(x + eps * xdot) - arm.energy(x - eps * xdot)) / (2 * eps)
    power = -np.einsum("ki,ij,kj->k", qd, arm.D, qd) + np.einsum("ki,ij,kj->k", qd, arm.G, u)
    bal = float(np.max(np.abs(dH - power)) / max(1.0, np.max(np.abs(power))))
    # Central difference of H along ẋ: truncation O(eps²) plus round-off O(1e-16/eps).
    items.append(CheckItem("energy_balance", bal, 1e-6))

    step(CHECKS[4])
    free = Arm(_undamped(arm.params))
    x0 = x[0]
    t = np.linspace(0.0, 1.0, 51)
    sim = _simulate(
        free, x0, lambda tt: np.zeros((np.size(tt), free.m)), t, _fastest_rate(free, x0)
    )
    H = free.energy(sim.x)
    drift = float(np.max(np.abs(H - H[0])) / max(abs(H[0]), 1e-3))
    # DOP853 (or Radau IIA) at rtol 1e-11 over 1 s keeps the energy to about 1e-9.
    items.append(CheckItem("energy_conservation", drift, 1e-7))

    if arm.m < arm.n:
        # A passive joint: not every q(t) is a motion of the arm, so there is
        # no input to reproduce it with.
        return ConformanceReport(arm.params.name, tuple(items))
    step(CHECKS[5])
    a = rng.uniform(0.2, 0.6, arm.n)
    w = rng.uniform(1.0, 3.0, arm.n)
    q0 = rng.uniform(-1.0, 1.0, arm.n)

    def joint(tt):
        tt = np.atleast_1d(tt)[:, None]
        return q0 + a * np.sin(w * tt), a * w * np.cos(w * tt), -a * w**2 * np.sin(w * tt)

    # An unstable open-loop motion amplifies the integration error by about
    # e^{λt}, λ the largest growth rate of the linearisation at the start (a
    # light link hanging under gravity: λ ≈ 19/s for the SO-101's jaw). Over a
    # horizon with e^{λt} ≤ e^7 ≈ 1100 the comparison still measures the inverse
    # dynamics, not the instability; arms with λ ≤ 7/s keep the full second.
    x_start = arm.state(*joint(0.0)[:2])[0]
    eig0 = np.linalg.eigvals(arm.jacobian(x_start))
    lam = float(np.max(eig0.real))
    horizon = 1.0 if lam <= 7.0 else 7.0 / lam
    u_of = _input_interpolant(arm, joint, horizon)
    t_id = np.linspace(0.0, horizon, 51)
    qs, qds, _ = joint(t_id)
    sim = _simulate(arm, arm.state(qs[0], qds[0]), u_of, t_id, float(np.max(np.abs(eig0))))
    err = float(np.max(np.abs(sim.q - qs)))
    # Only integration error separates the two; at rtol 1e-11 it is ~1e-10 rad.
    items.append(
        CheckItem("inverse_dynamics_vs_simulation", err, 1e-7, detail=f"over {horizon:.3g} s")
    )
    return ConformanceReport(arm.params.name, tuple(items))
