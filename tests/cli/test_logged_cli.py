"""``repetita learn rc|ilc --log DIR``: the hardware workflow through the real command.

The simulation mode writes its trials with ``--write-logs``; the log mode
replays them and must write the same next feedforward as the simulation
learned. Both files are written with ``repr`` (exact float64 round trip), and
the replay repeats the same operations, so they are compared for equality to
1e-12 of the largest value (room for a change of BLAS summation order only).
"""

import importlib.util
import json
import shutil

import numpy as np
import pytest

from repetita.models.robot_data import bundled_robot, example_robot_dir
from tests.cli.helpers import assert_bad_input, run_cli

REL = 1e-12  # see the module docstring


def _csv(path, skip):
    return np.loadtxt(path, delimiter=",", skiprows=skip, comments="#")


@pytest.fixture(scope="module")
def rc_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("rc_logged")
    runs = {}
    for law in ("seed", "model"):
        logs, out = root / f"logs-{law}", root / f"out-{law}"
        sim = run_cli(
            "learn", "rc", "--law", law, "--cycles", "3", "--open-loop-cycles", "1",
            "--write-logs", logs, "--outdir", out, "--no-plots", "--json",
        )  # fmt: skip
        # Three cycles are not a converged run (exit 4); the logs and the folder are written.
        assert sim.returncode == 4, sim.stderr
        runs[law] = (logs, out)
    return runs


@pytest.mark.parametrize("law", ["seed", "model"])
def test_rc_log_replay_writes_the_learned_input(rc_runs, law, tmp_path):
    logs, out = rc_runs[law]
    assert sorted(p.name for p in logs.iterdir()) == [
        "plant.toml", "trial_000.csv", "trial_001.csv", "trial_002.csv"
    ]  # fmt: skip
    nxt = tmp_path / "next.csv"
    proc = run_cli("learn", "rc", "--law", law, "--log", logs, "-o", nxt, "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["output"] == str(nxt) and data["cycles"] == 3 and data["next_cycle"] == 3
    assert nxt.read_text().splitlines()[0] == "t,ff1,ff2"
    # The simulation's learned input (learned_input.csv: '# period', then t,u1,u2).
    learned = _csv(out / "learned_input.csv", 2)
    got = _csv(nxt, 1)
    np.testing.assert_array_equal(got[:, 0], learned[:, 0])
    np.testing.assert_allclose(got[:, 1:], learned[:, 1:], rtol=0, atol=REL * 24)
    history = json.loads((out / "history.json").read_text())
    for key in ("rms_angle_error_rad", "rms_velocity_error_rad_s"):
        np.testing.assert_allclose(data[key], history[key], rtol=REL)


def test_ilc_log_replay_writes_the_learned_feedforward(tmp_path):
    from repetita.ilc.run import run_ilc
    from repetita.models import deluca3r
    from repetita.paths import example_path
    from repetita.plants.model_ilc import RedundantArmPlant

    logs = tmp_path / "logs"
    sim = run_cli("learn", "ilc", "--example", "straight", "--trials", "4",
                  "--write-logs", logs, "--json")  # fmt: skip
    # Four trials of the seed's law do not reach 1/10 of trial 1 (exit 4); the logs are written.
    assert sim.returncode == 4, sim.stderr
    nxt = tmp_path / "next.csv"
    proc = run_cli("learn", "ilc", "--example", "straight", "--log", logs, "-o", nxt, "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    sim_data = json.loads(sim.stdout)
    for key in ("rms_error_m", "rms_tangential_m", "rms_normal_m"):
        np.testing.assert_allclose(data[key], sim_data[key], rtol=REL)
    # The simulation does not write its next feedforward; the same run in
    # process gives it (the CLI and the library share run_ilc).
    direct = run_ilc(RedundantArmPlant(deluca3r(), example_path("straight")), "deluca", 4)
    ff = direct.history.feedforward
    np.testing.assert_allclose(_csv(nxt, 1)[:, 1:], ff, rtol=0, atol=REL * np.abs(ff).max())


@pytest.mark.skipif(
    importlib.util.find_spec("pinocchio") is None or example_robot_dir() is None,
    reason="the Panda needs Pinocchio and example-robot-data",
)
def test_spatial_ilc_log_replay_writes_the_learned_feedforward(tmp_path):
    # The Panda on the tilted circle: the log holds outputs x, y, z and three
    # feedforward columns (tangential, normal, binormal); the replay gives the
    # simulation's errors and the feedforward the library learns.
    from repetita.ilc.run import run_ilc
    from repetita.models import Arm, load_params
    from repetita.paths import circle3d_path, rest_configuration
    from repetita.plants.cartesian import default_gains
    from repetita.plants.model_ilc import RedundantArmPlant

    model = str(bundled_robot("panda.toml"))
    base = ("learn", "ilc", "--model", model, "--example", "circle3d")
    logs = tmp_path / "logs"
    sim = run_cli(*base, "--trials", "3", "--write-logs", logs, "--json")
    # Three trials of the seed's law are not converged (exit 4); the logs are written.
    assert sim.returncode == 4, sim.stderr
    assert 'outputs = ["x", "y", "z"]' in (logs / "plant.toml").read_text()
    nxt = tmp_path / "next.csv"
    proc = run_cli(*base, "--log", logs, "-o", nxt, "--json")
    assert proc.returncode == 0, proc.stderr
    data, sim_data = json.loads(proc.stdout), json.loads(sim.stdout)
    for key in ("rms_error_m", "rms_tangential_m", "rms_normal_m", "rms_binormal_m"):
        np.testing.assert_allclose(data[key], sim_data[key], rtol=REL)
    panda = Arm(load_params(model))
    path = circle3d_path()
    q0 = rest_configuration(panda, path.position(np.array([0.0]))[0])
    direct = run_ilc(RedundantArmPlant(panda, path, default_gains(panda), q0), "deluca", 3)
    ff = direct.history.feedforward
    assert ff.shape[1] == 3
    np.testing.assert_allclose(_csv(nxt, 1)[:, 1:], ff, rtol=0, atol=REL * np.abs(ff).max())
    # A planar log does not fit the spatial arm, nor the spatial log the planar arm.
    planar = tmp_path / "planar"
    planar.mkdir()
    (planar / "plant.toml").write_text('resets = true\noutputs = ["x", "y"]\nunits = ["m", "m"]\n')
    assert_bad_input(
        run_cli(*base, "--log", planar, "-o", tmp_path / "n.csv"),
        "ILC on this spatial arm needs outputs ['x', 'y', 'z']",
    )
    assert_bad_input(
        run_cli("learn", "ilc", "--example", "straight", "--log", logs, "-o", tmp_path / "n.csv"),
        "ILC on this planar arm needs outputs ['x', 'y']",
    )


def test_empty_log_gives_the_first_feedforward(tmp_path):
    (tmp_path / "plant.toml").write_text(
        'resets = false\noutputs = ["q1", "q2", "qd1", "qd2"]\n'
        'units = ["rad", "rad", "rad/s", "rad/s"]\ndelay = 1\n'
    )
    nxt = tmp_path / "ff0.csv"
    proc = run_cli("learn", "rc", "--log", tmp_path, "-o", nxt, "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["next_cycle"] == 0
    from repetita.cycles import seed_cycle
    from repetita.plants.model_rc import ScaraPlant

    # Trial 0 is the nominal model's input, the one the simulated plant starts from.
    expected = ScaraPlant(seed_cycle()).initial_feedforward()
    np.testing.assert_allclose(_csv(nxt, 1)[:, 1:], expected, rtol=0, atol=1e-12)


# -- bad logs and bad options: exit 2, one line, no traceback, no output overwritten ------


@pytest.fixture
def seed_log(rc_runs, tmp_path):
    logs = tmp_path / "logs"
    shutil.copytree(rc_runs["seed"][0], logs)
    return logs


def _edit_cell(path, row, column, value):
    lines = path.read_text().splitlines()
    j = lines[0].split(",").index(column)
    cells = lines[row].split(",")
    cells[j] = value(cells[j])
    lines[row] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


def _replay(logs, tmp_path, *extra):
    nxt = tmp_path / "next.csv"
    nxt.write_text("good\n")
    proc = run_cli("learn", "rc", "--law", "seed", "--log", logs, "-o", nxt, *extra)
    return proc, nxt


def test_feedforward_other_than_proposed(seed_log, tmp_path):
    # The hardware ran 0.05 V more on one sample of cycle 2 than was proposed.
    _edit_cell(seed_log / "trial_001.csv", 400, "ff1", lambda c: repr(float(c) + 0.05))
    proc, nxt = _replay(seed_log, tmp_path)
    assert_bad_input(proc, "trial_001.csv: logged ff1 differs from the proposed feedforward")
    assert nxt.read_text() == "good\n"


def test_missing_trial_file(seed_log, tmp_path):
    (seed_log / "trial_001.csv").unlink()
    proc, nxt = _replay(seed_log, tmp_path)
    assert_bad_input(proc, "trial_001.csv: trial file not found")
    assert nxt.read_text() == "good\n"


def test_nan_in_a_logged_output(seed_log, tmp_path):
    _edit_cell(seed_log / "trial_002.csv", 10, "y2", lambda c: "nan")
    proc, nxt = _replay(seed_log, tmp_path)
    assert_bad_input(proc, "column 'y2': NaN or infinite value")
    assert nxt.read_text() == "good\n"


def test_replay_with_other_gains(seed_log, tmp_path):
    # The log came from Table 2's gains; 10 % higher gains propose other inputs.
    proc, _ = _replay(seed_log, tmp_path, "--gain-scale", "1.1")
    assert_bad_input(proc, "trial_001.csv: logged ff")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--cycles", "5"), "--cycles applies to simulation"),
        (("--plant", "p.toml"), "--plant applies to simulation"),
        (("--ff-rtol", "-1"), "--ff-rtol must be non-negative"),
    ],
)
def test_rc_log_bad_options(seed_log, tmp_path, args, needle):
    proc, _ = _replay(seed_log, tmp_path, *args)
    assert_bad_input(proc, needle)


def test_rc_log_needs_output_and_an_rc_log(seed_log, tmp_path):
    assert_bad_input(run_cli("learn", "rc", "--log", seed_log), "--log needs -o/--output")
    toml = seed_log / "plant.toml"
    toml.write_text(toml.read_text().replace("resets = false", "resets = true"))
    proc, _ = _replay(seed_log, tmp_path)
    assert_bad_input(proc, "resets = true is an ILC log")
    toml.unlink()
    proc, _ = _replay(seed_log, tmp_path)
    assert_bad_input(proc, "plant.toml: file not found")


def test_ilc_log_bad_input(seed_log, tmp_path):
    base = ("learn", "ilc", "--example", "straight", "--log", seed_log, "-o", tmp_path / "n.csv")
    assert_bad_input(run_cli(*base), "resets = false is a repetitive-control log")
    assert_bad_input(run_cli(*base, "--method", "pd"), "--method pd needs the error rate")
    assert_bad_input(run_cli(*base, "--trials", "3"), "--trials applies to simulation")
    proc = run_cli("learn", "ilc", "--example", "straight", "-o", tmp_path / "n.csv")
    assert_bad_input(proc, "-o/--output applies to --log only")


def test_write_logs_refuses_a_folder_with_trials(seed_log):
    before = (seed_log / "trial_000.csv").read_text()
    proc = run_cli("learn", "rc", "--cycles", "1", "--write-logs", seed_log, "--json")
    assert_bad_input(proc, "already holds trial files")
    assert (seed_log / "trial_000.csv").read_text() == before
