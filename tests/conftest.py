"""Shared fixtures: arms and the seed cycle are built once per test module."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# As in the CLI: single-threaded BLAS for stacks of small matrices.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

# The property-based tests explore new random inputs on every local run; in CI
# they replay one fixed sequence, so that a landing is judged on the code, not
# on the draw (a failure found locally becomes a fixed example in the test).
from hypothesis import settings  # noqa: E402

settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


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
