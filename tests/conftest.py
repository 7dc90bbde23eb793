"""Shared fixtures: arms and the seed cycle are built once per test module."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# As in the CLI: single-threaded BLAS for stacks of small matrices.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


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
