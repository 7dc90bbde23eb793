"""The recipe of docs/models.md on an arm the project names nowhere else, end to end.

The smallest meaningful row of ``benchmarks/bench_arms.py`` (which prints the
full table): example-robot-data's two-joint arm through a base overlay,
``model --suggest-springs``, the conformance check, ``optimize`` on a task with
a Cartesian place point, ``floquet`` against MuJoCo's finite-difference
monodromy, and ``robustness``, each the real command, each exit 0.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("pinocchio")

from repetita.models.robot_data import example_robot_dir

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_arms.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_arms", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(example_robot_dir() is None, reason="example-robot-data is not installed")
def test_the_recipe_takes_an_unseen_arm_through_every_stage(tmp_path):
    mujoco = importlib.util.find_spec("mujoco") is not None
    row = _bench().arm_row("twodofs", tmp_path, with_mujoco=mujoco)
    assert row["ok"], row.get("error")
    assert row["check"] is True
    assert 0 < row["design_rho"] < 1 and 0 < row["rho"] < 1
    # The designed cycle's rho, recomputed by floquet at its default grid.
    assert row["rho"] == pytest.approx(row["design_rho"], rel=1e-7)
    if mujoco:
        # The default accuracy of floquet (1e-7 relative), against an independent flow.
        assert row["rel_mujoco"] <= 1e-7
    assert row["sound"] is True and row["eps_x"] > 0
