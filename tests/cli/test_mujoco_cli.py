"""``repetita learn rc`` and ``learn ilc`` on the MuJoCo plants, as real commands."""

from __future__ import annotations

from tests.cli.helpers import assert_bad_input, run_cli, run_json


def test_rc_on_the_mujoco_plant(tmp_path):
    plant = tmp_path / "plant.toml"
    plant.write_text(
        'engine = "mujoco"\ncoulomb = [0.18, 0.05]\nmass_scale = [1.05, 0.95]\n'
        "[payload]\nmass = 0.2\n"
    )
    logs = tmp_path / "logs"
    out = run_json(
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
