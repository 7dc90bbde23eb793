"""Every class of error a user can cause: one line on stderr, the documented exit status.

Bad input (exit 2) is refused before any work starts: the one-line check of
:func:`tests.cli.helpers.assert_bad_input` also proves that no stage began,
because every long command prints its stage header on stderr first. Learning
that diverges and simulations that blow up exit 4 (``EXIT_DIVERGED``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.cli.helpers import _env, assert_bad_input, run_cli


@pytest.fixture(scope="module")
def files(tmp_path_factory, seed_cycle):
    from repetita.formats import write_cycle_csv

    d = tmp_path_factory.mktemp("errors")
    write_cycle_csv(d / "C.csv", seed_cycle)
    # A zero-input cycle: the arm at rest, with multipliers on the unit circle
    # (the free joint has no spring, so rho = 1 exactly).
    t = np.arange(160) * 0.02
    (d / "U.csv").write_text("# period = 3.2\nt,u1,u2\n" + "".join(f"{v:.4f},0,0\n" for v in t))
    (d / "FILE").write_text("not a folder\n")
    (d / "DIR.csv").mkdir()
    np.save(d / "x.npy", np.zeros(3))
    return d


def _one_line(proc, status, fragment):
    assert proc.returncode == status, (proc.returncode, proc.stderr)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert fragment in lines[0], lines[0]


# --- output paths, checked before any work ------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("floquet", "{d}/C.csv", "--plot", "{d}/m.txt"), "figure format 'txt' is not supported"),
        (("simulate", "{d}/C.csv", "-o", "{d}/FILE/s.csv"), "FILE is a file, not a folder"),
        (("simulate", "{d}/C.csv", "-o", "{d}/DIR.csv"), "is a folder; -o names a file"),
        (("optimize", "-o", "{d}/FILE/c.csv"), "FILE is a file, not a folder"),
        (("optimize", "-o", "{d}/DIR.csv"), "is a folder; -o names a file"),
        (("robustness", "{d}/C.csv", "--plot", "{d}/FILE/p.png"), "is a file, not a folder"),
        (("learn", "rc", "--outdir", "{d}/FILE/x"), "FILE is a file, not a folder"),
        (("learn", "rc", "--animation", "{d}/FILE/a.gif"), "FILE is a file, not a folder"),
        (("learn", "rc", "--animation", "{d}/DIR.csv"), "is a folder; --animation names a file"),
        (("learn", "ilc", "--example", "straight", "--outdir", "{d}/FILE"), "names a folder"),
        (("learn", "rc", "--write-logs", "{d}/FILE"), "names a folder"),
        (("demo", "--outdir", "{d}/FILE"), "is a file; --outdir names a folder"),
        (("demo", "redundant", "--outdir", "{d}/FILE/sub"), "is a file, not a folder"),
        (("optimize", "--outdir", "{d}/FILE"), "is a file; --outdir names a folder"),
        (("optimize", "--animation", "{d}/FILE/a.gif"), "FILE is a file, not a folder"),
        (
            ("learn", "ilc", "--example", "straight", "--animation", "{d}/FILE/a.gif"),
            "FILE is a file, not a folder",
        ),
    ],
)
def test_bad_output_paths_are_refused_first(files, args, fragment):
    proc = run_cli(*[a.format(d=files) for a in args])
    assert_bad_input(proc, fragment)
    assert not (files / "m.txt").exists()
    assert (files / "FILE").read_text() == "not a folder\n"  # nothing lost
    assert not any((files / "DIR.csv").iterdir())


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_read_only_folder(files, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        proc = run_cli("simulate", files / "C.csv", "-o", ro / "s.csv")
        assert_bad_input(proc, "no permission to write")
    finally:
        ro.chmod(0o755)


# --- input files -----------------------------------------------------------------------


def test_an_npy_given_as_system(files):
    proc = run_cli("floquet", "--system", files / "x.npy")
    assert_bad_input(proc, "a single array (.npy), not an .npz archive")


def test_negative_period_in_the_file(tmp_path):
    path = tmp_path / "neg.csv"
    path.write_text("# period = -3\nt,q1,q2\n0,0,0\n0.5,0,0\n1,0,0\n1.5,0,0\n")
    assert_bad_input(run_cli("floquet", path), "period must be positive, got -3")


def test_errors_name_the_line_of_the_file(tmp_path):
    path = tmp_path / "c.csv"
    # Line 1 is the period, line 2 the header, line 4 the bad row.
    path.write_text("# period = 1\nt,q1,q2\n0,0,0\n0.25,x,0\n0.5,0,0\n")
    assert_bad_input(run_cli("floquet", path), "line 4, column 'q1': not a number: 'x'")
    path.write_text("# period = 1\n\nt,q1,q2\n0,0,0\n0.5,0,0\n0.4,0,0\n")
    assert_bad_input(run_cli("floquet", path), "line 6: time does not increase (0.4 s after 0.5 s)")


def test_a_parameter_out_of_range_names_file_and_key(tmp_path):
    path = tmp_path / "plant.toml"
    path.write_text("[sensor]\ndelay = inf\n")
    assert_bad_input(
        run_cli("learn", "rc", "--plant", path, "--cycles", "1"), "plant.toml [sensor]"
    )


@pytest.mark.parametrize("command", [("robustness",), ("learn", "rc")])
def test_a_cycle_with_rho_one_is_refused(files, command):
    proc = run_cli(*command, files / "U.csv")
    assert_bad_input(proc, "the cycle is not open-loop stable (spectral radius 1 >= 1)")


# --- sizes that would exhaust memory or time ------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("robustness", "{d}/C.csv", "--segments", "100000"), "--segments: 100000 is over"),
        (("robustness", "{d}/C.csv", "--random", "100000000"), "--random: 1e+08 is over"),
        (("robustness", "{d}/C.csv", "--montecarlo", "10000000"), "--montecarlo: 1e+07 is over"),
        (("simulate", "{d}/C.csv", "--cycles", "100000"), "samples is over the limit"),
        (("simulate", "{d}/C.csv", "--rate", "1e9"), "samples is over the limit"),
        (("learn", "rc", "--cycles", "10000000"), "--cycles: 1e+07 is over"),
        (("learn", "ilc", "--example", "straight", "--trials", "1000000"), "--trials: 1e+06"),
        (("floquet", "{d}/C.csv", "--max-step", "1e-9"), "3.2e+09 steps is over the limit"),
        (("robustness", "{d}/C.csv", "--max-step", "1e-9"), "3.2e+09 steps is over the limit"),
    ],
)
def test_sizes_are_estimated_up_front(files, args, fragment):
    assert_bad_input(run_cli(*[a.format(d=files) for a in args]), fragment)


# --- options that would be ignored ------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("robustness", "{d}/C.csv", "--eps-max", "inf"), "--eps-max must be a positive number"),
        (("robustness", "{d}/C.csv", "--seed", "-1"), "--seed must be 0 or more"),
        (("optimize", "--seed", "-1"), "--seed must be 0 or more"),
        (("robustness", "{d}/C.csv", "--stiffness", "1=1e308"), "at most 1e+06, got 1e+308"),
        (("simulate", "{d}/C.csv", "--rate", "1e-9"), "gives no sample in 9.6 s"),
        (("floquet", "--system", "{d}/C.csv"), "C.csv: not an .npz archive"),
    ],
)
def test_option_values_out_of_range(files, args, fragment):
    assert_bad_input(run_cli(*[a.format(d=files) for a in args]), fragment)


def test_messages_print_plain_numbers(tmp_path):
    far = tmp_path / "far.csv"
    # Moving a little: a path that stays at one point is refused before its reach.
    far.write_text("t,x,y\n0,5,0\n0.1,5,0.01\n0.2,5,0.02\n0.3,5,0.03\n")
    proc = run_cli("learn", "ilc", "--path", far, "--trials", "1")
    assert_bad_input(proc, "the path's first point (5, 0) m (reach 1.5 m)")
    assert "np.float64" not in proc.stderr


def test_ignored_options_are_errors(files):
    assert_bad_input(
        run_cli("learn", "rc", "--law", "model", "--gain-scale", "2"),
        "--gain-scale applies to --law seed",
    )
    assert_bad_input(
        run_cli("floquet", files / "C.csv", "--recover-tol", "0.01"),
        "--recover-tol applies to --recovery N",
    )


# --- simulations that blow up ------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        (("--x0", "1e10,0,0,0"), "exceeds 1e+06 at t = 0 s"),
        (("--rate", "1"), "at t = "),
        (("--rate", "2"), "at t = "),
        (("--rate", "3"), "at t = "),
    ],
)
def test_a_blown_up_simulation_exits_4_and_writes_nothing(files, tmp_path, options, fragment):
    out = tmp_path / "sim.csv"
    proc = run_cli("simulate", files / "C.csv", *options, "-o", out)
    _one_line(proc, 4, fragment)
    assert "diverged" in proc.stderr and "nothing written" in proc.stderr
    assert not out.exists()


def test_sigint_during_simulate_is_a_clean_interrupt(files, tmp_path):
    out = tmp_path / "long.csv"
    out.write_text("good\n")
    # A run of about 12 s, interrupted at several points of its work (after the
    # ~0.5 s start-up): loading, compiling, the CasADi sweep.
    command = [sys.executable, "-m", "repetita", "simulate", str(files / "C.csv")]
    for delay in (1.0, 1.6, 2.4, 3.5):
        proc = subprocess.Popen(
            [*command, "--cycles", "300", "-o", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=_env(),
        )
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130, (delay, err)
        assert err.strip() == "repetita: interrupted; no result was overwritten", (delay, err)
        assert out.read_text() == "good\n"


def test_an_interrupt_inside_a_callback_is_still_an_interrupt(monkeypatch, capsys):
    # CasADi turns a KeyboardInterrupt raised in its Python callbacks into
    # another exception (NotImplementedError, RuntimeError). After a SIGINT
    # the command line reports the interrupt, not a traceback.
    from repetita import cli, interrupt

    def func(args):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)  # the handler runs here
        except KeyboardInterrupt:
            raise NotImplementedError("Wrong number or type of arguments") from None

    monkeypatch.setattr(interrupt, "_SEEN", [])
    monkeypatch.setattr(interrupt, "_STATE", {"command": False, "taken": False})
    previous = signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        interrupt.watch()

        class Args:
            command = "simulate"

        Args.func = staticmethod(func)
        assert cli._run(Args()) == 130
    finally:
        signal.signal(signal.SIGINT, previous)
        # _interrupted blocks SIGINT for the process's exit; give it back to pytest.
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    assert "interrupted" in capsys.readouterr().err


def test_other_errors_still_raise(monkeypatch):
    # Without an interrupt a bug stays a bug (a traceback for the developer).
    from repetita import cli, interrupt

    monkeypatch.setattr(interrupt, "_SEEN", [])

    class Args:
        command = "simulate"

        @staticmethod
        def func(args):
            raise NotImplementedError("a bug")

    with pytest.raises(NotImplementedError):
        cli._run(Args())


# --- learning that diverges ------------------------------------------------------------


def test_diverging_rc_exits_4_and_keeps_the_last_good_input(tmp_path):
    out = tmp_path / "rc"
    proc = run_cli(
        "learn", "rc", "--law", "seed", "--gain-scale", "100", "--json", "--no-plots",
        "--outdir", out,
    )  # fmt: skip
    assert proc.returncode == 4, proc.stderr
    assert "Traceback" not in proc.stderr
    res = json.loads(proc.stdout)
    assert res["success"] is False
    assert res["stopped_at"] == len(res["pick_error_m"])  # the last cycle run
    assert "diverged at cycle" in res["message"]
    saved = json.loads((out / "history.json").read_text())
    assert saved["success"] is False and saved["stopped_at"] == res["stopped_at"]
    # The folder is complete (the run ended as designed) and records the status 4.
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["status"] == 4
    # The written input is the best one, finite: the nominal input of cycle 1.
    data = np.loadtxt(out / "learned_input.csv", delimiter=",", comments="#", skiprows=2)
    assert np.all(np.isfinite(data)) and np.abs(data[:, 1:]).max() < 24.0


def test_diverging_ilc_exits_4_and_writes_the_feedforward(tmp_path):
    out = tmp_path / "ilc"
    proc = run_cli(
        "learn", "ilc", "--example", "singular", "--method", "deluca-designed",
        "--trials", "40", "--json", "--outdir", out,
    )  # fmt: skip
    assert proc.returncode == 4, proc.stderr
    res = json.loads(proc.stdout)
    assert res["success"] is False and res["stopped_at"] is not None
    assert res["stopped_at"] == len(res["rms_error_m"]) < 40
    # Stopped because the error grew to 10x the best trial's (run_learning's rule).
    assert res["rms_error_m"][-1] > 10 * min(res["rms_error_m"][:-1])
    saved = json.loads((out / "result.json").read_text())
    assert {"success", "message", "stopped_at"} <= set(saved)
    ff = np.loadtxt(out / "feedforward.csv", delimiter=",", skiprows=1)
    assert ff.shape[1] == 3 and np.all(np.isfinite(ff))


def test_converging_learning_reports_success(tmp_path):
    # Success is judged over the last trials against the 0.1 target reduction: three
    # trials of the straight example only reach 0.52 of trial 1 (exit 4). Twenty trials
    # converge: over trials 11-20 the RMS error stays below 0.06 of trial 1's.
    proc = run_cli("learn", "ilc", "--example", "straight", "--trials", "20", "--json")
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    assert res["success"] is True and res["stopped_at"] is None
    assert res["window"]["converged"] is True and res["window"]["max_ratio"] <= 0.1
