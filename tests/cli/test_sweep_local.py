"""A sweep on a LocalCluster of 2 workers: each row is the single command's result."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from repetita.cli import main
from repetita.sweep.spec import sweep_from_mapping


@pytest.fixture(scope="module")
def client():
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def _sweep(client, data, out, folder="."):
    from repetita.sweep.run import run_sweep

    spec = sweep_from_mapping(data, "test sweep", folder)
    result = run_sweep(spec, out, client=client)
    import pyarrow.parquet as pq

    rows = pq.read_table(out / "results.parquet").to_pylist()
    return result, {r["index"]: r for r in rows}


def _cli_json(capsys, *argv):
    capsys.readouterr()
    status = main([*map(str, argv), "--json"])
    captured = capsys.readouterr()
    return status, json.loads(captured.out)


def test_design_rows_equal_repetita_optimize(client, tmp_path, capsys):
    data = {
        "kind": "design",
        "options": {"plots": False},
        "vary": {"waypoints.pick.q": [[0.4, 0.1], [0.45, 0.05]]},
    }
    result, rows = _sweep(client, data, tmp_path / "out")
    assert result.counts["ok"] == 2 and result.success
    assert {r["worker"] for r in rows.values()}  # ran on the cluster's workers
    for row in rows.values():
        assert row["waypoints.pick.q_rad[1]"] in (0.4, 0.45)
        # The job's resolved task, rerun by the single command.
        task = tmp_path / "out" / row["folder"] / "cycle.task.toml"
        status, single = _cli_json(capsys, "optimize", task, "-o", tmp_path / "single.csv")
        assert status == 0
        # Same function, same inputs, same machine: the same floating-point result.
        assert row["spectral_radius"] == single["spectral_radius"]
        assert row["eps_x"] == single["eps_x"]


def test_certify_rows_equal_repetita_robustness(client, tmp_path, capsys):
    from repetita.cycles import seed_cycle
    from repetita.formats import write_cycle_csv

    write_cycle_csv(tmp_path / "seed.csv", seed_cycle())
    data = {
        "kind": "certify",
        "base": "seed.csv",
        "options": {"n_random": 4, "plots": False},
        "vary": {"segments": [4, 6]},
    }
    result, rows = _sweep(client, data, tmp_path / "out", tmp_path)
    assert result.counts["ok"] == 2
    for row in rows.values():
        status, single = _cli_json(
            capsys,
            "robustness",
            tmp_path / "seed.csv",
            "--segments",
            row["segments"],
            "--random",
            4,
        )
        assert status == 0
        assert row["eps_x"] == single["eps_x"]
        assert row["audit_eps_unstable"] == single["audit"]["eps_unstable"]
        assert row["sound"] is single["sound"] is True


def test_learn_rc_rows_equal_repetita_learn_rc(client, tmp_path, capsys):
    data = {
        "kind": "learn-rc",
        "options": {"cycles": 3, "open_loop_cycles": 2, "plots": False},
        "vary": {"law": ["seed", "model"]},
    }
    result, rows = _sweep(client, data, tmp_path / "out")
    # Three cycles are not a converged run (judged over the window): "failed" rows, as the
    # command exits 4, with the same figures.
    assert result.counts["failed"] == 2
    for row in rows.values():
        status, single = _cli_json(
            capsys, "learn", "rc", "--law", row["law"], "--cycles", 3, "--open-loop-cycles", 2
        )
        assert status == 4 and row["status"] == "failed"
        assert row["input_unit"] == "V" and row["input_bound_V[1]"] == single["input"]["bound"][0]
        assert row["max_abs_input_V[2]"] == single["input"]["max_abs_input"][1]
        assert row["pick_error_m"] == single["pick_error_m"][-1]
        assert row["place_error_m"] == single["place_error_m"][-1]
        assert row["cycles_to_recover"] == single["open_loop"]["cycles_to_recover"]


def test_montecarlo_row_equals_the_library_call_and_a_failing_job_is_a_row(client, tmp_path):
    from repetita.cycles import seed_cycle
    from repetita.robust import SEED_UNCERTAINTY
    from repetita.robust.montecarlo import monte_carlo

    data = {
        "kind": "montecarlo",
        "options": {"eps": 0.05, "n_samples": 30, "knock_q": 0.01, "certify": False},
        "vary": {"sampling": ["uniform", "corners"]},
    }
    result, rows = _sweep(client, data, tmp_path / "out")
    assert result.counts == {"ok": 1, "failed": 0, "error": 1, "skipped": 0}
    ok, bad = rows[0], rows[1]
    assert bad["status"] == "error" and "sampling" in bad["error"]
    direct = monte_carlo(seed_cycle(), SEED_UNCERTAINTY, 0.05, n_samples=30, knock_q=0.01)
    assert ok["fraction_recovered"] == direct.fraction_recovered
    assert ok["fraction_settled"] == direct.fraction_settled
    assert ok["worst_final_error_m"] == direct.to_dict()["worst_final_error_m"]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["counts"] == {"ok": 1, "failed": 0, "error": 1}
    assert summary["best"]["fraction_recovered"][0]["key"] == ok["key"]
    assert (tmp_path / "out" / ok["folder"] / "montecarlo_recovery.png").stat().st_size > 0


def test_learn_ilc_rows_equal_repetita_learn_ilc(client, tmp_path, capsys):
    data = {
        "kind": "learn-ilc",
        "options": {"trials": 3, "plots": False},
        "vary": {"example": ["straight", "parabola"]},
    }
    result, rows = _sweep(client, data, tmp_path / "out")
    # Three trials of the seed's law do not reach 1/10 of trial 1: "failed" rows, exit 4.
    assert result.counts["failed"] == 2
    for row in rows.values():
        status, single = _cli_json(
            capsys, "learn", "ilc", "--example", row["example"], "--trials", 3
        )
        assert status == 4 and row["status"] == "failed"
        assert row["rms_error_m"] == single["rms_error_m"][-1]
        assert row["final_over_initial"] == single["final_over_initial"]
