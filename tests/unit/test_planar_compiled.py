"""The compiled planar functions with the numbers as inputs against each arm's own functions."""

import dataclasses

import numpy as np
import pytest

from repetita.models import deluca3r, scara
from repetita.models.arm import Arm
from repetita.models.planar_compiled import KINDS, planar_function


def _arms():
    nominal = scara()
    links = [
        dataclasses.replace(
            lk,
            stiffness=lk.stiffness + 0.15,
            damping=lk.damping + 0.01,
            motor=dataclasses.replace(lk.motor, kt=lk.motor.kt * 0.93),
        )
        for lk in nominal.params.links
    ]
    identified = Arm(dataclasses.replace(nominal.params, links=tuple(links)))
    vertical = Arm(dataclasses.replace(deluca3r().params, gravity=9.81))
    # Absolute angles with motors (the SCARA and a changed one), relative
    # angles with torque input, with and without gravity.
    return [nominal, identified, deluca3r(), vertical]


@pytest.mark.parametrize("arm", _arms(), ids=lambda a: a.params.name)
def test_batches_are_bit_for_bit_the_arms_own_functions(arm):
    """A, momentum and inverse dynamics, compiled and shared, against the virtual machine.

    The same operations on the same numbers (module docstring), so equality is
    exact, over batch sizes below, at and across the map's block of 256 points.
    """
    if planar_function("A", arm.n, arm.params.angles) is None:
        pytest.skip("no C compiler: the arm keeps its own functions")
    rng = np.random.default_rng(arm.n)
    n = arm.n
    for N in (1, 7, 256, 300, 1000):
        X = 2 * rng.standard_normal((N, 2 * n))
        q, qd, qdd = (2 * rng.standard_normal((N, n)) for _ in range(3))
        np.testing.assert_array_equal(arm.jacobian(X), arm._call_buffered(arm.cs_A, X))
        np.testing.assert_array_equal(arm.momentum(q, qd), arm._call(arm.cs_momentum, q, qd))
        np.testing.assert_array_equal(
            arm.inverse_dynamics(q, qd, qdd), arm._call(arm.cs_inverse_dynamics, q, qd, qdd)
        )
    # One point goes through the arm's own functions: the same numbers again.
    np.testing.assert_array_equal(arm.jacobian(X[0]), arm.jacobian(X[:1])[0])


def test_without_a_compiler_the_arm_keeps_its_own_functions(monkeypatch, tmp_path):
    """REPETITA_COMPILE=0: no shared functions, and the same numbers from the arm's own."""
    monkeypatch.setenv("REPETITA_COMPILE", "0")
    monkeypatch.setenv("REPETITA_CACHE", str(tmp_path))
    assert all(planar_function(kind, 2, "absolute") is None for kind in KINDS)
    arm = scara()
    X = np.random.default_rng(1).standard_normal((10, 4))
    np.testing.assert_array_equal(arm.jacobian(X), arm._call_buffered(arm.cs_A, X))
    assert arm._planar_batch("A", X) is None
    assert not list(tmp_path.iterdir())


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="kind must be one of"):
        planar_function("mass", 2, "absolute")
