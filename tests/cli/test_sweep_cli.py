"""``repetita sweep``: bad input before anything starts, interrupt and resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from tests.cli.helpers import _env, assert_bad_input, run_cli

pytest.importorskip("distributed")
pyarrow = pytest.importorskip("pyarrow")


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('kind = "design"\nspeed = 3\n', "unknown key 'speed'"),
        ('kind = "design"\n[vary]\n', "empty"),
        ('kind = "design"\n[vary]\n"waypoints.drop.q" = [[0, 0]]\n', "no item named 'drop'"),
        ('kind = "design"\n[vary]\n"waypoints.pick.qq" = [[0, 0]]\n', "qq"),
        (
            'kind = "design"\n[vary]\n'
            + "".join(f'"design.seed{i}" = [0,1,2,3,4,5,6,7,8,9]\n' for i in range(9)),
            "1,000,000,000 jobs",
        ),
    ],
)
def test_bad_sweep_file_is_one_line_and_nothing_starts(tmp_path, text, fragment):
    sweep = _write(tmp_path / "s.toml", text)
    proc = run_cli("sweep", sweep, "--outdir", tmp_path / "out")
    assert_bad_input(proc, fragment)
    assert not (tmp_path / "out").exists()


def test_outdir_that_is_a_file_is_refused(tmp_path):
    sweep = _write(tmp_path / "s.toml", 'kind = "noop"\n')
    (tmp_path / "out").write_text("x")
    assert_bad_input(run_cli("sweep", sweep, "--outdir", tmp_path / "out"), "names a folder")


def _rows(out):
    import pyarrow.parquet as pq

    return pq.read_table(out / "results.parquet").to_pylist()


def test_interrupted_sweep_keeps_its_rows_and_resumes(tmp_path):
    sweep = _write(
        tmp_path / "s.toml",
        'kind = "noop"\n[options]\nsleep = 0.4\n[vary]\nvalue = {from = 1, to = 12, step = 1}\n',
    )
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "repetita", "sweep", str(sweep), "--outdir", str(out)]
    proc = subprocess.Popen([*cmd, "--workers", "1"], env=_env(), stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if (out / "results.parquet").exists() and len(_rows(out)) >= 3:
                break
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    first = _rows(out)
    assert 3 <= len(first) < 12
    assert all(r["status"] == "ok" and r["value"] == r["index"] + 1 for r in first)
    again = run_cli("sweep", sweep, "--outdir", out, "--workers", "1", "--json")
    assert again.returncode == 0, again.stderr
    import json

    summary = json.loads(again.stdout)
    assert summary["skipped"] == len(first)
    assert summary["counts"]["ok"] == 12
    rows = _rows(out)
    assert sorted(r["value"] for r in rows) == list(range(1, 13))
    # The rows finished before the interrupt were not run again.
    before = {r["key"]: r["finished"] for r in first}
    assert all(r["finished"] == before[r["key"]] for r in rows if r["key"] in before)
    # The CSV beside the Parquet file holds the same rows.
    assert len((out / "results.csv").read_text().splitlines()) == 13


def test_missing_extra_is_named(tmp_path):
    sweep = _write(tmp_path / "s.toml", 'kind = "noop"\n')
    env = _env()
    # A path entry that hides pyarrow: a package of that name that fails to import
    # is found by find_spec, so shadow it with an empty namespace that has no spec.
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "sitecustomize.py").write_text(
        "import sys\nsys.modules['pyarrow'] = None\n", encoding="utf-8"
    )
    env["PYTHONPATH"] = os.pathsep.join([str(fake), env.get("PYTHONPATH", "")])
    proc = subprocess.run(
        [sys.executable, "-m", "repetita", "sweep", str(sweep), "--outdir", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert_bad_input(proc, "repetita[sweep]")


def test_more_jobs_than_max_jobs_need_yes(tmp_path):
    sweep = _write(tmp_path / "s.toml", 'kind = "noop"\nmax_jobs = 2\n[vary]\nvalue = [1, 2, 3]\n')
    out = tmp_path / "out"
    assert_bad_input(run_cli("sweep", sweep, "--outdir", out, "--dry-run"), "pass --yes")
    proc = run_cli("sweep", sweep, "--outdir", out, "--dry-run", "--yes", "--json")
    assert proc.returncode == 0, proc.stderr
    import json

    assert json.loads(proc.stdout) == {"kind": "noop", "jobs": 3}
    assert not out.exists()  # a dry run writes nothing


def test_unreachable_scheduler_is_one_line(tmp_path):
    import socket

    with socket.socket() as s:  # a free loopback port that nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    sweep = _write(tmp_path / "s.toml", 'kind = "noop"\n')
    env = _env()
    env["DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT"] = "2s"  # Dask's own setting, not 30 s
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "repetita",
            "sweep",
            str(sweep),
            "--outdir",
            str(tmp_path / "out"),
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert_bad_input(proc, "cannot connect")
    assert not (tmp_path / "out").exists()


def test_a_changed_sweep_file_into_the_same_folder_keeps_only_its_rows(tmp_path):
    """One value changed: its new jobs run, the table holds the current sweep's rows only,
    the old sweep's row is kept apart, and the command says so."""
    import json

    out = tmp_path / "out"
    sweep = tmp_path / "s.toml"
    _write(sweep, 'kind = "noop"\n[vary]\nvalue = [1, 2, 3]\n')
    first = run_cli("sweep", sweep, "--outdir", out, "--workers", "1", "--no-plots")
    assert first.returncode == 0, first.stderr
    _write(sweep, 'kind = "noop"\n[vary]\nvalue = [2, 3, 4]\n')
    again = run_cli("sweep", sweep, "--outdir", out, "--workers", "1", "--no-plots")
    assert again.returncode == 0, again.stderr
    # Rich wraps the line at the terminal's width: compare the words.
    said = " ".join((again.stdout + again.stderr).split())
    assert "1 rows of an earlier sweep specification moved to results-earlier" in said
    rows = _rows(out)
    assert sorted(r["value"] for r in rows) == [2, 3, 4]
    assert len({r["index"] for r in rows}) == 3 and len({r["spec"] for r in rows}) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["jobs"] == 3 and summary["skipped"] == 2 and summary["spec"] == rows[0]["spec"]
    earlier = pyarrow.parquet.read_table(out / "results-earlier.parquet").to_pylist()
    assert [r["value"] for r in earlier] == [1] and earlier[0]["spec"] != rows[0]["spec"]
    assert len((out / "results.csv").read_text().splitlines()) == 4
    # Timestamps are timestamps.
    schema = pyarrow.parquet.read_schema(out / "results.parquet")
    assert str(schema.field("finished").type).startswith("timestamp")


def test_a_sweep_of_another_kind_does_not_resume_into_the_folder(tmp_path):
    # Before, the rows of a design sweep were mixed into a certify sweep's table, exit 0.
    first = _write(tmp_path / "a.toml", 'kind = "noop"\n[vary]\nvalue = [1, 2]\n')
    out = tmp_path / "out"
    assert run_cli("sweep", first, "--outdir", out, "--workers", "1").returncode == 0
    before = (out / "results.parquet").read_bytes()
    other = _write(tmp_path / "b.toml", 'kind = "design"\n[vary]\n"design.seed" = [0, 1]\n')
    proc = run_cli("sweep", other, "--outdir", out, "--dry-run")
    assert_bad_input(proc, "holds the results of a noop sweep; a design sweep would mix")
    assert (out / "results.parquet").read_bytes() == before


def test_a_local_sweep_does_not_collide_with_another_dask_on_the_dashboard_port(tmp_path):
    # Another Dask on the machine holds the default dashboard port 8787: the local
    # cluster takes a free port instead, and says nothing about it.
    import socket

    holder = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        holder.bind(("127.0.0.1", 8787))
    except OSError:
        pass  # already held by another process: the collision this test is about
    else:
        holder.listen(1)
    try:
        sweep = _write(tmp_path / "s.toml", 'kind = "noop"\n[vary]\nvalue = [1, 2]\n')
        proc = run_cli("sweep", sweep, "--outdir", tmp_path / "out", "--workers", "1")
    finally:
        holder.close()
    assert proc.returncode == 0, proc.stderr
    assert "8787" not in proc.stdout + proc.stderr
    assert "already in use" not in proc.stdout + proc.stderr
