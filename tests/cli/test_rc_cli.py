"""``repetita learn rc`` as a real command."""

import json
import re
import subprocess
import sys

import pytest


def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "repetita", "learn", "rc", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture(scope="module")
def json_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rc")
    proc = _run(
        "--law", "seed", "--cycles", "3", "--open-loop-cycles", "2", "--outdir", str(out), "--json"
    )
    return proc, out


def test_rc_cli_json_keys(json_run):
    proc, _ = json_run
    # Three seed-law cycles are far from 1 mm: judged over the window, not a success.
    assert proc.returncode == 4, proc.stderr
    data = json.loads(proc.stdout)
    assert data["success"] is False and "not converged" in data["message"]
    assert data["window"]["max_m"] > data["window"]["target_m"] == 1e-3
    assert data["input"]["unit"] == "V" and len(data["input"]["max_abs_input"]) == 2
    assert len(data["pick_error_m"]) == 3 and len(data["place_error_m"]) == 3
    ol = data["open_loop"]
    # At least the two cycles asked for; the run goes on past the predicted recovery.
    n_open = len(ol["pick_error_m"])
    assert n_open >= 2 and len(ol["place_error_m"]) == n_open
    assert "cycles_to_recover" in ol
    # The prediction that comes with it, on the only model the seed law has.
    assert ol["prediction_model"] == "nominal"
    assert len(ol["predicted_deviation_m"]) == n_open
    assert ol["recovery_radius"]["cycles"] == 2 and ol["recovery_radius"]["radius_m"] > 0


def test_rc_cli_table_names_the_model_of_the_prediction(tmp_path):
    out = tmp_path / "out"
    proc = _run("--law", "model", "--cycles", "2", "--open-loop-cycles", "2", "--outdir", str(out))
    text = " ".join(proc.stdout.split())  # the table may wrap lines
    # Two cycles do not make a converged run; the figures are printed all the same.
    assert proc.returncode == 4, proc.stderr
    assert "not converged" in text
    ol = json.loads((out / "history.json").read_text())["open_loop"]
    # The model law predicts on its identified model, Coulomb friction included, and
    # the sentence gives the JSON's measured and predicted recoveries.
    assert ol["prediction_model"] == "identified with friction"
    assert "the identified model with its Coulomb friction predicts" in text
    words = "the identified model with its Coulomb friction predicts"
    m = re.search(rf"in (\d+) cycles \({words} (\d+)\)", text)
    assert m, text
    assert (int(m.group(1)), int(m.group(2))) == (
        ol["cycles_to_recover"],
        ol["predicted_cycles_to_recover"],
    )
    assert "comes back within 1 mm in 2 cycles" in text


def test_rc_cli_writes_outputs(json_run):
    _, out = json_run
    for name in ("learned_input.csv", "history.json", "history.csv", "settings.json", "errors.png"):
        assert (out / name).exists(), name
    rows = (out / "history.csv").read_text().splitlines()
    data = json.loads((out / "history.json").read_text())
    ol = data["open_loop"]
    n_open = len(ol["pick_error_m"])
    assert rows[0] == "cycle,phase,pick_error_m,place_error_m" and len(rows) == 1 + 3 + n_open
    # Plain numbers, in metres, equal to the JSON's (both written from the same floats).
    pick = data["pick_error_m"] + ol["pick_error_m"]
    place = data["place_error_m"] + ol["place_error_m"]
    for k, row in enumerate(rows[1:]):
        cycle, phase, p, q = row.split(",")
        assert (int(cycle), phase) == (k + 1, "learning" if k < 3 else "open_loop")
        assert (float(p), float(q)) == (pick[k], place[k])
    lines = (out / "learned_input.csv").read_text().splitlines()
    assert lines[0].startswith("# period") and lines[1] == "t,u1,u2" and len(lines) == 2 + 1600


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--cycles", "0"), "--cycles"),
        (("--plant", "missing.toml"), "missing.toml"),
        (("--law", "fast"), "invalid choice"),
        (("nope.csv",), "nope.csv"),
    ],
)
def test_rc_cli_bad_input(args, needle, tmp_path):
    proc = _run(*args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_rc_cli_unknown_plant_key(tmp_path):
    toml = tmp_path / "plant.toml"
    toml.write_text("extra_stiffness = [0.1, 0.2]\nbogus = 1\n[sensor]\ndelay = 2\n")
    proc = _run("--plant", str(toml), "--cycles", "1", cwd=tmp_path)
    assert proc.returncode == 2
    assert "bogus" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_rc_cli_reads_a_cycle_csv(tmp_path):
    from repetita.cycles import seed_cycle
    from repetita.formats import write_cycle_csv

    path = write_cycle_csv(tmp_path / "cycle.csv", seed_cycle(dt=0.004))
    proc = _run(str(path), "--law", "seed", "--cycles", "2", "--open-loop-cycles", "1", "--json")
    # Two seed-law cycles are not converged (exit 4); the file was read and run.
    assert proc.returncode == 4, proc.stderr
    data = json.loads(proc.stdout)
    # The first cycle starts on the cycle at the pick: the pick error is small,
    # the place error shows the plant's mismatch (tens of cm, as with the built-in cycle).
    assert data["pick_error_m"][0] < 0.01 < data["place_error_m"][0]
