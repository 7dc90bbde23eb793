"""Arms nobody tuned for: the recipe of docs/models.md on arms of example-robot-data.

Run: ``python benchmarks/bench_arms.py [--arms ur5,xarm7,...]`` (needs the
``urdf`` and ``robots`` extras, and ``mujoco`` for the reference monodromy;
about 10 min on a loaded 2-core machine for the default list).

For each arm, the steps a new user takes, each through the real command in a
subprocess (exit status 0 and no traceback, or the row says which step
failed):

1. a base overlay: the tip, realistic damping (light wrists of 0.5, 0.1 and
   0.02 Nms/rad on the last three joints, 2 Nms/rad on the others, or the
   file's own where it has some) and, on the arms of :data:`MOTORS`, a motor
   with back-EMF on every joint;
2. ``repetita model BASE --suggest-springs ARM.toml --rest Q``: the springs
   that hold the rest posture ``Q`` (the middle of each joint's limits, or 0)
   against gravity; ``repetita model ARM.toml``: the conformance check, timed;
3. a task with the rest posture as pick and a Cartesian place point (the tip
   with every joint 0.3 rad from rest, through inverse kinematics),
   ``repetita optimize``: ρ of the designed cycle;
4. ``repetita floquet``: ρ at the default grid, against the finite-difference
   monodromy of MuJoCo's one-period flow (the plain baseline, in-process; its
   time against the analysis' is the ratio column);
5. ``repetita robustness`` with the first joint's stiffness uncertain by 10 %
   (``--random 4`` audit systems besides the vertices, ``--random`` here):
   the certified ``eps_x`` and whether the audit finds it sound.

Prints the table (Markdown, as docs/models.md quotes it) and one JSON line.
``tests/cli/test_arms_recipe.py`` runs the same steps on one small arm.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: The default arms of the table.
ARMS = ("ur3", "ur5", "ur10", "panda", "kinova", "xarm7", "z1", "so101")

#: Motors with back-EMF (kt Nm/A, gear, R Ω, rotor kg m²), of the size such arms
#: carry, not their data sheets: the arms whose table rows have voltage input.
MOTORS = {
    "ur10": (0.125, 101.0, 0.35, 4e-5),
    "xarm7": (0.08, 101.0, 0.5, 3e-6),
}

#: The tip of the trees, whose other branches lock_off_path locks.
TIPS = {"panda": "panda_hand_tcp"}

LIGHT_WRIST = (0.5, 0.1, 0.02)  # Nms/rad on the last three joints


def _run(*args, cwd):
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "repetita", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"},
        timeout=1800,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0 or "Traceback" in proc.stderr:
        line = (proc.stderr.strip().splitlines() or ["(no message)"])[-1]
        raise RuntimeError(f"repetita {args[0]} exit {proc.returncode}: {line}")
    return proc.stdout, wall


def base_overlay(name: str, folder: Path) -> tuple[Path, np.ndarray]:
    """The overlay of step 1, and the rest posture of step 2."""
    from repetita.models.loader import load_params
    from repetita.models.robot_data import example_robot
    from repetita.models.robot_files import chain_from_file

    params = chain_from_file(example_robot(name), tip=TIPS.get(name), lock_off_path=0.0)
    n = params.n
    lines = [f'urdf = "example-robot-data:{name}"', f'tip = "{params.tip}"', f'name = "{name}"']
    if params.locked:
        lines.append("lock_off_path = 0.0")
    for j, joint in enumerate(params.joints):
        lines.append(f"[joints.{joint.name}]")
        wrist = j - (n - 3)
        damping = LIGHT_WRIST[wrist] if wrist >= 0 else max(joint.damping, 2.0)
        if name in MOTORS:
            kt, gear, res, rotor = MOTORS[name]
            if wrist >= 0:
                # The wrist's motor: light viscous damping in place of its back-EMF.
                lines.append(
                    f"motor = {{ kt = {kt}, gear = {gear}, resistance = {res}, "
                    f"damping = {damping} }}"
                )
            else:
                lines.append(
                    f"motor = {{ kt = {kt}, gear = {gear}, resistance = {res}, "
                    f"rotor_inertia = {rotor} }}"
                )
        else:
            lines.append(f"damping = {damping}")
    path = folder / f"{name}-base.toml"
    path.write_text("\n".join(lines) + "\n")
    lo = np.array([j.lower for j in params.joints])
    hi = np.array([j.upper for j in params.joints])
    with np.errstate(invalid="ignore"):
        rest = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
    load_params(path)  # the overlay reads
    return path, rest


def task_file(name: str, arm_toml: Path, rest: np.ndarray, motors: bool) -> Path:
    """The task of step 3: pick at rest, place at a tip point through inverse kinematics.

    The place point is where the tip is with every joint 0.3 rad (0.03 m) from
    rest, so that every arm reaches it, a planar one too.
    """
    from repetita.models import load_arm

    arm = load_arm(arm_toml)
    step = np.array([0.03 if j.kind == "prismatic" else 0.3 for j in arm.params.joints])
    place = arm.end_effector(rest + step)
    bound = 48.0 if motors else 500.0
    text = "\n".join(
        [
            f'model = "{arm_toml.name}"',
            f"input_bound = {bound}",
            "[[waypoints]]",
            'name = "pick"',
            f"q = [{', '.join(f'{v:.6f}' for v in rest)}]",
            "dwell = 0.3",
            "move = 1.0",
            "[[waypoints]]",
            'name = "place"',
            f"xyz = [{', '.join(repr(float(v)) for v in place)}]",
            "dwell = 0.3",
            "move = 1.0",
            "[design]",
            "coefficients = 2",
            "stop_spectral_radius = 0.5",
            "max_iter = 100",
        ]
    )
    path = arm_toml.parent / f"{name}-task.toml"
    path.write_text(text + "\n")
    return path


def mujoco_rho(cycle_csv: Path, arm_toml: Path) -> tuple[float, float]:
    """ρ of MuJoCo's one-period flow by central differences, and its time, s."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "invariants"))
    from mujoco_models import mujoco_model
    from test_floquet_spatial import mujoco_monodromy

    from repetita.formats import read_cycle_csv
    from repetita.models import load_arm

    arm = load_arm(arm_toml)
    cycle = read_cycle_csv(cycle_csv, arm)
    params = arm.params
    locked = tuple(name for name, _ in params.locked)
    model = mujoco_model(params.source, "urdf", params, locked=locked, passive=True)
    t0 = time.perf_counter()
    mono = mujoco_monodromy(cycle, model=model, gain=arm.G)
    return float(np.max(np.abs(np.linalg.eigvals(mono)))), time.perf_counter() - t0


def arm_row(name: str, folder: Path, with_mujoco: bool = True, random: int = 4) -> dict:
    """The figures of one arm (the steps of the module docstring)."""
    row: dict = {"arm": name}
    try:
        base, rest = base_overlay(name, folder)
        arm_toml = folder / f"{name}.toml"
        rest_arg = ",".join(f"{v:.6f}" for v in rest)
        _run(
            "model",
            base,
            "--no-check",
            "--suggest-springs",
            arm_toml,
            "--rest",
            rest_arg,
            cwd=folder,
        )
        out, wall = _run("model", arm_toml, "--json", cwd=folder)
        info = json.loads(out)
        row.update(n=info["n"], input=info["input_kind"], model_s=wall)
        row["check"] = info["check"]["success"]
        task = task_file(name, arm_toml, rest, name in MOTORS)
        design = folder / f"{name}-design"
        _, wall = _run("optimize", task, "--outdir", design, cwd=folder)
        summary = json.loads((design / "cycle.json").read_text())
        row["optimize_s"] = wall
        row["design_rho"] = summary.get("spectral_radius")
        out, wall = _run("floquet", design / "cycle.csv", "--model", arm_toml, "--json", cwd=folder)
        fl = json.loads(out)
        row.update(
            rho=fl["spectral_radius"], floquet_s=wall, rho_error=fl.get("rho_error_estimate")
        )
        if with_mujoco:
            rho_mj, mj_s = mujoco_rho(design / "cycle.csv", arm_toml)
            row.update(rho_mujoco=rho_mj, rel_mujoco=abs(row["rho"] - rho_mj) / rho_mj)
            row["mujoco_s"] = mj_s
        from repetita.models import load_params

        stiff = load_params(arm_toml).joints[0].stiffness
        out, wall = _run(
            "robustness",
            design / "cycle.csv",
            "--model",
            arm_toml,
            "--stiffness",
            f"1={0.1 * stiff:.6g}",
            "--random",
            random,
            "--json",
            cwd=folder,
        )
        rob = json.loads(out)
        row.update(eps_x=rob["eps_x"], sound=rob["sound"], robustness_s=wall)
        row["ok"] = True
    except Exception as exc:  # the row says which step failed, and the table goes on
        row.update(ok=False, error=str(exc))
    return row


def _fmt(v, spec):
    return "–" if v is None else format(v, spec)


def table(rows) -> str:
    head = (
        "| arm | joints | input | model check | optimize ρ (time) | floquet ρ | vs MuJoCo "
        "| robustness ε_x (sound) |\n|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in rows:
        if not r.get("ok"):
            lines.append(f"| {r['arm']} | {r.get('n', '–')} | failed: {r.get('error')} |||||| ")
            continue
        lines.append(
            f"| {r['arm']} | {r['n']} | {r['input']} | {r['model_s']:.1f} s "
            f"{'passed' if r['check'] else 'FAILED'} | {_fmt(r['design_rho'], '.4g')} "
            f"({r['optimize_s']:.0f} s) | {r['rho']:.6g} | "
            f"{_fmt(r.get('rel_mujoco'), '.1e')} | {r['eps_x']:.3g} "
            f"({'yes' if r['sound'] else 'NO'}) |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", default=",".join(ARMS), help="comma-separated short names")
    ap.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo reference")
    ap.add_argument(
        "--random", type=int, default=4, help="random systems of the robustness audit (default 4)"
    )
    ap.add_argument("--keep", default=None, help="keep the overlays and designs in this folder")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.keep or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        for name in args.arms.split(","):
            rows.append(arm_row(name, folder, not args.no_mujoco, args.random))
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(table(rows))
    print(subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    print(json.dumps(rows))
    return 0 if all(r.get("ok") for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
