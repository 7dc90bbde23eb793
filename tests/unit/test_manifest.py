"""``manifest.json`` of a results folder, atomic writes and plain CSV numbers."""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.io import atomic_write_text, csv_cell
from repetita.manifest import file_entry, results_folder

# SHA-256 of b"abc", the first example of FIPS 180-2 (appendix B.1).
ABC_SHA256 = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"


def _manifest(folder):
    return json.loads((folder / "manifest.json").read_text(encoding="utf-8"))


def test_file_entry_hash_and_size(tmp_path):
    path = tmp_path / "abc.txt"
    path.write_bytes(b"abc")
    assert file_entry(path, "abc.txt") == {"path": "abc.txt", "sha256": ABC_SHA256, "bytes": 3}


def test_folder_incomplete_while_running_complete_at_the_end(tmp_path):
    out = tmp_path / "run"
    task = tmp_path / "task.toml"
    task.write_bytes(b"abc")
    argv = ["learn", "rc", "--outdir", str(out)]
    with results_folder(out, argv, [task, None, "scara"]) as folder:
        during = _manifest(out)
        atomic_write_text(out / "a.csv", "t,u\n0,1\n")
        atomic_write_text(out / "sub" / "b.json", "{}\n")
        folder.status = 3
    assert during["complete"] is False and during["finished"] is None
    assert during["status"] is None and during["files"] == []
    done = _manifest(out)
    assert done["schema"] == 1 and done["tool"] == "repetita"
    assert done["command"] == ["repetita", *argv]
    assert done["cwd"] == os.getcwd()
    assert done["complete"] is True and done["status"] == 3
    assert done["started"].endswith("Z") and done["finished"].endswith("Z")
    # Only real files are inputs: None and a preset name are left out.
    assert done["inputs"] == [{"path": str(task), "sha256": ABC_SHA256, "bytes": 3}]
    files = {f["path"]: f for f in done["files"]}
    assert sorted(files) == ["a.csv", "sub/b.json"]
    data = (out / "a.csv").read_bytes()
    assert files["a.csv"]["bytes"] == len(data)
    assert files["a.csv"]["sha256"] == hashlib.sha256(data).hexdigest()


def test_interrupted_run_stays_incomplete(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt), results_folder(out, []):
        atomic_write_text(out / "half.csv", "t\n")
        raise KeyboardInterrupt
    m = _manifest(out)
    assert m["complete"] is False and m["status"] == 130 and m["finished"] is not None
    assert [f["path"] for f in m["files"]] == ["half.csv"]


def test_bad_input_inside_the_run_is_status_2(tmp_path):
    with pytest.raises(InputError), results_folder(tmp_path, []):
        raise InputError("bad")
    m = _manifest(tmp_path)
    assert m["complete"] is False and m["status"] == 2


def test_files_of_an_earlier_run_are_not_listed(tmp_path):
    old = tmp_path / "old.png"
    old.write_bytes(b"old")
    os.utime(old, (0, 0))  # written long before this run
    with results_folder(tmp_path, []):
        atomic_write_text(tmp_path / "new.csv", "x\n")
    assert [f["path"] for f in _manifest(tmp_path)["files"]] == ["new.csv"]


def test_results_follow_the_umask(tmp_path):
    previous = os.umask(0o027)
    try:
        path = atomic_write_text(tmp_path / "r.csv", "x\n")
    finally:
        os.umask(previous)
    # 0666 less the umask, as open(..., "w") would give, not mkstemp's private 0600.
    assert path.stat().st_mode & 0o777 == 0o640


def test_csv_cell_is_plain_and_exact():
    for value in (np.float64(0.000319567), np.float32(0.25), 3.2, np.int64(7)):
        text = csv_cell(value)
        assert "np." not in text and "(" not in text
        assert float(text) == float(value)
    assert csv_cell(np.float64(3.2)) == "3.2"


def test_task_period_is_the_decimal_sum():
    from repetita.design.task import decimal_sum, default_task

    # 0.4 + 0.8 + ... of the seed task: binary addition gives 3.1999999999999997.
    assert repr(default_task().period) == "3.2"
    assert decimal_sum([0.1, 0.2]) == 0.3 != 0.1 + 0.2
    # Each segment starts where the previous one ends, and the last ends at the period.
    task = default_task()
    _, t0, d, _, _ = task.segments()[-1]
    assert decimal_sum([t0, d]) == task.period


def test_a_file_in_the_way_is_bad_input(tmp_path):
    blocker = tmp_path / "taken"
    blocker.write_text("a file, not a folder\n")
    with pytest.raises(InputError, match="cannot write the results folder"):
        with results_folder(blocker / "out", []):
            pass
    assert blocker.read_text() == "a file, not a folder\n"
