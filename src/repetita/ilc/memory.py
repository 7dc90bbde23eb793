"""What an ILC run will hold in memory, estimated before it starts, and the refusal
of a run that cannot fit (issue 23).

Every part of a run is linear in the samples N of a trial (the lifted map of
norm-optimal ILC too, :mod:`repetita.ilc.lifted`), so a run's peak is
``fixed + N × (per trial × trials + per run)`` bytes. The per-sample figures
are counted from the arrays that the plant and the laws allocate, plus
CasADi's graphs of the mapped trial, which hold a few kB per sample whatever
the arm (measured by ``benchmarks/bench_ilc_memory.py``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

__all__ = ["MemoryEstimate", "check_ilc_memory", "estimate_ilc_memory", "memory_limit"]

_DOUBLE = 8

#: CasADi's mapped trial, law and (norm-optimal) sensitivity functions, bytes per
#: sample: 110 MB − 71 MB over the 3 600 samples from a 10 s to a 100 s path of the
#: 3R arm is 11 kB per sample for the whole run (benchmarks/bench_ilc_memory.py),
#: of which the arrays counted below are 3 kB; the rest, rounded up, is this.
CASADI_PER_SAMPLE = 12_000

#: Fraction of the machine's physical memory that a run may plan to use.
MEMORY_FRACTION = 0.5


@dataclass(frozen=True)
class MemoryEstimate:
    """The bytes an ILC run plans to hold, by part.

    Attributes
    ----------
    samples : int
        N, samples of a trial.
    reference : int
        The plant's reference at the RK4 stage times and CasADi's graphs, bytes.
    trials : int
        The recorded trials that the history keeps, bytes.
    law : int
        What the law keeps (norm-optimal: the lifted map and its Riccati gains), bytes.
    """

    samples: int
    reference: int
    trials: int
    law: int

    @property
    def total(self) -> int:
        """All parts, bytes."""
        return self.reference + self.trials + self.law


def estimate_ilc_memory(
    n: int, d: int, samples: int, substeps: int, trials: int, method: str, plants: int = 1
) -> MemoryEstimate:
    """Bytes an ILC run of ``trials`` trials of ``samples`` samples will hold.

    Parameters
    ----------
    n : int
        Joints of the arm (its state has 2n entries).
    d : int
        Task coordinates, 2 (planar) or 3 (spatial).
    samples : int
        N, samples of a trial (duration / T_c + 1).
    substeps : int
        Integration steps per sample interval (2 substeps + 1 stage times each).
    trials : int
        Trials kept in the history.
    method : str
        The law (:data:`repetita.ilc.run.METHODS`); norm-optimal keeps its
        lifted map.
    plants : int
        Simulated arms that hold the reference: 1 for the model itself, 2
        for a plant that is not its model (it carries the model's plant).

    Returns
    -------
    MemoryEstimate
    """
    f = 1 if d == 2 else 9  # the frame input: a tangent angle or a 3×3 rotation
    nx = 2 * n
    stages = 2 * substeps + 1
    # Stage times, the path's position, velocity, acceleration and frame there,
    # and the reference rows (p, v, frame) twice (built, then reshaped).
    reference = (
        plants
        * samples
        * (stages * (1 + 3 * d + f + 2 * (2 * d + f)) * _DOUBLE + CASADI_PER_SAMPLE)
    )
    # One trial: t, v, u', y, y_ref, x and the extras (errors, q, q̇, u, torques,
    # H, frame, path error), plus the next feedforward.
    per_trial = (3 + 8 * d + 6 * n + f + nx) * _DOUBLE
    law = 0
    if method == "norm-optimal":
        m = nx + d
        # A, B0, B1, C twice (CasADi's output and its transposed copy), and the
        # Riccati sweep's closed loop, gain and feedback per interval.
        law = samples * (2 * (nx * nx + 3 * nx * d) + m * m + 2 * d * m) * _DOUBLE
    return MemoryEstimate(samples, reference, samples * per_trial * trials, law)


def memory_limit() -> int:
    """Bytes a run may plan to use: :data:`MEMORY_FRACTION` of the physical memory.

    ``REPETITA_MEMORY_LIMIT`` (bytes) overrides it.

    Returns
    -------
    int
    """
    env = os.environ.get("REPETITA_MEMORY_LIMIT")
    if env:
        return int(float(env))
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # not on this platform
        total = 8 << 30
    return int(MEMORY_FRACTION * total)


def check_ilc_memory(estimate: MemoryEstimate, limit: int | None = None) -> None:
    """Refuse a run whose estimate is over ``limit``.

    Parameters
    ----------
    estimate : MemoryEstimate
    limit : int, optional
        Bytes; default :func:`memory_limit`.

    Raises
    ------
    ValueError
        One line: the samples, the estimate and the limit.
    """
    limit = memory_limit() if limit is None else int(limit)
    if estimate.total > limit:
        raise ValueError(
            f"a trial of {estimate.samples:,} samples needs about "
            f"{estimate.total / 2**30:.3g} GiB (path {estimate.reference / 2**30:.3g}, trials "
            f"{estimate.trials / 2**30:.3g}, law {estimate.law / 2**30:.3g}), over the limit "
            f"of {limit / 2**30:.3g} GiB: shorten the path or give fewer trials"
        )
