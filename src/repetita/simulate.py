"""Simulation of an arm: an adaptive integrator, and a sampled mode with
zero-order-hold inputs at a fixed rate, as a real-time controller runs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as cs
import numpy as np

from repetita.errors import ConvergenceError
from repetita.models.arm import Arm

__all__ = [
    "SimulationResult",
    "rk4_step_function",
    "rk4_sweep",
    "simulate",
    "simulate_fixed_step",
    "simulate_sampled",
]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A simulated trajectory.

    Attributes
    ----------
    arm : Arm
    t : ndarray, shape (K,)
        s.
    x : ndarray, shape (K, 2n)
        States ``(q, p)``.
    u : ndarray, shape (K, m)
        Input at the sample times.
    success : bool
    message : str
    """

    arm: Arm
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    success: bool = True
    message: str = ""

    @property
    def q(self) -> np.ndarray:
        """Joint positions, rad, (K, n)."""
        return self.x[:, : self.arm.n]

    @property
    def qd(self) -> np.ndarray:
        """Joint velocities, rad/s, (K, n)."""
        return self.arm.split(self.x)[1]

    def plot(self, ax=None):
        """Joint positions over time.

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
        for j in range(self.arm.n):
            ax.plot(self.t, self.q[:, j], label=f"q{j + 1}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("q (rad)")
        ax.legend()
        return fig


def simulate(
    arm: Arm,
    x0,
    u: Callable[[np.ndarray], np.ndarray],
    t_eval,
    *,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    breakpoints=None,
) -> SimulationResult:
    """Integrate ``ẋ = f(x) + B u(t)`` with an adaptive Runge–Kutta method (DOP853).

    Parameters
    ----------
    arm : Arm
    x0 : ndarray, shape (2n,)
    u : callable
        ``u(t)`` for a 1-D array of times returns (len(t), m); a
        :class:`~repetita.cycles.PeriodicInput` fits.
    t_eval : ndarray, shape (K,)
        Output times, increasing, starting at the initial time.
    rtol, atol : float
        Relative and absolute tolerances of ``scipy.integrate.solve_ivp``.
    breakpoints : array_like, optional
        Times where ``u`` has kinks or jumps; the integration restarts there.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConvergenceError
        When the integrator fails.
    """
    # Imported here: the fixed-step sweeps the analyses use need none of
    # scipy.integrate, which costs a tenth of a second to import.
    from scipy.integrate import solve_ivp

    t_eval = np.asarray(t_eval, float)
    y = np.asarray(x0, float)
    fun = arm.cs_dynamics
    cuts = [t_eval[0], t_eval[-1]]
    if breakpoints is not None:
        cuts += [b for b in np.asarray(breakpoints, float) if t_eval[0] < b < t_eval[-1]]
    cuts = np.unique(cuts)
    xs = []

    def rhs(t, y):
        return fun(y, u(np.array([t]))[0]).full().ravel()

    for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        last = k == len(cuts) - 2
        te = t_eval[(t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))]
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        if not sol.success:
            raise ConvergenceError(f"simulation failed at t = {a:g} s: {sol.message}")
        if te.size:
            xs.append(sol.sol(te).T)
        y = sol.y[:, -1]
    x = np.vstack(xs)
    return SimulationResult(arm, t_eval, x, np.asarray(u(t_eval)))


def rk4_step_function(arm: Arm, with_phi: bool = False) -> cs.Function:
    """CasADi step ``(y, [h, u_a, u_m, u_b]) → y⁺`` of classical RK4.

    ``u_a``, ``u_m``, ``u_b`` are the input at the start, middle and end of the
    step (all equal for a zero-order hold). With ``with_phi`` the state is
    augmented by the column-stacked transition matrix, so the step also
    propagates ``Φ̇ = ∂f/∂x Φ``. ``Function.mapaccum`` turns it into a compiled
    sweep over many steps.

    Parameters
    ----------
    arm : Arm
    with_phi : bool
        Augment the state by ``vec(Φ)``, (2n)² entries.

    Returns
    -------
    casadi.Function
        ``y`` of size 2n (or 2n + 4n²) and ``par`` of size 1 + 3m.
    """
    n, m = arm.nx, arm.m
    y = cs.SX.sym("y", n + (n * n if with_phi else 0))
    par = cs.SX.sym("par", 1 + 3 * m)
    h, ua, um, ub = par[0], par[1 : 1 + m], par[1 + m : 1 + 2 * m], par[1 + 2 * m :]

    def rhs(z, u):
        x = z[:n]
        xd = arm.cs_dynamics(x, u)
        if not with_phi:
            return xd
        Phi = cs.reshape(z[n:], n, n)
        return cs.vertcat(xd, cs.vec(arm.cs_A(x) @ Phi))

    k1 = rhs(y, ua)
    k2 = rhs(y + 0.5 * h * k1, um)
    k3 = rhs(y + 0.5 * h * k2, um)
    k4 = rhs(y + h * k3, ub)
    return cs.Function("rk4", [y, par], [y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)])


def rk4_sweep(arm: Arm, steps: int, with_phi: bool = False) -> cs.Function:
    """``rk4_step_function`` accumulated over ``steps`` steps, cached on the arm.

    Parameters
    ----------
    arm : Arm
    steps : int
        Number of RK4 steps of the sweep.
    with_phi : bool
        Also propagate the transition matrix (see :func:`rk4_step_function`).

    Returns
    -------
    casadi.Function
        ``Function.mapaccum`` of the step: inputs ``y₀`` and the (1 + 3m, steps)
        step parameters, output the states after every step.
    """
    key = ("rk4_sweep_phi" if with_phi else "rk4_sweep", steps)
    fn = arm._maps.get(key)
    if fn is None:
        fn = rk4_step_function(arm, with_phi).mapaccum("sweep", steps)
        arm._maps[key] = fn
    return fn


def simulate_fixed_step(arm: Arm, x0, u: Callable[[np.ndarray], np.ndarray], t) -> SimulationResult:
    """Classical RK4 on the grid ``t`` with the input evaluated at every stage.

    A compiled sweep: fast, and accurate to O(h⁴) when ``u`` is smooth between
    grid points (put the grid points on the input's kinks).

    Parameters
    ----------
    arm : Arm
    x0 : ndarray, shape (2n,)
    u : callable
        ``u(t)`` for a 1-D array of times, returning (len(t), m).
    t : ndarray, shape (K+1,)
        Increasing grid, s.
    """
    t = np.asarray(t, float)
    h = np.diff(t)
    par = np.hstack([h[:, None], u(t[:-1]), u(t[:-1] + 0.5 * h), u(t[1:])]).T
    return _sweep(arm, x0, par, t, u(t))


def _sweep(arm, x0, par, t, u_out) -> SimulationResult:
    roll = rk4_sweep(arm, par.shape[1])
    x0 = np.asarray(x0, float)
    X = roll(x0, par).full().T
    return SimulationResult(arm, t, np.vstack([x0[None], X]), np.asarray(u_out))


def simulate_sampled(arm: Arm, x0, u_samples, dt: float, *, substeps: int = 4) -> SimulationResult:
    """Simulate with inputs held constant over each sample interval ``dt``.

    Parameters
    ----------
    arm : Arm
    x0 : ndarray, shape (2n,)
    u_samples : ndarray, shape (K, m)
        Input for each interval ``[k dt, (k+1) dt)``, as a digital controller
        with a zero-order hold outputs it.
    dt : float
        Sample time, s (for example 0.002 for a 500 Hz controller).
    substeps : int
        RK4 sub-steps per interval.

    Returns
    -------
    SimulationResult
        ``t`` and ``x`` at the K+1 sample instants (the last one has the last
        input repeated in ``u``).
    """
    U = np.atleast_2d(np.asarray(u_samples, float))
    K = U.shape[0]
    Us = np.repeat(U, substeps, axis=0)
    h = np.full((K * substeps, 1), dt / substeps)
    par = np.hstack([h, Us, Us, Us]).T
    res = _sweep(
        arm, x0, par, np.arange(K * substeps + 1) * (dt / substeps), np.vstack([Us, U[-1:]])
    )
    keep = slice(0, None, substeps)
    return SimulationResult(arm, np.arange(K + 1) * dt, res.x[keep], np.vstack([U, U[-1:]]))
