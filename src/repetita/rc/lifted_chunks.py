"""The lifted cycle map in chunks of samples: its causal, state-driven structure.

One cycle of the sampled linearisation, ``δx_{k+1} = Φ_k δx_k + Γ_k U_k δw``
(``U_k`` the hat weights of the knots at sample ``k``), gives the position
responses ``[G | O]`` to the knot weights and to the start state
(:class:`~repetita.rc.lifted.LiftedCycle`). Split the cycle into
chunks of ``b`` samples starting at ``s_c``. Inside chunk ``c`` the state is

    Z_{s_c + k} = Φ(s_c + k, s_c) Y_c + L_c(k),

``Y_c = [Z | Φ(s_c, 0)]`` the responses at the chunk's start and ``L_c(k)``
the response to the inputs inside the chunk, which reach only the few knots
with a weight there (a hat spans two knot spacings). So every chunk of rows
of ``[G | O]`` is a product of rank ``nx`` plus a narrow block:

    [G | O]_c = C Φ(s_c + k, s_c) Y_c + C L_c(k) placed on the chunk's columns.

Products with ``[G | O]`` then need ``nx`` numbers per chunk and the narrow
blocks, never the dense ``G`` (8 MB for the seed cycle): the normal matrix of
the model law's update costs a tenth of the dense product, and ``Gᵀ δq`` a
fifth. The recursion itself runs over the ``b`` samples of every chunk at
once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ChunkedLift", "chunked_lift"]


@dataclass(frozen=True, eq=False)
class ChunkedLift:
    """The position responses ``[G | O]`` of a lifted cycle, by chunks of samples.

    ``c`` chunks of ``b`` samples (the last one padded with rows of zeros),
    ``n`` positions, ``nx`` states, ``W`` local columns per chunk and
    ``n_wx = n_w + nx`` columns of ``[G | O]`` (knot weights, then start state).

    Attributes
    ----------
    start : ndarray, shape (c, nx, n_wx)
        ``Y_c``: the state's responses at the first sample of each chunk.
    through : ndarray, shape (c, b·n, nx)
        ``C Φ(s_c + k, s_c)``: positions at the chunk's samples per start state.
    local : ndarray, shape (c, b·n, W)
        ``C L_c(k)``: positions per knot weight of the chunk's own inputs.
    columns : ndarray of int, shape (c, W)
        The column of ``[G | O]`` of each local column; ``n_wx`` for padding
        (local columns of zeros).
    n_samples : int
        Samples of the cycle, N.
    chunk : int
        Samples per chunk, b.
    """

    start: np.ndarray
    through: np.ndarray
    local: np.ndarray
    columns: np.ndarray
    n_samples: int
    chunk: int

    @property
    def width(self) -> int:
        """Columns of ``[G | O]``, ``n_wx``."""
        return self.start.shape[2]

    def first_rows(self, samples: int) -> ChunkedLift:
        """The same map with the rows of samples from ``samples`` on set to zero.

        Parameters
        ----------
        samples : int
            Samples kept, from the first (at most N).

        Returns
        -------
        ChunkedLift
        """
        n_chunks, rows, _ = self.through.shape
        b = self.chunk
        n = rows // b
        keep = (np.arange(n_chunks * b) < samples).reshape(n_chunks, b, 1, 1)
        through = (self.through.reshape(n_chunks, b, n, -1) * keep).reshape(self.through.shape)
        local = (self.local.reshape(n_chunks, b, n, -1) * keep).reshape(self.local.shape)
        return ChunkedLift(self.start, through, local, self.columns, self.n_samples, b)

    def rmatmul(self, y: np.ndarray) -> np.ndarray:
        """``[G | O]ᵀ y``: the transpose applied to position deviations.

        Parameters
        ----------
        y : ndarray, shape (R,) or (R, r)
            Rows in the order of ``G.reshape(N·n, -1)``, ``R ≤ N·n``; the
            missing rows count as zero.

        Returns
        -------
        ndarray, shape (n_wx,) or (n_wx, r)
        """
        y = np.asarray(y, float)
        cols = y.reshape(len(y), -1)
        n_chunks, rows, _ = self.through.shape
        padded = np.zeros((n_chunks * rows, cols.shape[1]))
        padded[: len(cols)] = cols
        padded = padded.reshape(n_chunks, rows, -1)
        # nx numbers per chunk carry everything before it ...
        at_start = np.matmul(self.through.transpose(0, 2, 1), padded)
        n_wx = self.width
        out = self.start.reshape(-1, n_wx).T @ at_start.reshape(-1, cols.shape[1])
        # ... and the chunk's own inputs act on its few local columns.
        near = np.matmul(self.local.transpose(0, 2, 1), padded).reshape(-1, cols.shape[1])
        index = self.columns.reshape(-1)
        for j in range(cols.shape[1]):
            out[:, j] += np.bincount(index, near[:, j], minlength=n_wx + 1)[:n_wx]
        return out[:, 0] if y.ndim == 1 else out

    def gram(self) -> np.ndarray:
        """``[G | O]ᵀ [G | O]``, shape (n_wx, n_wx), chunk by chunk.

        With ``T_c`` the through map, ``L_c`` the placed local block:
        ``Σ_c Y_cᵀ (T_cᵀ T_c) Y_c + Y_cᵀ T_cᵀ L_c + L_cᵀ T_c Y_c + L_cᵀ L_c``.
        """
        n_wx = self.width
        tr_t = self.through.transpose(0, 2, 1)
        start = self.start
        weighted = np.matmul(np.matmul(tr_t, self.through), start)
        gram = np.zeros((n_wx + 1, n_wx + 1))
        gram[:n_wx, :n_wx] = start.reshape(-1, n_wx).T @ weighted.reshape(-1, n_wx)
        cross = np.matmul(start.transpose(0, 2, 1), np.matmul(tr_t, self.local))
        near = np.matmul(self.local.transpose(0, 2, 1), self.local)
        # Repeated indices are only the padding column, whose sums are dropped.
        for c, cols in enumerate(self.columns):
            gram[:n_wx, cols] += cross[c]
            gram[cols, :n_wx] += cross[c].T
            gram[np.ix_(cols, cols)] += near[c]
        return gram[:n_wx, :n_wx]

    def dense(self) -> np.ndarray:
        """``[G | O]`` itself, shape (N, n, n_wx)."""
        n_wx = self.width
        n_chunks, rows, _ = self.through.shape
        full = np.matmul(self.through, self.start)
        for c, cols in enumerate(self.columns):
            real = cols < n_wx
            full[c][:, cols[real]] += self.local[c][:, real]
        b = self.chunk
        return full.reshape(n_chunks * b, rows // b, n_wx)[: self.n_samples]


def chunked_lift(
    Phi: np.ndarray,
    Gamma: np.ndarray,
    basis: np.ndarray,
    n: int,
    chunk: int = 64,
    support: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[ChunkedLift, np.ndarray]:
    """Lift the steps ``(Φ_k, Γ_k)`` of one cycle with the hat inputs ``basis``, by chunks.

    Parameters
    ----------
    Phi : ndarray, shape (N, nx, nx)
        Step transition matrices.
    Gamma : ndarray, shape (N, nx, m)
        Zero-order-hold input matrices.
    basis : ndarray, shape (N, K)
        Hat weights of the K knots at each sample; input ``i`` on knot ``j``
        is column ``j m + i`` of ``G``.
    n : int
        Positions: the first ``n`` states.
    chunk : int
        Samples per chunk, b.
    support : (ndarray, ndarray), optional
        ``(rows, knots)`` of the non-zero weights of ``basis``, ordered as by
        ``np.nonzero(basis)``, when the caller knows them (``np.nonzero`` on
        the seed cycle's 1600 × 160 hats costs 1.5 ms, a third of the lift).

    Returns
    -------
    lift : ChunkedLift
        Rows of the samples 0 … N−1.
    end : ndarray, shape (nx, n_w + nx)
        ``[Γ_N | Φ_N]``: the end state's responses (``Φ_N`` the monodromy).
    """
    n_samples, nx, _ = Phi.shape
    m = Gamma.shape[2]
    n_knots = basis.shape[1]
    n_w = n_knots * m
    n_wx = n_w + nx
    n_chunks = -(-n_samples // chunk)
    pad = n_chunks * chunk - n_samples
    steps = np.concatenate([Phi, np.broadcast_to(np.eye(nx), (pad, nx, nx))])
    steps = steps.reshape(n_chunks, chunk, nx, nx)
    # The knots with a weight in each chunk, each given a slot there.
    rows, knots = np.nonzero(basis) if support is None else support
    weights = basis[rows, knots]
    of_chunk, in_chunk = rows // chunk, rows % chunk
    pairs = np.unique(of_chunk * n_knots + knots)
    pair_chunk, pair_knot = pairs // n_knots, pairs % n_knots
    counts = np.bincount(pair_chunk, minlength=n_chunks)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pair_slot = np.arange(len(pairs)) - first[pair_chunk]
    slots = int(counts.max())
    slot_of = np.zeros((n_chunks, n_knots), int)
    slot_of[pair_chunk, pair_knot] = pair_slot
    knot_of = np.full((n_chunks, slots), -1)
    knot_of[pair_chunk, pair_slot] = pair_knot
    columns = knot_of[:, :, None] * m + np.arange(m)
    columns = np.where(knot_of[:, :, None] < 0, n_wx, columns).reshape(n_chunks, slots * m)
    # Z[k, c] = [Φ(s_c + k, s_c) | L_c(k)], all chunks at once (sample-major:
    # each step's product runs on contiguous memory, twice as fast); Γ_k U_k
    # is written in place first, as in a sample-by-sample recursion.
    Z = np.zeros((chunk + 1, n_chunks, nx, nx + slots * m))
    Z[0, :, :, :nx] = np.eye(nx)
    col = nx + slot_of[of_chunk, knots] * m
    for i in range(m):
        Z[in_chunk + 1, of_chunk, :, col + i] = Gamma[rows, :, i] * weights[:, None]
    steps = np.ascontiguousarray(steps.transpose(1, 0, 2, 3))
    for k in range(chunk):
        Z[k + 1] += steps[k] @ Z[k]
    # The chunks' start responses, one chunk after the other.
    start = np.zeros((n_chunks + 1, nx, n_wx + 1))
    start[0, :, n_w:n_wx] = np.eye(nx)
    for c in range(n_chunks):
        start[c + 1] = Z[chunk, c, :, :nx] @ start[c]
        start[c + 1][:, columns[c]] += Z[chunk, c, :, nx:]
    rows_kept = (np.arange(n_chunks * chunk) < n_samples).reshape(n_chunks, chunk, 1, 1)
    positions = Z[:chunk, :, :n].transpose(1, 0, 2, 3) * rows_kept
    through = np.ascontiguousarray(positions[..., :nx]).reshape(n_chunks, chunk * n, nx)
    local = np.ascontiguousarray(positions[..., nx:]).reshape(n_chunks, chunk * n, -1)
    lift = ChunkedLift(start[:n_chunks, :, :n_wx].copy(), through, local, columns, n_samples, chunk)
    return lift, start[n_chunks, :, :n_wx].copy()
