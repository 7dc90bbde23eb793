"""A sweep job's key is a hash of everything its result depends on.

Resuming a sweep runs the jobs whose keys are not in the table yet, so a key
must change whenever an input changes, including the files the sweep names
(its base cycle or task, and a model file), and must not change when only
where the files live changes.
"""

from __future__ import annotations

import shutil

from repetita.cycles import seed_cycle
from repetita.formats import write_cycle_csv
from repetita.sweep.spec import load_sweep

SWEEP_CYCLE = """kind = "certify"
base = "cycle.csv"
[vary]
method = ["lyapunov", "paper"]
"""

SWEEP_TASK = """kind = "design"
base = "task.toml"
[vary]
input_bound = [4.0, 5.0]
"""


def _keys(path):
    return [job.key for job in load_sweep(path).jobs()]


def test_editing_the_base_cycle_changes_every_key(tmp_path):
    cyc = seed_cycle()
    write_cycle_csv(tmp_path / "cycle.csv", cyc)
    (tmp_path / "sweep.toml").write_text(SWEEP_CYCLE)
    before = _keys(tmp_path / "sweep.toml")
    assert len(set(before)) == 2
    # The same files elsewhere: the same jobs.
    moved = tmp_path / "moved"
    shutil.copytree(tmp_path, moved, ignore=shutil.ignore_patterns("moved"))
    assert _keys(moved / "sweep.toml") == before
    # One sample of the cycle edited: every job's input changed.
    text = (tmp_path / "cycle.csv").read_text().splitlines()
    i = next(k for k, line in enumerate(text) if line[:1].isdigit())
    first = text[i].split(",")
    first[1] = repr(float(first[1]) + 1e-3)
    text[i] = ",".join(first)
    (tmp_path / "cycle.csv").write_text("\n".join(text) + "\n")
    after = _keys(tmp_path / "sweep.toml")
    assert not set(after) & set(before)


def test_editing_the_base_task_changes_every_key(tmp_path):
    from importlib import resources

    seed = resources.files("repetita").joinpath("data", "seed_task.toml").read_text("utf-8")
    (tmp_path / "task.toml").write_text(seed)
    (tmp_path / "sweep.toml").write_text(SWEEP_TASK)
    before = _keys(tmp_path / "sweep.toml")
    assert len(set(before)) == 2
    # The design's target edited in the task file, not in the sweep file.
    lines = [
        "target_spectral_radius = 0.65" if ln.startswith("target_spectral_radius") else ln
        for ln in seed.splitlines()
    ]
    edited = "\n".join(lines) + "\n"
    assert edited != seed
    (tmp_path / "task.toml").write_text(edited)
    after = _keys(tmp_path / "sweep.toml")
    assert not set(after) & set(before)
