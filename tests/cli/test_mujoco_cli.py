"""``repetita learn rc`` and ``learn ilc`` on the MuJoCo plants, as real commands."""

from __future__ import annotations

import json

import numpy as np

from tests.cli.helpers import assert_bad_input, run_cli, run_json


def test_rc_on_the_mujoco_plant(tmp_path):
    plant = tmp_path / "plant.toml"
    plant.write_text(
        'engine = "mujoco"\ncoulomb = [0.18, 0.05]\nmass_scale = [1.05, 0.95]\n'
        "[payload]\nmass = 0.2\n"
    )
    logs = tmp_path / "logs"
    proc = run_cli(
        "learn",
        "rc",
        "--plant",
        plant,
        "--cycles",
        "3",
        "--open-loop-cycles",
        "1",
        "--write-logs",
        logs,
        "--json",
    )
    # Three cycles are far from the 1 mm target over the window: a run that is not
    # converged (exit 4, `success: false`), its figures and logs written all the same.
    assert proc.returncode == 4, proc.stderr
    out = json.loads(proc.stdout)
    assert out["success"] is False and "not converged" in out["message"]
    assert len(out["pick_error_m"]) == 3
    # Written in the hardware log format: plant.toml and one CSV per cycle.
    assert (logs / "plant.toml").exists()
    assert sorted(p.name for p in logs.glob("trial_*.csv")) == [
        "trial_000.csv",
        "trial_001.csv",
        "trial_002.csv",
    ]


def test_ilc_on_the_mujoco_plant(tmp_path):
    plant = tmp_path / "plant.toml"
    plant.write_text('engine = "mujoco"\nmass_scale = [1.1, 0.9, 1.1]\n')
    out = run_json(
        "learn",
        "ilc",
        "--example",
        "straight",
        "--plant",
        plant,
        "--method",
        "norm-optimal",
        "--trials",
        "3",
        "--json",
    )
    assert out["rms_error_m"][-1] < 0.1 * out["rms_error_m"][0]


def test_bad_plant_settings_are_one_line(tmp_path):
    plant = tmp_path / "plant.toml"
    plant.write_text('engine = "bullet"\n')
    assert_bad_input(run_cli("learn", "ilc", "--example", "straight", "--plant", plant), "engine")
    assert_bad_input(run_cli("learn", "rc", "--plant", plant, "--cycles", "1"), "engine")
    plant.write_text("coulomb = [0.2, 0.1, 0.1]\n")
    assert_bad_input(run_cli("learn", "ilc", "--example", "straight", "--plant", plant), "mujoco")


def test_demo_payload_runs_end_to_end(tmp_path):
    import json

    out = tmp_path / "payload"
    proc = run_cli("demo", "payload", "--outdir", out)
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["payload"]["mass_kg"] == 0.5 and s["payload"]["mass_bounds_kg"] == [0.0, 1.0]
    # With no payload the hybrid map is the designed cycle's sampled map: its
    # ρ equals the design's continuous-time one to the O(dt²) of the 2 ms hold
    # (measured 2.4e-7 relative on the seed cycle); 1e-5 leaves margin.
    rho = s["hybrid"]["spectral_radius_at_mass_kg"]
    assert abs(rho["0"] - s["design"]["spectral_radius"]) < 1e-5 * rho["0"]
    assert set(rho) == {"0", "1"} and abs(s["hybrid"]["spectral_radius"] - rho["0"]) > 1e-3
    cert = s["robustness"]["optimized"]
    assert cert["sound"] is True and 0 < cert["eps_x"] < cert["audit"]["eps_unstable"]
    assert [p["name"] for p in cert["parameters"]][-1] == "payload_mass"
    lo, hi = s["certified_payload_mass_kg"]
    assert lo < 0.5 < hi
    # The model law within 1 mm at pick and place in ≤ 15 cycles on the MuJoCo plant with
    # the default mismatch, friction and the payload (one the law without the payload in
    # its model does not learn), judged on the window's max, and within the 5 V bound at
    # every sample. The design keeps to 0.8 of the bound (input_fraction), and the cycle
    # carries the whole bound for the learning: with the whole bound for the design the
    # law ended at 1.80 / 1.60 mm (measured).
    assert s["design"]["input_bound"] == [5.0, 5.0]
    assert s["design"]["design_input_bound"] == [4.0, 4.0]
    assert max(s["design"]["max_abs_input"]) <= 4.0 * (1 + 1e-9)
    rc = s["learning"]["model"]
    assert rc["input_bound"] == [5.0, 5.0] and max(rc["max_abs_input_learning"]) <= 5.0 + 1e-9
    assert rc["success"] is True and rc["window_max_error_m"] <= 1e-3
    assert rc["first_cycle_within_1mm"] is not None and rc["first_cycle_within_1mm"] <= 15
    assert max(rc["pick_error_m_last"], rc["place_error_m_last"]) < 1e-3
    assert rc["open_loop_cycles_to_recover"] is not None
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["status"] == 0
    listed = {f["path"] for f in manifest["files"]}
    for name in ("report.html", "hybrid/floquet.json", "robustness/optimized.json"):
        assert name in listed
    assert (out / "learning" / "rc-model" / "learned_input.csv").stat().st_size > 500


def test_rc_model_law_is_told_the_plant_payload(tmp_path):
    # 0.5 kg in the plant file: before the model law was told it, the same
    # command diverged at cycle 6 (exit 4, measured); now it converges and the
    # recovery is predicted on the hybrid cycle with the payload.
    plant = tmp_path / "plant.toml"
    plant.write_text('engine = "mujoco"\n[payload]\nmass = 0.5\n')
    out = run_json("learn", "rc", "--law", "model", "--plant", plant, "--cycles", "15", "--json")
    assert out["success"] and out["stopped_at"] is None
    assert max(out["pick_error_m"][-1], out["place_error_m"][-1]) < 1e-3
    ol = out["open_loop"]
    assert ol["prediction_model"] == "identified with friction and payload"
    # Against the MuJoCo open-loop run, an independent simulation: the
    # predicted recovery is right to a cycle (measured 6 and 6), and the
    # predicted decay per cycle late in the run, where the linearisation
    # holds, within 10 % of the measured one (measured 0.48 against 0.50: the
    # identified model's own error).
    assert abs(ol["predicted_cycles_to_recover"] - ol["cycles_to_recover"]) <= 1
    measured = np.array(ol["deviation_m"])
    predicted = np.array(ol["predicted_deviation_m"])
    rate = measured[6] / measured[5]
    rate_pred = predicted[6] / predicted[5]
    np.testing.assert_allclose(rate_pred, rate, rtol=0.10)


def test_a_run_that_ends_worse_than_it_started_is_no_success_whatever_the_target(tmp_path):
    """A 1000 kg payload on the SCARA's MuJoCo plant: the model law, which does not know
    it, takes the pick/place error from 752 mm at cycle 1 to a median of 1.21 m over
    cycles 4–6 (measured). Against a target of 10 m the window is within it; the run is
    still no success (exit 4), because it ends worse than it started."""
    plant = tmp_path / "plant.toml"
    plant.write_text('engine = "mujoco"\n[payload]\nmass = 1000.0\n')
    proc = run_cli(
        "learn", "rc", "--plant", plant, "--law", "model", "--cycles", "6",
        "--open-loop-cycles", "1", "--tol", "10000", "--json",
    )  # fmt: skip
    assert proc.returncode == 4, proc.stderr
    out = json.loads(proc.stdout)
    assert out["success"] is False and out["window"]["within"] is True
    assert out["window"]["worse_than_start"] is True
    assert "ends worse than it started" in out["message"]
