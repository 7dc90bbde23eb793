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
    assert len(csv) == 3 and csv[0].startswith('"key","spec","index","kind","status","error"')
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


def test_column_names_carry_their_units():
    from repetita.sweep.table import column_name

    assert column_name("input_bound") == "input_bound_V"
    assert column_name("input_bound", "Nm") == "input_bound_Nm"
    assert column_name("max_abs_input[2]") == "max_abs_input_V[2]"
    assert column_name("waypoints.pick.q[1]") == "waypoints.pick.q_rad[1]"
    assert column_name("waypoints.place.dwell") == "waypoints.place.dwell_s"
    assert column_name("period") == "period_s"
    assert column_name("friction_nm[1]") == "friction_Nm[1]"  # Nm, not nanometres
    assert column_name("plant.extra_stiffness[2]") == "plant.extra_stiffness_Nm_rad[2]"
    # Already with a unit, or a plain number: unchanged.
    assert column_name("pick_error_m") == "pick_error_m"
    assert column_name("spectral_radius") == "spectral_radius"


def test_a_changed_specification_keeps_only_its_rows(tmp_path):
    """Rows of jobs the new specification does not have move to results-earlier.*; rows of
    jobs it shares stay (a job is its content) and are marked as the new one's."""
    import pyarrow.parquet as pq

    old = ResultsTable(tmp_path, "spec-old", {"a", "b", "c"})
    for i, k in enumerate("abc"):
        old.add({"key": k, "spec": "spec-old", "index": i, "status": "ok"})
    old.flush()
    new = ResultsTable(tmp_path, "spec-new", {"b", "c", "d"})
    assert new.moved == 1
    assert sorted(new.keys()) == ["b", "c"]
    current = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert sorted(r["key"] for r in current) == ["b", "c"]
    assert {r["spec"] for r in current} == {"spec-new"}
    earlier = pq.read_table(tmp_path / "results-earlier.parquet").to_pylist()
    assert [(r["key"], r["spec"]) for r in earlier] == [("a", "spec-old")]
    assert len((tmp_path / "results-earlier.csv").read_text().splitlines()) == 2
    # A third specification adds its stale rows to the earlier ones, losing none.
    third = ResultsTable(tmp_path, "spec-3", {"d"})
    assert third.moved == 2 and third.keys() == set()
    earlier = pq.read_table(tmp_path / "results-earlier.parquet").to_pylist()
    assert sorted(r["key"] for r in earlier) == ["a", "b", "c"]


def test_the_table_is_written_between_one_and_ten_seconds_apart():
    from repetita.sweep.run import FLUSH_MAX_SECONDS, FLUSH_SECONDS, flush_interval

    assert flush_interval(0.001) == FLUSH_SECONDS == 1.0  # a small table: once a second
    assert flush_interval(0.2) == 4.0  # 5 % of the time writing
    assert flush_interval(5.0) == FLUSH_MAX_SECONDS == 10.0  # never more than 10 s apart


def test_map_labels_resolve_the_spread_of_their_colours():
    """A map over 0.5248–0.5252 labels each cell apart, not "0.525" everywhere."""
    from repetita.sweep.plots import cell_format

    values = np.array([0.52481, 0.52497, 0.52512, 0.52519])
    labels = [format(v, cell_format(values)) for v in values]
    assert len(set(labels)) == len(values), labels
    assert cell_format([0.41, 0.63, 0.88]) == ".3f"  # a wide spread: three significant digits
