"""Benchmarks of Cartesian ILC (seed 002): speed and the learning targets.

Run: ``python benchmarks/bench_ilc.py``. Prints

1. the wall time of 10 trials of example 1 (eq. 31) with the learner of eq. 19:
   the compiled CasADi trial against a plain ``scipy.integrate.solve_ivp`` run of
   the same closed loop and learner, with the ratio and the largest state
   difference between the two;
2. the RMS error of trial 10 over trial 1 for examples 1 and 2 and a 1 s circle
   with the seed's data (28)-(30), for every learning law, and the trials
   norm-optimal ILC needs to reach 1/100 (exact model and a model whose link
   masses and inertias are 20 % low);
3. the readings of seed 002 examined for the learner of eq. 19 (which filter is
   the outer W(n), β̂, the shift Δ, the discretisation of α̂, the task rotation,
   the timing of the singular path): trial 10 / trial 1 for examples 1 and 2,
   tangential and normal (Fig. 6), and min H / peak joint speed for Fig. 17;
4. α̂ designed from W(s) (``filter_design``) against eq. 30 on examples 1, 2 and
   the circle: trial 10 / trial 1, trials to 1/100 within 40 trials and the
   design time, for the default design ("deluca-designed": worst case over the
   loops along the path) and for a design at q0 only (the seed's single point).
   ``python benchmarks/bench_ilc.py designed`` runs this section alone.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from repetita.ilc.filter_design import design_for_plant, design_lead_lag
from repetita.ilc.filters import LeadLag, WCAMFilter, wcam_eq16, wcam_order1
from repetita.ilc.laws import DeLucaLearner
from repetita.ilc.loop import linearised_loop
from repetita.ilc.run import make_learner, run_ilc
from repetita.models import Arm, deluca3r
from repetita.paths import circle_path, parabola_path, singular_path, straight_line, straight_path
from repetita.plants.cartesian import CartesianGains, SingularityAvoidance, feedback_function
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.trials import run_learning


class ScipyPlant:
    """The same closed loop integrated by solve_ivp (RK45), one call per trial."""

    resets = True

    def __init__(self, fast: RedundantArmPlant, rtol=1e-8, atol=1e-10):
        self.fast, self.rtol, self.atol = fast, rtol, atol
        self.law = feedback_function(fast.arm, fast.gains, fast.avoidance)

    @property
    def t(self):
        return self.fast.t

    def initial_feedforward(self):
        return self.fast.initial_feedforward()

    def run(self, feedforward, index=0):
        arm, path, t = self.fast.arm, self.fast.path, self.fast.t
        v = np.asarray(feedforward, float)

        def rhs(tt, x):
            p, pd, _, phi = path.sample([tt])
            vv = np.array([np.interp(tt, t, v[:, 0]), np.interp(tt, t, v[:, 1])])
            u = np.asarray(self.law(x, p[0], pd[0], phi[0], vv)[0]).ravel()
            return arm.dynamics(x, u)

        sol = solve_ivp(rhs, (0, t[-1]), self.fast.x0, t_eval=t, rtol=self.rtol, atol=self.atol)
        return self.fast._record(sol.y.T, v, index)


def bench_speed(trials=10):
    arm = deluca3r()
    t0 = time.perf_counter()
    plant = RedundantArmPlant(arm, straight_path())
    plant.run(plant.initial_feedforward())  # builds and compiles the graph
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    fast = run_learning(plant, DeLucaLearner(), trials)
    t_fast = time.perf_counter() - t0
    slow_plant = ScipyPlant(plant)
    t0 = time.perf_counter()
    slow = run_learning(slow_plant, DeLucaLearner(), trials)
    t_slow = time.perf_counter() - t0
    dx = max(np.abs(a.x - b.x).max() for a, b in zip(fast.trials, slow.trials))
    print(f"cores available: {os.cpu_count()}")
    print(f"{trials} trials of example 1, compiled RK4 (8 steps / 25 ms): {t_fast:.3f} s")
    print(f"  one-time graph construction + first trial:            {t_build:.3f} s")
    print(f"{trials} trials, scipy solve_ivp RK45 (rtol 1e-8):          {t_slow:.3f} s")
    print(f"speed-up: {t_slow / t_fast:.0f}x; largest state difference {dx:.2e}")
    print(f"target <= 1 s for 10 trials: {'met' if t_fast <= 1.0 else 'NOT met'}")


def _mismatched(arm: Arm, factor: float) -> Arm:
    P = arm.params
    links = tuple(
        dataclasses.replace(lk, mass=lk.mass * factor, inertia=lk.inertia * factor)
        for lk in P.links
    )
    return Arm(dataclasses.replace(P, links=links))


def bench_targets(trials=10):
    arm = deluca3r()
    low_model = _mismatched(arm, 0.8)
    paths = {"example 1": straight_path(), "example 2": parabola_path(), "circle": circle_path()}
    print()
    print(f"RMS error of trial {trials} / trial 1 (target <= 0.01), seed data (28)-(30)")
    print(
        f"{'path':<10} {'deluca':>8} {'p':>8} {'pd':>8} {'norm-opt':>8}  norm-opt trials to 1/100"
    )
    for name, path in paths.items():
        plant = RedundantArmPlant(arm, path)
        ratios = {m: run_ilc(plant, m, trials).final_over_initial for m in ("deluca", "p", "pd")}
        exact = run_ilc(plant, "norm-optimal", trials)
        low = run_ilc(
            plant, "norm-optimal", trials, learner=make_learner("norm-optimal", plant, low_model)
        )
        print(
            f"{name:<10} {ratios['deluca']:8.4f} {ratios['p']:8.4f} {ratios['pd']:8.4f} "
            f"{exact.final_over_initial:8.4f}  {exact.trials_to(0.01)} (exact model), "
            f"{low.trials_to(0.01)} (masses -20 %)"
        )
    print("deluca limit (40 trials, eq. 11 floor):", end="")
    for name, path in paths.items():
        res = run_ilc(RedundantArmPlant(arm, path), "deluca", 40)
        print(f"  {name} {res.rms_error.min() / res.rms_error[0]:.4f}", end="")
    print()


def _ratios(res):
    return (
        res.rms_error[-1] / res.rms_error[0],
        res.rms_tangential[-1] / res.rms_tangential[0],
        res.rms_normal[-1] / res.rms_normal[0],
    )


def bench_readings(trials=10):
    """Trial 10 / trial 1 under each reading of eqs. 19 and 27 that the text allows."""
    arm = deluca3r()
    W1, W2, one = wcam_order1(), wcam_eq16(), WCAMFilter((1.0,))
    readings = {
        "n = 1: outer W(1), beta W(1) (eqs. 19 + 27; default)": DeLucaLearner(),
        "outer eq. 17 W(2), beta W(1)": DeLucaLearner(smoothing=W2),
        "outer and beta eq. 17 W(2) (eq. 19, n = 2)": DeLucaLearner(beta=W2, smoothing=W2),
        "no outer filter, beta W(1)": DeLucaLearner(smoothing=None),
        "no outer filter, beta 1 (eq. 12)": DeLucaLearner(beta=one, smoothing=None),
        "Delta = 0": DeLucaLearner(alpha=LeadLag(lead=0.0), smoothing=W1),
        "Delta = 2 T_c": DeLucaLearner(alpha=LeadLag(lead=0.05), smoothing=W1),
        **{
            f"alpha discretised by {m}": DeLucaLearner(alpha=LeadLag(discretisation=m))
            for m in ("backward_diff", "foh", "zoh")
        },
    }
    plants = {
        "ex. 1": RedundantArmPlant(arm, straight_path()),
        "ex. 2": RedundantArmPlant(arm, parabola_path()),
    }
    print()
    print(f"Readings of eq. 19: RMS trial {trials} / trial 1 (norm, tangential, normal)")
    for name, learner in readings.items():
        row = [f"{name:<55}"]
        for key, plant in plants.items():
            n, t, m = _ratios(run_ilc(plant, trials=trials, learner=learner))
            row.append(f"{key} {n:.4f} ({t:.4f}, {m:.4f})")
        print("  ".join(row))
    flat = RedundantArmPlant(arm, parabola_path(), CartesianGains(rotate=False))
    n, t, m = _ratios(run_ilc(flat, trials=trials))
    print(f"{'ex. 2 without the rotation R(p_d)':<55}  ex. 2 {n:.4f} ({t:.4f}, {m:.4f})")
    print()
    print("Fig. 17 (singular path): min H and peak |qd| over all trials, off / on (eq. 34)")
    base = singular_path()
    y = float(base.position([0.0])[0][1])
    for duration, n_trials in ((1.0, 10), (1.0, 30), (0.7, 10), (0.5, 10)):
        path = straight_line((-0.25, y), (0.15, y), duration, 0.2, name="singular", q0=base.q0)
        row = [f"duration {duration} s, {n_trials} trials:"]
        for avoid in (None, SingularityAvoidance()):
            res = run_ilc(RedundantArmPlant(arm, path, avoidance=avoid), trials=n_trials)
            H = min(tr.extras["manipulability"].min() for tr in res.history.trials)
            w = max(np.abs(tr.extras["qd"]).max() for tr in res.history.trials)
            row.append(f"{'on ' if avoid else 'off'} min H {H:.4f} peak {w:.2f} rad/s")
        print("  ".join(row))


def bench_designed(trials=10, horizon=40):
    """Eq. 30 against α̂ designed from W(s): trial 10 / trial 1, trials to 1/100, design time."""
    arm = deluca3r()
    paths = {"example 1": straight_path(), "example 2": parabola_path(), "circle": circle_path()}
    print()
    print(
        f"Designed alpha (filter_design) vs eq. 30: RMS trial {trials} / trial 1, "
        f"trials to 1/100 within {horizon}, smallest over {horizon}, design time"
    )
    print(f"{'path':<10} {'law':<26} {'10/1':>8} {'to 1/100':>9} {'min':>8} {'design':>8}")
    for name, path in paths.items():
        plant = RedundantArmPlant(arm, path)
        rows = {"deluca (eq. 30)": (DeLucaLearner(), 0.0)}
        t0 = time.perf_counter()
        design = design_for_plant(plant)
        rows["deluca-designed"] = (design.learner(), time.perf_counter() - t0)
        t0 = time.perf_counter()
        w1 = design_for_plant(plant, beta=wcam_order1())
        rows["designed, W(1) filters"] = (w1.learner(), time.perf_counter() - t0)
        t0 = time.perf_counter()
        loop = linearised_loop(arm, plant.gains, plant.q0, plant.phi_ref[0])
        single = design_lead_lag(loop, plant.dt)
        rows["designed at q0, W(1)"] = (single.learner(), time.perf_counter() - t0)
        for law, (learner, t_design) in rows.items():
            res = run_ilc(plant, trials=horizon, learner=learner)
            rms = res.rms_error / res.rms_error[0]
            hit = res.trials_to(0.01)
            print(
                f"{name:<10} {law:<26} {rms[trials - 1]:8.4f} {hit or '-'!s:>9} "
                f"{rms.min():8.4f} {t_design:7.2f}s" + ("" if res.success else f"  ({res.message})")
            )
        print(f"{'':<10} design: {design.message}")
        print(f"{'':<10} q0 only: {single.message}")


if __name__ == "__main__":
    if sys.argv[1:] == ["designed"]:
        bench_designed()
    else:
        bench_speed()
        bench_targets()
        bench_readings()
        bench_designed()
