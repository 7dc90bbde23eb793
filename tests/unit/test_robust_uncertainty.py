"""Uncertainty specification: TOML and CLI forms, Δ matrices, vertices."""

from __future__ import annotations

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.robust.uncertainty import (
    SEED_UNCERTAINTY,
    UncertainParameter,
    Uncertainty,
    load_uncertainty,
    parse_joint_bound,
    uncertainty_from_mapping,
    vertex_signs,
)


def test_seed_case():
    assert SEED_UNCERTAINTY.bounds.tolist() == [0.3, 1.0]
    assert [p.joint for p in SEED_UNCERTAINTY.parameters] == [0, 1]


def test_stiffness_delta_is_single_minus_one(scara_arm):
    x = np.zeros((3, 4))
    D = SEED_UNCERTAINTY.delta_function(scara_arm)(x)
    assert D.shape == (2, 3, 4, 4)
    for j in range(2):
        expected = np.zeros((4, 4))
        expected[2 + j, j] = -1.0  # row p_j, column q_j
        np.testing.assert_array_equal(D[j, 0], expected)


def test_matrix_entry_and_round_trip():
    data = {
        "parameters": [
            {"kind": "matrix", "row": 3, "col": 1, "bound": 0.5},
            {"kind": "damping", "joint": 2, "bound": 0.1},
        ]
    }
    unc = uncertainty_from_mapping(data)
    assert unc.parameters[0] == UncertainParameter("matrix", 0.5, row=2, col=0)
    assert unc.parameters[1].label() == "damping[2]"
    assert uncertainty_from_mapping(unc.to_mapping()) == unc


@pytest.mark.parametrize(
    "data, fragment",
    [
        ({"parameters": [{"kind": "stiffness", "joint": 1, "bound": 0.3, "extra": 1}]}, "extra"),
        ({"parameters": [{"kind": "spring", "joint": 1, "bound": 0.3}]}, "kind"),
        ({"parameters": [{"kind": "stiffness", "joint": 0, "bound": 0.3}]}, "1-based"),
        ({"parameters": [{"kind": "stiffness", "joint": 1, "bound": -1}]}, "positive"),
        ({"parameters": [{"kind": "stiffness", "joint": 1}]}, "bound"),
        ({"parameters": []}, "non-empty"),
        ({"params": []}, "unknown key"),
    ],
)
def test_bad_mappings(data, fragment):
    with pytest.raises(InputError, match=fragment):
        uncertainty_from_mapping(data, where="u.toml")


def test_toml_file(tmp_path):
    path = tmp_path / "u.toml"
    path.write_text('[[parameters]]\nkind = "stiffness"\njoint = 2\nbound = 1.0\n')
    assert load_uncertainty(path).parameters[0].joint == 1
    with pytest.raises(InputError, match="not found"):
        load_uncertainty(tmp_path / "missing.toml")


def test_cli_form():
    assert parse_joint_bound("1=0.3") == UncertainParameter("stiffness", 0.3, joint=0)
    for bad in ("1", "a=0.3", "0=0.3", "1=-2", "1=nan"):
        with pytest.raises(InputError):
            parse_joint_bound(bad)


def test_index_checks(scara_arm):
    unc = Uncertainty((UncertainParameter("stiffness", 1.0, joint=4),))
    with pytest.raises(InputError, match="joint 5"):
        unc.delta_function(scara_arm)
    with pytest.raises(InputError, match="needs an arm"):
        SEED_UNCERTAINTY.check(4, None)


def test_vertex_signs_cover_all_pairs():
    s = vertex_signs(3)
    assert s.shape == (4, 3)
    full = {tuple(v) for v in s} | {tuple(-v) for v in s}
    assert len(full) == 8
