"""The MuJoCo plants side by side with the compiled ones: speed, RC and ILC.

1. Speed: 300 s of arm time (94 cycles of the 3.2 s seed cycle, 500 Hz
   control, 2 physics steps per sample) on the compiled SCARA plant (the
   baseline) and on the MuJoCo plant with ``implicitfast`` (its default) and
   ``RK4``, best of 3. Target: MuJoCo ≥ 200× real time.
2. Repetitive control of the seed cycle by each law (model: 15 cycles; seed:
   40) on the compiled and the MuJoCo plant with the same default mismatch and
   friction, and on MuJoCo with a 0.2 kg payload held from pick to place:
   pick/place error per cycle, cycles to 1 mm, open-loop recovery measured and
   predicted (with and without the identified friction).
3. Cartesian ILC of the 3R arm, ±10 % link-mass and inertia mismatch, on the
   compiled and the MuJoCo plant, every law, 15 trials: trials to 1/100 of
   trial 1's RMS error. Norm-optimal ILC and the designed filters use the
   model's lifted matrix and loops.
4. The cycle with the payload: ρ of the hybrid Floquet analysis
   (:mod:`repetita.hybrid`) against a finite-difference monodromy of the MuJoCo
   plant's one-period map, friction off. Target: 6 significant digits.

Run: ``python benchmarks/bench_mujoco_plant.py [--outdir DIR]`` (DIR gets
``rc.png`` and ``ilc.png``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from repetita.cycles import seed_cycle
from repetita.ilc.run import METHODS, run_ilc
from repetita.models import deluca3r
from repetita.models.mjcf_export import Payload
from repetita.paths import example_path
from repetita.plants.factory import make_ilc_plant, make_scara_plant
from repetita.plants.ilc_params import ILCPlantParams
from repetita.plants.rc_params import ScaraPlantParams
from repetita.rc.run import run_repetitive

LEARNING_TIME = 300.0
PAYLOAD = Payload(mass=0.2)
ILC_MISMATCH = {"mass_scale": (1.1, 0.9, 1.1), "inertia_scale": (0.9, 1.1, 0.9)}


def speed(cycle) -> None:
    n_cycles = int(np.ceil(LEARNING_TIME / cycle.period))
    arm_time = n_cycles * cycle.period
    rows = []
    for label, params in (
        ("compiled RK4 (baseline)", ScaraPlantParams()),
        ("MuJoCo implicitfast", ScaraPlantParams(engine="mujoco")),
        ("MuJoCo RK4", ScaraPlantParams(engine="mujoco", integrator="RK4")),
    ):
        plant = make_scara_plant(cycle, params)
        ff = plant.initial_feedforward()
        plant.run(ff)  # warm-up
        best = np.inf
        for _ in range(3):
            plant.reset()
            t0 = time.perf_counter()
            for k in range(n_cycles):
                plant.run(ff, k)
            best = min(best, time.perf_counter() - t0)
        rows.append((label, best))
    print(f"\n1. speed: {n_cycles} cycles = {arm_time:.1f} s of arm time, best of 3")
    base = rows[0][1]
    for label, t in rows:
        print(
            f"   {label:26s} {t:7.3f} s  {arm_time / t:7.0f}x real time  "
            f"{t / base:5.1f}x the compiled plant's time"
        )
    ok = arm_time / rows[1][1] >= 200
    print(f"   target MuJoCo (default) >= 200x real time: {'met' if ok else 'NOT met'}")


def _to_mm(err, tol=1e-3):
    hit = np.flatnonzero(np.maximum(err[0], err[1]) <= tol)
    return int(hit[0]) + 1 if hit.size else None


def repetitive(cycle):
    plants = {
        "compiled": ScaraPlantParams(),
        "mujoco": ScaraPlantParams(engine="mujoco"),
        "mujoco+payload": ScaraPlantParams(engine="mujoco", payload=PAYLOAD),
    }
    print("\n2. repetitive control, default mismatch and friction (payload 0.2 kg where named)")
    print(
        f"   {'plant':15s} {'law':5s} {'cycles':>6s} {'pick mm':>8s} {'place mm':>8s} "
        f"{'to 1 mm':>7s} {'recover':>7s} {'pred':>4s} {'pred no fric':>12s}"
    )
    results = {}
    for name, params in plants.items():
        for law, n in (("model", 15), ("seed", 40)):
            t0 = time.perf_counter()
            r = run_repetitive(cycle, law=law, plant_params=params, cycles=n, open_loop_cycles=8)
            wall = time.perf_counter() - t0
            results[name, law] = r
            wo = r.predicted_without_friction
            print(
                f"   {name:15s} {law:5s} {n:6d} {1e3 * r.pick_error[-1]:8.3f} "
                f"{1e3 * r.place_error[-1]:8.3f} {_to_mm((r.pick_error, r.place_error))!s:>7s} "
                f"{r.cycles_to_recover!s:>7s} {r.predicted.cycles_to_recover!s:>4s} "
                f"{(wo.cycles_to_recover if wo else '-')!s:>12s}   ({wall:.1f} s)"
            )
    for key in (("mujoco+payload", "model"), ("mujoco", "model")):
        r = results[key]
        print(
            f"   per-cycle max(pick, place) mm, {key[0]} {key[1]}: "
            + " ".join(f"{1e3 * e:.2f}" for e in np.maximum(r.pick_error, r.place_error))
        )
    return results


def ilc():
    arm = deluca3r()
    print("\n3. ILC on the 3R arm, ±10 % link mass and inertia, 15 trials: trials to 1/100")
    print(f"   {'plant':9s} {'path':9s} " + " ".join(f"{m:>16s}" for m in METHODS))
    results = {}
    for engine in ("compiled", "mujoco"):
        params = ILCPlantParams(engine=engine, **ILC_MISMATCH)
        for example in ("straight", "parabola", "circle"):
            plant = make_ilc_plant(arm, example_path(example), params=params)
            cells = []
            for method in METHODS:
                res = run_ilc(plant, method, 15)
                results[engine, example, method] = res
                n = res.trials_to(0.01)
                cells.append(f"{(n if n else '-')!s:>5s} {res.final_over_initial:10.1e}")
            print(f"   {engine:9s} {example:9s} " + " ".join(f"{c:>16s}" for c in cells))
    print("   (each cell: trials to 1/100, last/first RMS)")
    return results


def hybrid(cycle) -> None:
    from repetita.floquet import floquet
    from repetita.hybrid import finite_difference_monodromy, hybrid_feedforward, hybrid_floquet
    from repetita.plants.mujoco_rc import MujocoScaraPlant

    t0 = time.perf_counter()
    res = hybrid_floquet(cycle, PAYLOAD)
    t_model = time.perf_counter() - t0
    ff = hybrid_feedforward(cycle, PAYLOAD, 0.002)
    plant = MujocoScaraPlant(
        cycle, ScaraPlantParams.nominal(engine="mujoco", integrator="RK4", payload=PAYLOAD)
    )

    def period_map(x):
        plant.reset(x)
        return plant.simulate(ff)[-1]

    q0, qd0, _ = cycle.joint_at(np.array([0.0]))
    t0 = time.perf_counter()
    _, J = finite_difference_monodromy(period_map, np.concatenate([q0[0], qd0[0]]))
    t_fd = time.perf_counter() - t0
    rho_fd = float(np.abs(np.linalg.eigvals(J)).max())
    print("\n4. Floquet across the payload switches (0.2 kg, friction off)")
    print(f"   hybrid Floquet rho      {res.spectral_radius:.10f}  ({t_model:.2f} s)")
    print(f"   MuJoCo FD monodromy rho {rho_fd:.10f}  ({t_fd:.2f} s)")
    print(f"   relative difference     {abs(res.spectral_radius - rho_fd) / rho_fd:.1e}")
    print(f"   without payload rho     {floquet(cycle).spectral_radius:.10f}")


def plots(outdir: Path, rc, il) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, law in zip(axes, ("model", "seed")):
        for name in ("compiled", "mujoco", "mujoco+payload"):
            r = rc[name, law]
            k = np.arange(1, len(r.pick_error) + 1)
            (line,) = ax.semilogy(k, 1e3 * r.pick_error, label=f"{name} pick")
            ax.semilogy(k, 1e3 * r.place_error, "--", color=line.get_color(), label="place")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set(title=f"{law} law", xlabel="cycle", ylabel="error, mm")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(outdir / "rc.png", dpi=120)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), sharey=True)
    for i, engine in enumerate(("compiled", "mujoco")):
        for j, example in enumerate(("straight", "parabola", "circle")):
            ax = axes[i, j]
            for method in METHODS:
                r = il[engine, example, method]
                ax.semilogy(np.arange(1, 16), r.rms_error / r.rms_error[0], label=method)
            ax.axhline(0.01, color="k", lw=0.8)
            ax.set(title=f"{engine}: {example}", xlabel="trial", ylabel="RMS / trial 1")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(outdir / "ilc.png", dpi=120)
    print(f"\nwrote {outdir / 'rc.png'} and {outdir / 'ilc.png'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outdir", type=Path, default=None, help="write rc.png and ilc.png here")
    args = ap.parse_args()
    cycle = seed_cycle()
    speed(cycle)
    rc = repetitive(cycle)
    il = ilc()
    hybrid(cycle)
    if args.outdir is not None:
        plots(args.outdir, rc, il)


if __name__ == "__main__":
    main()
