"""The results table and the maps over the grid."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

pytest.importorskip("pyarrow")

from repetita.sweep.plots import figure_map, sweep_plots
from repetita.sweep.table import ResultsTable, input_columns


def _row(i, pick, place, bound, rho, status="ok"):
    inputs = {"waypoints.pick.q": pick, "waypoints.place.q": place, "input_bound": bound}
    return {
        "key": f"k{i}",
        "index": i,
        "kind": "design",
        "status": status,
        "error": "",
        **input_columns(inputs),
        "spectral_radius": rho,
        "inputs": json.dumps(inputs),
    }


def test_map_cell_is_the_best_over_the_other_inputs():
    picks, places = [[0.4, 0.1], [0.5, 0.0]], [[-0.3, -1.0], [-0.2, -1.2]]  # in increasing order
    rng = np.random.default_rng(0)
    rho = rng.uniform(0.4, 0.9, (2, 2, 2))  # pick, place, bound
    rows = []
    for i, p in enumerate(picks):
        for j, q in enumerate(places):
            for k, b in enumerate([4.0, 5.0]):
                rows.append(_row(len(rows), p, q, b, rho[i, j, k]))
    rows.append(_row(99, picks[0], places[0], 6.0, 0.01, status="failed"))  # not counted
    fig = figure_map(rows, "spectral_radius", lower_is_better=True)
    image = fig.axes[0].images[0].get_array()
    np.testing.assert_array_equal(np.asarray(image), rho.min(axis=2))


def test_table_round_trip_and_mixed_columns(tmp_path):
    table = ResultsTable(tmp_path)
    table.add({"key": "b", "index": 1, "status": "ok", "x": 1.5, "note": "a"})
    table.add({"key": "a", "index": 0, "status": "error", "error": "boom", "x": None, "note": 3})
    table.flush()
    again = ResultsTable(tmp_path)
    assert [r["key"] for r in again.rows] == ["a", "b"]  # in sweep order
    assert again.rows[0]["note"] == "3"  # a column of mixed types is text
    assert again.keys({"ok"}) == {"b"}
    csv = (tmp_path / "results.csv").read_text().splitlines()
    assert len(csv) == 3 and csv[0].startswith('"key","index","kind","status","error"')
    assert "np.float64" not in "".join(csv)
    # The files follow the umask, not the 0600 of a temporary file.
    mask = os.umask(0)
    os.umask(mask)
    for name in ("results.csv", "results.parquet"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~mask


def test_sweep_plots_writes_the_maps(tmp_path):
    rows = [
        _row(0, [0.4, 0.1], [-0.2, -1.2], 5.0, 0.6),
        _row(1, [0.5, 0.0], [-0.2, -1.2], 5.0, 0.5),
    ]
    rows[0]["eps_x"] = rows[1]["eps_x"] = 0.1
    paths = sweep_plots("design", rows, tmp_path)
    assert sorted(p.name for p in paths) == ["eps_x_map.png", "rho_map.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_an_unreachable_input_bound_is_a_one_line_reason_in_its_row():
    """The design job of a bound the moves cannot meet: its row's reason is the CLI's line."""
    from repetita.sweep.jobs import run_job
    from repetita.sweep.spec import sweep_from_mapping

    (job,) = sweep_from_mapping({"kind": "design", "vary": {"input_bound": [0.2]}}).jobs()
    row, _ = run_job(job)
    assert row["status"] == "error"
    assert row["error"].startswith("InputError: input_bound 0.2: the moves cannot be made")
    assert "\n" not in row["error"] and "casadi" not in row["error"].lower()
