"""Ctrl-C as a request: recorded, polled by C loops, and never followed by a write."""

from __future__ import annotations

import os
import signal
import time

import pytest

from repetita import interrupt
from repetita.io import WRITTEN, atomic_write_text, staged


@pytest.fixture(autouse=True)
def fresh(monkeypatch):
    """No SIGINT recorded, Python's own handler: whatever ran before in this session."""
    previous = signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(interrupt, "_SEEN", [])
    monkeypatch.setattr(interrupt, "_MARKS", [])
    monkeypatch.setattr(interrupt, "_STATE", {"command": False, "taken": False})
    signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _sigint_now():
    """Send this process a real SIGINT and give the handler a bytecode to run on."""
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.01)


@pytest.fixture
def command_line():
    """The state of a command after :func:`interrupt.watch` (on top of ``fresh``)."""
    interrupt.watch()
    yield
    interrupt.taken()  # no repeated interrupt into the test session
    signal.signal(signal.SIGALRM, signal.SIG_DFL)


def test_a_sigint_inside_deferred_is_raised_when_the_block_ends():
    # Outside the command line: the handler is installed for the block only.
    reached_end_of_block = False
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            _sigint_now()
            assert interrupt.pending()
            reached_end_of_block = True
    assert reached_end_of_block
    # A library user's next call starts afresh.
    assert not interrupt.pending() and not interrupt.seen()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_an_error_after_a_deferred_sigint_is_the_interrupt():
    # CasADi turns the callback's failure into its own exception.
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            _sigint_now()
            raise RuntimeError("Error in Function::call for 'iterations'")


def test_without_a_sigint_an_error_stays_an_error():
    with pytest.raises(RuntimeError):
        with interrupt.deferred():
            raise RuntimeError("a bug")


def test_the_command_line_remembers_the_sigint(command_line):
    with pytest.raises(KeyboardInterrupt):
        _sigint_now()
    assert interrupt.seen()
    with pytest.raises(KeyboardInterrupt):
        interrupt.raise_if_seen()


def test_a_swallowed_interrupt_is_raised_again_until_taken(command_line):
    # C code that catches the KeyboardInterrupt and goes on (as a CasADi
    # integrator does) still ends the command: it comes again.
    with pytest.raises(KeyboardInterrupt):
        try:
            _sigint_now()
        except KeyboardInterrupt:
            pass  # swallowed
        time.sleep(10 * interrupt.REPEAT_S)
    interrupt.taken()
    time.sleep(2 * interrupt.REPEAT_S)  # no more once taken


def test_no_result_is_replaced_after_a_sigint(command_line, tmp_path):
    out = tmp_path / "cycle.csv"
    out.write_text("good\n")
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            _sigint_now()  # swallowed, as CasADi would
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(out, "after the interrupt\n")
    assert out.read_text() == "good\n"
    assert [p.name for p in tmp_path.iterdir()] == ["cycle.csv"]  # no temporary left
    # The manifest is bookkeeping: it still records the run as interrupted.
    atomic_write_text(tmp_path / "manifest.json", "{}\n", bookkeeping=True)
    assert (tmp_path / "manifest.json").read_text() == "{}\n"


def test_a_staged_folder_replaces_all_its_files_or_none(command_line, tmp_path):
    for name in ("a.csv", "b.json"):
        (tmp_path / name).write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        with staged():
            atomic_write_text(tmp_path / "a.csv", "new\n")
            assert (tmp_path / "a.csv").read_text() == "old\n"  # held back
            _sigint_now()
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {
        "a.csv": "old\n",
        "b.json": "old\n",
    }
    interrupt._SEEN.clear()
    n = len(WRITTEN)
    with staged():
        atomic_write_text(tmp_path / "a.csv", "first\n")
        atomic_write_text(tmp_path / "a.csv", "new\n")  # the later write wins
        atomic_write_text(tmp_path / "b.json", "new\n")
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == {
        "a.csv": "new\n",
        "b.json": "new\n",
    }
    assert WRITTEN[n:] == [tmp_path / "a.csv", tmp_path / "b.json"]


def test_ipopt_stops_at_the_iteration_after_a_sigint(scara_arm):
    # The design's own solver, interrupted from its progress callback at
    # iteration 3: IPOPT's intermediate callback asks it to stop, so at most
    # one more iteration is reported (the one IPOPT may have begun), and the
    # interrupt reaches the caller instead of a result.
    from repetita.design.optimize import optimize_cycle
    from repetita.design.task import default_task

    seen = []

    def progress(report):
        if report.iteration:
            seen.append(report.iteration)
        if report.iteration == 3:
            _sigint_now()

    with pytest.raises(KeyboardInterrupt):
        optimize_cycle(default_task(), progress=progress)
    assert seen[-1] <= 4, seen


_STUCK_SCRIPT = """
import os, sys, time
import numpy as np
from repetita import interrupt

def stuck():
    sys.stderr.write("watchdog\\n")
    sys.stderr.flush()
    os._exit(130)

interrupt.watch(stuck=stuck)
a = np.random.default_rng(0).standard_normal((1500, 1500))
sys.stdout.write("ready\\n")
sys.stdout.flush()
# One C call of seconds: Python's own handler runs only after it returns.
for _ in range(20):
    np.linalg.eigvals(a)
sys.stderr.write("returned\\n")
"""


def test_a_sigint_inside_a_long_c_call_ends_the_command_through_the_watchdog():
    import subprocess
    import sys

    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen(
        [sys.executable, "-c", _STUCK_SCRIPT],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.3)  # inside the first eigvals, which takes seconds
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = proc.stderr.read()
    assert proc.returncode == 130, err
    assert "watchdog" in err and "returned" not in err, err
    # STUCK_S and the exit; the 1 s of the interrupt guarantee (docs/cli.md).
    assert took <= 1.0, took


def test_the_watchdog_does_not_fire_when_the_interrupt_is_taken():
    # A command that handles its KeyboardInterrupt (taken()) finishes its own exit.
    import subprocess
    import sys

    script = (
        "import os, sys, time\n"
        "from repetita import interrupt\n"
        "interrupt.watch(stuck=lambda: os._exit(99))\n"
        "print('ready', flush=True)\n"
        "try:\n"
        "    time.sleep(30)\n"
        "except KeyboardInterrupt:\n"
        "    interrupt.taken()\n"
        "    time.sleep(1.0)  # longer than STUCK_S: a slow but orderly clean-up\n"
        "    sys.exit(130)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(0.3)  # inside the try block's sleep, not before it
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130, proc.stderr.read()
