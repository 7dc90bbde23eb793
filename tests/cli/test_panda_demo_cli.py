"""``repetita demo panda`` through the real command."""

import json

import pytest

from repetita.models.robot_data import example_robot_dir
from tests.cli.helpers import assert_bad_input, run_cli


@pytest.mark.skipif(example_robot_dir() is None, reason="example-robot-data is not installed")
def test_demo_panda_learns_and_certifies(tmp_path):
    out = tmp_path / "panda"
    # Eight learning cycles keep the test short; the demo's default is 15. (The model law
    # reaches 1 mm at cycle 5 on this plant, and ends at 0.26 / 0.24 mm at cycle 8,
    # measured.)
    proc = run_cli("demo", "panda", "--outdir", out, "--cycles", "8")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    d = s["design"]
    # IPOPT's good-enough stop (ρ ≤ 0.2 of panda-task.toml) on a stable design that
    # improves on its quintic start (ρ 0.2567, docs/repetitive.md).
    assert d["success"] and s["spectral_radius"] == d["spectral_radius"]
    assert s["spectral_radius"] <= 0.2 * (1 + 1e-3) < d["quintic_spectral_radius"]
    # panda-task.toml designs within 0.9 of the URDF's limits, the room that learning's
    # transients and the perturbed recovery need: without it (limit_fraction 1) the
    # second learning cycle crossed joint 1's speed limit, 2.177 against 2.175 rad/s.
    _assert_within_the_urdf_limits(out / "design" / "cycle.csv", fraction=0.9)
    for method in ("paper", "lyapunov"):
        r = s["robustness"][method]
        # A certificate was found, and its audit found no unstable system below it.
        assert r["eps_x"] > 0 and r["sound"] is True
    rc = s["learning"]
    # The nominal input misses by centimetres on this plant (unit test of the
    # chain plant); within 1 mm at pick and place in the 8 cycles run.
    assert rc["first_cycle_within_1mm"] is not None and rc["first_cycle_within_1mm"] <= 8
    assert max(rc["pick_error_m_last"], rc["place_error_m_last"]) < 1e-3
    assert rc["open_loop_cycles_to_recover"] is not None
    history = json.loads((out / "learning" / "history.json").read_text())
    # Every simulated cycle was checked against the URDF's limits, and none crossed them.
    assert history["joint_limit_crossing"] is None
    assert history["open_loop"]["joint_limit_crossing"] is None
    assert history["window"]["converged"] is True
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["status"] == 0
    listed = {f["path"] for f in manifest["files"]}
    assert {
        "summary.json",
        "design/cycle.csv",
        "learning/learned_input.csv",
        "robustness/paper.json",
    } <= listed
    assert (out / "report.html").is_file()


def _assert_within_the_urdf_limits(cycle_csv, fraction: float = 1.0):
    """Joint angles and speeds of the written cycle against ``fraction`` of the Panda
    URDF's <limit>s (speeds scaled, ranges narrowed about their middle)."""
    import xml.etree.ElementTree as ET

    import numpy as np

    from repetita.models.robot_data import example_robot

    lines = [ln for ln in cycle_csv.read_text().splitlines() if not ln.startswith("#")]
    columns = lines[0].split(",")
    table = np.loadtxt(lines[1:], delimiter=",")
    data = {name: table[:, i] for i, name in enumerate(columns)}
    root = ET.parse(example_robot("panda")).getroot()
    limits = {j.get("name"): j.find("limit") for j in root.iter("joint")}
    for k in range(7):
        el = limits[f"panda_joint{k + 1}"]
        q, qd = data[f"q{k + 1}"], data[f"qd{k + 1}"]
        lo, hi = float(el.get("lower")), float(el.get("upper"))
        cut = 0.5 * (1 - fraction) * (hi - lo)
        # The CSV's 17 significant digits: the limit to rounding.
        assert lo + cut - 1e-9 <= q.min() and q.max() <= hi - cut + 1e-9
        assert np.abs(qd).max() <= fraction * float(el.get("velocity")) * (1 + 1e-9)


def test_demo_panda_without_example_robot_data_says_how_to_install(tmp_path, monkeypatch, capsys):
    import repetita.models.robot_data as robot_data
    from repetita.cli import main

    monkeypatch.setattr(robot_data, "example_robot_dir", lambda: None)
    out = tmp_path / "panda"
    assert main(["demo", "panda", "--outdir", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'pip install "repetita[urdf,robots]"' in err
    assert not out.exists()


def test_demo_cycles_is_for_the_panda_only(tmp_path):
    proc = run_cli("demo", "scara", "--outdir", tmp_path / "x", "--cycles", "3")
    assert_bad_input(proc, "--cycles applies to demo panda")


def test_demo_payload_without_mujoco_says_how_to_install_before_any_work(
    tmp_path, monkeypatch, capsys
):
    import importlib.util

    from repetita.cli import main

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "mujoco" else real(name, *a)
    )
    out = tmp_path / "payload"
    assert main(["demo", "payload", "--outdir", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'pip install "repetita[mujoco]"' in err
    # Refused before the design stage: nothing was written.
    assert not out.exists()
