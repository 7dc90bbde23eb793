"""The lifted cycle map of the model law: how one cycle's input moves the next
cycle's states, from the step matrices of the linearisation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from repetita.cycles import Cycle
from repetita.floquet import PeriodicSystem, step_matrices
from repetita.rc.lifted_chunks import ChunkedLift, chunked_lift

__all__ = ["LiftedCycle", "lifted_cycle"]


@dataclass(frozen=True, eq=False)
class LiftedCycle:
    """The sampled linearisation of a cycle: one cycle as a linear map.

    With the input held over each sample (zero-order hold), deviations from
    the desired cycle obey ``δx_{k+1} = Φ_k δx_k + Γ_k δu_k``. Over one cycle
    of ``N`` samples, the sampled joint positions are

        δq = O δx_0 + G δw,      δx_N = Φ_N δx_0 + Γ_N δw,

    where ``δu = basis @ δw`` (per joint) is an input change spanned by
    periodic hat functions.

    Attributes
    ----------
    dt : float
        Sample time, s.
    x_ref : ndarray, shape (N+1, nx)
        Desired states at the sample instants (``x_ref[N] = x_ref[0]``).
    Phi, Gamma : ndarray, shapes (N, nx, nx), (N, nx, m)
        Step transition and zero-order-hold input matrices.
    basis : ndarray, shape (N, K)
        Hat functions of the input change, one column per knot.
    O : ndarray, shape (N, n, nx)
        Position response to the initial state deviation.
    response : ChunkedLift
        ``[G | O]`` by chunks of samples
        (:mod:`repetita.rc.lifted_chunks`), for products with ``G``
        that never form it.
    monodromy : ndarray, shape (nx, nx)
        ``Φ_{N−1} ⋯ Φ_0``; equals the Floquet monodromy of the cycle.
    Gamma_N : ndarray, shape (nx, K·m)
        End-state response to the knot weights.
    """

    dt: float
    x_ref: np.ndarray
    Phi: np.ndarray
    Gamma: np.ndarray
    basis: np.ndarray
    O: np.ndarray
    response: ChunkedLift
    monodromy: np.ndarray
    Gamma_N: np.ndarray

    @functools.cached_property
    def G(self) -> np.ndarray:
        """Position response to the knot weights, shape (N, n, K·m), formed on first use.

        Columns ordered knot-major: ``(knot 0, input 0), (knot 0, input 1), …``.
        """
        return self.response.dense()[:, :, : -self.O.shape[2]]


def _hat_support(n_samples: int, spacing: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``(rows, knots)`` of the non-zero hat weights in the order of ``np.nonzero``.

    Only the 2 spacing − 1 samples around each knot carry its hat, and on a
    circle of at least 2 spacing samples the offset from the knot is the
    circular distance; None on a shorter circle.
    """
    if n_samples < 2 * spacing:
        return None
    n_knots = int(np.ceil(n_samples / spacing))
    j = np.arange(n_knots)
    rows = np.concatenate([(j * spacing + d) % n_samples for d in range(1 - spacing, spacing)])
    knots = np.tile(j, 2 * spacing - 1)
    order = np.argsort(rows * n_knots + knots)
    return rows[order], knots[order]


def _hat_basis(n_samples: int, spacing: int) -> np.ndarray:
    """Periodic piecewise-linear hat functions with knots every ``spacing`` samples, (N, K)."""
    n_knots = int(np.ceil(n_samples / spacing))
    support = _hat_support(n_samples, spacing)
    if support is not None:
        # Write the samples of each hat (_hat_support), not all N × K distances.
        rows, knots = support
        basis = np.zeros((n_samples, n_knots))
        d = (rows - knots * spacing + spacing) % n_samples - spacing
        basis[rows, knots] = 1.0 - np.abs(2 * d) / (2.0 * spacing)
        return basis / basis.sum(axis=1, keepdims=True)
    k = np.arange(n_samples)[:, None]
    j = np.arange(n_knots)[None, :]
    # Twice the distance of every sample to every knot on the circle of N
    # samples, in integers (N may be odd; an integer modulo is the cheaper one).
    dist2 = np.abs((2 * (k - j * spacing) + n_samples) % (2 * n_samples) - n_samples)
    basis = np.clip(1.0 - dist2 / (2.0 * spacing), 0.0, None)
    return basis / basis.sum(axis=1, keepdims=True)


def _basis_support(basis: np.ndarray, spacing: int) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, knots)`` of the non-zero weights of ``basis``, as ``np.nonzero`` gives them.

    From the hats' own pattern (:func:`_hat_support`) when ``basis`` has
    exactly those non-zeros (``np.nonzero`` itself costs 1.5 ms on 1600 × 160).
    """
    support = _hat_support(len(basis), spacing)
    if (
        support is not None
        and basis.shape[1] == int(np.ceil(len(basis) / spacing))
        and np.all(basis[support] != 0)
        and np.count_nonzero(basis) == len(support[0])
    ):
        return support
    return np.nonzero(basis)


def _lower_inverse(L: np.ndarray, leaf: int = 64) -> np.ndarray:
    """Inverse of the lower-triangular ``L`` (n, n), by halves.

    ``[[A, 0], [B, C]]⁻¹ = [[A⁻¹, 0], [−C⁻¹ B A⁻¹, C⁻¹]]``, recursively down to
    blocks of ``leaf``: n³/3 operations instead of the 2n³ of a general
    inverse, and for the 320 × 320 factor of the model law a tenth of the time
    of ``np.linalg.inv`` (which does not know the zeros).
    """
    n = len(L)
    if n <= leaf:
        return np.linalg.inv(L)
    h = n // 2
    A = _lower_inverse(L[:h, :h], leaf)
    C = _lower_inverse(L[h:, h:], leaf)
    out = np.zeros_like(L)
    out[:h, :h] = A
    out[h:, h:] = C
    out[h:, :h] = -C @ (L[h:, :h] @ A)
    return out


def _causal_bands(basis: np.ndarray, n: int, valid: int, m: int, bands: int = 16):
    """Row bands of the lifted ``G`` (``valid·n`` rows) and the columns each needs.

    Sample ``k`` responds only to the knots with a weight on a sample before
    ``k`` (the zero-order hold acts from the next sample on), and these are
    the first knots: column ``j m + i`` is zero above the first sample of knot
    ``j``. Returns ``(row_start, row_stop, n_columns)`` per band, the columns
    to the right of ``n_columns`` being zero in the band's rows. This is the
    causality the chunked map (:mod:`repetita.rc.lifted_chunks`) rests
    on; the update no longer needs the bands, the tests check ``G`` by them.
    """
    first = np.argmax(basis > 0, axis=0)  # first weighted sample of each knot
    edges = np.linspace(0, valid, bands + 1).round().astype(int)
    out = []
    for k0, k1 in zip(edges[:-1], edges[1:]):
        if k1 > k0:
            # Rows of samples < k1 see the knots whose first sample is < k1 − 1.
            seen = np.flatnonzero(first <= k1 - 2)
            # A prefix of the columns: the knots are in time order except where
            # a hat wraps around the end of the cycle.
            knots = int(seen.max()) + 1 if len(seen) else 0
            out.append((int(k0) * n, int(k1) * n, knots * m))
    return out


def lifted_cycle(
    cycle: Cycle,
    dt: float,
    knot_spacing: int = 10,
    friction: PeriodicSystem | None = None,
    payload=None,
) -> LiftedCycle:
    """Lift the linearisation of ``cycle`` on the nominal model to a cycle map.

    The step matrices come from :func:`repetita.floquet.step_matrices` (exact
    ``expm`` at rest, fourth-order Magnus while moving) applied to the
    augmented system ``[[A(t), B], [0, 0]]``, whose transition matrix over one
    sample holds both ``Φ_k`` and the zero-order-hold ``Γ_k = ∫ Φ(t_{k+1}, s) B ds``.

    Parameters
    ----------
    cycle : Cycle
        Desired cycle with its nominal arm.
    dt : float
        Sample time, s; the period must be a whole number of samples.
    knot_spacing : int
        Samples between the knots of the input change (default 10: 20 ms at
        500 Hz, well above the bandwidth the arm's damping lets through).
    friction : PeriodicSystem, optional
        The cycle's linearisation with Coulomb friction
        (:func:`~repetita.rc.friction.friction_system`) to lift instead
        of the arm's own.
    payload : Payload, optional
        Held from the pick sample to the place sample
        (:func:`~repetita.cycle_samples.pick_place_indices`): the steps
        in between are the loaded arm's (:func:`~repetita.hybrid.payload_arm`)
        and the map includes the jumps ``J`` of :mod:`repetita.hybrid` at both
        switches, so that its monodromy is the hybrid one.
    """
    arm = cycle.arm
    n_samples = round(cycle.period / dt)
    nx, m, n = arm.nx, arm.m, arm.n
    system = PeriodicSystem.from_cycle(cycle) if friction is None else friction
    jumps = {}
    if payload is not None:
        if friction is not None:
            raise ValueError("lift either the friction or the payload, not both")
        from repetita.rc.payload_lift import hybrid_lift

        system, jumps = hybrid_lift(cycle, payload, dt)
    B = arm.B

    def aug(t):
        A = system.A(t)
        out = np.zeros((len(A), nx + m, nx + m))
        out[:, :nx, :nx] = A
        out[:, :nx, nx:] = B
        return out

    aug_system = PeriodicSystem(cycle.period, aug, nx + m, tuple(cycle.rest))
    t_grid = np.arange(n_samples + 1) * dt
    # Steps inside a rest interval have a constant A: one exact expm each.
    t0, t1 = t_grid[:-1], t_grid[1:]
    constant = np.zeros(n_samples, bool)
    for a, b in cycle.rest:
        constant |= (a - 1e-12 <= t0) & (t1 <= b + 1e-12)
    S = step_matrices(aug_system, t_grid, constant)
    Phi, Gamma = S[:, :nx, :nx], S[:, :nx, nx:]
    for k, J in jumps.items():
        # The jump at the start of sample k ends step k − 1 (k ≥ 1); it keeps
        # the positions, so the sampled positions O and G are unchanged by it.
        Phi[k - 1], Gamma[k - 1] = J @ Phi[k - 1], J @ Gamma[k - 1]
    basis = _hat_basis(n_samples, knot_spacing)
    n_w = basis.shape[1] * m
    # The responses by chunks of samples (repetita.rc.lifted_chunks):
    # rank nx from before each chunk plus the few knots inside it.
    response, end = chunked_lift(
        Phi, Gamma, basis, n, support=_hat_support(n_samples, knot_spacing)
    )
    O = np.matmul(response.through, response.start[:, :, n_w:])
    O = O.reshape(-1, n, nx)[:n_samples]
    x_ref = cycle.state_at(t_grid)
    monodromy, Gamma_N = end[:, n_w:], end[:, :n_w]
    return LiftedCycle(float(dt), x_ref, Phi, Gamma, basis, O, response, monodromy, Gamma_N)
