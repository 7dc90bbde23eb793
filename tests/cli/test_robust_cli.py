"""``repetita robustness`` as a user runs it: real subprocesses, good and bad input."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from tests.shown import assert_shown, expected_scale, rich_table


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "repetita", "robustness", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture(scope="module")
def seed_csv(tmp_path_factory, seed_cycle):
    from repetita.formats import write_cycle_csv

    path = tmp_path_factory.mktemp("robust") / "seed.csv"
    write_cycle_csv(path, seed_cycle)
    return path


@pytest.fixture(scope="module")
def mathieu_npz(tmp_path_factory):
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    A = np.zeros((400, 2, 2))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -(1.0 + 0.4 * np.cos(t))
    A[:, 1, 1] = -0.2
    path = tmp_path_factory.mktemp("robust") / "mathieu.npz"
    np.savez(path, t=t, A=A, period=2 * np.pi, Delta=np.array([[[0, 0], [-1.0, 0]]]), bounds=[1.0])
    return path


def test_json_keys_and_plot(seed_csv, tmp_path):
    plot = tmp_path / "eps.png"
    r = run(
        seed_csv,
        "--model",
        "scara",
        "--stiffness",
        "1=0.3",
        "--stiffness",
        "2=1.0",
        "--method",
        "lyapunov",
        "--random",
        "2",
        "--json",
        "--plot",
        plot,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)  # exactly one JSON object on stdout
    for key in ("eps_x", "method", "audit", "sound", "spectral_radius"):
        assert key in out
    assert set(out["audit"]) >= {"eps_unstable", "systems_checked"}
    assert out["method"] == "lyapunov" and out["sound"] is True
    assert 0 < out["eps_x"] < out["audit"]["eps_unstable"]
    assert plot.stat().st_size > 1000


def test_unsound_certificate_exits_3(seed_csv):
    r = run(seed_csv, "--method", "paper", "--tol", "1e-2", "--random", "0", "--json")
    assert r.returncode == 3, r.stderr
    out = json.loads(r.stdout)
    assert out["sound"] is False
    assert out["eps_x"] > out["audit"]["eps_unstable"]


def test_npz_system_human_output(mathieu_npz):
    # Every printed number against the JSON of the same command (tests/shown.py).
    args = ("--system", mathieu_npz, "--method", "paper", "--random", "2", "--eps-max", "2")
    shown = run(*args)
    assert shown.returncode == 0, shown.stderr
    data = json.loads(run(*args, "--json").stdout)
    header, rows = rich_table(shown.stdout)
    assert header == ["quantity", "value"]
    table = {q: v for q, v in rows}
    assert_shown(table["eps_x (fraction of the bounds)"], data["eps_x"], 1.0, "eps_x")
    assert_shown(table["smallest at t (s)"], data["t_min"], expected_scale("t (s)", "t_s"), "t")
    certified = table["certified |delta[1]|"]
    assert_shown(certified, data["parameters"][0]["certified"], 1.0, "certified |delta|")
    assert re.search(r"\(bound ([\d.]+)\)", certified).group(1) == "1"
    assert_shown(table["spectral radius (nominal)"], data["spectral_radius"], 1.0, "rho")
    assert_shown(table["audit: eps_unstable"], data["audit"]["eps_unstable"], 1.0, "audit eps")
    assert int(table["audit: systems checked"]) == data["audit"]["systems_checked"]
    assert table["sound"] == {True: "yes", False: "NO", None: "not audited"}[data["sound"]]


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--stiffness", "5=0.3"], "joint 5"),
        (["--stiffness", "1:0.3"], "JOINT=BOUND"),
        (["--stiffness", "1=0.3", "--uncertainty", "u.toml"], "not both"),
        (["--tol", "-1"], "--tol"),
        (["--uncertainty", "missing.toml"], "not found"),
    ],
)
def test_bad_cycle_options(seed_csv, args, fragment):
    r = run(seed_csv, *args)
    assert r.returncode == 2
    assert fragment in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert r.stdout == ""


def test_bad_system_inputs(tmp_path, mathieu_npz):
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=[0.0, 0.5], A=-np.ones((2, 2, 2)), period=1.0)  # no Delta, no uncertainty
    for args, fragment in (
        (["--system", bad], "no 'Delta'"),
        (["--system", tmp_path / "none.npz"], "not found"),
        (["--system", mathieu_npz, "--stiffness", "1=1"], "need an arm"),
        (["--method", "magic", "--system", mathieu_npz], "invalid choice"),
    ):
        r = run(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert fragment in r.stderr
        assert "Traceback" not in r.stderr


def test_unknown_key_in_uncertainty_toml(seed_csv, tmp_path):
    u = tmp_path / "u.toml"
    u.write_text('[[parameters]]\nkind = "stiffness"\njoint = 1\nbound = 0.3\nwhy = 1\n')
    r = run(seed_csv, "--uncertainty", u)
    assert r.returncode == 2 and "unknown key 'why'" in r.stderr


def test_montecarlo_next_to_the_certificate(seed_csv):
    r = run(seed_csv, "--random", "2", "--montecarlo", "30", "--seed", "4", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    mc = out["monte_carlo"]
    assert mc["eps"] == out["eps_x"] == mc["eps_x"] and mc["n_samples"] == 30
    for key in ("fraction_recovered", "fraction_settled", "tol_m", "friction_nm", "knock_q_rad"):
        assert key in mc
    # Inside the certified box every sampled plant settles (test_montecarlo.py
    # checks settling against the Floquet multipliers of each plant).
    assert mc["fraction_settled"] == 1.0 and 0 < mc["fraction_recovered"] <= 1
    human = run(seed_csv, "--random", "2", "--montecarlo", "30", "--seed", "4")
    assert human.returncode == 0, human.stderr
    assert "Monte Carlo" in human.stdout and "recovered within 1 mm" in human.stdout


def test_montecarlo_bad_input(mathieu_npz, seed_csv):
    r = run("--system", mathieu_npz, "--montecarlo", "10")
    assert r.returncode == 2 and "needs a cycle" in r.stderr and "Traceback" not in r.stderr
    r = run(seed_csv, "--montecarlo", "-1")
    assert r.returncode == 2 and "--montecarlo" in r.stderr


def test_payload_uncertainty_toml(seed_csv, tmp_path):
    toml = tmp_path / "payload.toml"
    toml.write_text(
        '[[parameters]]\nkind = "stiffness"\njoint = 2\nbound = 1.0\n\n'
        "[payload]\nmass = 0.2\nmass_bounds = [0.0, 0.4]\n"
    )
    r = run(seed_csv, "--uncertainty", toml, "--random", "2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    names = [p["name"] for p in out["parameters"]]
    assert names == ["stiffness[2]", "payload_mass"] and out["parameters"][1]["bound"] == 0.2
    assert out["sound"] is True and 0 < out["eps_x"] < out["audit"]["eps_unstable"]
    toml.write_text("[payload]\nmass = 0.5\nmass_bounds = [0.0, 0.4]\n")
    r = run(seed_csv, "--uncertainty", toml)
    assert r.returncode == 2 and "mass_bounds" in r.stderr and "Traceback" not in r.stderr


def test_boundary_case_is_sound_with_the_bracket(seed_csv):
    # Joint 1's spring is 1.6 Nm/rad: with bound 0.8 the exact margin is eps = 2.
    proc = run(seed_csv, "--stiffness", "1=0.8", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    br = out["bracket"]
    assert br["lower"] == out["eps_x"] < 2.0 <= br["upper"] == out["audit"]["eps_unstable"]
    assert out["audit"]["eps_unstable"] <= out["audit"]["eps_unstable_sampled"]
    assert out["details"]["eps_refined"] < out["details"]["eps_sampled"]
    human = run(seed_csv, "--stiffness", "1=0.8")
    assert human.returncode == 0 and "<= true margin <=" in human.stdout
