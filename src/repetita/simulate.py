"""Simulation of an arm: an adaptive integrator, and a sampled mode with
zero-order-hold inputs at a fixed rate, as a real-time controller runs."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import casadi as cs
import numpy as np

from repetita.errors import ConvergenceError
from repetita.models.arm import Arm

__all__ = [
    "STATE_BOUND",
    "SimulationResult",
    "rk4_step_function",
    "rk4_sweep",
    "run_cycle_input",
    "simulate",
    "simulate_fixed_step",
    "simulate_sampled",
    "step_grid",
]


#: Largest magnitude of a state entry (rad for ``q``, kg m²/s for ``p``) that a
#: simulation accepts. An arm of this toolkit never turns 10⁶ rad or carries
#: that momentum; beyond it the run has blown up (an unstable start, or a step
#: too long for the fastest mode) and every later sample is garbage.
STATE_BOUND = 1e6


def _checked(arm, t, x, u) -> SimulationResult:
    """The result, with ``success`` False and the time named when the state blew up."""
    bad = ~np.all(np.isfinite(x) & (np.abs(x) <= STATE_BOUND), axis=1)
    if not bad.any():
        return SimulationResult(arm, t, x, u)
    k = int(np.argmax(bad))
    what = "is not finite" if not np.all(np.isfinite(x[k])) else f"exceeds {STATE_BOUND:g}"
    return SimulationResult(
        arm, t, x, u, success=False, message=f"the state {what} at t = {float(t[k]):.6g} s"
    )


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
        False when the state became non-finite or exceeded :data:`STATE_BOUND`;
        the samples from that time on are then meaningless.
    message : str
        Names the time of the blow-up when ``success`` is False.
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
    method: str = "DOP853",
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
    method : {"DOP853", "Radau"}
        ``"Radau"`` (implicit, with the exact ``∂f/∂x``) for a stiff arm, whose
        fast modes would hold the explicit method's step down.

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

    if method == "DOP853":
        options = {"method": "DOP853"}
    elif method == "Radau":
        options = {"method": "Radau", "jac": lambda t, y: arm.jacobian(y)}
    else:
        raise ValueError(f"method must be 'DOP853' or 'Radau', not {method!r}")

    for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        last = k == len(cuts) - 2
        te = t_eval[(t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))]
        sol = solve_ivp(rhs, (a, b), y, rtol=rtol, atol=atol, dense_output=True, **options)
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
    return _checked(arm, t, np.vstack([x0[None], X]), np.asarray(u_out))


def simulate_sampled(
    arm: Arm, x0, u_samples, dt: float, *, substeps: int = 4, t0: float = 0.0
) -> SimulationResult:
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
    t0 : float
        Time of the first sample, s (the dynamics do not depend on it; it
        places the samples and a blow-up in time).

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
    return _checked(arm, t0 + np.arange(K + 1) * dt, res.x[keep], np.vstack([U, U[-1:]]))


def run_cycle_input(
    cycle, x0, cycles: int, *, rate: float | None = None, max_step: float = 1e-3
) -> Iterator[SimulationResult]:
    """Run a cycle's periodic input from ``x0`` for ``cycles`` periods, one piece at a time.

    Long runs are streamed: each piece (one period, or one period's worth of
    samples with ``rate``) starts where the last one ended, so memory does not
    grow with the run, and a run that blows up stops at the first piece whose
    state is not finite or exceeds :data:`STATE_BOUND`.

    Parameters
    ----------
    cycle : Cycle
        Its ``input_at`` is the periodic input; its arm is simulated.
    x0 : ndarray, shape (2n,)
        Initial state ``(q, p)``.
    cycles : int
        Number of periods.
    rate : float, optional
        Sampled mode: the input held over each ``1/rate`` s (zero-order hold,
        :func:`simulate_sampled`), ``round(cycles T rate)`` samples. Default:
        classical RK4 steps of at most ``max_step`` that end on every input
        sample, so the piecewise-linear input has no kink inside a step.
    max_step : float
        Largest RK4 step without ``rate``, s.

    Yields
    ------
    SimulationResult
        The samples from the start of the piece up to and including its end,
        which is the next piece's first sample. The last one yielded has
        ``success`` False when the run blew up.
    """
    arm = cycle.arm
    x = np.asarray(x0, float)
    T = float(cycle.period)
    if rate is None:
        one = step_grid(np.append(cycle.t, T), max_step)
        h = np.diff(one)
        u = cycle.input_at
        # The input is periodic: every period has the same step parameters.
        par = np.hstack([h[:, None], u(one[:-1]), u(one[:-1] + 0.5 * h), u(one[1:])]).T
        u_out = np.asarray(u(one))
        pieces = ((j * T, None) for j in range(cycles))
    else:
        dt = 1.0 / rate
        total = round(cycles * T / dt)
        block = max(1, round(T / dt))
        pieces = ((k, min(k + block, total)) for k in range(0, total, block))
    for start, stop in pieces:
        if rate is None:
            res = _sweep(arm, x, par, one + start, u_out)
        else:
            k = np.arange(start, stop)
            res = simulate_sampled(arm, x, cycle.input_at(k * dt), dt, t0=start * dt)
        yield res
        if not res.success:
            return
        x = res.x[-1]


def step_grid(knots, max_step: float) -> np.ndarray:
    """Split each interval between ``knots`` into equal steps of at most ``max_step``.

    Parameters
    ----------
    knots : array_like, shape (J,)
        Increasing times that must be step edges, s.
    max_step : float
        Largest step, s.

    Returns
    -------
    ndarray, shape (K+1,)
        The step edges, which include every knot.
    """
    knots = np.asarray(knots, float)
    parts = [knots[:1]]
    for a, b in zip(knots[:-1], knots[1:]):
        k = max(1, int(np.ceil((b - a) / max_step - 1e-9)))
        parts.append(np.linspace(a, b, k + 1)[1:])
    return np.concatenate(parts)
