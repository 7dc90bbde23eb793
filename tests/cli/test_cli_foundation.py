"""``repetita floquet``, ``simulate`` and ``demo`` through the real command."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from tests.cli.helpers import assert_bad_input, run_cli, run_json
from tests.shown import assert_shown, rich_table


@pytest.fixture(scope="module")
def cycle_files(tmp_path_factory, seed_cycle):
    from repetita.formats import write_cycle_csv

    folder = tmp_path_factory.mktemp("cycles")
    write_cycle_csv(folder / "full.csv", seed_cycle)
    write_cycle_csv(folder / "input.csv", seed_cycle, input_only=True)
    return folder


def test_floquet_json_on_both_cycle_forms(cycle_files, seed_cycle):
    from repetita.floquet import floquet

    expected = floquet(seed_cycle)
    full = run_json("floquet", cycle_files / "full.csv", "--model", "scara", "--json")
    # rho_error_estimate: the Richardson estimate of the default grid (repetita.floquet).
    assert set(full) == {"multipliers", "spectral_radius", "stable", "rho_error_estimate"}
    assert 0 < full["rho_error_estimate"] <= 1e-7 * full["spectral_radius"]
    # The same computation in another process: identical up to round-off.
    assert full["spectral_radius"] == pytest.approx(expected.spectral_radius, rel=1e-12)
    assert full["stable"] is True
    mods = [abs(complex(*m)) for m in full["multipliers"]]
    assert mods == sorted(mods, reverse=True)
    only_u = run_json("floquet", cycle_files / "input.csv", "--json")
    # Orbit from shooting a 1 ms piecewise-linear input: within 1e-5 (see test_cycles).
    assert only_u["spectral_radius"] == pytest.approx(expected.spectral_radius, abs=1e-5)


def test_floquet_table_output(cycle_files, seed_cycle):
    # Every printed number against the JSON of the same command (tests/shown.py).
    shown = run_cli("floquet", cycle_files / "full.csv")
    assert shown.returncode == 0, shown.stderr
    data = json.loads(run_cli("floquet", cycle_files / "full.csv", "--json").stdout)
    header, rows = rich_table(shown.stdout)
    assert header == ["#", "Re μ", "Im μ", "|μ|", "exponent [1/s]"]
    assert len(rows) == len(data["multipliers"]) == 4
    for (i, re_, im, mod, expo), (mu_re, mu_im) in zip(rows, data["multipliers"]):
        assert_shown(re_, mu_re, 1.0, f"Re μ{i}")
        assert_shown(im, mu_im, 1.0, f"Im μ{i}")
        modulus = math.hypot(mu_re, mu_im)
        assert_shown(mod, modulus, 1.0, f"|μ{i}|")
        # The characteristic exponent log|μ| / T, from the JSON's multiplier, 1/s.
        assert_shown(expo, math.log(modulus) / seed_cycle.period, 1.0, f"exponent {i}")
    m = re.search(r"spectral radius ([\d.]+) < 1", shown.stdout)
    assert m and data["stable"] is True
    assert_shown(m.group(1), data["spectral_radius"], 1.0, "spectral radius")


def test_floquet_on_an_npz_system(tmp_path):
    from scipy.linalg import expm

    A = np.array([[0.0, 1.0], [-2.0, -0.5]])
    t = np.linspace(0, 1.5, 30, endpoint=False)
    np.savez(tmp_path / "sys.npz", t=t, A=np.repeat(A[None], 30, axis=0), period=1.5)
    out = run_json("floquet", "--system", tmp_path / "sys.npz", "--json")
    mu = np.linalg.eigvals(expm(1.5 * A))
    # Constant A: the product of exact exponentials is expm(A T) to round-off.
    assert out["spectral_radius"] == pytest.approx(np.abs(mu).max(), rel=1e-10)


def test_floquet_recovery_radius(cycle_files, seed_cycle):
    from repetita.recovery import recovery_radius

    out = run_json(
        "floquet", cycle_files / "full.csv", "--model", "scara", "--recovery", "2", "--json"
    )
    expected = recovery_radius(seed_cycle, 2, tol=1e-3)
    # Same computation in another process, on the cycle read back from CSV.
    assert out["recovery"]["radius_m"] == pytest.approx(expected.radius, rel=1e-9)
    assert out["recovery"]["cycles"] == 2
    proc = run_cli("floquet", cycle_files / "full.csv", "--model", "scara", "--recovery", "2")
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())  # the console may wrap lines
    mm = f"{1e3 * expected.radius:.3g} mm"
    assert (
        f"a start at rest up to {mm} off at the gripper comes back within 1 mm in 2 cycles" in text
    )


def test_floquet_recovery_bad_input(tmp_path, cycle_files):
    A = np.zeros((3, 2, 2))
    np.savez(tmp_path / "sys.npz", t=np.array([0.0, 0.5, 1.0]), A=A, period=1.5)
    assert_bad_input(
        run_cli("floquet", "--system", tmp_path / "sys.npz", "--recovery", "2"), "needs a cycle"
    )
    assert_bad_input(
        run_cli("floquet", cycle_files / "full.csv", "--recovery", "-1"),
        "below the smallest accepted 0",
    )
    assert_bad_input(
        run_cli("floquet", cycle_files / "full.csv", "--recovery", "2", "--recover-tol", "0"),
        "positive distance",
    )


def test_a_folder_given_as_input_is_bad_input(tmp_path):
    assert_bad_input(run_cli("floquet", tmp_path), "is a folder, not a file")
    assert_bad_input(run_cli("learn", "ilc", "--path", tmp_path), "is a folder, not a file")


def test_simulate_writes_a_trajectory(tmp_path, cycle_files):
    out = tmp_path / "sim.csv"
    proc = run_cli(
        "simulate", cycle_files / "full.csv", "--cycles", "2", "--rate", "500", "-o", out
    )
    assert proc.returncode == 0, proc.stderr
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (2 * 1600 + 1, 7)  # 2 periods of 3.2 s at 500 Hz
    # Started on the cycle with a 500 Hz ZOH version of its input: after two
    # periods the arm is back at the pick position to within the ZOH error.
    np.testing.assert_allclose(data[-1, 1:3], [0.4, 0.1], atol=2e-3)


def test_simulate_from_a_perturbed_state_converges(tmp_path, cycle_files):
    out = tmp_path / "sim.csv"
    proc = run_cli(
        "simulate", cycle_files / "full.csv", "--cycles", "4", "--x0", "0.2,0.5,0,0", "-o", out
    )
    assert proc.returncode == 0, proc.stderr
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    # Open-loop stable with ρ ≈ 0.62: a 0.4 rad error shrinks below 0.4·0.62⁴ ≈ 0.06.
    assert np.abs(data[-1, 1:3] - [0.4, 0.1]).max() < 0.06
    assert np.abs(data[0, 1:3] - [0.2, 0.5]).max() < 1e-12


def test_demo_runs_the_seed000_pipeline(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("demo", "--outdir", out)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    design = summary["design"]
    # Issue targets for the designed cycle (benchmarks/bench_design.py measures them).
    assert design["spectral_radius"] <= 0.62
    assert max(design["max_abs_input"]) <= 5.0
    for method in ("paper", "optimized"):
        cert = summary["robustness"][method]
        assert cert["sound"] is True
        assert 0 < cert["eps_x"] < cert["audit"]["eps_unstable"]
    # The seed's hardware figures (1 cm pick, 2.5 cm place) within 40 cycles.
    seed = summary["learning"]["seed"]
    assert seed["pick_error_m_cycle40"] <= 0.01
    assert seed["place_error_m_cycle40"] <= 0.025
    # The open-loop recovery comes with its prediction: the seed law has only
    # the nominal model, the model law its identified one.
    assert seed["prediction_model"] == "nominal"
    assert summary["learning"]["model"]["prediction_model"] == "identified with friction"
    for law in summary["learning"].values():
        assert law["recovery_radius_cycles"] == 2
        assert 0 < law["recovery_radius_m"] < 0.01
        # Learning keeps the design's 5 V bound at every sample of every cycle, the
        # bound the cycle carries; the learned inputs are the bounded QP's or the
        # projection's, exact to Clarabel's tolerance (1e-9 V here is rounding).
        assert law["input_bound"] == [5.0, 5.0]
        assert max(law["max_abs_input_learning"]) <= 5.0 + 1e-9
        assert max(law["max_abs_input"]) <= max(law["max_abs_input_learning"])
    # The model law within 1 mm at pick and place by cycle 10, judged on the window's max
    # (the last cycles of its run), not on one cycle.
    model = summary["learning"]["model"]
    assert model["first_cycle_within_1mm_for_good"] <= 10
    assert model["window"]["converged"] and model["window"]["max_m"] <= 1e-3
    assert model["success"] is True
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["status"] == 0
    listed = {f["path"] for f in manifest["files"]}
    assert {"summary.json", "design/cycle.csv", "learning/rc-model/history.csv"} <= listed
    # The command reports the demo's open-loop recovery for the demo's cycle,
    # although it asks for 6 open-loop cycles where the demo asks for 10.
    rc = run_json("learn", "rc", out / "design" / "cycle.csv", "--law", "model", "--json")
    model = summary["learning"]["model"]
    assert model["open_loop_cycles_to_recover"] is not None
    assert rc["open_loop"]["cycles_to_recover"] == model["open_loop_cycles_to_recover"]
    for name in (
        "design/cycle.csv",
        "design/cycle.multipliers.png",
        "robustness/optimized.png",
        "learning/rc-model/learned_input.csv",
        "learning/rc-seed/errors.png",
        "learning/rc-model/recovery.png",
    ):
        assert (out / name).stat().st_size > 500, name
    assert "seed-000 pipeline" in proc.stdout


@pytest.fixture()
def bad_files(tmp_path):
    files = {
        "missing": "# period = 1\nt,q1\n0,0\n0.5,0\n",
        "time": "# period = 1\nt,q1,q2\n0,0,0\n0.5,0,0\n0.4,0,0\n0.7,0,0\n",
        "nan": "# period = 1\nt,q1,q2\n0,0,0\n0.25,nan,0\n0.5,0,0\n0.75,0,0\n",
        "open": "# period = 1\nt,q1,q2\n" + "".join(f"{k / 8},{k / 100},0\n" for k in range(8)),
    }
    for name, text in files.items():
        (tmp_path / f"{name}.csv").write_text(text)
    np.savez(tmp_path / "extra.npz", t=[0.0], A=np.zeros((1, 2, 2)), period=1.0, B=np.ones(2))
    return tmp_path


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("floquet", "{d}/missing.csv"), "column 'q2' is missing"),
        (("floquet", "{d}/time.csv"), "time does not increase"),
        (("floquet", "{d}/nan.csv"), "NaN"),
        (("floquet", "{d}/open.csv"), "not periodic"),
        (("floquet", "{d}/time.csv", "--model", "puma"), "unknown model 'puma'"),
        (("floquet", "--system", "{d}/extra.npz"), "unknown key 'B'"),
        (("floquet", "{d}/nothere.csv"), "file not found"),
        (("floquet",), "no cycle given"),
        (("simulate", "{d}/time.csv"), "time does not increase"),
        (("simulate", "{d}/time.csv", "--cycles", "0"), "--cycles must be at least 1"),
        (("floquet", "--bogus"), "unrecognized arguments"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(bad_files, args, fragment):
    proc = run_cli(*[a.format(d=bad_files) for a in args])
    assert_bad_input(proc, fragment)


def test_bad_input_does_not_overwrite_output(tmp_path, bad_files, cycle_files):
    out = tmp_path / "keep.csv"
    out.write_text("good result\n")
    proc = run_cli("simulate", bad_files / "nan.csv", "-o", out)
    assert proc.returncode == 2
    assert out.read_text() == "good result\n"
