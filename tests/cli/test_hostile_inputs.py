"""Classes of hostile input, each refused in one line before any work (exit 2, nothing written).

One test per class of defect, each with the examples that were found and
others of the same class: sizes past the table of limits, values of the wrong
TOML type, options that would be ignored, and write places that cannot be
written.
"""

from __future__ import annotations

import pytest

from tests.cli.helpers import assert_bad_input, run_cli


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["optimize", "--starts", "100000", "-o", "x.csv"], "--starts: 100000 is over the limit"),
        (["learn", "rc", "--cycles", "0"], "--cycles: 0 is below the smallest accepted 1"),
        (["learn", "ilc", "--example", "straight", "--trials", "20000"], "--trials: 20000"),
        (["robustness", "--segments", "1000"], "--segments: 1000 is over the limit of 100"),
        (["robustness", "--random", "-1"], "--random: -1 is below the smallest"),
    ],
)
def test_a_size_option_past_the_table_of_limits_is_refused(tmp_path, args, fragment):
    assert_bad_input(run_cli(*args, cwd=tmp_path), fragment)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("name", "text", "fragment"),
    [
        ("task.toml", "coefficients = 100000", "coefficients: 100000 is over the limit"),
        ("task.toml", "starts = 100000", "starts: 100000 is over the limit"),
        ("plant.toml", "dt = 1e-9\n", "steps is over the limit of 1e+07"),
        ("plant.toml", "substeps = 1000000\n", "substeps: 1e+06 is over the limit of 1000"),
    ],
)
def test_a_size_in_a_file_past_the_table_of_limits_is_refused(tmp_path, name, text, fragment):
    if name == "task.toml":
        # The seed task with the [design] table added.
        from importlib.resources import files

        seed = files("repetita").joinpath("data/seed_task.toml").read_text(encoding="utf-8")
        import re

        key = text.split(" = ")[0]
        path = _write(tmp_path / name, re.sub(rf"^{key} = .*$", text, seed, flags=re.M))
        proc = run_cli("optimize", path, "-o", tmp_path / "c.csv")
    else:
        path = _write(tmp_path / name, text)
        proc = run_cli("learn", "rc", "--plant", path, "--cycles", "1")
    assert_bad_input(proc, fragment)


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        ('kind = "learn-rc"\n[options]\ncycles = 100000000\n', "options.cycles: 1e+08"),
        ('kind = "learn-ilc"\n[options]\ntrials = -5\n', "options.trials: -5 is below"),
        ('kind = "certify"\n[options]\nsegments = 100000\n', "options.segments: 100000"),
        ('kind = "montecarlo"\n[options]\nn_samples = 1000000000\n', "options.n_samples: 1e+09"),
        (
            'kind = "noop"\n[vary]\nvalue = {from = 1, to = 1000000000000, step = 1}\n',
            "1e+12 jobs is over the limit",
        ),
    ],
)
def test_a_sweep_past_the_table_of_limits_is_refused_before_its_jobs(tmp_path, options, fragment):
    pytest.importorskip("distributed")
    sweep = _write(tmp_path / "s.toml", options)
    proc = run_cli("sweep", sweep, "--outdir", tmp_path / "out", "--dry-run", "--yes")
    assert_bad_input(proc, fragment)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["robustness", "--tol", "1e-6"], "--tol applies to --method paper only"),
        (["robustness", "--no-audit", "--eps-max", "3"], "--eps-max applies to the audit"),
        (["robustness", "--method", "paper", "--segments", "3"], "--segments applies to"),
        (
            ["learn", "ilc", "--example", "straight", "--avoidance-gain", "2"],
            "--avoidance-gain applies with --avoidance on only",
        ),
    ],
)
def test_an_option_that_would_be_ignored_is_refused(args, fragment):
    assert_bad_input(run_cli(*args), fragment)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["optimize", "-o", "nodir/x.csv"], "folder nodir does not exist"),
        (["optimize", "--outdir", ""], "--outdir: empty value"),
        (["optimize", "--outdir="], "--outdir: empty value"),
        (["optimize", "-o", ""], "-o: empty value"),
        (["learn", "rc", "--animation", "nodir/a.gif"], "folder nodir does not exist"),
    ],
)
def test_a_write_place_is_checked_before_the_work(tmp_path, args, fragment):
    assert_bad_input(run_cli(*args, cwd=tmp_path), fragment)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("substeps = true\n", "substeps: expected a whole number, got True"),
        ("payload = 0.5\n", "[payload]: expected a table, got 0.5"),
        ('flexible = "yes"\n', "[flexible]: expected a table, got 'yes'"),
        ('coulomb = ["0", "0"]\n', "coulomb: expected an array of numbers"),
    ],
)
def test_a_plant_value_of_the_wrong_type_is_refused(tmp_path, text, fragment):
    plant = _write(tmp_path / "plant.toml", text)
    assert_bad_input(run_cli("learn", "rc", "--plant", plant, "--cycles", "1"), fragment)


@pytest.mark.parametrize(
    ("address", "fragment"),
    [
        ("tcp://127.0.0.1:99999", "the port must be a number 1 to 65535"),
        ("tcp://127.0.0.1:port", "the port must be a number 1 to 65535"),
        ("tcp://127.0.0.1", "expected tcp://HOST:PORT"),
        ("127.0.0.1:8786", "expected tcp://HOST:PORT"),
    ],
)
def test_a_scheduler_that_cannot_exist_is_refused_at_once(tmp_path, address, fragment):
    # Before, Dask waited its 30 s connect timeout for a port beyond 65535.
    pytest.importorskip("distributed")
    sweep = _write(tmp_path / "s.toml", 'kind = "noop"\n')
    proc = run_cli("sweep", sweep, "--outdir", tmp_path / "out", "--scheduler", address)
    assert_bad_input(proc, fragment)


def test_an_overflowing_system_is_reported_without_warning_text(tmp_path):
    # An unstable A with entries of 1e3 over 10 s: the monodromy overflows.
    # Before, LAPACK's LinAlgError on inf was a traceback after RuntimeWarnings.
    import json

    import numpy as np

    system = tmp_path / "big.npz"
    np.savez(system, A=np.full((2, 2, 2), 1e3), t=np.array([0.0, 5.0]), period=np.array(10.0))
    proc = run_cli("floquet", "--system", system, "--json")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "", proc.stderr
    out = json.loads(proc.stdout)
    assert out["stable"] is False and out["spectral_radius"] is None


@pytest.mark.parametrize(
    ("move", "fragment"),
    [
        ("1e-6", "move 1e-06 s is shorter than the cycle's sample step 0.001 s"),
        ("1e6", "1e+09 samples is over the limit"),
    ],
)
def test_a_move_the_cycles_time_grid_cannot_hold_is_refused(tmp_path, move, fragment):
    # Before: 48 s of IPOPT on a 1 µs move, and a LinAlgError traceback for 1e6 s.
    import re
    from importlib.resources import files

    seed = files("repetita").joinpath("data/seed_task.toml").read_text(encoding="utf-8")
    text = re.sub(r"^move = \S+", f"move = {move}", seed, count=1, flags=re.M)
    task = _write(tmp_path / "task.toml", text)
    assert_bad_input(run_cli("optimize", task, "-o", tmp_path / "c.csv"), fragment)


def test_a_csv_with_a_byte_order_mark_reads_as_without(tmp_path, seed_cycle):
    # Spreadsheets write a BOM; it was read as part of the column name 't'.
    import json

    from repetita.formats import write_cycle_csv

    plain = write_cycle_csv(tmp_path / "c.csv", seed_cycle)
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    first, second = (json.loads(run_cli("floquet", p, "--json").stdout) for p in (plain, bom))
    assert first == second


def test_a_second_period_line_is_refused_not_ignored(tmp_path, seed_cycle):
    from repetita.formats import write_cycle_csv

    plain = write_cycle_csv(tmp_path / "c.csv", seed_cycle)
    lines = plain.read_text().splitlines(keepends=True)
    twice = _write(tmp_path / "twice.csv", lines[0] + "# period = 3.3\n" + "".join(lines[1:]))
    assert lines[0].startswith("# period")
    assert_bad_input(
        run_cli("floquet", twice), "line 2: a second '# period' line (the first is line 1)"
    )


@pytest.mark.parametrize("command", ["floquet", "simulate", "robustness"])
def test_an_input_only_cycle_too_long_to_sample_is_refused_up_front(tmp_path, command):
    # A 1e6 s period reached 7.9 GB and a MemoryError in floquet and simulate.
    cycle = _write(tmp_path / "inp.csv", "# period = 1e6\nt,u1,u2\n0,0,0\n1,0.1,0\n")
    proc = run_cli(command, cycle, cwd=tmp_path)
    assert_bad_input(proc, "an input-only cycle of period 1e+06 s at 0.001 s steps: 1e+09 samples")


def test_an_example_path_on_another_arm_names_its_start_posture():
    # Before: "q0 needs 2 angles", naming nothing the user typed.
    proc = run_cli("learn", "ilc", "--example", "straight", "--model", "scara")
    assert_bad_input(
        proc, "starts from the 3-joint posture of seed 002; for this 2-joint arm give --q0"
    )
