"""The sweep file: expansion of grids, ranges, cases and random draws; content keys; errors."""

from __future__ import annotations

import pytest

from repetita.errors import InputError
from repetita.sweep.spec import apply_path, expand_values, sweep_from_mapping


def _spec(**data):
    return sweep_from_mapping({"kind": "design", **data}, "s.toml")


def test_grid_is_every_combination_in_order():
    spec = _spec(vary={"input_bound": [4.0, 5.0], "design.seed": [0, 1, 2]})
    settings = spec.settings()
    assert spec.n_jobs == len(settings) == 6
    assert settings[0] == {"input_bound": 4.0, "design.seed": 0}
    assert settings[-1] == {"input_bound": 5.0, "design.seed": 2}
    assert len({tuple(sorted(s.items())) for s in settings}) == 6


def test_ranges_include_their_ends():
    assert list(expand_values({"from": 0, "to": 3, "step": 1}, "k")) == [0, 1, 2, 3]
    assert list(expand_values({"from": 0.0, "to": 0.2, "num": 5}, "k")) == pytest.approx(
        [0.0, 0.05, 0.1, 0.15, 0.2]
    )
    # 0.3 / 0.1 is 2.9999999999999996 in binary; the end is still included.
    assert len(expand_values({"from": 0.0, "to": 0.3, "step": 0.1}, "k")) == 4


def test_cases_times_grid_and_random_draws_repeat_with_the_seed():
    spec = _spec(
        vary={"input_bound": [4.0, 5.0]},
        cases=[{"design.seed": 1}, {"design.seed": 2}],
        random={"n": 3, "seed": 7, "vary": {"target_spectral_radius": {"uniform": [0.5, 0.9]}}},
    )
    assert spec.n_jobs == 12
    a = spec.settings()
    assert len(_spec().settings()) == 1  # nothing varied: one job, the base
    again = _spec(
        vary={"input_bound": [4.0, 5.0]},
        cases=[{"design.seed": 1}, {"design.seed": 2}],
        random={"n": 3, "seed": 7, "vary": {"target_spectral_radius": {"uniform": [0.5, 0.9]}}},
    )
    assert again.settings() == a
    draws = {s["target_spectral_radius"] for s in a}
    assert len(draws) == 3 and all(0.5 <= d <= 0.9 for d in draws)


def test_keys_are_content_hashes():
    one = _spec(vary={"input_bound": [4.0, 5.0]}).jobs()
    more = _spec(vary={"input_bound": [4.0, 5.0, 6.0]}).jobs()
    # A new value adds one new key; the old jobs keep theirs.
    assert {j.key for j in one} < {j.key for j in more}
    # The same inputs through a case instead of the grid: the same job.
    case = _spec(cases=[{"input_bound": 5.0}]).jobs()
    assert case[0].key == one[1].key


def test_waypoints_are_found_by_name():
    task = {"waypoints": [{"name": "pick", "q": [0, 0]}, {"name": "place", "q": [1, 1]}]}
    apply_path(task, ["waypoints", "place", "q"], [2, 3], "k")
    apply_path(task, ["waypoints", "1", "dwell"], 0.5, "k")
    assert task["waypoints"] == [
        {"name": "pick", "q": [0, 0], "dwell": 0.5},
        {"name": "place", "q": [2, 3]},
    ]
    with pytest.raises(InputError, match="no item named 'drop'.*pick, place"):
        apply_path(task, ["waypoints", "drop", "q"], [0, 0], "k")


@pytest.mark.parametrize(
    ("data", "fragment"),
    [
        ({"kind": "design", "speed": 1}, "speed"),
        ({"kind": "fly"}, "kind must be one of"),
        ({"kind": "design", "vary": {}}, "empty"),
        ({"kind": "design", "vary": {"input_bound": []}}, "empty list"),
        ({"kind": "design", "options": {"n_samples": 3}}, "no option 'n_samples'"),
        ({"kind": "montecarlo", "vary": {"options.lr": [1]}}, None),
        ({"kind": "design", "random": {"n": 0}}, "random.n"),
        ({"kind": "design", "plant": {}}, "learn-rc only"),
    ],
)
def test_bad_files_name_the_problem(data, fragment):
    if fragment is None:  # an unknown option is found when the jobs are expanded
        spec = sweep_from_mapping(data, "s.toml")
        with pytest.raises(InputError, match="no option 'lr'"):
            spec.jobs()
        return
    with pytest.raises(InputError, match=fragment):
        sweep_from_mapping(data, "s.toml")


def test_huge_grid_is_counted_without_expanding():
    spec = _spec(vary={f"design.k{i}": list(range(10)) for i in range(9)})
    assert spec.n_jobs == 10**9
    # A range of 10^12 values is counted, not built.
    spec = _spec(vary={"design.seed": {"from": 1, "to": 10**12, "step": 1}})
    assert spec.n_jobs == 10**12
    assert spec.grid["design.seed"][-1] == 10**12


def test_the_specification_key_follows_its_content():
    a = _spec(vary={"input_bound": [4.0, 5.0]})
    assert a.key == _spec(vary={"input_bound": [4.0, 5.0]}).key
    assert a.key != _spec(vary={"input_bound": [4.0, 5.5]}).key
    assert a.key != _spec(vary={"input_bound": [4.0, 5.0]}, options={"plots": False}).key
    assert len(a.key) == 16
