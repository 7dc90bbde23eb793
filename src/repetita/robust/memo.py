"""A small memo of the last evaluations of a function of time, shared by the robust systems."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__: list[str] = []


class _Memo:
    """Remember the last few evaluations of ``fn(t)`` by the bytes of ``t``.

    The audit evaluates many perturbed systems on the same integration grid;
    the nominal ``A`` and the ``Δ_j`` there are computed once.
    """

    def __init__(self, fn: Callable[[np.ndarray], np.ndarray], size: int = 6):
        self.fn = fn
        self.size = size
        self.store: dict[bytes, np.ndarray] = {}

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, float))
        key = t.tobytes()
        hit = self.store.get(key)
        if hit is None:
            hit = self.fn(t)
            if len(self.store) >= self.size:
                self.store.pop(next(iter(self.store)))
            self.store[key] = hit
        return hit
