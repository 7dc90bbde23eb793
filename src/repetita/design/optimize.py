"""Cycle optimisation for open-loop stability (seed 000, §3.3).

The decision variables are the parameters ``θ`` of a parametrisation
(:class:`~repetita.design.joint_space.JointSpaceMoves` or
:class:`~repetita.design.piecewise_input.PiecewiseLinearInput`). The NLP

    minimise   J(Φ(T; θ))        (the smooth spectral stand-in of repetita.design.spectral)
    subject to |u_j(t; θ)| ≤ ū_j, and the parametrisation's rest constraints

is solved by IPOPT through CasADi with exact first derivatives and a
limited-memory quasi-Newton Hessian. The first start is the quintic
rest-to-rest cycle; further starts are random, with a settable seed. The best
start (by the spectral radius of its discretised monodromy) is turned into a
:class:`~repetita.cycles.Cycle`, and ρ is then evaluated exactly with
:func:`repetita.floquet.floquet`.

The input bound of the joint-space design is imposed on a grid. If the final
cycle, checked on a grid 25 times finer, still exceeds the bound between grid
points, the bound used in the NLP is lowered by the excess and the solve is
repeated from the solution (at most three times).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as cs
import numpy as np

from repetita import interrupt
from repetita.cycles import Cycle
from repetita.design.joint_space import JointSpaceMoves
from repetita.design.piecewise_input import PiecewiseLinearInput
from repetita.design.spectral import spectral_surrogate
from repetita.design.task import Task
from repetita.floquet import FloquetResult, floquet

__all__ = [
    "DesignResult",
    "IterationReport",
    "check_task",
    "optimize_cycle",
    "parametrization_for",
]

#: Status of a solve stopped by ``DesignOptions.stop_spectral_radius``.
GOOD_ENOUGH = "Stopped_Good_Enough"

#: IPOPT statuses that count as a converged solve (and the good-enough stop).
SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level", GOOD_ENOUGH)

#: Longest generated C of a design derivative that is compiled, bytes (_derivative_options).
_MAX_COMPILED_SOURCE = 2_000_000

#: Relative slack on the input bound when checking a design (rounding only).
_BOUND_RTOL = 1e-9


@dataclass(frozen=True)
class IterationReport:
    """One progress event of the optimisation.

    Attributes
    ----------
    stage : str
        ``"start 1/3"``, ``"tighten"``, ``"robust"``, ``"evaluate"``, ...
    iteration : int
        IPOPT iteration within the stage (0 for stage events).
    value : float
        ``exp`` of the current NLP objective: the spectral stand-in ``exp(J) ≥ ρ`` for
        ρ designs, ``1/ε_proxy`` for the robust design; NaN for stage events.
    """

    stage: str
    iteration: int
    value: float


Progress = Callable[[IterationReport], None]


@dataclass(frozen=True, eq=False)
class DesignResult:
    """An optimised cycle and how it was found.

    Attributes
    ----------
    task : Task
    parametrization : str
        ``"joint"`` or ``"pwl"``.
    objective : str
        ``"spectral_radius"`` or ``"robust"``.
    cycle : Cycle
        The designed cycle.
    floquet : FloquetResult
        Exact Floquet analysis of ``cycle`` (:func:`repetita.floquet.floquet`).
    theta : ndarray
        The parameters of the parametrisation.
    spectral_radius : float
        ``floquet.spectral_radius``.
    surrogate : float
        ``exp(J)`` at the optimum, the stand-in that was minimised (≥ ρ of the
        discretised monodromy).
    max_abs_input : ndarray, shape (m,)
        ``max_t |u_j(t)|`` of the design on a fine grid, V or Nm.
    rest_error : float
        Largest ``|q − q_waypoint|`` (rad) or ``|q̇|`` (rad/s) during the dwells.
    eps_x : float or None
        Certified robustness (``repetita.robust``, optimised method), when computed.
    elapsed_s : float
        Wall time of the optimisation including the exact evaluation, s.
    iterations : int
        IPOPT iterations over all starts and stages.
    starts : tuple of dict
        Per start: ``status``, ``iterations``, ``rho`` (discretised), ``surrogate``.
    success : bool
    message : str
    certificate : object, optional
        The robustness certificate, when computed.
    """

    task: Task
    parametrization: str
    objective: str
    cycle: Cycle
    floquet: FloquetResult
    theta: np.ndarray
    spectral_radius: float
    surrogate: float
    max_abs_input: np.ndarray
    rest_error: float
    eps_x: float | None
    elapsed_s: float
    iterations: int
    starts: tuple[dict, ...]
    success: bool
    message: str
    certificate: Any = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """The JSON summary (``spectral_radius``, ``eps_x``, ``max_abs_input``, ...)."""
        return {
            "arm": self.task.arm.params.name,
            "spectral_radius": float(self.spectral_radius),
            "eps_x": None if self.eps_x is None else float(self.eps_x),
            "max_abs_input": [float(v) for v in self.max_abs_input],
            "parametrization": self.parametrization,
            "elapsed_s": float(self.elapsed_s),
            "objective": self.objective,
            "input_bound": list(self.task.input_bound),
            # What the design kept to (input_fraction of the bound): room for learning.
            "design_input_bound": list(self.task.within_input_fraction().input_bound),
            "rest_error": float(self.rest_error),
            "surrogate": float(self.surrogate),
            "iterations": int(self.iterations),
            "starts": list(self.starts),
            "multipliers": self.floquet.to_dict()["multipliers"],
            "period": float(self.cycle.period),
            "success": bool(self.success),
            "message": self.message,
        }

    def _repr_html_(self) -> str:
        """A short table and the main figure of :meth:`plot`, for notebooks."""
        from repetita.report.notebook import notebook_html

        return notebook_html(
            self,
            f"Designed cycle ({self.parametrization}, {self.objective})",
            [
                ("spectral radius ρ", f"{self.spectral_radius:.6g}"),
                ("max |u|", ", ".join(f"{v:.4g}" for v in self.max_abs_input)),
                ("certified ε_x", "—" if self.eps_x is None else f"{self.eps_x:.4g}"),
                ("success", "yes" if self.success else "no"),
            ],
        )

    def plot(self, ax=None):
        """Joint positions and velocities over the cycle (seed 000, Fig. 3).

        Parameters
        ----------
        ax : array of matplotlib.axes.Axes, shape (2, n), optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.design import joint_plot

        return joint_plot(self, ax=ax)


class _IterationCallback(cs.Callback):
    """Forwards IPOPT's iterations to ``report(k, f, g)``; a true return stops IPOPT."""

    def __init__(self, nx: int, ng: int, report: Callable[[int, float, np.ndarray], bool]):
        cs.Callback.__init__(self)
        self.nx, self.ng, self.report = nx, ng, report
        self.k = 0
        self.construct("iterations", {})

    def get_n_in(self):
        return cs.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return cs.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = cs.nlpsol_out(i)
        if name == "f":
            return cs.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return cs.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return cs.Sparsity.dense(self.ng)
        return cs.Sparsity(0, 0)

    def eval(self, arg):
        self.k += 1
        # Outputs of nlpsol: x, f, g, ...; a non-zero return asks IPOPT to stop.
        stop = self.report(self.k, float(arg[1]), np.asarray(arg[2]).ravel())
        return [1 if stop else 0]


def parametrization_for(task: Task, name: str | None = None):
    """The parametrisation object named in ``task.design`` (or ``name``).

    Parameters
    ----------
    task : Task
    name : {"joint", "pwl"}, optional
        Overrides ``task.design.parametrization``.

    Returns
    -------
    JointSpaceMoves or PiecewiseLinearInput
        Built with ``task.design.coefficients`` or ``task.design.pieces``.
    """
    name = name or task.design.parametrization
    if name == "joint":
        return JointSpaceMoves(task, coefficients=task.design.coefficients)
    if name == "pwl":
        return PiecewiseLinearInput(task, pieces=task.design.pieces)
    raise ValueError(f"unknown parametrization {name!r} (known: joint, pwl)")


class _Solver:
    """The IPOPT problem of a parametrisation, reusable across starts and bounds.

    A second instance of the same NLP is warm-started from a previous solution
    (its multipliers and a small barrier parameter) for the re-solves with a
    tightened input bound.

    With ``compiled`` (and a parametrisation that states its task's numbers
    as NLP parameters, ``nlp_parameters``), IPOPT's derivatives run as
    compiled C (:func:`_derivative_options`), which pays off because the
    parameters make the compiled code the same for every task of one
    structure. The robust design's objective holds each round's certificate
    data as constants, so it stays interpreted.
    """

    def __init__(self, par, objective_fn, g_extra=None, max_iter=300, compiled=False):
        theta = cs.MX.sym("theta", par.n_params)
        compiled = compiled and hasattr(par, "nlp_parameters")
        self.p_value = par.nlp_parameters() if compiled else np.zeros(0)
        p = cs.MX.sym("p", len(self.p_value))
        Phi, g = par.nlp(theta, p) if compiled else par.nlp(theta)
        self.theta = theta
        Phi_fn = cs.Function("Phi", [theta, p], [Phi])
        self.Phi_fn = lambda th: Phi_fn(th, self.p_value)
        f = objective_fn(theta, Phi)
        # The parametrisation's own ∂g/∂θ where it has one (cheaper than AD through it).
        jac = None
        if hasattr(par, "constraint_jacobian"):
            jac = par.constraint_jacobian(theta, p) if compiled else par.constraint_jacobian(theta)
        # Extra constraints ``lo <= c(θ, Φ) <= hi`` after the parametrisation's own.
        self.extra_lbg = self.extra_ubg = np.zeros(0)
        if g_extra is not None:
            c, self.extra_lbg, self.extra_ubg = g_extra(theta, Phi)
            g = cs.vertcat(g, c)
            if jac is not None:
                jac = cs.vertcat(jac, cs.jacobian(c, theta))
        self.ng = g.shape[0]
        self._report: Callable[[int, float], None] = lambda k, v: None
        self._stop: Callable[[float, np.ndarray], bool] | None = None
        self._stopped = False
        self._cb = _IterationCallback(par.n_params, self.ng, self._iteration)
        opts = {
            "print_time": False,
            "iteration_callback": self._cb,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.hessian_approximation": "limited-memory",
            "ipopt.tol": 1e-6,
            # The stand-in is flat near its minimum and L-BFGS crawls along it (hundreds
            # of iterations for the last 1e-4 of ρ); stop when J changes by less than
            # 1e-5 (relative) for three iterations in a row.
            "ipopt.acceptable_tol": 1e-3,
            "ipopt.acceptable_obj_change_tol": 1e-5,
            "ipopt.acceptable_iter": 3,
            "ipopt.max_iter": int(max_iter),
        }
        self._nlp = {"x": theta, "p": p, "f": f, "g": g}
        self._opts = opts | _derivative_options(theta, p, f, g, jac, compiled)
        self.solver = cs.nlpsol("design", "ipopt", self._nlp, self._opts)
        self._warm_solver = None
        self.last = None

    @property
    def warm_solver(self):
        """The same NLP with IPOPT's warm start (built on first use)."""
        if self._warm_solver is None:
            warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-5}
            self._warm_solver = cs.nlpsol("design_warm", "ipopt", self._nlp, self._opts | warm)
        return self._warm_solver

    def _iteration(self, k: int, f: float, g: np.ndarray) -> bool:
        if interrupt.pending():
            # Ctrl-C: IPOPT stops at this iteration; solve() then raises it.
            return True
        self._report(k, f)
        if self._stop is not None and self._stop(f, g):
            self._stopped = True
        return self._stopped

    def solve(self, x0, lbx, ubx, lbg, ubg, report, warm: bool = False, stop_rho=None):
        """Run IPOPT; returns ``(theta, J, status, iterations)``.

        With ``stop_rho``, IPOPT stops at the first iterate whose constraints hold
        and whose stand-in ``exp(J)`` is at or below it; the status is then
        :data:`GOOD_ENOUGH`. ``exp(J)`` bounds the discretised ρ from above, so the
        stopped iterate's ρ is no larger than ``stop_rho``.
        """
        self._cb.k = 0
        self._report = report
        lbg = np.concatenate([lbg, self.extra_lbg])
        ubg = np.concatenate([ubg, self.extra_ubg])
        self._stopped = False
        self._stop = None
        if stop_rho is not None:
            # Feasible to rounding: the input bound is checked again on a fine grid.
            slack = 1e-9 * np.maximum(1.0, np.maximum(np.abs(lbg), np.abs(ubg)))
            log_stop = float(np.log(stop_rho))
            self._stop = lambda f, g: bool(
                f <= log_stop and np.all(g >= lbg - slack) and np.all(g <= ubg + slack)
            )
        args = {"x0": x0, "p": self.p_value, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        solver = self.solver
        if warm and self.last is not None:
            solver = self.warm_solver
            args.update(lam_x0=self.last["lam_x"], lam_g0=self.last["lam_g"])
        # A SIGINT inside IPOPT is recorded and stops it at its next iteration
        # (the callback above), then raised here: CasADi would otherwise catch
        # the KeyboardInterrupt in the callback and let IPOPT go on.
        with interrupt.deferred():
            sol = solver(**args)
        self.last = sol
        stats = solver.stats()
        return (
            np.array(sol["x"]).ravel(),
            float(sol["f"]),
            GOOD_ENOUGH if self._stopped else stats["return_status"],
            stats["iter_count"],
        )

    def rho(self, theta) -> float:
        """Spectral radius of the discretised monodromy at ``theta``."""
        return float(np.max(np.abs(np.linalg.eigvals(self.Phi_fn(theta).full()))))


def _derivative_options(theta, p, f, g, jac=None, compiled: bool = False) -> dict:
    """IPOPT's ``grad_f`` and ``jac_g`` as nlpsol options (those missing: CasADi's own).

    ``jac`` is ``∂g/∂θ`` when the parametrisation states it (else CasADi
    differentiates ``g``). With ``compiled``, both functions run as compiled
    C, which takes most of an iteration's time away (the reverse sweep through
    the Magnus steps of the monodromy, the input Jacobians on the constraint
    grid): about ten times faster than CasADi's virtual machine, with the same
    numbers. The libraries come from the disk cache of
    :func:`repetita.models.compiled.compiled_function`, keyed by their C
    source: compiled (a few seconds) on the first use of a model and task
    structure, loaded in milliseconds after that. Without a compiler, or with
    ``REPETITA_COMPILE=0``, they stay interpreted.
    """
    given = jac is not None
    jac = jac if given else cs.jacobian(g, theta)
    jac_g = cs.Function("design_jac_g", [theta, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
    if compiled:
        from repetita.models.compiled import compiled_function

        grad_f = cs.Function(
            "design_grad_f", [theta, p], [f, cs.gradient(f, theta)], ["x", "p"], ["f", "grad_f_x"]
        )
        # gcc takes about 6 s per MB of this C: 2.5 s once for the SCARA's 0.4 MB,
        # but more than the 120 s limit for the Panda's 8 MB gradient, far longer than
        # its whole interpreted design (about 25 s). Beyond 2 MB a design stays interpreted.
        fast = {
            "grad_f": compiled_function(grad_f, max_source_bytes=_MAX_COMPILED_SOURCE),
            "jac_g": compiled_function(jac_g, max_source_bytes=_MAX_COMPILED_SOURCE),
        }
        if None not in fast.values():
            return fast
    return {"jac_g": jac_g} if given else {}


def _rest_error(task: Task, cycle: Cycle) -> float:
    """Largest deviation from rest at the waypoints over the dwells (rad or rad/s)."""
    err = 0.0
    for kind, t0, d, k, _ in task.segments():
        if kind != "dwell":
            continue
        tt = t0 + d * np.linspace(0.0, 1.0, 21)[:-1]
        q, qd, _ = cycle.joint_at(tt)
        err = max(err, float(np.max(np.abs(q - task.q[k]))), float(np.max(np.abs(qd))))
    return err


def _fine_grid(task: Task, per_move: int = 4000) -> np.ndarray:
    """Uniform times over one period, 4000 per waypoint, s: where a design is checked."""
    n_t = per_move * len(task.waypoints)
    return np.arange(n_t) * (task.period / n_t)


def _max_abs_input(par, theta, task: Task) -> np.ndarray:
    """``max |u_j|`` of the design on the fine grid of :func:`_fine_grid`."""
    return np.max(np.abs(par.input_at(theta, _fine_grid(task))), axis=0)


def _bound_words(task: Task) -> str:
    """``the bound``, or ``0.8 of the bound`` when the design keeps to a fraction of it."""
    f = task.design.input_fraction
    return "the bound" if f == 1.0 else f"{f:g} of the bound"


def _fraction_words(task: Task) -> str:
    """`` (limit_fraction f of the file's)`` when the design narrows the limits, else ''."""
    f = task.design.limit_fraction
    return "" if f == 1.0 else f" (limit_fraction {f:g} of the file's)"


def _limit_excess(task: Task, q: np.ndarray, qd: np.ndarray) -> tuple[float, str | None]:
    """How far samples ``q, q̇`` (K, n) leave the joint limits of the task's chain.

    Returns
    -------
    excess : float
        Largest excess relative to the limit's range (positions) or to the
        velocity limit; 0 within the limits, and for the presets (no limits).
    message : str or None
        The worst joint and value, when the excess is beyond rounding (1e-9).
    """
    limits = task.design_limits()
    if limits is None:
        return 0.0, None
    S, lower, upper, vmax = limits
    theta, speed = q @ S.T, np.abs(qd @ S.T)
    with np.errstate(invalid="ignore"):
        span = np.where(np.isfinite(upper - lower), upper - lower, 1.0)
    finite_v = np.isfinite(vmax)
    rows = np.stack(
        [
            (lower - theta.min(axis=0)) / span,
            (theta.max(axis=0) - upper) / span,
            np.where(finite_v, speed.max(axis=0) - vmax, -np.inf) / np.where(finite_v, vmax, 1.0),
        ]
    )
    kind, j = np.unravel_index(int(np.argmax(rows)), rows.shape)
    excess = max(0.0, float(rows[kind, j]))
    if excess <= _BOUND_RTOL:
        return excess, None
    name = task.arm.params.joint_names[j]
    if kind == 2:
        return (
            excess,
            f"{name} moves at {speed[:, j].max():.4g}, above its velocity limit {vmax[j]:.4g}"
            + _fraction_words(task),
        )
    value = theta[:, j].min() if kind == 0 else theta[:, j].max()
    return (
        excess,
        f"{name} reaches {value:.4g}, outside its limits [{lower[j]:.4g}, {upper[j]:.4g}]"
        + _fraction_words(task),
    )


#: Sample step of a designed cycle, s (the ``dt`` of :func:`optimize_cycle`).
CYCLE_DT = 1e-3


def check_task(task: Task, where: str = "task", dt: float = CYCLE_DT) -> None:
    """Raise :class:`InputError` if a waypoint cannot be held within the input bound.

    A waypoint outside the joint limits of a chain's file is refused too, and
    so are moves and dwells that the cycle's time grid cannot hold.

    Parameters
    ----------
    task : Task
        Its holding inputs ``u = G⁻¹ ∂V/∂q`` at the waypoints are compared
        with ``task.input_bound``.
    where : str
        The task file named in the message.
    dt : float
        Sample step of the designed cycle, s.
    """
    from repetita import limits as size_limits
    from repetita.errors import InputError

    for w in task.waypoints:
        # A move shorter than one sample is not a move of the sampled cycle
        # (IPOPT spent its whole iteration budget on one before failing).
        if w.move < dt:
            raise InputError(
                f"{where}: waypoint {w.name!r}: move {w.move:g} s is shorter than the "
                f"cycle's sample step {dt:g} s"
            )
    size_limits.check_count(
        "samples", task.period / dt, f"{where}: period {task.period:g} s at {dt:g} s", "samples"
    )

    arm = task.arm
    limits = task.design_limits()
    if limits is not None:
        S, lower, upper, _ = limits
        theta = np.atleast_2d(task.q) @ S.T
        for k, w in enumerate(task.waypoints):
            out = (theta[k] < lower) | (theta[k] > upper)
            if np.any(out):
                j = int(np.argmax(out))
                raise InputError(
                    f"{where}: waypoint {w.name!r}: {arm.params.joint_names[j]} = "
                    f"{theta[k, j]:.4g} is outside its limits [{lower[j]:.4g}, {upper[j]:.4g}]"
                    + _fraction_words(task)
                )
    hold = arm.inverse_dynamics(task.q, np.zeros_like(task.q), np.zeros_like(task.q))
    bound = np.asarray(task.input_bound)
    for k, w in enumerate(task.waypoints):
        over = np.abs(hold[k]) > bound
        if np.any(over):
            j = int(np.argmax(over))
            raise InputError(
                f"{where}: waypoint {w.name!r}: holding it needs "
                f"|u{j + 1}| = {abs(hold[k, j]):.3g}, above the bound {bound[j]:g}"
            )


def optimize_cycle(
    task: Task,
    *,
    parametrization: str | None = None,
    starts: int | None = None,
    seed: int | None = None,
    progress: Progress | None = None,
    dt: float = CYCLE_DT,
) -> DesignResult:
    """Minimise the spectral radius of a task's cycle (seed 000, §3.3).

    Parameters
    ----------
    task : Task
    parametrization : {"joint", "pwl"}, optional
        Overrides ``task.design.parametrization``.
    starts, seed : int, optional
        Override ``task.design.starts`` / ``task.design.seed``.
    progress : callable, optional
        Called with an :class:`IterationReport` at every IPOPT iteration.
    dt : float
        Sample spacing of the returned cycle, s.

    Returns
    -------
    DesignResult
        ``objective = "spectral_radius"``, ``eps_x = None``.
    """
    t_start = time.perf_counter()
    # The design keeps to input_fraction of the bound; the cycle carries the whole bound.
    full, task = task, task.within_input_fraction()
    opts = task.design
    name = parametrization or opts.parametrization
    n_starts = opts.starts if starts is None else int(starts)
    # Built only for random starts: numpy.random is imported on first use (~6 ms).
    rng = np.random.default_rng(opts.seed if seed is None else seed) if n_starts > 1 else None
    report = progress or (lambda r: None)
    check_task(task, dt=dt)
    par = parametrization_for(task, name)
    solver = _Solver(
        par, lambda theta, Phi: spectral_surrogate(Phi), max_iter=opts.max_iter, compiled=True
    )
    bound = np.asarray(task.input_bound, float)

    records, best, iterations = [], None, 0
    for i in range(n_starts):
        x0 = par.initial_guess() if i == 0 else par.random_guess(rng)
        stage = f"start {i + 1}/{n_starts}"
        report(IterationReport(stage, 0, float("nan")))
        theta, f, status, its = solver.solve(
            x0,
            *par.bounds(bound),
            *par.constraint_bounds(bound),
            _relay(report, stage),
            stop_rho=opts.stop_spectral_radius,
        )
        iterations += its
        rho_d = solver.rho(theta)
        records.append(
            {"status": status, "iterations": its, "rho": rho_d, "surrogate": float(np.exp(f))}
        )
        ok = status in SOLVED
        if best is None or (ok, -rho_d) > (best[0], -best[1]):
            best = (ok, rho_d, theta, f, status, solver.last)
    _, _, theta, f, status, solver.last = best
    theta, f, status, its, umax = _enforce_bound(
        par, solver, task, theta, f, status, report, stop_rho=opts.stop_spectral_radius
    )
    iterations += its

    if hasattr(par, "polish"):
        report(IterationReport("polish", 0, float("nan")))
        theta = par.polish(theta)
    report(IterationReport("evaluate", 0, float("nan")))
    # The cycle carries the task's bound (the actuator's): learning on it keeps to it.
    cycle = dataclasses.replace(
        par.cycle(theta, dt=dt), input_bound=tuple(map(float, full.input_bound))
    )
    result = floquet(cycle)
    rest_error = _rest_error(task, cycle)
    within = bool(np.all(umax <= bound * (1 + _BOUND_RTOL)))
    _, outside = _limit_excess(task, cycle.q, cycle.qd)
    success = status in SOLVED and within and result.stable and outside is None
    if success:
        message = f"{result.message}; |u| within {_bound_words(full)}"
        limits = task.design_limits()
        if limits is not None and not np.all(np.isinf(np.concatenate(limits[1:]))):
            message += " and the joints within their limits"
    elif outside is not None:
        message = f"the cycle leaves the joint limits: {outside}"
    elif not within:
        message = f"the input exceeds its bound: max |u| = {np.array2string(umax, precision=4)}"
    elif not result.stable:
        message = result.message
    else:
        message = f"IPOPT: {status}"
    return DesignResult(
        task=full,
        parametrization=par.name,
        objective="spectral_radius",
        cycle=cycle,
        floquet=result,
        theta=theta,
        spectral_radius=result.spectral_radius,
        surrogate=float(np.exp(f)),
        max_abs_input=umax,
        rest_error=rest_error,
        eps_x=None,
        elapsed_s=time.perf_counter() - t_start,
        iterations=iterations,
        starts=tuple(records),
        success=bool(success),
        message=message,
    )


def _relay(report: Progress, stage: str) -> Callable[[int, float], None]:
    """IPOPT iteration ``(k, J)`` → an :class:`IterationReport` with ``exp(J)``."""
    return lambda k, v: report(IterationReport(stage, k, float(np.exp(v))))


def _enforce_bound(par, solver, task, theta, f, status, report, rounds: int = 5, stop_rho=None):
    """Re-solve until the input bound and joint limits hold on a fine grid, not just the NLP's.

    The optimal input rides the bound with sharp turns that can poke through
    between the grid points of the NLP. Each round lowers the bound in the NLP
    by 1.2 times the excess found on the fine grid, narrows the joint limits
    (``par.limit_scale``, joint-space design) by 1.2 times their relative
    excess, and re-solves warm-started.

    Returns ``(theta, f, status, iterations, max_abs_input)``.
    """
    bound = np.asarray(task.input_bound, float)
    nlp_bound = bound.copy()
    tighten_limits = hasattr(par, "limit_scale") and task.design_limits() is not None
    t_fine = _fine_grid(task)

    def excesses(theta):
        if not tighten_limits:
            return np.max(np.abs(par.input_at(theta, t_fine)), axis=0), 0.0
        # One evaluation of the motion serves the input (its inverse dynamics) and the limits.
        q, qd, qdd = par.joint_at(theta, t_fine)
        umax = np.max(np.abs(task.arm.inverse_dynamics(q, qd, qdd)), axis=0)
        return umax, _limit_excess(task, q, qd)[0]

    umax, limit = excesses(theta)
    iterations = 0
    for k in range(rounds):
        excess = umax - bound
        if np.all(excess <= _BOUND_RTOL * bound) and limit <= _BOUND_RTOL:
            break
        nlp_bound = np.where(excess > 0, nlp_bound - 1.2 * excess, nlp_bound)
        if np.any(nlp_bound <= 0):
            # Not a poke-through between grid points: the optimum itself needs far more
            # than the bound, which no tightening can fix (and a bound ≤ 0 is ill-posed).
            from repetita.errors import InputError

            j = int(np.argmax(excess))
            raise InputError(
                f"input_bound {bound[j]:g}: the moves cannot be made within it, the best "
                f"cycle found needs |u{j + 1}| = {umax[j]:.3g} (raise the bound or lengthen "
                "the moves)"
            )
        if limit > _BOUND_RTOL:
            par.limit_scale -= 1.2 * limit
        stage = f"input bound {k + 1}"
        report(IterationReport(stage, 0, float("nan")))
        theta, f, status, its = solver.solve(
            theta,
            *par.bounds(nlp_bound),
            *par.constraint_bounds(nlp_bound),
            _relay(report, stage),
            warm=True,
            stop_rho=stop_rho,
        )
        iterations += its
        umax, limit = excesses(theta)
    return theta, f, status, iterations, umax
