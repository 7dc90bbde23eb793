"""The one table of limits: every size a user sets is checked against it, before any work."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.fuzzing import examples

from repetita import limits
from repetita.errors import InputError

NAMES = sorted(limits.LIMITS)


@settings(max_examples=examples(60), deadline=None)
@given(name=st.sampled_from(NAMES), value=st.one_of(st.integers(), st.floats()))
def test_a_size_is_accepted_exactly_within_its_range(name, value):
    # Property: accepted <=> a finite number within [smallest, largest]
    # (a whole number for counts); refused in one line naming the option.
    lim = limits.LIMITS[name]
    inside = (
        math.isfinite(value)
        and lim.smallest <= value <= lim.largest
        and (not lim.integer or float(value).is_integer())
    )
    try:
        limits.check(name, value, "plant.toml", f"--{name}")
    except InputError as exc:
        assert not inside, (name, value)
        text = str(exc)
        assert "\n" not in text and text.startswith(f"plant.toml: --{name}: "), text
    else:
        assert inside, (name, value)


@pytest.mark.parametrize("name", NAMES)
def test_each_limit_is_its_own_edge(name):
    lim = limits.LIMITS[name]
    limits.check(name, lim.largest, "")
    limits.check(name, lim.smallest, "")
    with pytest.raises(InputError, match="over the limit"):
        limits.check(name, lim.largest + 1, "")
    with pytest.raises(InputError, match="below the smallest"):
        limits.check(name, lim.smallest - 1, "")
    for bad in (True, "10", None, float("nan")):
        with pytest.raises(InputError):
            limits.check(name, bad, "")


@settings(max_examples=examples(40), deadline=None)
@given(value=st.floats(allow_nan=True, allow_infinity=True))
def test_an_implied_size_is_refused_past_its_limit_or_when_not_finite(value):
    lim = limits.LIMITS["samples"]
    refused = not math.isfinite(value) or value > lim.largest
    try:
        limits.check_count("samples", value, "cycle.csv: period 1e+06 s", "samples")
    except InputError as exc:
        assert refused
        assert str(exc).startswith("cycle.csv: period 1e+06 s: ")
    else:
        assert not refused


def test_the_design_options_of_a_task_keep_to_the_table():
    from repetita.design.task import DesignOptions

    for name in ("coefficients", "starts", "pieces", "max_iter"):
        with pytest.raises(ValueError, match=f"{name}: .* over the limit"):
            DesignOptions(**{name: int(limits.LIMITS[name].largest) + 1})


def test_a_sweeps_options_keep_to_the_table():
    limits.check_options({"cycles": 40, "law": "seed"}, "s.toml (job 0)")
    for options in ({"cycles": 10**8}, {"trials": -5}, {"segments": 10**5}, {"n_samples": 10**9}):
        with pytest.raises(InputError, match=r"s.toml \(job 0\): options\."):
            limits.check_options(options, "s.toml (job 0)")


def test_the_docs_print_the_table():
    from pathlib import Path

    docs = Path(__file__).resolve().parents[2] / "docs" / "cli.md"
    assert limits.limits_table() in docs.read_text(encoding="utf-8")


def test_a_spectral_radius_next_to_one_is_not_printed_as_one():
    # "spectral radius 1 < 1" was the message for a 1 µs period.
    from repetita.floquet import format_near_one

    assert format_near_one(0.5249) == "0.5249"
    assert format_near_one(1 - 3e-8) == "1 - 3e-08"
    assert format_near_one(1 + 2e-9) == "1 + 2e-09"
    assert format_near_one(1.0) == "1"
