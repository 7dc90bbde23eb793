"""Conformance check that any arm model must pass.

:func:`check_arm` tests the properties every mechanical model has, whatever
its parameters, against computations that do not share code with the model's
derivatives: finite differences, an adaptive integrator and the energy
balance. The test suite runs it over every preset.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from repetita.models.arm import Arm, ArmParams

__all__ = ["CheckItem", "ConformanceReport", "check_arm"]


@dataclass(frozen=True)
class CheckItem:
    """One check: its measured value against its tolerance."""

    name: str
    value: float
    tolerance: float
    detail: str = ""

    @property
    def passed(self) -> bool:
        """The value is finite and at most the tolerance."""
        return bool(np.isfinite(self.value) and self.value <= self.tolerance)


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


def check_arm(arm: Arm, *, seed: int = 0, samples: int = 20) -> ConformanceReport:
    """Check an arm model against independent computations.

    Parameters
    ----------
    arm : Arm
        The model to check (any preset or a loaded TOML model).
    seed : int
        Seed of the random states, inputs and test trajectory.
    samples : int
        Number of random states for the pointwise checks.

    Returns
    -------
    ConformanceReport
        One :class:`CheckItem` per check below; ``success`` if all pass.

    Checks
    ------
    mass_matrix_symmetric, mass_matrix_positive
        ``M(q)`` symmetric and positive definite at random ``q``.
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
    """
    from repetita.simulate import simulate

    rng = np.random.default_rng(seed)
    items = []
    q, qd, x = _random_states(arm, rng, samples)
    M = arm.mass_matrix(q)
    asym = float(np.max(np.abs(M - np.swapaxes(M, 1, 2))) / np.max(np.abs(M)))
    # Round-off only: the matrix is built as a sum of JᵀJ terms.
    items.append(CheckItem("mass_matrix_symmetric", asym, 1e-12))
    min_eig = float(np.min(np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, 1, 2)))))
    # Positive definite: the smallest eigenvalue must be clearly above round-off.
    items.append(
        CheckItem("mass_matrix_positive", -min_eig, -1e-9, f"smallest eigenvalue {min_eig:.3g}")
    )

    A = arm.jacobian(x)
    h = 1e-6
    worst = 0.0
    for k in range(samples):
        fd = np.empty((arm.nx, arm.nx))
        for j in range(arm.nx):
            e = np.zeros(arm.nx)
            e[j] = h
            fd[:, j] = (arm.f(x[k] + e) - arm.f(x[k] - e)) / (2 * h)
        worst = max(worst, float(np.max(np.abs(fd - A[k])) / max(1.0, np.max(np.abs(A[k])))))
    # Central differences with h = 1e-6 carry O(h²) ≈ 1e-12 truncation and
    # O(eps/h) ≈ 1e-10 round-off; 1e-7 leaves margin and still catches any
    # wrong term (those show up at order 1).
    items.append(CheckItem("jacobian_vs_finite_differences", worst, 1e-7))

    u = rng.normal(0.0, 1.0, (samples, arm.m))
    xdot = arm.dynamics(x, u)
    eps = 1e-7
    dH = (arm.energy(x + eps * xdot) - arm.energy(x - eps * xdot)) / (2 * eps)
    power = -np.einsum("ki,ij,kj->k", qd, arm.D, qd) + np.einsum("ki,ij,kj->k", qd, arm.G, u)
    bal = float(np.max(np.abs(dH - power)) / max(1.0, np.max(np.abs(power))))
    # Central difference of H along ẋ: truncation O(eps²) plus round-off O(1e-16/eps).
    items.append(CheckItem("energy_balance", bal, 1e-6))

    free = Arm(_undamped(arm.params))
    x0 = x[0]
    t = np.linspace(0.0, 1.0, 51)
    sim = simulate(free, x0, lambda tt: np.zeros((np.size(tt), free.m)), t, rtol=1e-11, atol=1e-12)
    H = free.energy(sim.x)
    drift = float(np.max(np.abs(H - H[0])) / max(abs(H[0]), 1e-3))
    # DOP853 at rtol 1e-11 over 1 s keeps the energy to about 1e-9.
    items.append(CheckItem("energy_conservation", drift, 1e-7))

    if arm.m < arm.n:
        # A passive joint: not every q(t) is a motion of the arm, so there is
        # no input to reproduce it with.
        return ConformanceReport(arm.params.name, tuple(items))
    a = rng.uniform(0.2, 0.6, arm.n)
    w = rng.uniform(1.0, 3.0, arm.n)
    q0 = rng.uniform(-1.0, 1.0, arm.n)

    def joint(tt):
        tt = np.atleast_1d(tt)[:, None]
        return q0 + a * np.sin(w * tt), a * w * np.cos(w * tt), -a * w**2 * np.sin(w * tt)

    def u_of(tt):
        return arm.inverse_dynamics(*joint(tt))

    # An unstable open-loop motion amplifies the integration error by about
    # e^{λt}, λ the largest growth rate of the linearisation at the start (a
    # light link hanging under gravity: λ ≈ 19/s for the SO-101's jaw). Over a
    # horizon with e^{λt} ≤ e^7 ≈ 1100 the comparison still measures the inverse
    # dynamics, not the instability; arms with λ ≤ 7/s keep the full second.
    x_start = arm.state(*joint(0.0)[:2])[0]
    lam = float(np.max(np.linalg.eigvals(arm.jacobian(x_start)).real))
    horizon = 1.0 if lam <= 7.0 else 7.0 / lam
    t_id = np.linspace(0.0, horizon, 51)
    qs, qds, _ = joint(t_id)
    sim = simulate(arm, arm.state(qs[0], qds[0]), u_of, t_id, rtol=1e-11, atol=1e-12)
    err = float(np.max(np.abs(sim.q - qs)))
    # Only integration error separates the two; at rtol 1e-11 it is ~1e-10 rad.
    items.append(CheckItem("inverse_dynamics_vs_simulation", err, 1e-7, f"over {horizon:.3g} s"))
    return ConformanceReport(arm.params.name, tuple(items))
