"""Strict TOML: a value of the wrong type is refused in one line, never coerced in silence."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.fuzzing import examples

from repetita.config import dataclass_from_mapping, require_finite
from repetita.errors import InputError


def _plant_readers():
    from repetita.plants.ilc_params import ILCPlantParams, ilc_plant_params_from_mapping
    from repetita.plants.rc_params import ScaraPlantParams, plant_params_from_mapping

    return [
        (plant_params_from_mapping, ScaraPlantParams()),
        (ilc_plant_params_from_mapping, ILCPlantParams()),
    ]


#: TOML values that are of one type and look like another.
LOOKALIKES = st.sampled_from(
    [True, False, "0", "1.5", "yes", 42, 0.5, ["0", "0", "-9.81"], [True, False], {}, {"a": 1}]
)


def _kind(value):
    """The TOML kind of a default value (None: a field without a plain default)."""
    if isinstance(value, bool):
        return bool
    if isinstance(value, int | float):
        return float
    if isinstance(value, str):
        return str
    if isinstance(value, tuple):
        return tuple
    return None


def _fits(kind, value):
    if kind is bool:
        return isinstance(value, bool)
    if kind is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind is str:
        return isinstance(value, str)
    return False  # tuples are checked per element below


@settings(max_examples=examples(80), deadline=None)
@given(data=st.data(), value=LOOKALIKES)
def test_a_plant_file_refuses_a_value_of_another_type(data, value):
    # Property, per plant reader and field: a value of the wrong TOML type is an
    # InputError that names the key (never int(True), float("0"), a coerced tuple).
    read, default = data.draw(st.sampled_from(_plant_readers()))
    fields = [
        f.name
        for f in dataclasses.fields(default)
        if _kind(getattr(default, f.name)) in (bool, float, str)
    ]
    key = data.draw(st.sampled_from(fields))
    kind = _kind(getattr(default, key))
    if kind is float and isinstance(getattr(default, key), int) and isinstance(value, float):
        return  # a float for a count is the dataclass's own check
    try:
        read({key: value}, "plant.toml")
    except InputError as exc:
        assert "\n" not in str(exc) and key in str(exc), str(exc)
    else:
        assert _fits(kind, value), (key, value)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ({"substeps": True}, "substeps: expected a whole number, got True"),
        ({"dt": "0.001"}, "dt: expected a number, got '0.001'"),
        ({"coulomb": ["0", "1"]}, "coulomb: expected an array of numbers"),
        ({"payload": 0.5}, "[payload]: expected a table, got 0.5"),
        ({"sensor": 5}, "[sensor]: expected a table, got 5"),
        ({"flexible": "yes"}, "[flexible]: expected a table, got 'yes'"),
    ],
)
def test_each_class_of_coercion_is_named(text, fragment):
    from repetita.plants.rc_params import plant_params_from_mapping

    with pytest.raises(InputError, match=None) as info:
        plant_params_from_mapping(text, "plant.toml")
    assert fragment in str(info.value)


def test_a_model_file_refuses_a_name_that_is_a_number_and_a_string_gravity():
    from repetita.models.loader import params_from_mapping

    link = {"mass": 1.0, "length": 1.0, "com": 0.5, "inertia": 0.1}
    with pytest.raises(InputError, match="name: expected a string, got 42"):
        params_from_mapping({"name": 42, "links": [link]}, "arm.toml")
    with pytest.raises(InputError, match="gravity: expected a number, got '0'"):
        params_from_mapping({"gravity": "0", "links": [link]}, "arm.toml")


@given(st.one_of(st.text(), st.booleans()))
def test_require_finite_takes_numbers_only(value):
    with pytest.raises(InputError, match="expected a number"):
        require_finite(value, "task.toml: input_bound")


def test_a_table_is_built_only_from_a_table():
    from repetita.models.arm import Motor

    for bad in (0.5, "yes", [1, 2], True):
        with pytest.raises(InputError, match="expected a table"):
            dataclass_from_mapping(Motor, bad, "arm.toml: links[1].motor")
