"""Cartesian ILC on arms the project was not tuned for, with the gains from the arm (issue 19).

Run: ``python benchmarks/bench_ilc_arms.py`` (about 5 min per arm on 2 cores; needs
``pip install "repetita[urdf,robots]"``). For the UR10, the Unitree Z1 and the
xArm7 of example-robot-data it writes an overlay by the recipe of docs/models.md:
the start posture of ``circle3d`` (inverse kinematics nearest the middle of the joint
limits), a spring on every joint, ``k_i = max(5, 2 |∂²V_g/∂q_i²|)`` N m/rad, whose rest
angle makes that posture an equilibrium against gravity, and light damping, 1 N m s/rad
on the arm's joints and 0.1 N m s/rad on its last three (the wrist). Then it runs

    repetita learn ilc --model ARM.toml --example circle3d --method norm-optimal
        --gains G --avoidance on --trials 15 --json

for ``G`` = ``arm`` (the gains of ``plants.cartesian.arm_gains``) and ``published``
(200 N/m, 40 N s/m, 3 N m s/rad on every joint), and prints, per arm and rule, the exit
status, the RMS error of trial 1, the trial that first reaches 1/100 of it and the
ratio at trial 15, with the wall time and the load average.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: Arm: (file under example-robot-data's robots folder, tip, locked joints).
ARMS = {
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0", {}),
    "z1": ("z1_description/urdf/z1.urdf", "link06", {"jointGripper": 0.0}),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link7", {}),
}
WRIST = 3  # joints at the end of the chain with the light damping


def overlay(name: str, folder: Path) -> Path:
    """Write the overlay of ``name`` by the recipe of the module docstring; its path."""
    from repetita.models.ik import inverse_kinematics
    from repetita.models.loader import load_arm
    from repetita.models.robot_data import example_robot_dir
    from repetita.paths import circle3d_path

    rel, tip, locks = ARMS[name]
    head = [f'urdf = "{example_robot_dir() / rel}"', f'tip = "{tip}"', f'name = "{name}"']
    for joint, value in locks.items():
        head += [f"[joints.{joint}]", f"lock = {value}"]
    bare = folder / f"{name}_bare.toml"
    bare.write_text("\n".join(head) + "\n")
    arm = load_arm(str(bare))
    n = arm.n
    # The posture the springs are made to hold; at an equilibrium, the command's start
    # (paths.rest_configuration: least potential with the tip held) stays there.
    q = inverse_kinematics(arm, circle3d_path().position([0.0])[0])
    x = np.concatenate([q, np.zeros(n)])
    grad = -np.asarray(arm.dynamics(x, np.zeros(arm.G.shape[1])))[n:]  # ∂V/∂q at rest
    k = np.maximum(5.0, 2 * np.abs(np.diag(-arm.jacobian(x)[n:, :n])))
    rest = q + grad / k
    damping = [1.0] * (n - WRIST) + [0.1] * WRIST
    lines = list(head)
    for i, joint in enumerate(arm.params.joint_names):
        lines += [f"[joints.{joint}]", f"stiffness = {k[i]:.6g}", f"rest = {rest[i]:.9g}"]
        lines += [f"damping = {damping[i]}"]
    out = folder / f"{name}.toml"
    out.write_text("\n".join(lines) + "\n")
    return out


def run(model: Path, gains: str, trials: int = 15) -> dict:
    """One ``learn ilc`` command: exit status, wall time and the RMS errors."""
    cmd = ["repetita", "learn", "ilc", "--model", str(model), "--example", "circle3d"]
    cmd += ["--method", "norm-optimal", "--gains", gains, "--avoidance", "on"]
    cmd += ["--trials", str(trials), "--json"]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    out = {"status": res.returncode, "wall_s": time.perf_counter() - t0, "rms": []}
    out["traceback"] = "Traceback" in res.stderr
    try:
        out["rms"] = json.loads(res.stdout)["rms_error_m"]
    except (ValueError, KeyError):
        out["error"] = res.stderr.strip().splitlines()[-1:] or [""]
    return out


def main(names) -> None:
    folder = Path(tempfile.mkdtemp(prefix="bench_ilc_arms_"))
    cols = (
        "arm",
        "gains",
        "exit",
        "trial 1 RMS (mm)",
        "trials to 1/100",
        "trial 15 / 1",
        "wall (s)",
    )
    print("| " + " | ".join(cols) + " |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        model = overlay(name, folder)
        for gains in ("arm", "published"):
            r = run(model, gains)
            rms = np.asarray(r["rms"])
            if rms.size:
                ratio = rms / rms[0]
                hit = np.flatnonzero(ratio <= 0.01)
                to = str(hit[0] + 1) if hit.size else "—"
                cells = f"{1e3 * rms[0]:.3g} | {to} | {ratio[-1]:.2g}"
            else:
                cells = f"{r.get('error')} | — | —"
            tb = " (traceback)" if r["traceback"] else ""
            print(f"| {name} | {gains} | {r['status']}{tb} | {cells} | {r['wall_s']:.0f} |")
    print(f"\nload average (1 min): {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main(sys.argv[1:] or list(ARMS))
