"""`repetita learn rc` stops at a joint-limit crossing of a learning transient (exit 4)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli.helpers import run_cli

DATA = Path(__file__).parents[1] / "data" / "limited_scara"

#: Upper limit of joint 2 in tests/data/limited_scara/scara.urdf (θ2 = q2 − q1, rad): above
#: the cycle's 1.0 rad, below the 1.223 rad that the model law's fifth cycle reaches
#: (measured, as in tests/unit/test_learning_joint_limits.py).
UPPER = 1.18


@pytest.fixture(scope="module")
def limited_cycle(tmp_path_factory):
    pytest.importorskip("pinocchio")
    from repetita.cycles import rest_to_rest
    from repetita.formats import write_cycle_csv
    from repetita.models import Arm, load_params

    arm = Arm(load_params(DATA / "scara.toml"))
    cycle = rest_to_rest(arm, [[0.3, 1.2], [1.0, 2.0]], dwell=0.2, move=0.6, dt=0.002)
    theta2 = cycle.q[:, 1] - cycle.q[:, 0]
    assert theta2.max() < UPPER  # the designed cycle itself is within the limit
    path = tmp_path_factory.mktemp("limited") / "cycle.csv"
    write_cycle_csv(path, cycle)
    return path


def _learn(cycle, *extra):
    return run_cli(
        "learn", "rc", cycle, "--model", DATA / "scara.toml", "--law", "model",
        "--cycles", "8", "--open-loop-cycles", "1", "--json", *extra,
    )  # fmt: skip


def test_a_transient_across_a_joint_limit_stops_learn_rc_with_exit_4(limited_cycle):
    proc = _learn(limited_cycle)
    assert proc.returncode == 4, proc.stderr
    out = json.loads(proc.stdout)
    # Cycle 5 crosses joint 2's upper limit: the run stops there, names the joint, the
    # sample and the value, and keeps only the four cycles before it.
    hit = out["joint_limit_crossing"]
    assert hit["joint"] == "joint2" and hit["kind"] == "position" and hit["value"] > UPPER
    assert hit["limit"] == UPPER and out["stopped_at"] == 5
    assert len(out["pick_error_m"]) == 4 and out["success"] is False
    assert "cycle 5: joint 'joint2' position" in out["message"]
    assert f"at sample {hit['sample']} " in out["message"]
    # The value is printed with the digits that tell it from the limit (it crosses at
    # 1.1802 rad, which four digits would print as the limit's 1.18).
    words = out["message"].split("position ", 1)[1].split(" rad", 1)[0]
    assert float(words) > UPPER


def test_soft_joint_limits_note_the_crossing_and_learn_on(limited_cycle):
    proc = _learn(limited_cycle, "--soft-joint-limits")
    out = json.loads(proc.stdout)
    assert out["joint_limit_crossing"]["joint"] == "joint2"
    assert len(out["pick_error_m"]) == 8 and "joint limits soft" in out["message"]
