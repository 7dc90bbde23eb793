"""``repetita floquet CYCLE --basin`` as a user runs it."""

from __future__ import annotations

import pytest

from tests.cli.helpers import assert_bad_input, run_cli, run_json


@pytest.fixture(scope="module")
def seed_csv(tmp_path_factory, seed_cycle):
    from repetita.formats import write_cycle_csv

    path = tmp_path_factory.mktemp("basin") / "seed.csv"
    write_cycle_csv(path, seed_cycle)
    return path


def test_seed_cycle_basin_with_the_linear_radius(seed_csv, tmp_path):
    plot = tmp_path / "basin.png"
    out = run_json("floquet", seed_csv, "--basin", "--workers", "1", "--basin-plot", plot, "--json")
    basin = out["basin"]
    assert basin["sampled_estimate"] is True
    # The worst ray is the smallest radius, and its first lost start lies beyond it.
    radii = [r["radius_rad"] for r in basin["rays"]]
    assert basin["radius_rad"] == min(radii) <= basin["max_offset_rad"]
    beyond = basin["worst_beyond_rad"]
    assert beyond is None or beyond > basin["radius_rad"]
    assert basin["worst_outcome"] in ("same", "other", "diverged", "unsettled")
    # The linear recovery radius (1 mm in 2 cycles, to first order) is a few mrad:
    # far inside what the nonlinear arm comes back from.
    assert 0 < basin["linear_recovery_radius_rad"] < basin["radius_rad"]
    assert {r["kind"] for r in basin["rays"]} == {"floquet", "plane", "random"}
    assert plot.stat().st_size > 0


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--workers", "2"), "--workers applies to --basin"),
        (("--basin", "--workers", "0"), "--workers must be at least 1"),
        (("--basin", "--basin-max-offset", "-1"), "--basin-max-offset must be in"),
        (("--basin", "--basin-plot", "x.txt"), "x.txt"),
    ],
)
def test_bad_basin_options(seed_csv, args, fragment):
    assert_bad_input(run_cli("floquet", seed_csv, *args), fragment)
