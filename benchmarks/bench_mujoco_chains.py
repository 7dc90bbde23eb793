"""The MuJoCo engine on spatial chains: speed on the Panda, and the learning targets.

1. ``speed``: the Panda plant of ``panda-plant.toml`` with ``engine = "mujoco"`` at
   1 kHz control (``dt = 0.001``, its physics step from the arm's fastest mode), 10
   cycles of the task's 2.4 s rest-to-rest cycle, best of 3; side by side in the same
   run with two baselines: the bare engine (one :func:`mujoco.rollout.rollout` of the
   same MJCF with the same inputs, nothing of repetita around it) and the compiled
   model engine of the same plant file. Reports arm time over wall time (target:
   MuJoCo plant ≥ 100× real time) and the plant's overhead over the bare engine.
2. ``rc``: ``run_repetitive`` with the model law on MuJoCo for the Panda, the UR5 and
   the SO-ARM101 (``examples/arms``), each plant file's mismatch with Coulomb friction
   and encoder quantisation, 15 cycles on the quintic rest-to-rest cycle of its task:
   the cycle from which pick and place stay within 1 mm.
3. ``ilc``: every ILC law on MuJoCo for the Panda and the UR5, ±10 % link-mass and
   inertia mismatch (alternating by joint), the 3-D circle, 15 trials: the last
   trial's RMS error over the first.

Run: ``python benchmarks/bench_mujoco_chains.py [speed] [rc] [ilc]`` (default: speed).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from repetita.config import load_toml
from repetita.design.task import load_task
from repetita.models.robot_data import bundled_robot
from repetita.plants.factory import make_scara_plant
from repetita.plants.rc_params import plant_params_from_mapping

ARMS = Path(__file__).resolve().parents[1] / "examples" / "arms"
RC_ARMS = {
    "panda": (bundled_robot("panda-task.toml"), bundled_robot("panda-plant.toml")),
    "ur5": (ARMS / "ur5-task.toml", ARMS / "ur5-plant.toml"),
    "so101": (ARMS / "so101-task.toml", ARMS / "so101-plant.toml"),
}


def _plant_params(path, **changes):
    params = plant_params_from_mapping(load_toml(path), str(path))
    return dataclasses.replace(params, **changes)


def _best(fn, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def speed(n_cycles: int = 10) -> None:
    import mujoco
    import mujoco.rollout

    task, plant_file = RC_ARMS["panda"]
    dt = 0.001
    cycle = load_task(task).quintic_cycle(dt)
    arm_time = n_cycles * cycle.period
    mj = make_scara_plant(cycle, _plant_params(plant_file, engine="mujoco", dt=dt))
    ff = mj.initial_feedforward()
    mj.run(ff)  # warm-up

    def plant_cycles():
        for k in range(n_cycles):
            mj.run(ff, k)

    t_plant = _best(plant_cycles)
    # The bare engine: the same model and inputs, one rollout per cycle, nothing else.
    model = mujoco.MjModel.from_xml_string(mj.mjcf)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    data = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    ctrl = np.repeat(np.clip(ff, -87.0, 87.0), mj.substeps, axis=0)[None]

    def bare_cycles():
        for _ in range(n_cycles):
            mujoco.rollout.rollout(model, data, state[None], ctrl)

    t_bare = _best(bare_cycles)
    compiled = make_scara_plant(cycle, _plant_params(plant_file, dt=dt))
    compiled.run(ff)

    def compiled_cycles():
        for k in range(n_cycles):
            compiled.run(ff, k)

    t_compiled = _best(compiled_cycles)
    print(f"Panda, {n_cycles} cycles of {cycle.period:g} s at 1 kHz ({arm_time:g} s of arm time)")
    print(f"  MuJoCo plant: {mj.substeps} physics steps per sample (from the fastest mode)")
    for label, t in (
        ("MuJoCo plant", t_plant),
        ("bare MuJoCo rollout (baseline)", t_bare),
        ("compiled model engine (baseline)", t_compiled),
    ):
        print(f"  {label:34s} {t:7.3f} s wall, {arm_time / t:7.0f}x real time")
    print(f"  plant / bare engine: {t_plant / t_bare:.2f}", end="; ")
    print(f"plant / compiled: {t_plant / t_compiled:.2f}")


def rc() -> None:
    from repetita.rc.run import run_repetitive

    for name, (task, plant_file) in RC_ARMS.items():
        params = _plant_params(plant_file, engine="mujoco")
        cycle = load_task(task).quintic_cycle(params.dt)
        res = run_repetitive(cycle, law="model", plant_params=params, cycles=15)
        err = np.maximum(res.pick_error, res.place_error) * 1e3
        within = [k for k in range(len(err)) if np.all(err[k:] <= 1.0)]
        first = within[0] + 1 if within else None
        print(
            f"{name:6s} model law, MuJoCo: worst of pick/place per cycle (mm) "
            f"{np.array2string(err, precision=2)}; within 1 mm from cycle {first}"
        )


def ilc() -> None:
    from repetita.ilc.run import METHODS, run_ilc
    from repetita.models.loader import load_arm
    from repetita.paths import circle3d_path
    from repetita.plants.cartesian import default_gains
    from repetita.plants.factory import make_ilc_plant
    from repetita.plants.ilc_params import ILCPlantParams

    for name, model in (("panda", bundled_robot("panda.toml")), ("ur5", ARMS / "ur5.toml")):
        arm = load_arm(str(model))
        scale = np.where(np.arange(arm.n) % 2 == 0, 1.1, 0.9)
        params = ILCPlantParams(
            engine="mujoco", mass_scale=tuple(scale), inertia_scale=tuple(2.0 - scale)
        )
        for method in METHODS:
            plant = make_ilc_plant(arm, circle3d_path(), default_gains(arm), params=params)
            res = run_ilc(plant, method, 15)
            ratio = res.summary()["final_over_initial"]
            # A joint-limit crossing stops the run (run_ilc's default): say where.
            k = len(res.rms_error)
            stop = "" if res.history.crossing is None else f" ({res.message})"
            head = f"{name:6s} {method:16s} last/first RMS error after {k} trials"
            print(f"{head}: {ratio:.4f}{stop}")


if __name__ == "__main__":
    parts = sys.argv[1:] or ["speed"]
    for part in parts:
        {"speed": speed, "rc": rc, "ilc": ilc}[part]()
