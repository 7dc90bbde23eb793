"""A planar arm's batch functions with its numbers as inputs, compiled once per structure.

CasADi's virtual machine evaluates the SCARA's ``∂f/∂x`` (610 instructions)
at about 1.5 µs per point, and one run of repetitive control asks for it at
some 4500 points, on the nominal arm and on the identified one. Compiling each
arm's own functions (:mod:`repetita.models.compiled`) would compile again for
every identified or perturbed arm. Here the link numbers are symbols: the
functions of every planar arm with the same number of links and the same
angle convention share one compiled library, and an arm passes its numbers in.
The expressions are those of :class:`~repetita.models.arm.Arm` built on
symbols (:func:`~repetita.models.planar.planar_mechanics`), so they carry out the
same operations on the same values: the results agree with the arm's own
functions to the last bit (``tests/unit/test_planar_compiled.py``).

Inverse dynamics is compiled up to ``G u``: the arm's own function divides by
the (diagonal) input gain last, which :meth:`Arm.inverse_dynamics` does in numpy.
"""

from __future__ import annotations

import functools
import os
from types import SimpleNamespace

import casadi as cs
import numpy as np

from repetita.models.params import ArmParams
from repetita.models.planar import hamiltonian_drift, inverse_dynamics_rhs, planar_mechanics

__all__ = ["KINDS", "planar_function", "planar_numbers"]

#: Numbers per link in :func:`planar_numbers`.
_PER_LINK = ("mass", "length", "com", "inertia", "stiffness", "rest_angle", "damping")


#: The functions :func:`planar_function` compiles, and their inputs (``θ`` last).
KINDS = {
    "A": "(x, θ) ↦ ∂f/∂x, dense (2n, 2n)",
    "momentum": "(q, q̇, θ) ↦ p = M(q) q̇",
    "input_torque": "(q, q̇, q̈, θ) ↦ G u, the joint torques of the motion",
}


def planar_numbers(params: ArmParams) -> np.ndarray:
    """``θ``: the numbers of a planar arm in the order of :func:`planar_function`.

    Per link its mass, length, centre of mass, inertia, stiffness, rest angle
    and total damping (the joint's own plus the motor's back-EMF, as the arm
    adds them), then the gravity.

    Parameters
    ----------
    params : ArmParams

    Returns
    -------
    ndarray, shape (7 n + 1,)
        SI units.
    """
    out = []
    for lk in params.links:
        damping = lk.damping + (lk.motor.back_emf_damping if lk.motor else 0.0)
        out.extend([lk.mass, lk.length, lk.com, lk.inertia, lk.stiffness, lk.rest_angle, damping])
    out.append(params.gravity)
    return np.array(out, float)


def planar_function(kind: str, n: int, angles: str) -> cs.Function | None:
    """The compiled function ``kind`` of planar arms of ``n`` links, or None without a compiler.

    Built and looked up in the on-disk cache once per process, structure and
    compile settings (``REPETITA_COMPILE``, ``CC``, ``REPETITA_CACHE``), and
    only when first asked for.

    Parameters
    ----------
    kind : {"A", "momentum", "input_torque"}
        See :data:`KINDS`.
    n : int
        Links.
    angles : {"absolute", "relative"}
        The arm's angle convention.

    Returns
    -------
    casadi.Function or None
        None when compilation is off or fails (:func:`~repetita.models.compiled.compiled_function`).
    """
    from repetita.models.compiled import cache_dir

    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, not {kind!r}")
    settings = tuple(os.environ.get(v) for v in ("REPETITA_COMPILE", "CC"))
    return _planar_function(kind, int(n), str(angles), settings, str(cache_dir()))


@functools.lru_cache(maxsize=16)
def _planar_function(kind: str, n: int, angles: str, *_settings) -> cs.Function | None:
    """:func:`planar_function` for one structure; ``_settings`` only key the cache."""
    from repetita.models.compiled import compiled_function

    inputs, output = _planar_expressions(n, angles)[kind]
    return compiled_function(cs.Function(f"planar{n}_{angles}_{kind}", inputs, [output]))


@functools.lru_cache(maxsize=8)
def _planar_expressions(n: int, angles: str) -> dict:
    """Inputs and output of each of :data:`KINDS`, on symbols for the numbers ``θ``."""
    theta = cs.SX.sym("theta", len(_PER_LINK) * n + 1)
    links = [
        SimpleNamespace(**{k: theta[len(_PER_LINK) * i + j] for j, k in enumerate(_PER_LINK)})
        for i in range(n)
    ]
    params = SimpleNamespace(links=links, angles=angles, gravity=theta[-1], n=n)
    damping = cs.vertcat(*[lk.damping for lk in links])
    q, p = cs.SX.sym("q", n), cs.SX.sym("p", n)
    qd, qdd = cs.SX.sym("qd", n), cs.SX.sym("qdd", n)
    x = cs.vertcat(q, p)
    M, V, _, _ = planar_mechanics(params, q)

    def damp(v):
        return damping * v

    _, dHdq, f = hamiltonian_drift(p, cs.solve(M, p), V, q, damp)
    return {
        "A": ([x, theta], cs.densify(cs.jacobian(f, x))),
        "momentum": ([q, qd, theta], M @ qd),
        "input_torque": ([q, qd, qdd, theta], inverse_dynamics_rhs(M, dHdq, q, p, qd, qdd, damp)),
    }
