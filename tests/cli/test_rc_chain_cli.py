"""`repetita learn rc` on a spatial chain: --model any arm, --plant on MuJoCo."""

from __future__ import annotations

import json

import pytest

from repetita.models.robot_data import bundled_robot, example_robot_dir
from tests.cli.helpers import assert_bad_input, run_cli

pytest.importorskip("mujoco")
pytestmark = pytest.mark.skipif(
    example_robot_dir() is None, reason='needs pip install "repetita[robots]"'
)


@pytest.fixture(scope="module")
def panda_cycle(tmp_path_factory):
    from repetita.design.task import load_task
    from repetita.formats import write_cycle_csv

    path = tmp_path_factory.mktemp("panda") / "cycle.csv"
    write_cycle_csv(path, load_task(bundled_robot("panda-task.toml")).quintic_cycle(0.002))
    return path


def test_chain_without_a_plant_file_is_one_line_and_exit_2(panda_cycle):
    proc = run_cli("learn", "rc", str(panda_cycle), "--model", str(bundled_robot("panda.toml")))
    assert_bad_input(proc, "a 7-joint torque-driven arm needs --plant PLANT.toml")


def test_panda_learns_on_mujoco_through_the_command(panda_cycle, tmp_path):
    plant = tmp_path / "plant.toml"
    text = bundled_robot("panda-plant.toml").read_text()
    plant.write_text('engine = "mujoco"\n' + text)
    proc = run_cli(
        "learn",
        "rc",
        str(panda_cycle),
        "--model",
        str(bundled_robot("panda.toml")),
        "--plant",
        str(plant),
        "--law",
        "model",
        "--cycles",
        "3",
        "--open-loop-cycles",
        "1",
        "--json",
    )
    # Three cycles are judged over the window against the 1 mm target: not converged
    # (exit 4, `success: false`), the figures reported all the same.
    assert proc.returncode == 4, proc.stderr
    out = json.loads(proc.stdout)
    assert out["success"] is False and "not converged" in out["message"]
    place = out["place_error_m"]
    assert len(out["pick_error_m"]) == len(place) == 3
    # The model law on the Panda's plant file (mismatch, Coulomb friction, 2^18-count
    # encoders) on MuJoCo: the place error, 36 mm on the nominal feedforward, falls
    # below 5 mm by the third cycle (measured 1.3 mm; 15 cycles reach 0.05 mm,
    # docs/repetitive.md). A plant that ignored the input would stay at 36 mm.
    assert place[0] > 0.01
    assert place[2] < 0.005
