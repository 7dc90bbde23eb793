"""``repetita sweep --scheduler``: a cluster of ``dask scheduler`` and two ``dask worker``
processes on 127.0.0.1; one worker is killed in the middle of the sweep."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from tests.cli.helpers import _env

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")


def _start(args, log):
    # Own process group: a kill reaches nothing but this process and its children.
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *args],
        env=_env(),
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )


def _wait(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _rows(out):
    import pyarrow.parquet as pq

    if not (out / "results.parquet").exists():
        return []
    return pq.read_table(out / "results.parquet").to_pylist()


def test_worker_killed_mid_sweep_every_job_finishes_once(tmp_path):
    from dask.distributed import Client

    procs = []
    log = open(tmp_path / "dask.log", "w")
    try:
        sched_file = tmp_path / "scheduler.json"
        procs.append(
            _start(
                [
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(sched_file),
                ],
                log,
            )
        )
        _wait(sched_file.exists, 60, "the scheduler")
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        workers = [
            _start(
                [
                    "worker",
                    address,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--host",
                    "127.0.0.1",
                    "--no-dashboard",
                    "--name",
                    f"w{i}",
                    "--death-timeout",
                    "60",
                ],
                log,
            )
            for i in range(2)
        ]
        procs += workers
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        sweep = tmp_path / "s.toml"
        sweep.write_text(
            'kind = "noop"\n[options]\nsleep = 0.3\n[vary]\nvalue = {from = 1, to = 20, step = 1}\n'
        )
        out = tmp_path / "out"
        run = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "repetita",
                "sweep",
                str(sweep),
                "--outdir",
                str(out),
                "--scheduler",
                address,
                "--json",
            ],
            env=_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        procs.append(run)
        _wait(lambda: len(_rows(out)) >= 4, 60, "the first rows")
        victim = workers[0]
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=30)
        stdout, stderr = run.communicate(timeout=120)
        assert run.returncode == 0, stderr
        summary = json.loads(stdout)
        assert summary["counts"] == {"ok": 20, "failed": 0, "error": 0}
        rows = _rows(out)
        assert len(rows) == 20 and len({r["key"] for r in rows}) == 20
        assert sorted(r["value"] for r in rows) == list(range(1, 21))
        survivor = f":{workers[1].pid}"
        finished_by = {r["worker"].rsplit(":", 1)[1] for r in rows}
        assert finished_by <= {str(victim.pid), str(workers[1].pid)}
        assert any(r["worker"].endswith(survivor) for r in rows)
        # The killed worker was working: it finished rows before it died.
        assert any(r["worker"].endswith(f":{victim.pid}") for r in rows)
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.kill()
                p.wait(timeout=30)
        log.close()
