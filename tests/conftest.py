"""Shared fixtures: arms and the seed cycle are built once per test module."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="module")
def scara_arm():
    from repetita.models import scara

    return scara()


@pytest.fixture(scope="module")
def deluca_arm():
    from repetita.models import deluca3r

    return deluca3r()


@pytest.fixture(scope="module")
def seed_cycle(scara_arm):
    from repetita.cycles import seed_cycle

    return seed_cycle(scara_arm)
