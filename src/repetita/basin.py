"""The basin of attraction of an open-loop cycle on the nonlinear plant, sampled (seed 000 §5.4).

The Floquet multipliers say that a *small* knock dies out; how large a knock
the arm survives is a question for the nonlinear plant. This module answers it
along rays: the arm starts at the cycle's start state with its joints moved by
``r d`` (``d`` a unit vector of joint offsets, the velocity kept, as a knock
at rest does), runs the cycle's input open-loop, and each run ends in one of

* ``"same"``: back on the cycle, the joint error of the last period below
  ``settle`` times the start offset;
* ``"other"``: on another periodic motion (the last two periods agree to that
  tolerance, far from the cycle), e.g. a joint one turn round;
* ``"diverged"``: the state blew up or grew past ``grow`` times the offset;
* ``"unsettled"``: none of those within the horizon.

Bisection on r between a start that comes back and one that does not gives
the basin's extent along the ray: ``radius`` is the largest offset tried that
came back, ``beyond`` the smallest that did not and how it ended. The rays are
the joint parts of the Floquet eigenvectors of the slowest multipliers (both
signs), directions round the plane of the two slowest, and random directions.

This is a **sampled estimate**: a basin need not be star-shaped, bisection
only finds one crossing per ray, and a direction not sampled can be worse.
Next to it, :func:`repetita.recovery.recovery_radius` gives the linear
estimate (the offset brought back within a tolerance in N cycles, to first
order), which knows nothing of the nonlinear limits.

The plant is any function ``plant(cycle, x0, cycles) -> (ok, q_last, q_prev)``
(:func:`model_plant`: the model engine, :func:`repetita.simulate.run_cycle_input`),
so another engine can be passed in. Rays run in parallel local processes when
``workers > 1``; the cycle is then rebuilt in each process by a picklable
``loader`` (the CLI passes the cycle file and the model).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["BasinResult", "RayResult", "basin_directions", "basin_of_attraction", "model_plant"]

#: Fewest periods a run lasts.
_MIN_HORIZON = 8

#: Outcomes of one run.
OUTCOMES = ("same", "other", "diverged", "unsettled")


@dataclass(frozen=True)
class RayResult:
    """The basin along one direction of joint offsets.

    Attributes
    ----------
    direction : ndarray, shape (n,)
        Unit vector of joint offsets.
    kind : str
        ``"floquet"``, ``"plane"`` or ``"random"``.
    radius : float
        Largest offset that came back to the cycle, rad (0 if none tried did).
    beyond : float or None
        Smallest offset that did not, rad; None if every offset up to
        ``max_offset`` came back (``radius`` is then a lower bound).
    outcome : str
        How the run at ``beyond`` ended (``"same"`` when ``beyond`` is None).
    runs : int
    """

    direction: np.ndarray
    kind: str
    radius: float
    beyond: float | None
    outcome: str
    runs: int


@dataclass(frozen=True, eq=False)
class BasinResult:
    """A sampled estimate of the basin of attraction of a cycle.

    Attributes
    ----------
    rays : tuple of RayResult
    radius : float
        Smallest ``radius`` over the rays (the worst sampled direction), rad.
    worst : RayResult
    linear_radius : float
        The linear recovery radius (:func:`~repetita.recovery.recovery_radius`,
        joint offsets, rad) for ``recover_tol`` in ``recover_cycles`` cycles.
    recover_cycles : int
    recover_tol : float
        m at the gripper.
    plane : ndarray, shape (2, n)
        Orthonormal joint directions of the two slowest Floquet modes.
    multipliers : ndarray, shape (2,)
        Their multipliers' moduli.
    cycles : int
        Horizon of every run, periods.
    max_offset : float
        Largest offset tried, rad.
    spectral_radius : float
    """

    rays: tuple[RayResult, ...]
    radius: float
    worst: RayResult
    linear_radius: float
    recover_cycles: int
    recover_tol: float
    plane: np.ndarray
    multipliers: np.ndarray
    cycles: int
    max_offset: float
    spectral_radius: float

    @property
    def message(self) -> str:
        """The estimate in plain words."""
        w = self.worst
        if w.beyond is None:
            return (
                f"sampled basin: every start up to {self.max_offset:.3g} rad off along "
                f"{len(self.rays)} directions came back (linear recovery radius "
                f"{self.linear_radius:.3g} rad)"
            )
        return (
            f"sampled basin radius {self.radius:.3g} rad (worst of {len(self.rays)} directions, "
            f"{w.kind}; at {w.beyond:.3g} rad: {w.outcome}); linear recovery radius "
            f"{self.linear_radius:.3g} rad; a sampled estimate, not a bound"
        )

    def to_dict(self) -> dict:
        """The JSON form."""
        return {
            "sampled_estimate": True,
            "radius_rad": self.radius,
            "worst_direction": [float(v) for v in self.worst.direction],
            "worst_kind": self.worst.kind,
            "worst_beyond_rad": self.worst.beyond,
            "worst_outcome": self.worst.outcome,
            "linear_recovery_radius_rad": self.linear_radius,
            "recover_cycles": self.recover_cycles,
            "recover_tol_m": self.recover_tol,
            "cycles": self.cycles,
            "max_offset_rad": self.max_offset,
            "spectral_radius": self.spectral_radius,
            "rays": [
                {
                    "direction": [float(v) for v in r.direction],
                    "kind": r.kind,
                    "radius_rad": r.radius,
                    "beyond_rad": r.beyond,
                    "outcome": r.outcome,
                    "runs": r.runs,
                }
                for r in self.rays
            ],
            "message": self.message,
        }

    def plot(self, ax=None):
        """The basin in the plane of the two slowest Floquet directions, with the linear estimate.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.basin import basin_plot

        return basin_plot(self, ax=ax)


# -- the plant --------------------------------------------------------------------------------
def model_plant(cycle, x0, cycles: int):
    """Run the cycle's input open-loop on its own model (:func:`repetita.simulate.run_cycle_input`).

    Parameters
    ----------
    cycle : Cycle
    x0 : ndarray, shape (2n,)
        Start state ``(q, p)``.
    cycles : int
        Periods to run.

    Returns
    -------
    ok : bool
        False if the run blew up.
    err_last : ndarray, shape (K,)
        ``‖q(t) − q*(t)‖`` over the last period's samples, rad.
    q_shift : ndarray, shape (K,)
        ``‖q(t) − q(t − T)‖`` over the same samples, rad (a periodic motion has zero).
    """
    from repetita.simulate import run_cycle_input

    prev = None
    last = None
    for piece in run_cycle_input(cycle, x0, cycles):
        if not piece.success:
            return False, None, None
        prev, last = last, piece
    n = cycle.n
    T = float(cycle.period)
    tq = np.mod(last.t, T)
    q_ref = cycle.state_at(tq)[:, :n]
    err = np.linalg.norm(last.x[:, :n] - q_ref, axis=1)
    if prev is None:
        return True, err, np.full_like(err, np.inf)
    shift = np.linalg.norm(last.x[:, :n] - prev.x[:, :n], axis=1)
    return True, err, shift


def _classify(ok, err, shift, r, settle, grow) -> str:
    if not ok:
        return "diverged"
    if np.max(err) <= settle * r:
        return "same"
    if np.max(err) > grow * max(r, 1.0):
        return "diverged"
    if np.max(shift) <= settle * r:
        return "other"
    return "unsettled"


def _start_state(cycle, offset):
    """The cycle's start with the joints moved by ``offset`` and the velocity kept."""
    q0 = cycle.q[0] + offset
    return cycle.arm.state(q0, cycle.qd[0])


def _bisect_ray(cycle, plant, direction, kind, cycles, max_offset, steps, settle, grow):
    runs = 0

    def outcome(r):
        nonlocal runs
        runs += 1
        ok, err, shift = plant(cycle, _start_state(cycle, r * direction), cycles)
        return _classify(ok, err, shift, r, settle, grow)

    top = outcome(max_offset)
    if top == "same":
        return RayResult(direction, kind, float(max_offset), None, "same", runs)
    lo, hi, how = 0.0, float(max_offset), top
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        res = outcome(mid)
        if res == "same":
            lo = mid
        else:
            hi, how = mid, res
    return RayResult(direction, kind, lo, hi, how, runs)


# -- directions -------------------------------------------------------------------------------
def basin_directions(cycle, n_plane: int = 8, n_random: int = 4, seed: int = 0, fl=None):
    """Unit joint directions: the slowest Floquet modes (±), the plane of the two slowest, random.

    Parameters
    ----------
    cycle : Cycle
    n_plane : int
        Directions evenly round the plane of the two slowest Floquet directions.
    n_random : int
        Random unit directions (seeded), uniform on the sphere of joint offsets.
    seed : int
    fl : FloquetResult, optional
        The cycle's Floquet analysis, to reuse.

    Returns
    -------
    directions : list of (ndarray (n,), str)
    plane : ndarray, shape (2, n)
        Orthonormal basis of the slowest plane.
    moduli : ndarray, shape (2,)
        ``|μ|`` of the multipliers that span it (NaN for the missing second of one joint).
    """
    from repetita.floquet import floquet

    n = cycle.n
    fl = floquet(cycle) if fl is None else fl
    mu, V = np.linalg.eig(fl.monodromy)
    order = np.argsort(-np.abs(mu), kind="stable")
    # Real joint directions of the slowest modes: Re and Im of a complex pair.
    basis, moduli = [], []
    for i in order:
        for part in (V[:n, i].real, V[:n, i].imag):
            v = part - sum((part @ b) * b for b in basis)
            if np.linalg.norm(v) > 1e-8 * max(np.linalg.norm(part), 1e-300) and len(basis) < n:
                basis.append(v / np.linalg.norm(v))
                moduli.append(abs(mu[i]))
        if len(basis) >= 2 or len(basis) >= n:
            break
    while len(basis) < min(2, n):  # a 1-joint arm, or degenerate modes
        e = np.eye(n)[len(basis)]
        basis.append(e)
        moduli.append(0.0)
    # One joint: the "plane" is the joint's line (second row zero).
    plane = np.array(basis[:2]) if n >= 2 else np.array([basis[0], np.zeros(1)])
    moduli = [*moduli, np.nan][:2]
    dirs = []
    for b in basis[:2]:
        dirs += [(b, "floquet"), (-b, "floquet")]
    if n >= 2:
        for a in np.arange(n_plane) * 2 * np.pi / max(n_plane, 1):
            d = np.cos(a) * plane[0] + np.sin(a) * plane[1]
            if all(np.linalg.norm(d - e) > 1e-9 for e, _ in dirs):
                dirs.append((d, "plane"))
    rng = np.random.default_rng(seed)
    for _ in range(n_random):
        g = rng.standard_normal(n)
        dirs.append((g / np.linalg.norm(g), "random"))
    return dirs, plane, np.array(moduli[:2])


def _horizon(rho: float, settle: float) -> int:
    """Periods for the linear error to fall ten times below ``settle``: ``ρᴺ ≤ settle / 10``.

    At least :data:`_MIN_HORIZON`: near the basin's edge the nonlinear arm is
    slow (it lingers by an unstable posture), slower than any multiplier says.
    """
    if not 0 < rho < 1:
        return _MIN_HORIZON
    return int(np.clip(np.ceil(np.log(0.1 * settle) / np.log(rho)), _MIN_HORIZON, 200))


# -- parallel workers -------------------------------------------------------------------------
_WORKER = {}


def _init_worker(loader, plant):
    _WORKER["cycle"] = loader()
    _WORKER["plant"] = plant


def _worker_ray(args):
    return _bisect_ray(_WORKER["cycle"], _WORKER["plant"], *args)


def basin_of_attraction(
    cycle,
    *,
    max_offset: float = np.pi,
    steps: int = 8,
    n_plane: int = 8,
    n_random: int = 4,
    seed: int = 0,
    settle: float = 1e-2,
    grow: float = 100.0,
    cycles: int | None = None,
    recover_cycles: int = 2,
    recover_tol: float = 1e-3,
    plant: Callable | None = None,
    workers: int = 1,
    loader: Callable | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> BasinResult:
    """Sample the basin of attraction of ``cycle`` on the nonlinear plant (module docstring).

    Parameters
    ----------
    cycle : Cycle
        Open-loop stable.
    max_offset : float
        Largest joint offset tried per ray, rad (default π: half a turn, beyond
        which an offset of a revolute joint is another posture).
    steps : int
        Bisection steps per ray (the bracket shrinks to ``max_offset / 2^steps``).
    n_plane, n_random, seed
        Directions, see :func:`basin_directions`.
    settle : float
        A run is back on the cycle when its last period's joint error is below
        ``settle`` times the start offset.
    grow : float
        A run has diverged when that error exceeds ``grow`` times the offset (or 1 rad).
    cycles : int, optional
        Horizon, periods; default the ``N`` with ``ρᴺ ≤ settle/10`` (8 to 200).
    recover_cycles, recover_tol
        Of the linear recovery radius reported beside the basin (cycles, m).
    plant : callable, optional
        ``plant(cycle, x0, cycles) -> (ok, err_last, q_shift)``; default :func:`model_plant`.
        Must be picklable with ``workers > 1``.
    workers : int
        Local processes; above 1 needs ``loader``.
    loader : callable, optional
        Picklable; ``loader()`` rebuilds the cycle in each worker process.
    progress : callable, optional
        ``progress(done, total)`` as rays finish.

    Returns
    -------
    BasinResult
    """
    from repetita.floquet import floquet
    from repetita.recovery import recovery_radius

    if not max_offset > 0:
        raise ValueError(f"max_offset must be positive, got {max_offset:g}")
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    plant = model_plant if plant is None else plant
    fl = floquet(cycle)
    rho = float(fl.spectral_radius)
    if not rho < 1.0:
        raise ValueError(f"the cycle is not open-loop stable (spectral radius {rho:.4g})")
    horizon = _horizon(rho, settle) if cycles is None else int(cycles)
    dirs, plane, moduli = basin_directions(cycle, n_plane, n_random, seed, fl)
    jobs = [(d, kind, horizon, float(max_offset), steps, settle, grow) for d, kind in dirs]
    rays = []
    if workers > 1 and loader is not None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # Fresh interpreters ("spawn"): a fork of a process that runs CasADi's and
        # BLAS's threads can deadlock.
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(
            min(workers, len(jobs)), mp_context=ctx, initializer=_init_worker,
            initargs=(loader, plant),
        ) as ex:  # fmt: skip
            for k, ray in enumerate(ex.map(_worker_ray, jobs)):
                rays.append(ray)
                if progress is not None:
                    progress(k + 1, len(jobs))
    else:
        for k, job in enumerate(jobs):
            rays.append(_bisect_ray(cycle, plant, *job))
            if progress is not None:
                progress(k + 1, len(jobs))
    worst = min(rays, key=lambda r: r.radius)
    lin = recovery_radius(cycle, recover_cycles, tol=recover_tol, floquet_result=fl)
    return BasinResult(
        tuple(rays),
        float(worst.radius),
        worst,
        float(lin.joint_radius),
        int(recover_cycles),
        float(recover_tol),
        plane,
        moduli,
        horizon,
        float(max_offset),
        rho,
    )
