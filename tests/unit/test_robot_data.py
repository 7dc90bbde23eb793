"""The robots of example-robot-data, and what a user is told when the extras are missing."""

from __future__ import annotations

import importlib.util

import pytest

import repetita.models.robot_data as robot_data
from repetita.errors import InputError


@pytest.mark.parametrize(
    ("pinocchio", "extras"), [(True, '"repetita[robots]"'), (False, '"repetita[urdf,robots]"')]
)
def test_a_missing_robot_package_names_every_extra_it_needs(monkeypatch, pinocchio, extras):
    real = importlib.util.find_spec
    monkeypatch.setattr(robot_data, "example_robot_dir", lambda: None)
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        # Any spec object stands for an installed Pinocchio.
        lambda name, *a: (
            (object() if pinocchio else None) if name == "pinocchio" else real(name, *a)
        ),
    )
    with pytest.raises(InputError, match=r"pip install ") as err:
        robot_data.example_robot("panda")
    assert str(err.value).endswith(f"pip install {extras}")
