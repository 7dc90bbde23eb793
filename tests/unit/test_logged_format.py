"""The logged-trial format and the checks of :class:`LoggedPlant` (repetita.hardware)."""

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.hardware import (
    FEEDFORWARD_RTOL,
    LoggedPlant,
    LogInfo,
    next_feedforward,
    read_log_info,
    read_trial_csv,
    trial_path,
    write_feedforward_csv,
    write_log,
    write_log_info,
    write_trial_csv,
)
from repetita.plants.protocol import Trial

N, M, K = 25, 2, 3


def _trial(index, rng, feedback=True):
    t = np.arange(N) * 0.01
    return Trial(
        index=index,
        t=t,
        feedforward=rng.normal(size=(N, M)) * 3.0,
        feedback=rng.normal(size=(N, M)) if feedback else np.zeros((N, M)),
        y=rng.normal(size=(N, K)),
        y_ref=np.zeros((N, K)),
    )


@pytest.fixture
def log(tmp_path):
    rng = np.random.default_rng(0)
    trials = [_trial(k, rng) for k in range(3)]
    write_log(tmp_path, LogInfo(True, ("a", "b", "c"), ("m", "m", "rad")), trials)
    return tmp_path, trials


def _plant(folder, **kw):
    return LoggedPlant(folder, np.arange(N) * 0.01, np.zeros((N, K)), **kw)


def test_trial_csv_round_trips_exactly(tmp_path):
    # repr() is the shortest text that parses back to the same float64, so the
    # round trip is exact: no tolerance.
    rng = np.random.default_rng(1)
    tr = _trial(0, rng)
    t, ff, y, fb = read_trial_csv(write_trial_csv(tmp_path / "x.csv", tr), K)
    for a, b in ((t, tr.t), (ff, tr.feedforward), (y, tr.y), (fb, tr.feedback)):
        np.testing.assert_array_equal(a, b)


def test_zero_feedback_is_left_out(tmp_path):
    tr = _trial(0, np.random.default_rng(2), feedback=False)
    path = write_trial_csv(tmp_path / "x.csv", tr)
    assert path.read_text().splitlines()[0] == "t,ff1,ff2,y1,y2,y3"
    assert read_trial_csv(path, K)[3] is None


def test_feedforward_csv_has_only_t_and_ff(tmp_path):
    ff = np.arange(2 * N, dtype=float).reshape(N, 2)
    path = write_feedforward_csv(tmp_path / "next.csv", np.arange(N) * 0.01, ff)
    lines = path.read_text().splitlines()
    assert lines[0] == "t,ff1,ff2" and len(lines) == N + 1
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 1:], ff)


def test_plant_toml_round_trips(tmp_path):
    info = LogInfo(False, ("q1", "qd1"), ("rad", "rad/s"), delay=2)
    write_log_info(tmp_path, info)
    assert read_log_info(tmp_path) == info


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ('resets = true\noutputs = ["x"]\nunits = ["m"]\nspeed = 1\n', "unknown key 'speed'"),
        ('outputs = ["x"]\nunits = ["m"]\n', "'resets' is missing"),
        ('resets = "yes"\noutputs = ["x"]\nunits = ["m"]\n', "resets must be true or false"),
        ('resets = true\noutputs = ["x", "y"]\nunits = ["m"]\n', "2 outputs but 1 units"),
        ('resets = true\noutputs = ["x"]\nunits = ["m"]\ndelay = -1\n', "delay"),
    ],
)
def test_bad_plant_toml_is_named(tmp_path, text, needle):
    (tmp_path / "plant.toml").write_text(text)
    with pytest.raises(InputError, match="plant.toml") as exc:
        read_log_info(tmp_path)
    assert needle in str(exc.value)


def test_replay_returns_the_logged_trials(log):
    folder, trials = log
    plant = _plant(folder)
    assert plant.resets and plant.n_trials == 3
    np.testing.assert_array_equal(plant.initial_feedforward(), trials[0].feedforward)
    got = plant.run(trials[2].feedforward, 2)
    assert got.index == 2
    np.testing.assert_array_equal(got.y, trials[2].y)
    np.testing.assert_array_equal(got.feedback, trials[2].feedback)


def test_feedforward_check_sits_at_the_stated_tolerance(log):
    # The check is |logged - proposed| <= rtol * max|proposed| + atol: half the
    # tolerance passes, twice the tolerance is refused, on one sample.
    folder, trials = log
    plant = _plant(folder)
    ff = trials[1].feedforward
    tol = FEEDFORWARD_RTOL * np.abs(ff).max() + plant.atol
    near = ff.copy()
    near[7, 1] += 0.5 * tol
    plant.run(near, 1)
    far = ff.copy()
    far[7, 1] += 2.0 * tol
    with pytest.raises(InputError, match=r"trial_001\.csv: logged ff2 differs") as exc:
        plant.run(far, 1)
    assert "\n" not in str(exc.value)


def test_seven_significant_digits_pass_the_default_tolerance(tmp_path):
    # A controller that logs its command with %.7g is off by at most 5e-7 of
    # each value (half a unit in the 7th digit), below FEEDFORWARD_RTOL = 1e-6
    # of the largest value: such a log replays.
    rng = np.random.default_rng(3)
    tr = _trial(0, rng)
    write_log_info(tmp_path, LogInfo(True, ("a", "b", "c"), ("m", "m", "m")))
    rows = np.column_stack([tr.t, tr.feedforward, tr.y])
    text = "t,ff1,ff2,y1,y2,y3\n" + "\n".join(",".join(f"{v:.7g}" for v in r) for r in rows)
    trial_path(tmp_path, 0).write_text(text + "\n")
    _plant(tmp_path).run(tr.feedforward, 0)
    # The same log against a proposal 1e-5 (relative) away is refused.
    with pytest.raises(InputError, match="differs"):
        _plant(tmp_path).run(tr.feedforward * (1 + 1e-5), 0)


def test_missing_trial_file_is_named(log):
    folder, trials = log
    with pytest.raises(InputError, match=r"trial_003\.csv: trial file not found"):
        _plant(folder).run(trials[2].feedforward, 3)
    trial_path(folder, 1).unlink()
    with pytest.raises(InputError, match=r"trial_001\.csv: trial file not found"):
        _ = _plant(folder).n_trials


@pytest.mark.parametrize("column", ["ff2", "y3", "fb1", "t"])
def test_nan_is_named_with_file_and_column(log, column):
    folder, trials = log
    path = trial_path(folder, 2)
    lines = path.read_text().splitlines()
    j = lines[0].split(",").index(column)
    cells = lines[5].split(",")
    cells[j] = "nan"
    lines[5] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        InputError, match=rf"trial_002\.csv: line 6, column '{column}': NaN or infinite value"
    ):
        _plant(folder).run(trials[2].feedforward, 2)


def test_missing_and_unknown_columns_are_named(log):
    folder, _ = log
    path = trial_path(folder, 0)
    header, *rows = path.read_text().splitlines()
    path.write_text("\n".join([header.replace("y3", "z3"), *rows]) + "\n")
    with pytest.raises(InputError, match=r"trial_000\.csv: column 'y3' is missing"):
        _plant(folder).read(0)
    path.write_text("\n".join([header + ",y4", *(r + ",0.0" for r in rows)]) + "\n")
    with pytest.raises(InputError, match=r"trial_000\.csv: unknown column 'y4'"):
        _plant(folder).read(0)


def test_other_time_grid_is_refused(log):
    folder, _ = log
    plant = LoggedPlant(folder, np.arange(N) * 0.02, np.zeros((N, K)))
    with pytest.raises(InputError, match=r"trial_000\.csv: column 't' differs"):
        plant.read(0)
    shorter = LoggedPlant(folder, np.arange(N - 1) * 0.01, np.zeros((N - 1, K)))
    with pytest.raises(InputError, match="samples, the reference has"):
        shorter.read(0)


def test_frame_rotates_the_error(log):
    folder, trials = log
    phi = np.linspace(0, 1, N)
    c, s = np.cos(phi), np.sin(phi)
    R = np.zeros((N, K, K))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, s, -s, c, 1
    y_ref = np.ones((N, K))
    tr = LoggedPlant(folder, np.arange(N) * 0.01, y_ref, frame=R).read(1)
    e = y_ref - trials[1].y
    expected = np.column_stack([c * e[:, 0] + s * e[:, 1], -s * e[:, 0] + c * e[:, 1], e[:, 2]])
    np.testing.assert_allclose(tr.extras["task_error"], expected, rtol=0, atol=1e-15)


def test_no_trial_logged(tmp_path):
    write_log_info(tmp_path, LogInfo(True, ("a", "b", "c"), ("m", "m", "m")))

    class Never:
        def update(self, trial):
            raise AssertionError("no trial to learn from")

    with pytest.raises(InputError, match="no trial logged"):
        next_feedforward(_plant(tmp_path), Never())


def test_write_log_refuses_a_folder_with_trials(log):
    folder, trials = log
    before = trial_path(folder, 0).read_text()
    with pytest.raises(InputError, match="already holds trial files"):
        write_log(folder, LogInfo(True, ("a", "b", "c"), ("m", "m", "m")), trials[:1])
    assert trial_path(folder, 0).read_text() == before
