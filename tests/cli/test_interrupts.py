"""Ctrl-C at any moment: exit 130 within 1 s, nothing overwritten, a true message.

Each test runs the real command in a subprocess, waits until it is inside its
work (its results folder is started, or IPOPT is running), sends a real
SIGINT and times the exit. The 1 s bound is the interrupt guarantee stated in
``docs/cli.md``; it is measured from the signal to the process's end.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.cli.helpers import _env

#: The interrupt guarantee of docs/cli.md, s.
EXIT_WITHIN_S = 1.0
NOTHING = "repetita: interrupted; no result was overwritten"


def _snapshot(folder):
    """Checksums of the results under ``folder`` (the manifest is bookkeeping)."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != "manifest.json"
    }


def _interrupt(args, ready, after_s, group=False):
    """Start ``repetita ARGS``, wait for ``ready()``, sleep ``after_s``, SIGINT; (proc, err, s).

    With ``group`` the SIGINT goes to the command's whole process group, as a
    Ctrl-C at a terminal does (worker processes included).
    """
    proc = subprocess.Popen(
        [sys.executable, "-m", "repetita", *map(str, args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
        start_new_session=group,
    )
    try:
        deadline = time.monotonic() + 240
        while not ready() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(after_s)
        assert proc.poll() is None, "the command ended before it was interrupted"
        if group:
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        sent = time.monotonic()
        proc.wait(timeout=120)
        took = time.monotonic() - sent
        err = proc.stderr.read()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL) if group else proc.kill()
            proc.wait()
    return proc, err, took


def _assert_clean(proc, err, took, before, after):
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    assert took <= EXIT_WITHIN_S, (took, err)
    last = err.strip().splitlines()[-1]
    assert last == NOTHING, err
    assert after == before


def _planted(folder, names):
    folder.mkdir()
    for name in names:
        (folder / name).write_text(f"the earlier {name}\n")
    return _snapshot(folder)


@pytest.mark.parametrize("after_s", [0.2, 1.5])
def test_optimize_into_a_file_stops_ipopt_and_writes_nothing(tmp_path, after_s):
    # The run: -o onto an existing cycle, SIGINT while IPOPT works (sixteen
    # starts keep it busy for about 7 s on an idle machine; four ended before the
    # signal). Before, IPOPT went on for seconds and the cycle was replaced.
    out = tmp_path / "cycle.csv"
    out.write_text("the earlier cycle\n")
    before = out.read_bytes()
    started = tmp_path / "started"  # no folder here: wait for the start-up to pass

    def ready():
        if not started.exists():
            started.write_text("")
            time.sleep(2.0)  # start-up and the CasADi build, before IPOPT's first start
        return True

    proc, err, took = _interrupt(["optimize", "--starts", "16", "-o", out], ready, after_s)
    _assert_clean(proc, err, took, before, out.read_bytes())


@pytest.mark.parametrize("after_s", [0.5, 2.5])
def test_optimize_into_a_folder_replaces_none_of_its_files(tmp_path, after_s):
    out = tmp_path / "out"
    before = _planted(out, ["cycle.csv", "cycle.json", "cycle.task.toml"])
    proc, err, took = _interrupt(
        ["optimize", "--starts", "16", "--outdir", out, "--no-plots"],
        lambda: (out / "manifest.json").exists(),
        after_s,
    )
    _assert_clean(proc, err, took, before, _snapshot(out))


@pytest.mark.parametrize(
    ("args", "planted", "after_s"),
    [
        (["learn", "rc", "--cycles", "1000", "--no-plots"], ["learned_input.csv"], 1.0),
        (["learn", "ilc", "--example", "straight", "--trials", "500"], ["result.json"], 1.0),
        (["demo"], ["summary.json"], 2.0),
    ],
    ids=["learn-rc", "learn-ilc", "demo"],
)
def test_a_results_folder_run_is_interrupted_within_a_second(tmp_path, args, planted, after_s):
    out = tmp_path / "out"
    before = _planted(out, planted)
    proc, err, took = _interrupt(
        [*args, "--outdir", out], lambda: (out / "manifest.json").exists(), after_s
    )
    _assert_clean(proc, err, took, before, _snapshot(out))


def _chain_urdf(path, n):
    """A URDF chain of ``n`` revolute joints, alternating axes (a long model check)."""
    inertia = '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
    links = [f'<link name="l0"><inertial><mass value="1"/>{inertia}</inertial></link>']
    for i in range(1, n + 1):
        axis = "0 0 1" if i % 2 else "0 1 0"
        links.append(
            f'<link name="l{i}"><inertial><origin xyz="0.05 0 0"/><mass value="1"/>{inertia}'
            f'</inertial></link><joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
            f'<child link="l{i}"/><origin xyz="0.1 0 0"/><axis xyz="{axis}"/>'
            '<limit lower="-3" upper="3" effort="100" velocity="3"/></joint>'
        )
    path.write_text('<robot name="chain">' + "".join(links) + "</robot>\n")
    return path


@pytest.mark.parametrize(
    ("joints", "after_s"),
    # 40 joints: from about 2 s on the check is inside single C calls of CasADi
    # (code generation 4.4 s, a substitution 1.1 s, measured on a loaded 2-core
    # machine) that Python's SIGINT handler waits for.
    [(12, 1.0), (12, 4.0), (40, 2.0), (40, 5.0)],
)
def test_model_is_interrupted_within_a_second(tmp_path, monkeypatch, joints, after_s):
    # A fresh cache: the check builds and compiles the model's functions.
    pytest.importorskip("pinocchio")
    monkeypatch.setenv("REPETITA_CACHE", str(tmp_path / "cache"))
    urdf = _chain_urdf(tmp_path / "chain.urdf", joints)
    proc, err, took = _interrupt(["model", urdf], lambda: True, after_s)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and took <= EXIT_WITHIN_S, (took, err)
    assert err.strip().splitlines()[-1] == NOTHING


def test_sweep_is_interrupted_within_a_second_without_a_dask_traceback(tmp_path):
    pytest.importorskip("distributed")
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        'kind = "noop"\n[options]\nsleep = 0.3\n[vary]\nvalue = {from = 1, to = 40, step = 1}\n'
    )
    out = tmp_path / "out"
    proc, err, took = _interrupt(
        ["sweep", sweep, "--outdir", out, "--workers", "1"],
        lambda: (out / "results.parquet").exists(),
        0.3,
        group=True,
    )
    assert proc.returncode == 130, err
    assert took <= EXIT_WITHIN_S, (took, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert not any("Traceback" in ln or "distributed" in ln for ln in lines), err
    assert lines[-1].startswith("repetita: interrupted"), err
