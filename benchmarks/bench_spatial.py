"""Spatial chains: the Panda's ∂f/∂x, its Floquet analysis and its model build.

Run: ``python benchmarks/bench_spatial.py`` (needs the ``robots`` and ``urdf``
extras: example-robot-data and Pinocchio).

* ∂f/∂x per point: ``Arm.jacobian`` on a batch of 882 states of the Panda
  (the compiled chain Jacobian of ``repetita.models.compiled``) against
  Pinocchio's ``computeABADerivatives`` at the same states, one call per
  point, and against the same CasADi function interpreted (``REPETITA_COMPILE=0``
  behaviour, the plain baseline);
* the Floquet analysis of the Panda cycle of ``tests/invariants/test_floquet_spatial.py``
  at the default grid, in-process after a warm-up;
* the model build (overlay → Pinocchio → chain → ``Arm`` → compiled ∂f/∂x),
  in a fresh process with an empty cache folder and then with the cache filled.

Targets: ∂f/∂x at 882 points ≤ 30 ms and within 3x of Pinocchio per point;
the analysis ≤ 30 ms; the build ≤ 5 s first, ≤ 0.5 s cached. Prints a table
and one JSON line.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from repetita.cycles import rest_to_rest
from repetita.floquet import floquet
from repetita.models import Arm, load_params
from repetita.models.robot_data import bundled_robot

HOME = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785])
AWAY = HOME + np.array([0.6, 0.3, 0.2, 0.3, -0.3, -0.3, 0.4])

_BUILD = """
import time, numpy as np
t0 = time.perf_counter()
from repetita.models import Arm, load_params
from repetita.models.robot_data import bundled_robot
t1 = time.perf_counter()
arm = Arm(load_params(bundled_robot("panda.toml")))
arm.jacobian(np.zeros((2, 14)))
print(time.perf_counter() - t1, t1 - t0)
"""


def best_time(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def pinocchio_derivatives(params, x):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(params.source)
    ids = [model.getJointId(f"panda_finger_joint{i}") for i in (1, 2)]
    model = pin.buildReducedModel(model, ids, pin.neutral(model))
    data = model.createData()
    n = model.nv
    q, v = x[:, :n].copy(), x[:, n:].copy()
    tau = np.zeros(n)

    def run():
        for k in range(len(x)):
            pin.computeABADerivatives(model, data, q[k], v[k], tau)

    return run


def build_times():
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as cache:
        env["REPETITA_CACHE"] = cache
        out = []
        for _ in range(2):
            proc = subprocess.run(
                [sys.executable, "-c", _BUILD], env=env, capture_output=True, text=True, check=True
            )
            out.append(float(proc.stdout.split()[0]))
    return out


def main():
    params = load_params(bundled_robot("panda.toml"))
    arm = Arm(params)
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.uniform(-1.5, 1.5, (882, 7)), rng.normal(0, 1, (882, 7))])
    arm.jacobian(x)  # warm-up: compiles or loads the library, builds the map
    t_rep, _ = best_time(lambda: arm.jacobian(x), repeat=30)
    t_pin, _ = best_time(pinocchio_derivatives(params, x), repeat=10)
    t_vm, _ = best_time(lambda: arm._call(arm.cs_A, x), repeat=5)

    cycle = rest_to_rest(arm, [HOME, AWAY], dwell=0.2, move=0.8)
    floquet(cycle)  # warm-up
    t_floq, res = best_time(lambda: floquet(cycle), repeat=20)
    first, cached = build_times()

    per = 1e6 / len(x)
    print(f"{'quantity':<52}{'time':>12}")
    print(f"{'repetita ∂f/∂x, 882 points (compiled, batched)':<52}{1e3 * t_rep:>9.2f} ms")
    print(f"{'  per point':<52}{per * t_rep:>9.2f} µs")
    print(f"{'Pinocchio computeABADerivatives, per point':<52}{per * t_pin:>9.2f} µs")
    print(f"{'CasADi interpreted ∂f/∂x, per point (baseline)':<52}{per * t_vm:>9.2f} µs")
    print(f"{'Floquet analysis of the Panda cycle (default grid)':<52}{1e3 * t_floq:>9.2f} ms")
    print(f"{'model build, empty cache (fresh process)':<52}{first:>9.2f} s")
    print(f"{'model build, from the cache (fresh process)':<52}{cached:>9.2f} s")
    print(
        f"ratio to Pinocchio {t_rep / t_pin:.2f}x, speed-up over interpreted {t_vm / t_rep:.1f}x"
        "   (targets: ≤ 30 ms, ≤ 3x Pinocchio, analysis ≤ 30 ms, build ≤ 5 s / ≤ 0.5 s)"
    )
    print(
        json.dumps(
            {
                "benchmark": "spatial_panda",
                "jacobian_882_s": t_rep,
                "pinocchio_882_s": t_pin,
                "interpreted_882_s": t_vm,
                "ratio_to_pinocchio": t_rep / t_pin,
                "floquet_s": t_floq,
                "spectral_radius": res.spectral_radius,
                "build_first_s": first,
                "build_cached_s": cached,
            }
        )
    )


if __name__ == "__main__":
    main()
