"""Property tests of every reader of user files: a damaged file is read or refused in one line.

Each test starts from a valid file, damages it at random (a number replaced by
a nasty value, a character changed, a line dropped or repeated, the file cut
short, bytes flipped) and reads it back. The reader must either return a
result or raise :class:`~repetita.errors.InputError` with a one-line message
that names the file; any other exception is a traceback a user would see.
The number of examples is kept small so that the whole module runs in well
under a minute.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tests.fuzzing import examples

from repetita.errors import InputError

#: Values that break constructors: signs, zeros, non-finite, huge and tiny
#: magnitudes, wrong types (TOML strings, arrays, booleans, tables).
NASTY = (
    "-1",
    "0",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e-308",
    "1e400",
    '"x"',
    "[]",
    "[1, 2, 3]",
    "true",
    "{}",
    "",
    "0x10",
    "1_000",
)
_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")

_edit = st.one_of(
    st.tuples(st.just("number"), st.integers(0, 10_000), st.sampled_from(NASTY)),
    st.tuples(
        st.just("char"),
        st.integers(0, 10_000),
        st.sampled_from(list(",.-e#=[]\"'\n\t x0\x00é")),
    ),
    st.tuples(st.just("drop_line"), st.integers(0, 10_000), st.just("")),
    st.tuples(st.just("repeat_line"), st.integers(0, 10_000), st.just("")),
    st.tuples(st.just("cut"), st.integers(0, 10_000), st.just("")),
    st.tuples(st.just("insert"), st.integers(0, 10_000), st.text(max_size=8)),
)
edits = st.lists(_edit, min_size=1, max_size=3)
#: Few examples (CI time), no deadline (the first example compiles CasADi functions).
fuzz = settings(
    max_examples=examples(40),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


def damage(text: str, changes) -> str:
    """Apply the edits to ``text``; positions wrap around its length."""
    for kind, pos, value in changes:
        if kind == "number":
            hits = list(_NUMBER.finditer(text))
            if hits:
                m = hits[pos % len(hits)]
                text = text[: m.start()] + value + text[m.end() :]
        elif kind in ("drop_line", "repeat_line"):
            lines = text.splitlines(keepends=True)
            if lines:
                k = pos % len(lines)
                lines[k : k + 1] = [] if kind == "drop_line" else [lines[k]] * 2
                text = "".join(lines)
        elif kind == "cut":
            text = text[: pos % (len(text) + 1)]
        elif kind == "char" and text:
            k = pos % len(text)
            text = text[:k] + value + text[k + 1 :]
        elif kind == "insert":
            k = pos % (len(text) + 1)
            text = text[:k] + value + text[k:]
    return text


def read_or_refuse(read, path):
    """Call ``read(path)``: a result, or an InputError in one line naming the file."""
    try:
        return read(path)
    except InputError as exc:
        msg = str(exc)
        assert "\n" not in msg, msg
        assert msg.strip(), "empty message"
        assert "np.float64" not in msg, msg
        assert path.name in msg, msg
        return None


#: Keys that files count from 1 and the objects from 0 (docs/robustness.md).
ONE_BASED = ("joint", "row", "col")


def assert_file_values(obj, mapping, where="file"):
    """Every value of the (parsed) file that ``obj`` has an attribute for is that value.

    Numbers must be finite and equal (a scalar of the file may fill a tuple);
    tables recurse into the attribute, arrays of tables into its items.
    """
    for key, value in mapping.items():
        if not hasattr(obj, key):
            continue
        attr, at = getattr(obj, key), f"{where}.{key}"
        if isinstance(value, dict):
            assert_file_values(attr, value, at)
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            assert len(attr) == len(value), at
            for item, table in zip(attr, value):
                assert_file_values(item, table, at)
        elif isinstance(value, str):
            assert attr == value, (at, attr, value)
        elif isinstance(value, bool):
            assert attr is value, (at, attr, value)
        else:
            got = np.asarray(attr, float)
            want = np.asarray(value, float) - (1 if key in ONE_BASED else 0)
            assert np.all(np.isfinite(got)), (at, attr)
            assert got.shape == want.shape or want.ndim == 0, (at, attr, value)
            np.testing.assert_array_equal(got, np.broadcast_to(want, got.shape), err_msg=at)


def parsed_toml(path):
    """The file as tomllib reads it, or None when it is not valid TOML."""
    import tomllib

    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        return None


def csv_columns(text: str) -> dict[str, np.ndarray]:
    """The columns of a CSV by header name, read with the csv module (comments skipped)."""
    import csv
    import io

    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    header, body = rows[0], rows[1:]
    assert all(len(r) == len(header) for r in body), "ragged rows accepted"
    return {name: np.array([float(r[j]) for r in body]) for j, name in enumerate(header)}


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --- cycle CSV -----------------------------------------------------------------


@pytest.fixture(scope="module")
def cycle_text(scara_arm):
    """A small smooth trajectory cycle (24 samples), written by ``write_cycle_csv``."""
    import tempfile
    from pathlib import Path

    from repetita.cycles import joint_trajectory
    from repetita.formats import write_cycle_csv

    T = 1.2
    t = np.arange(24) * (T / 24)
    w = 2 * np.pi / T
    q = np.column_stack([0.4 + 0.1 * np.sin(w * t), 0.1 + 0.05 * np.cos(w * t)])
    qd = np.column_stack([0.1 * w * np.cos(w * t), -0.05 * w * np.sin(w * t)])
    cycle = joint_trajectory(scara_arm, t, q, qd, period=T)
    with tempfile.TemporaryDirectory() as d:
        path = write_cycle_csv(Path(d) / "c.csv", cycle)
        return path.read_text()


@fuzz
@given(changes=edits)
def test_cycle_csv(tmp_path, scara_arm, cycle_text, changes):
    from repetita.cycles import Cycle
    from repetita.formats import read_cycle_csv

    path = _write(tmp_path, "cycle.csv", damage(cycle_text, changes))
    out = read_or_refuse(lambda p: read_cycle_csv(p, scara_arm), path)
    assert out is None or isinstance(out, Cycle)


# --- path CSV ------------------------------------------------------------------

PATH_TEXT = "# a straight move\nt,x,y\n" + "".join(
    f"{k / 7:.6g},{0.3 + 0.1 * k / 7:.6g},{0.2:.6g}\n" for k in range(8)
)


@fuzz
@given(changes=edits)
def test_path_csv(tmp_path, changes):
    from repetita.paths import csv_path

    path = _write(tmp_path, "path.csv", damage(PATH_TEXT, changes))
    out = read_or_refuse(csv_path, path)
    if out is not None:
        assert np.all(np.isfinite(out.position(np.linspace(0, out.duration, 5))))


# --- system .npz ---------------------------------------------------------------


def _load_system(path):
    from repetita.formats import load_system_npz

    return load_system_npz(path)


@fuzz
@given(
    flips=st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), max_size=4),
    cut=st.integers(0, 10_000) | st.none(),
)
def test_system_npz_bytes(tmp_path, flips, cut):
    t = np.linspace(0, 1.5, 6, endpoint=False)
    A = np.repeat(np.array([[0.0, 1.0], [-2.0, -0.5]])[None], 6, axis=0)
    good = tmp_path / "good.npz"
    np.savez(good, t=t, A=A, period=1.5)
    data = bytearray(good.read_bytes())
    for pos, byte in flips:
        data[pos % len(data)] = byte
    if cut is not None:
        data = data[: cut % (len(data) + 1)]
    path = tmp_path / "sys.npz"
    path.write_bytes(bytes(data))
    out = read_or_refuse(_load_system, path)
    if out is not None:
        # The archive's checksums passed: what was read is what was written.
        system, arrays = out
        assert system.period == 1.5 and system.n == 2
        np.testing.assert_array_equal(arrays["t"], t)
        np.testing.assert_array_equal(system.A(np.array([0.1, 1.4])), A[:2])


_shapes = st.lists(st.integers(0, 3), min_size=0, max_size=4).map(tuple)
_dtypes = st.sampled_from(["f8", "f4", "i4", "c16", "U3", "b1"])


@fuzz
@given(
    t_shape=_shapes,
    a_shape=_shapes,
    period=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just([1.0, 2.0])),
    dtype=_dtypes,
    extra=st.booleans(),
)
def test_system_npz_arrays(tmp_path, t_shape, a_shape, period, dtype, extra):
    arrays = {
        "t": np.linspace(0, 1, int(np.prod(t_shape)) or 0).reshape(t_shape).astype(dtype),
        "A": np.ones(a_shape, dtype=dtype),
        "period": np.asarray(period),
    }
    if extra:
        arrays["bounds"] = np.ones(2)
    path = tmp_path / "sys.npz"
    np.savez(path, **arrays)
    out = read_or_refuse(_load_system, path)
    if out is not None:
        system, _ = out
        t, A = arrays["t"].astype(float), arrays["A"].astype(float)
        assert t.ndim == 1 and A.shape == (len(t), system.n, system.n)
        assert system.period == float(np.ravel(period)[0]) and np.isfinite(system.period)
        # At its own sample times the interpolated A(t) is the file's A.
        got = system.A(t)
        assert np.all(np.isfinite(got))
        np.testing.assert_array_equal(got, A)


def test_an_npy_file_is_refused_in_one_line(tmp_path):
    path = tmp_path / "x.npy"
    np.save(path, np.zeros(3))
    with pytest.raises(InputError, match=r"x\.npy: a single array \(\.npy\)"):
        _load_system(path)


# --- TOML files: model, task, plant, uncertainty, log ---------------------------


@pytest.fixture(scope="module")
def model_text():
    import tomli_w

    from repetita.models.loader import params_to_mapping
    from repetita.models.presets import scara_params

    return tomli_w.dumps(params_to_mapping(scara_params()))


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(changes=edits)
def test_model_toml(tmp_path, model_text, changes):
    from repetita.models.loader import load_arm

    path = _write(tmp_path, "arm.toml", damage(model_text, changes))
    arm = read_or_refuse(load_arm, path)
    if arm is not None:
        assert_file_values(arm.params, parsed_toml(path))
        M = np.reshape(arm.mass_matrix(np.zeros(arm.n)), (arm.n, arm.n))
        assert np.all(np.isfinite(M)) and np.all(np.linalg.eigvalsh(M) > 0)


@pytest.fixture(scope="module")
def task_text():
    from importlib.resources import files

    return files("repetita.data").joinpath("seed_task.toml").read_text()


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(changes=edits)
def test_task_toml(tmp_path, task_text, changes):
    from repetita.design.optimize import check_task
    from repetita.design.task import load_task

    path = _write(tmp_path, "task.toml", damage(task_text, changes))

    def read(p):
        # As `repetita optimize` does: read, then check before designing.
        check_task(task := load_task(p), str(p))
        return task

    task = read_or_refuse(read, path)
    if task is not None:
        assert_file_values(task, parsed_toml(path))
        assert all(len(w.q) == task.params.n for w in task.waypoints)


@pytest.fixture(scope="module")
def plant_text():
    import dataclasses

    import tomli_w

    from repetita.plants.rc_params import ScaraPlantParams
    from repetita.writers.design import _toml_safe

    return tomli_w.dumps(_toml_safe(dataclasses.asdict(ScaraPlantParams())))


@fuzz
@given(changes=edits)
def test_plant_toml(tmp_path, plant_text, changes):
    from repetita.config import load_toml
    from repetita.plants.rc_params import plant_params_from_mapping

    path = _write(tmp_path, "plant.toml", damage(plant_text, changes))
    out = read_or_refuse(lambda p: plant_params_from_mapping(load_toml(p), str(p)), path)
    if out is not None:
        assert_file_values(out, parsed_toml(path))


#: The ILC plant file of a spatial chain (docs/ilc.md): seven entries per list.
ILC_PLANT_TEXT = (
    "mass_scale = [1.1, 0.9, 1.1, 0.9, 1.1, 0.9, 1.1]\n"
    "inertia_scale = [0.9, 1.1, 0.9, 1.1, 0.9, 1.1, 0.9]\n"
    "extra_stiffness = [6.0, -6.0, 6.0, -6.0, 2.0, -2.0, 2.0]\n"
    "damping_scale = [1.2, 0.8, 1.2, 0.8, 1.2, 0.8, 1.2]\n"
)


@fuzz
@given(changes=edits)
def test_ilc_plant_toml(tmp_path, changes):
    # Read as `learn ilc --plant` does: a result with finite per-joint lists, or one line.
    from repetita.config import load_toml
    from repetita.plants.ilc_params import ILCPlantParams, ilc_plant_params_from_mapping

    path = _write(tmp_path, "plant.toml", damage(ILC_PLANT_TEXT, changes))
    out = read_or_refuse(lambda p: ilc_plant_params_from_mapping(load_toml(p), str(p)), path)
    assert out is None or isinstance(out, ILCPlantParams)
    if out is not None:
        for name in ("mass_scale", "inertia_scale", "extra_stiffness", "damping_scale"):
            values = getattr(out, name)
            assert all(isinstance(v, float) and np.isfinite(v) for v in values), (name, values)


UNCERTAINTY_TEXT = (
    '[[parameters]]\nkind = "stiffness"\njoint = 1\nbound = 0.3\n\n'
    '[[parameters]]\nkind = "damping"\njoint = 2\nbound = 0.1\n\n'
    '[[parameters]]\nkind = "matrix"\nrow = 3\ncol = 1\nbound = 0.5\n'
)


@fuzz
@given(changes=edits)
def test_uncertainty_toml(tmp_path, changes):
    from repetita.robust.uncertainty import load_uncertainty

    path = _write(tmp_path, "u.toml", damage(UNCERTAINTY_TEXT, changes))

    def read(p):
        # As `repetita robustness` does: read, then fit it to the SCARA (4 states, 2 joints).
        unc = load_uncertainty(p)
        unc.check(4, 2, str(p))
        return unc

    unc = read_or_refuse(read, path)
    if unc is not None:
        assert_file_values(unc, parsed_toml(path))
        assert all(par.bound > 0 for par in unc.parameters)


# --- logged trials ---------------------------------------------------------------


@pytest.fixture(scope="module")
def log_texts(tmp_path_factory):
    from repetita.hardware import LogInfo, trial_path, write_log
    from repetita.plants.protocol import Trial

    folder = tmp_path_factory.mktemp("log")
    t = np.arange(16) * 0.01
    ff = np.column_stack([np.sin(t), np.cos(t)])
    y = np.column_stack([t, 2 * t])
    trial = Trial(0, t, ff, np.zeros_like(ff), y, y + 0.01)
    write_log(folder, LogInfo(True, ("x", "y"), ("m", "m")), [trial])
    return (folder / "plant.toml").read_text(), trial_path(folder, 0).read_text()


@pytest.fixture(scope="module")
def log_texts_3d(tmp_path_factory):
    """A spatial ILC log: outputs x, y, z, three feedforward and feedback columns."""
    from repetita.cli.learn_ilc import ilc_outputs
    from repetita.hardware import LogInfo, trial_path, write_log
    from repetita.plants.protocol import Trial

    folder = tmp_path_factory.mktemp("log3d")
    t = np.arange(16) * 0.01
    ff = np.column_stack([np.sin(t), np.cos(t), t**2])
    y = np.column_stack([t, 2 * t, 0.5 - t])
    trial = Trial(0, t, ff, 0.1 * ff, y, y + 0.01)
    write_log(folder, LogInfo(True, *ilc_outputs(3)), [trial])
    return (folder / "plant.toml").read_text(), trial_path(folder, 0).read_text(), y + 0.01


@fuzz
@given(changes=edits)
def test_log_plant_toml(tmp_path, log_texts, changes):
    from repetita.hardware import read_log_info

    _write(tmp_path, "plant.toml", damage(log_texts[0], changes))
    try:
        read_log_info(tmp_path)
    except InputError as exc:
        assert "\n" not in str(exc) and "plant.toml" in str(exc), str(exc)


@fuzz
@given(changes=edits)
def test_log_trial_csv(tmp_path, log_texts, changes):
    from repetita.hardware import read_trial_csv

    path = _write(tmp_path, "trial_000.csv", damage(log_texts[1], changes))
    out = read_or_refuse(lambda p: read_trial_csv(p, 2), path)
    if out is not None:
        t, ff, y, fb = out
        cols = csv_columns(path.read_text(encoding="utf-8"))
        assert ff.shape == (len(t), 2) and y.shape == (len(t), 2) and fb is None
        np.testing.assert_array_equal(t, cols["t"])
        np.testing.assert_array_equal(ff, np.column_stack([cols["ff1"], cols["ff2"]]))
        np.testing.assert_array_equal(y, np.column_stack([cols["y1"], cols["y2"]]))
        assert np.all(np.isfinite(t)) and np.all(np.isfinite(ff)) and np.all(np.isfinite(y))


@fuzz
@given(changes=edits)
def test_log_plant_toml_3d(tmp_path, log_texts_3d, changes):
    from repetita.hardware import read_log_info

    _write(tmp_path, "plant.toml", damage(log_texts_3d[0], changes))
    try:
        info = read_log_info(tmp_path)
    except InputError as exc:
        assert "\n" not in str(exc) and "plant.toml" in str(exc), str(exc)
    else:
        assert len(info.units) == len(info.outputs)


@fuzz
@given(changes=edits)
def test_log_trial_csv_3d(tmp_path, log_texts_3d, changes):
    # The spatial trial through the replay's reader (LoggedPlant.read: columns, the
    # time grid, the task-frame error): a result of the right shape, or one line.
    from repetita.hardware import LoggedPlant

    plant_toml, trial_csv, y_ref = log_texts_3d
    _write(tmp_path, "plant.toml", plant_toml)
    path = _write(tmp_path, "trial_000.csv", damage(trial_csv, changes))
    t = np.arange(16) * 0.01
    frame = np.broadcast_to(np.eye(3), (16, 3, 3))
    plant = LoggedPlant(tmp_path, t, y_ref, frame=frame)
    out = read_or_refuse(lambda p: plant.read(0), path)
    if out is not None:
        assert out.y.shape == (16, 3) and out.extras["task_error"].shape == (16, 3)
        assert np.all(np.isfinite(out.y))


def test_damage_changes_the_file():
    # The edits do reach the text (a fuzz test whose damage is a no-op tests nothing).
    assert damage("a,1.5\n", [("number", 0, "nan")]) == "a,nan\n"
    assert damage("x\ny\n", [("drop_line", 1, "")]) == "x\n"
    assert damage("x\ny\n", [("repeat_line", 0, "")]) == "x\nx\ny\n"
    assert damage("abc", [("cut", 2, "")]) == "ab"
