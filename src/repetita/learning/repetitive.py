"""Repetitive control of the open-loop input (seed 000 §2.4, §3.4) and a
model-based learner on the cycle's own linearisation.

Both learners implement :class:`~repetita.learning.api.Learner` and run
against a plant with ``resets = False`` through
:func:`~repetita.learning.api.run_learning`: after each cycle, the input of
the next cycle is computed from the errors the sensors saw.

:class:`SeedRC` is the law of eqs. 13–20 with the gains of Table 2.
:class:`ModelRC` is a norm-optimal update on the lifted cycle map: the
zero-order-hold discretisation of the linearisation ``A(t) = ∂f/∂x`` along the
desired cycle (:mod:`repetita.floquet`) gives the response of one cycle's
sampled positions to an input change and to the state the cycle starts in.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field

import casadi as cs
import numpy as np

from repetita.cycles import Cycle, samples_per_period
from repetita.floquet import PeriodicSystem, floquet, step_matrices
from repetita.learning.api import LearningHistory, Trial
from repetita.learning.lifted_chunks import ChunkedLift, chunked_lift
from repetita.learning.savgol import savgol_periodic
from repetita.learning.windows import apply_window, parabolic_window
from repetita.models.arm import Arm
from repetita.models.mjcf_export import Payload
from repetita.recovery import (
    RecoveryPrediction,
    RecoveryRadius,
    cycles_to_recover,
    predict_recovery,
    recovery_radius,
)

__all__ = [
    "DEFAULT_PERTURBATION",
    "OPEN_LOOP_MARGIN",
    "OPEN_LOOP_MAX_CYCLES",
    "OPEN_LOOP_SETTLE_CYCLES",
    "RECOVERY_RADIUS_CYCLES",
    "LiftedCycle",
    "MismatchEstimate",
    "ModelRC",
    "ModelRCSettings",
    "RepetitiveResult",
    "SeedRC",
    "SeedRCGains",
    "cycle_reference",
    "default_perturbation",
    "identify_mismatch",
    "learner_for",
    "lifted_cycle",
    "make_learner",
    "model_words",
    "nominal_feedforward",
    "run_repetitive",
    "run_repetitive_demo",
    "state_rms_errors",
    "write_repetitive",
]


def _table2_p() -> np.ndarray:
    # Seed 000, Table 2 with the structure of eq. 17; columns (q1, q2, q̇1, q̇2).
    return np.array([[1.5, 0.0, 0.3, 0.0], [0.0, 0.6, 0.0, 0.4]])


def _table2_d() -> np.ndarray:
    # Seed 000, Table 2 with the structure of eq. 18: only D22 is non-zero.
    return np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.4, 0.0, 0.0]])


@dataclass(frozen=True)
class SeedRCGains:
    """Gains of the repetitive controller of seed 000 (eqs. 17–20, Table 2).

    Attributes
    ----------
    P : ndarray, shape (m, 2n)
        Proportional learning gain on the errors ``(q, q̇)``, V/rad and Vs/rad.
    D : ndarray, shape (m, 2n)
        Gain on the change of the errors between two cycles (the "damping
        between iterations").
    t_final : float
        ``t_RCfinal``: the learning rate α falls linearly from 1 at t = 0 to
        0 at ``t_final`` s (§3.4: 300 s).
    window : int
        Length of the parabolic window φ = σ, samples (eq. 19: 50).
    scale : float
        Factor on P and D (1 for Table 2). Seed 000 warns that the law is
        stable only for gains that are not too high; ``scale`` explores that.
    """

    P: np.ndarray = field(default_factory=_table2_p)
    D: np.ndarray = field(default_factory=_table2_d)
    t_final: float = 300.0
    window: int = 50
    scale: float = 1.0

    def __post_init__(self):
        P = np.atleast_2d(np.asarray(self.P, float))
        D = np.atleast_2d(np.asarray(self.D, float))
        if P.shape != D.shape:
            raise ValueError(f"P {P.shape} and D {D.shape} must have the same shape")
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(D))):
            raise ValueError("P and D must be finite")
        if self.t_final <= 0 or self.window < 3 or self.scale < 0:
            raise ValueError("t_final must be positive, window at least 3, scale non-negative")
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "D", D)

    @classmethod
    def for_arm(cls, arm: Arm, q=None, **changes) -> SeedRCGains:
        """Table 2 carried over to an arm of n joints by each joint's inertia over its gain.

        The rule: a gain of Table 2 times the SCARA joint's input gain ``G_jj``
        (Nm per input unit) over its effective inertia ``M_jj`` (kg m², at the
        seed cycle's start) is the angular acceleration the correction asks
        for per radian (or radian per second) of error. Each joint of the new
        arm keeps that acceleration: its gain is the same ratio times its own
        ``M_jj / G_jj``. The first joint takes the ratios of SCARA joint 1
        (it carries the whole arm), every further joint those of SCARA joint 2
        (the D gain included, which Table 2 gives on joint 2 only). On the
        SCARA itself the rule returns Table 2.

        Parameters
        ----------
        arm : Arm
            Fully actuated: one input per joint.
        q : array_like, shape (n,), optional
            Posture at which ``M`` is taken, rad (pass the cycle's start);
            default zero.
        **changes
            Other fields (``t_final``, ``window``, ``scale``).

        Returns
        -------
        SeedRCGains
        """
        from repetita.cycles import seed_cycle
        from repetita.models.presets import scara

        ref_arm = scara()
        ref_q = seed_cycle(ref_arm).q[0]
        ratio_ref = np.diag(ref_arm.G) / np.diag(ref_arm.mass_matrix(ref_q))
        P0, D0 = _table2_p(), _table2_d()
        # Normalised gains of the SCARA joints: (position, velocity, D) per joint.
        norm = np.array([[P0[j, j], P0[j, 2 + j], D0[j, j]] for j in range(2)]) * ratio_ref[:, None]
        n = arm.n
        if arm.m != n:
            raise ValueError("the seed law needs one input per joint")
        q = np.zeros(n) if q is None else np.asarray(q, float)
        scale = np.diag(arm.mass_matrix(q)) / np.diag(arm.G)
        P, D = np.zeros((n, 2 * n)), np.zeros((n, 2 * n))
        for j in range(n):
            pos, vel, dmp = norm[min(j, 1)] * scale[j]
            P[j, j], P[j, n + j], D[j, j] = pos, vel, dmp
        return cls(P=P, D=D, **changes)


class SeedRC:
    """The repetitive controller of seed 000, eqs. 13–16 with 17–20.

    ``u(k) = u(k − p) + α(k) (Δu_P(k) + Δu_D(k))`` with

    * ``Δu_P(k) = Σ_i φ(i) P e(k − p + i)`` (eq. 14),
    * ``Δu_D(k) = Σ_i σ(i) D (e(k − p + i) − e(k − 2p + i))`` (eq. 15),
    * ``e = x* − x`` the error of the measured ``(q, q̇)`` (eq. 16),
    * ``φ = σ`` the 50-sample parabolic window (eq. 19, normalised; see
      :func:`~repetita.learning.windows.parabolic_window`),
    * ``α(k) = max(0, 1 − t_k / t_RCfinal)``, ``t_k`` the time since learning
      began (§3.4).

    Eq. 15 is garbled in the extracted text (``e(k−p+i) − x̄(k−2p+i)``); since
    ``x̄`` and ``e`` both denote the error (eq. 16), it is read as the change of
    the error between the last two cycles. For the first cycle there is no
    earlier one and the D term is zero. The state is ``(q, q̇)`` with
    velocities: Table 2 gives P13 and P24 in Vs/rad.

    Parameters
    ----------
    dt : float
        Sample time, s.
    gains : SeedRCGains
    """

    def __init__(self, dt: float, gains: SeedRCGains | None = None):
        self.dt = float(dt)
        self.gains = SeedRCGains() if gains is None else gains
        self.window = parabolic_window(self.gains.window)
        self._last_error: np.ndarray | None = None

    def alpha(self, index: int, n_samples: int) -> np.ndarray:
        """α at the samples of cycle ``index`` (0-based), shape (N,).

        ``α(k) = max(0, 1 − t_k / t_RCfinal)`` with ``t_k`` the time since
        learning began (seed 000 §3.4).

        Parameters
        ----------
        index : int
            Cycle number, 0-based.
        n_samples : int
            Samples per cycle, N.

        Returns
        -------
        ndarray, shape (N,)
            In [0, 1].
        """
        t = (index * n_samples + np.arange(n_samples)) * self.dt
        return np.clip(1.0 - t / self.gains.t_final, 0.0, 1.0)

    def update(self, trial: Trial) -> np.ndarray:
        """The input of the next cycle, shape (N, m) (eq. 13).

        Parameters
        ----------
        trial : Trial
            The cycle just run: ``error`` is the measured ``(q, q̇)`` error
            (rad, rad/s), ``feedforward`` the input it applied (V).

        Returns
        -------
        ndarray, shape (N, m)
            V.
        """
        e = np.asarray(trial.error, float)
        g = self.gains
        du = apply_window(e, self.window) @ (g.scale * g.P).T
        if self._last_error is not None and np.any(g.D):
            du += apply_window(e - self._last_error, self.window) @ (g.scale * g.D).T
        self._last_error = e
        a = self.alpha(trial.index + 1, len(e))
        return trial.feedforward + a[:, None] * du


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
        (:mod:`repetita.learning.lifted_chunks`), for products with ``G``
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
    causality the chunked map (:mod:`repetita.learning.lifted_chunks`) rests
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
        (:func:`~repetita.learning.friction.friction_system`) to lift instead
        of the arm's own.
    payload : Payload, optional
        Held from the pick sample to the place sample
        (:func:`~repetita.learning.scara_plant.pick_place_indices`): the steps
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
        from repetita.learning.payload_model import hybrid_lift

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
    # The responses by chunks of samples (repetita.learning.lifted_chunks):
    # rank nx from before each chunk plus the few knots inside it.
    response, end = chunked_lift(
        Phi, Gamma, basis, n, support=_hat_support(n_samples, knot_spacing)
    )
    O = np.matmul(response.through, response.start[:, :, n_w:])
    O = O.reshape(-1, n, nx)[:n_samples]
    x_ref = cycle.state_at(t_grid)
    monodromy, Gamma_N = end[:, n_w:], end[:, :n_w]
    return LiftedCycle(float(dt), x_ref, Phi, Gamma, basis, O, response, monodromy, Gamma_N)


@dataclass(frozen=True)
class MismatchEstimate:
    """Per-joint mismatch of the plant against the nominal model, from data.

    Attributes
    ----------
    gain_scale : ndarray, shape (n,)
        Factor on the motor gain ``kt g / R``.
    extra_stiffness : ndarray, shape (n,)
        Added joint stiffness, Nm/rad (the uncertainty of seed 000 §3.3).
    extra_damping : ndarray, shape (n,)
        Added viscous damping, Nms/rad.
    coulomb : ndarray, shape (n,)
        Coulomb friction, Nm.
    residual : ndarray, shape (n,)
        RMS of the regression residual per joint, V.
    """

    gain_scale: np.ndarray
    extra_stiffness: np.ndarray
    extra_damping: np.ndarray
    coulomb: np.ndarray
    residual: np.ndarray

    def arm(self, nominal: Arm) -> Arm:
        """The nominal arm with this mismatch (Coulomb friction has no place in it and is left out).

        The estimates are clipped to a physical range: a gain factor in
        [0.5, 2], a total stiffness and damping that stay non-negative. A
        joint with a motor takes the gain factor on its torque constant and
        the damping change on the motor's damping; a joint without one (a
        torque-driven chain) takes the damping change on its own damping and
        keeps its unit gain: the gain factor has no parameter there to go to,
        and the norm-optimal update tolerates a few per cent of gain error.

        Parameters
        ----------
        nominal : Arm
            A planar arm (the ``scara`` preset) or a spatial chain, every
            joint actuated.

        Returns
        -------
        Arm
        """
        from repetita.models.chain import ChainParams

        P = nominal.params
        parts = P.joints if isinstance(P, ChainParams) else P.links
        out = []
        for j, part in enumerate(parts):
            mot = part.motor
            stiffness = max(part.stiffness + float(self.extra_stiffness[j]), 0.0)
            if mot is None:
                damping = max(part.damping + float(self.extra_damping[j]), 0.1 * part.damping)
                out.append(dataclasses.replace(part, stiffness=stiffness, damping=damping))
                continue
            gain = float(np.clip(self.gain_scale[j], 0.5, 2.0))
            damping = max(
                mot.back_emf_damping + float(self.extra_damping[j]), 0.1 * mot.back_emf_damping
            )
            new_motor = dataclasses.replace(mot, kt=mot.kt * gain, damping=damping)
            out.append(dataclasses.replace(part, stiffness=stiffness, motor=new_motor))
        field_name = "joints" if isinstance(P, ChainParams) else "links"
        return Arm(dataclasses.replace(P, **{field_name: tuple(out)}))


def identify_mismatch(
    arm: Arm,
    records,
    dt: float,
    delay: int = 0,
    *,
    window: int = 41,
    friction_velocity: float = 0.01,
    payload=None,
    held=None,
) -> MismatchEstimate:
    """Least-squares estimate of gain, stiffness, damping and friction errors.

    On the plant, ``s_g G u = M q̈ + c + (K + δ) q + (D + ΔD) q̇ + F tanh(q̇/v)``;
    the nominal inverse dynamics gives ``G u_ID = M q̈ + c + K q + D q̇`` from the
    same measured motion. Per joint therefore

        u_ID = s_g u − (δ/G) q − (ΔD/G) q̇ − (F/G) tanh(q̇/v) + b,

    linear in the unknowns. ``q``, ``q̇``, ``q̈`` come from the encoder angles
    (delay undone) by a periodic Savitzky–Golay filter (cubic, ``window``
    samples); ``u`` is the mean of the two held inputs around each sample.
    This uses the arm being fully actuated, as the cycle design does.

    Parameters
    ----------
    arm : Arm
        The nominal (voltage-driven) model.
    records : sequence of (q_meas (N, n), u (N, m))
        Recorded cycles: measured angles and the applied feedforward.
    dt : float
        Sample time, s.
    delay : int
        Measurement delay, samples.
    window : int
        Savitzky–Golay window, samples (odd).
    friction_velocity : float
        Velocity scale of the friction sign, rad/s.
    payload : Payload, optional
        Carried on the samples ``held``: there the nominal inverse dynamics is
        the loaded arm's (:func:`~repetita.hybrid.payload_arm`).
    held : ndarray of bool, shape (N,), optional
        The samples with the payload (required with ``payload``).
    """
    rows = {j: ([], []) for j in range(arm.n)}
    if payload is not None:
        from repetita.hybrid import payload_arm

        if held is None:
            raise ValueError("a payload needs the samples that hold it")
        held = np.asarray(held, bool)
        loaded = Arm(payload_arm(arm.params, payload))
    for q_meas, u in records:
        q = np.roll(np.asarray(q_meas, float), -delay, axis=0)
        # The last `delay` rows wrap to the cycle's start: drop them below.
        qs = savgol_periodic(q, window, 3)
        qd = savgol_periodic(q, window, 3, deriv=1, delta=dt)
        qdd = savgol_periodic(q, window, 3, deriv=2, delta=dt)
        u_id = arm.inverse_dynamics(qs, qd, qdd)
        if payload is not None:
            u_id[held] = loaded.inverse_dynamics(qs[held], qd[held], qdd[held])
        um = 0.5 * (u + np.roll(u, 1, axis=0))
        keep = slice(window, len(q) - window - delay)
        for j in range(arm.n):
            X = np.column_stack(
                [
                    um[:, j],
                    qs[:, j],
                    qd[:, j],
                    np.tanh(qd[:, j] / friction_velocity),
                    np.ones(len(q)),
                ]
            )
            rows[j][0].append(X[keep])
            rows[j][1].append(u_id[keep, j])
    g = np.diag(arm.G)
    out = np.zeros((5, arm.n))
    for j in range(arm.n):
        X, y = np.vstack(rows[j][0]), np.concatenate(rows[j][1])
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        a, b, c, d, _ = coef
        out[:, j] = [a, -b * g[j], -c * g[j], -d * g[j], np.sqrt(np.mean((X @ coef - y) ** 2))]
    return MismatchEstimate(*out)


@dataclass(frozen=True)
class ModelRCSettings:
    """Settings of :class:`ModelRC`.

    Attributes
    ----------
    gain : float
        Fraction β of the norm-optimal step taken per cycle (default 1).
    regularisation : float
        Weight of ``‖δw‖²`` relative to the mean diagonal of ``GᵀG`` (default
        2e-3); it keeps the input change small in the directions the model
        barely sees, where a model error would otherwise be amplified.
    knot_spacing : int
        Samples between the knots of the input change (default 10).
    delay : int
        Measurement delay to undo, samples (a known property of the sensor
        chain; default 0).
    fit_samples : int
        Samples used to estimate the state at the start and end of the first
        cycle from the measured positions (default 10).
    fit_order : int
        Order of the polynomial fitted to those samples (default 2).
    identify_after : tuple of int
        Cycle indices after which the mismatch is estimated from the cycles
        recorded so far (:func:`identify_mismatch`) and the cycle is re-lifted
        on the corrected model (default ``(0,)``: once, after the first
        cycle; ``()`` keeps the nominal model throughout).
    horizon : {"periodic", "next", "both"}
        Which prediction the update minimises: the settled periodic error
        (default), the next cycle's error, or both stacked.
    lift_friction : bool
        Also lift the update's map with the identified Coulomb friction
        linearised along the cycle (default False). The identified model
        always has it (:attr:`ModelRC.model_system`, used for the recovery
        prediction, where it is right to 5 %), but the learning update does
        not take it: the linearised ``tanh`` holds for velocity deviations
        below ``friction_velocity`` only, and the corrections at the dwells
        are far larger, so on the default plant the update with it diverged
        (pick/place error 245, 166, 147, 225, 716 mm in the first cycles; 1 mm
        in 7 cycles without it).
    friction_velocity : float
        Velocity scale of the friction sign in the identification and the
        linearisation, rad/s (default 0.01, the plant's ``coulomb_velocity``).
    payload : Payload, optional
        A payload the model knows, held from the pick sample to the place
        sample (:mod:`repetita.learning.payload_model`): the identification
        uses the loaded arm there and the identified model's lifted map is
        the hybrid cycle's (default None: the model carries nothing). It
        enters with the identification, so ``identify_after`` must hold 0.
    """

    gain: float = 1.0
    regularisation: float = 2e-3
    knot_spacing: int = 10
    delay: int = 0
    fit_samples: int = 10
    fit_order: int = 2
    identify_after: tuple[int, ...] = (0,)
    horizon: str = "periodic"
    lift_friction: bool = False
    friction_velocity: float = 0.01
    payload: Payload | None = None

    def __post_init__(self):
        if not 0 < self.gain <= 2:
            raise ValueError("gain must lie in (0, 2]")
        if self.regularisation < 0 or self.knot_spacing < 1 or self.delay < 0:
            raise ValueError("regularisation, knot_spacing and delay must be non-negative")
        if self.fit_samples < 2:
            raise ValueError("fit_samples must be at least 2")
        object.__setattr__(self, "identify_after", tuple(int(i) for i in self.identify_after))
        if self.horizon not in ("next", "periodic", "both"):
            raise ValueError("horizon must be 'next', 'periodic' or 'both'")
        if not self.friction_velocity > 0:
            raise ValueError("friction_velocity must be positive")
        if self.payload is not None and (self.lift_friction or 0 not in self.identify_after):
            raise ValueError("a payload needs identify_after with 0 and no lift_friction")


class ModelRC:
    """Norm-optimal repetitive control on the lifted cycle map, with identified mismatch.

    After cycle ``c`` with sampled position deviations ``δq_c`` (encoders,
    delay undone), the learned input is predicted to give

    * next cycle (``horizon="next"``):
      ``δq_{c+1} = δq_c + O Δx_{c+1} + G δw``;
    * once the start state has settled with no further update
      (``horizon="periodic"``, the default):
      ``δq_∞ = δq_c + O S Δx_{c+1} + (G + O S Γ_N) δw``, ``S = (I − M)⁻¹``.

    ``Δx_{c+1} = δx_{c+1} − δx_c`` is the change of the start state (the next
    cycle starts where this one ended: no reset) and ``M`` the monodromy. The
    update minimises ``‖δq‖² + λ ‖δw‖²`` and takes the fraction β of it:
    ``u_{c+1} = u_c + β basis δw*``. The periodic horizon also accounts for the
    way the inputs near the end of a cycle set the start of the next one. With
    the one-cycle horizon a 1 mm error stayed at the start of the cycle (the
    fast joint-1 momentum), because no input of the same cycle can remove it.

    ``Δx_{c+1}`` is not measured directly. From the second cycle on, the
    change of the position deviations between two cycles is
    ``O Δx_c + G δw_{c−1}``, and the last update ``δw_{c−1}`` is known. So
    ``Δx_c`` is a least-squares fit over all N samples, and
    ``Δx_{c+1} = M Δx_c + Γ_N δw_{c−1}``. For the first cycle it comes from
    polynomial fits to a few samples at both ends. Fitting boundary samples
    every cycle was tried first: the quantised velocities it implies made the
    update diverge on the default plant.

    The lifted map is first that of the nominal model. After the cycles in
    ``identify_after``, the gain, stiffness, damping and friction errors are
    estimated by :func:`identify_mismatch` from the recorded cycles, and the
    cycle is re-lifted on the corrected model (with cycle 0 among them, the
    default, no update uses the nominal map, so it is not built). Without this step the extra
    joint-2 stiffness of the default plant leaves the nominal map
    qualitatively wrong at low frequencies (nominal joint 2 has no spring), and
    the learning needs about twice as many cycles. The identified Coulomb
    friction is part of the corrected model (:attr:`model_system`, its
    linearisation with the friction, :mod:`repetita.learning.friction`) and
    of the recovery prediction, but not of the update's map
    (:attr:`ModelRCSettings.lift_friction` says why).

    Only positions are used: the encoder velocity is a filtered difference of
    the same positions, so it adds lag and no information.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle (nominal model).
    dt : float
        Sample time, s.
    settings : ModelRCSettings
    lifted : LiftedCycle, optional
        Reuse a lifted map built before.
    """

    def __init__(
        self, cycle: Cycle, dt: float, settings: ModelRCSettings | None = None, lifted=None
    ):
        self.settings = ModelRCSettings() if settings is None else settings
        s = self.settings
        self.cycle = cycle
        self.dt = float(dt)
        self.n = cycle.arm.n
        self.estimate: MismatchEstimate | None = None
        # The corrected model's linearisation with its identified Coulomb
        # friction (repetita.learning.friction), once identified.
        self.model_system: PeriodicSystem | None = None
        self._records: list[tuple[np.ndarray, np.ndarray]] = []
        self._last = None
        self.model_cycle = cycle
        self.lifted: LiftedCycle | None = None
        if lifted is not None:
            self._set_model(cycle, lifted)
        elif 0 not in s.identify_after:
            self._set_model(cycle, lifted_cycle(cycle, dt, s.knot_spacing))
        # Otherwise the first update re-lifts on the identified model before it
        # uses any map, and the nominal one is built only if it is ever needed.

    def _set_model(self, cycle: Cycle, lifted: LiftedCycle) -> None:
        """Build the update gains from the lifted map of ``cycle`` (its arm is the model)."""
        s = self.settings
        self.model_cycle = cycle
        self.lifted = L = lifted
        n_samples = len(L.O)
        self.N = n_samples
        valid = n_samples - s.delay
        self._valid = valid
        O = L.O[:valid].reshape(valid * self.n, -1)
        # Without further updates, the start states approach a periodic
        # motion: summing Δx over all later cycles gives (I − M)⁻¹.
        S = np.linalg.inv(np.eye(len(L.monodromy)) - L.monodromy)
        # The stacked Gs (rows of G, or of G_per = G + O P with P = S Γ_N on the
        # periodic horizon) is never formed: with c_G blocks of G and c_P
        # periodic ones, Gsᵀ Gs = c_G Gᵀ G + c_P (Gᵀ O P + Pᵀ Oᵀ G + Pᵀ Oᵀ O P),
        # and the products with G go through its chunks (ChunkedLift): a tenth
        # of the work of the dense Gᵀ G, and no dense G at all.
        P = S @ L.Gamma_N  # (nx, n_w)
        n_G = 2 if s.horizon == "both" else 1
        n_P = 0 if s.horizon == "next" else 1
        response = L.response.first_rows(valid)
        n_w = P.shape[1]
        gram = response.gram()
        GtG, GtO = gram[:n_w, :n_w], gram[:n_w, n_w:]
        O_pinv = np.linalg.pinv(O)
        O_pinv_G = response.rmatmul(O_pinv.T)[:n_w].T
        OtO = O.T @ O
        H = n_G * GtG
        if n_P:
            cross = GtO @ P
            H += cross + cross.T + P.T @ OtO @ P
        # Gsᵀ Os: Gᵀ O on the next-cycle block, G_perᵀ O S on the periodic one.
        per_O = (GtO + P.T @ OtO) @ S
        GsO = {"next": GtO, "periodic": per_O, "both": GtO + per_O}[s.horizon]
        lam = s.regularisation * float(np.mean(np.diag(H)))
        # Invert the (n_w × n_w) normal matrix once, through its Cholesky factor
        # L, and apply (H + λI)⁻¹ = L⁻ᵀ L⁻¹ to one vector per update: the gain
        # (H + λI)⁻¹ Gsᵀ itself (n_w × rows) cost a triangular solve with
        # thousands of right-hand sides, most of the set-up time, and two
        # products with L⁻¹ per update cost less than forming L⁻ᵀ L⁻¹ once.
        # λ bounds the condition number by 1 + n_w / regularisation (λ_max ≤
        # trace H), so the explicit inverse loses at most that factor of
        # round-off; numpy alone keeps scipy.linalg out of the command's imports.
        self._inv_chol = _lower_inverse(np.linalg.cholesky(H + lam * np.eye(H.shape[0])))
        # Gsᵀ δq = c_G Gᵀ δq + c_P Pᵀ (Oᵀ δq), through the chunks.
        self._n_G = n_G
        self._SGamma = P * n_P  # zero without a periodic block
        self._response = response
        self._GsO = GsO  # (n_w, nx)
        self._O_pinv = O_pinv
        self._O_pinv_G = O_pinv_G  # (nx, n_w): the start-state change a known δw explains
        self._q_ref = L.x_ref[:n_samples, : self.n]
        rows, knots = _basis_support(L.basis, s.knot_spacing)
        self._hats = (rows, knots, L.basis[rows, knots])
        arm = cycle.arm
        q, qd = cs.SX.sym("q", self.n), cs.SX.sym("qd", self.n)
        p = arm.cs_momentum(q, qd)
        jac = cs.Function("dp", [q, qd], [cs.jacobian(p, q), cs.jacobian(p, qd)])
        qs, qds, _ = cycle.joint_at(np.array([0.0]))
        self._dp = [a.full() for a in jac(qs[0], qds[0])]

    @property
    def _normal_inv(self) -> np.ndarray:
        """``(H + λI)⁻¹``, the inverse normal matrix of the update, (n_w, n_w)."""
        return self._inv_chol.T @ self._inv_chol

    def _identify(self) -> None:
        """Estimate the mismatch from the cycles so far and re-lift on the corrected model."""
        s = self.settings
        held = None
        if s.payload is not None:
            from repetita.learning.payload_model import held_samples

            held = held_samples(self.cycle, self.dt)
        est = identify_mismatch(
            self.cycle.arm,
            self._records,
            self.dt,
            s.delay,
            friction_velocity=s.friction_velocity,
            payload=s.payload,
            held=held,
        )
        self.estimate = est
        arm = est.arm(self.cycle.arm)
        c = self.cycle
        corrected = Cycle(arm, c.period, c.t, c.q, c.qd, c.qdd, c.u, c.rest, c.kind, c.input_hold)
        from repetita.learning.friction import friction_system

        self.model_system = friction_system(corrected, est.coulomb, s.friction_velocity)
        lift = self.model_system if s.lift_friction else None
        lifted = lifted_cycle(corrected, self.dt, s.knot_spacing, lift, payload=s.payload)
        self._set_model(corrected, lifted)

    def _state_deviation(self, dq: np.ndarray, k: float, rows: slice) -> np.ndarray:
        """``δx = (δq, δp)`` at sample ``k`` from a line fit to ``dq[rows]``."""
        idx = np.arange(len(dq))[rows]
        tk = (idx - k) * self.lifted.dt
        A = np.vander(tk, self.settings.fit_order + 1, increasing=True)
        coef, *_ = np.linalg.lstsq(A, dq[rows], rcond=None)
        d_q, d_qd = coef[0], coef[1]
        d_p = self._dp[0] @ d_q + self._dp[1] @ d_qd
        return np.concatenate([d_q, d_p])

    def _stacked_transpose(self, dq: np.ndarray) -> np.ndarray:
        """``Gsᵀ δq`` for the horizon's stack of ``δq`` (each block the same), (n_w,)."""
        n_w = self._SGamma.shape[1]
        both = self._response.rmatmul(dq)  # (Gᵀ δq, Oᵀ δq)
        return self._n_G * both[:n_w] + self._SGamma.T @ both[n_w:]

    def update(self, trial: Trial) -> np.ndarray:
        """The input of the next cycle, shape (N, m).

        ``u_{c+1} = u_c + β basis δw*`` with ``δw*`` minimising
        ``‖δq‖² + λ ‖δw‖²`` over the chosen horizon (class docstring).

        Parameters
        ----------
        trial : Trial
            The cycle just run: ``y`` holds the measured positions first
            (rad), ``feedforward`` the input it applied (V).

        Returns
        -------
        ndarray, shape (N, m)
            V.
        """
        s = self.settings
        q_meas = np.asarray(trial.y, float)[:, : self.n]
        if s.identify_after:
            self._records.append((q_meas, np.asarray(trial.feedforward, float)))
            if trial.index in s.identify_after:
                self._identify()
                self._records = self._records[-3:]
        if self.lifted is None:
            self._set_model(self.cycle, lifted_cycle(self.cycle, self.dt, s.knot_spacing))
        n, valid = self.n, self._valid
        dq = (q_meas[s.delay :] - self._q_ref[:valid]).reshape(-1)
        if self._last is None:
            # First cycle: no earlier one to compare with; fit the boundaries.
            dq2 = dq.reshape(valid, n)
            fit = min(s.fit_samples, valid)
            x_start = self._state_deviation(dq2, 0.0, slice(0, fit))
            x_end = self._state_deviation(dq2, float(self.N), slice(valid - fit, valid))
            step_next = x_end - x_start
        else:
            last_dq, last_dw = self._last
            # The change of the start state since the last cycle, from the
            # whole cycle: Δy = O Δx0 + G δw with δw the last update (known).
            step_now = self._O_pinv @ (dq - last_dq) - self._O_pinv_G @ last_dw
            step_next = self.lifted.monodromy @ step_now + self.lifted.Gamma_N @ last_dw
        rhs = self._GsO @ step_next + self._stacked_transpose(dq)
        dw = -s.gain * (self._inv_chol.T @ (self._inv_chol @ rhs))
        self._last = (dq, dw)
        m = trial.feedforward.shape[1]
        # basis @ δw over the few hats of each sample (the dense basis is 2 MB).
        rows, knots, weights = self._hats
        W = dw.reshape(-1, m)
        du = np.column_stack(
            [np.bincount(rows, weights * W[knots, i], minlength=self.N) for i in range(m)]
        )
        return trial.feedforward + du


# -- the whole experiment: learn, then run open-loop ------------------------------------------
#: Default perturbation of the open-loop check (seed 000 Fig. 4): the arm starts
#: at rest 0.1 rad off on both joints (1.75 cm at the gripper on the seed cycle).
DEFAULT_PERTURBATION = (0.1, -0.1, 0.0, 0.0)


def default_perturbation(n: int) -> tuple[float, ...]:
    """The open-loop check's start offset for ``n`` joints: ±0.1 rad in turn, at rest.

    The rule of :data:`DEFAULT_PERTURBATION` (seed 000 Fig. 4) for any number
    of joints: joint ``j`` starts ``0.1 (−1)^j`` rad off, every velocity zero.

    Parameters
    ----------
    n : int
        Number of joints.

    Returns
    -------
    tuple of 2n floats
        ``(Δq, Δq̇)``, rad and rad/s.
    """
    return tuple(0.1 * (-1.0) ** j for j in range(n)) + (0.0,) * n


#: Open-loop cycles for which :func:`run_repetitive` reports the recovery radius
#: (the two cycles of seed 000 §4.2).
RECOVERY_RADIUS_CYCLES = 2
#: Unperturbed open-loop cycles run before the settled motion is recorded.
OPEN_LOOP_SETTLE_CYCLES = 8
#: Cycles the perturbed open-loop run goes on past the predicted recovery.
OPEN_LOOP_MARGIN = 2
#: Longest perturbed open-loop run, cycles, unless more are asked for.
OPEN_LOOP_MAX_CYCLES = 30


def model_words(prediction_model: str) -> str:
    """The model a recovery was predicted on, in words, for tables and titles.

    Parameters
    ----------
    prediction_model : str
        :attr:`RepetitiveResult.prediction_model`: "nominal", "identified",
        "identified with friction" or "identified with friction and payload".

    Returns
    -------
    str
        For example ``"identified model with its Coulomb friction"``.
    """
    if prediction_model == "identified with friction":
        return "identified model with its Coulomb friction"
    if prediction_model == "identified with friction and payload":
        return "identified hybrid model with its Coulomb friction and the payload"
    return f"{prediction_model} model"


@dataclass(frozen=True, eq=False)
class RepetitiveResult:
    """Learning by repetitive control, then the open-loop check (seed 000 §4.2).

    Attributes
    ----------
    law : str
        ``"seed"`` or ``"model"``.
    history : LearningHistory
        Every learning cycle.
    feedforward : ndarray, shape (N, m)
        The learned input (the last good one if learning was stopped).
    t : ndarray, shape (N,)
        Sample times of one cycle, s.
    reference : ndarray, shape (N, 2n)
        Desired ``(q, q̇)``.
    reference_end_effector : ndarray, shape (N, 2)
        Desired gripper path, m.
    pick_error, place_error : ndarray, shape (n_learn,)
        Gripper distance from the desired pick and place per learning cycle, m.
    open_loop : tuple of Trial
        The learned input run with learning off, from the perturbed start.
    open_loop_pick_error, open_loop_place_error : ndarray, shape (n_open,)
        The same errors per open-loop cycle, m.
    cycles_to_recover : int or None
        Open-loop cycles completed before the gripper is back within
        ``recover_tol`` of the unperturbed learned motion at both pick and
        place and stays there; None if it never is.
    recover_tol : float
        m.
    deviation : ndarray, shape (n_open, 2)
        Pick and place distance from the unperturbed learned motion, m.
    steady_error : ndarray, shape (2,)
        Pick and place error of the learned input run open-loop without
        perturbation, once settled, m: the accuracy the learning delivered.
    perturbation : ndarray, shape (4,)
        Start offset ``(Δq1, Δq2, Δq̇1, Δq̇2)``.
    predicted : RecoveryPrediction
        The same start predicted from the cycle's linearisation
        (:func:`repetita.recovery.predict_recovery`) on the model named by
        ``prediction_model``.
    radius : RecoveryRadius
        Largest start offset that model's cycle takes back within
        ``recover_tol`` in :data:`RECOVERY_RADIUS_CYCLES` cycles
        (:func:`repetita.recovery.recovery_radius`).
    predicted_without_friction : RecoveryPrediction or None
        With ``"identified with friction"`` (and payload): the same prediction with the
        friction left out, which shows what friction changes (on the default
        plant one cycle more: the dwells hold the arm). None otherwise.
    prediction_model : {"nominal", "identified", "identified with friction", \
"identified with friction and payload"}
        ``"identified"`` when the learner corrected the model from data (the
        model law), ``"identified with friction"`` when that model also has
        the identified Coulomb friction (:mod:`repetita.learning.friction`),
        ``"... and payload"`` when the model law knows a payload: then the
        prediction is the hybrid cycle's, in velocity coordinates
        (:func:`repetita.robust.payload.payload_system`), else the nominal model.
    success : bool
    message : str
    """

    law: str
    history: LearningHistory
    feedforward: np.ndarray
    t: np.ndarray
    reference: np.ndarray
    reference_end_effector: np.ndarray
    pick_error: np.ndarray
    place_error: np.ndarray
    open_loop: tuple
    open_loop_pick_error: np.ndarray
    open_loop_place_error: np.ndarray
    cycles_to_recover: int | None
    recover_tol: float
    deviation: np.ndarray
    steady_error: np.ndarray
    perturbation: np.ndarray
    predicted: RecoveryPrediction
    radius: RecoveryRadius
    prediction_model: str
    success: bool
    message: str
    predicted_without_friction: RecoveryPrediction | None = None

    @property
    def stopped_at(self) -> int | None:
        """Cycle (1-based) at which the learning was stopped for diverging, or None."""
        return self.history.stopped_at

    def summary(self, tol: float = 1e-3) -> dict:
        """The few figures a demonstration reports of the learning and the open-loop run.

        Parameters
        ----------
        tol : float
            "Within" means a gripper error at pick and at place of at most this, m.

        Returns
        -------
        dict
            ``law``, ``cycles``, the last cycle's ``pick_error_m_last`` and
            ``place_error_m_last``, ``first_cycle_within_1mm`` (1-based, None if
            never), the open-loop ``open_loop_cycles_to_recover`` and its
            prediction, ``prediction_model``, the steady open-loop errors,
            ``success`` and ``message``.
        """
        worst = np.maximum(self.pick_error, self.place_error)
        within = np.nonzero(worst <= tol)[0]
        return {
            "law": self.law,
            "cycles": len(worst),
            "pick_error_m_last": float(self.pick_error[-1]),
            "place_error_m_last": float(self.place_error[-1]),
            "first_cycle_within_1mm": int(within[0]) + 1 if len(within) else None,
            "open_loop_cycles_to_recover": self.cycles_to_recover,
            "open_loop_predicted_cycles_to_recover": self.predicted.cycles_to_recover,
            "prediction_model": self.prediction_model,
            "steady_pick_error_m": float(self.steady_error[0]),
            "steady_place_error_m": float(self.steady_error[1]),
            "success": bool(self.success),
            "message": self.message,
        }

    def to_dict(self) -> dict:
        """The JSON summary (the ``repetita learn rc --json`` keys)."""
        return {
            "law": self.law,
            "success": self.success,
            "message": self.message,
            "stopped_at": self.stopped_at,
            "pick_error_m": self.pick_error,
            "place_error_m": self.place_error,
            "open_loop": {
                "pick_error_m": self.open_loop_pick_error,
                "place_error_m": self.open_loop_place_error,
                "cycles_to_recover": self.cycles_to_recover,
                "recover_tol_m": self.recover_tol,
                "steady_pick_error_m": self.steady_error[0],
                "steady_place_error_m": self.steady_error[1],
                "perturbation": self.perturbation,
                "predicted_cycles_to_recover": self.predicted.cycles_to_recover,
                "prediction_model": self.prediction_model,
                "predicted_cycles_to_recover_without_friction": (
                    None
                    if self.predicted_without_friction is None
                    else self.predicted_without_friction.cycles_to_recover
                ),
                "predicted_deviation_m": self.predicted.deviation,
                "deviation_m": self.deviation,
                "recovery_radius": self.radius.to_dict(),
            },
        }

    def _repr_html_(self) -> str:
        """A short table and the error per cycle, for notebooks."""
        from repetita.report.notebook import result_html

        rec = self.cycles_to_recover
        return result_html(
            f"Repetitive control, {self.law} law",
            [
                ("learning cycles", len(self.pick_error)),
                (
                    "last cycle: pick / place error (mm)",
                    f"{1e3 * self.pick_error[-1]:.3g} / {1e3 * self.place_error[-1]:.3g}",
                ),
                (
                    "open loop: cycles back to tolerance",
                    "not within the run" if rec is None else rec,
                ),
                ("message", self.message),
            ],
            self.plot(),
        )

    def plot(self, ax=None):
        """Pick and place error against cycle (Fig. 5 style).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.repetitive import error_plot

        return error_plot(self, ax=ax)


def make_learner(law: str, plant, cycle: Cycle, *, gains: SeedRCGains | None = None, settings=None):
    """The learner for ``law`` (``"seed"`` or ``"model"``) on ``plant``.

    Parameters
    ----------
    law : {"seed", "model"}
        :class:`SeedRC` (seed 000, eqs. 13–20) or :class:`ModelRC`.
    plant : ScaraPlant
        Gives the sample time and, for ``"model"``, the sensor delay.
    cycle : Cycle
        The desired cycle (``"model"`` lifts it).
    gains : SeedRCGains, optional
        For ``"seed"``.
    settings : ModelRCSettings, optional
        For ``"model"``; default with the plant's sensor delay.

    Returns
    -------
    SeedRC or ModelRC
    """
    return learner_for(
        law, cycle, plant.dt, delay=plant.params.sensor.delay, gains=gains, settings=settings
    )


def learner_for(
    law: str,
    cycle: Cycle,
    dt: float,
    *,
    delay: int = 0,
    gains: SeedRCGains | None = None,
    settings: ModelRCSettings | None = None,
):
    """The learner for ``law`` from the sample time and sensor delay alone.

    :func:`make_learner` reads ``dt`` and ``delay`` from a simulated plant;
    this builds the same learner without one, for instance for logged
    hardware trials (:mod:`repetita.learning.logged`).

    Parameters
    ----------
    law : {"seed", "model"}
        :class:`SeedRC` (seed 000, eqs. 13–20) or :class:`ModelRC`.
    cycle : Cycle
        The desired cycle (``"model"`` lifts it).
    dt : float
        Sample time, s.
    delay : int
        Measurement delay of the sensor chain, samples; used by ``"model"``
        when ``settings`` is None.
    gains : SeedRCGains, optional
        For ``"seed"``.
    settings : ModelRCSettings, optional
        For ``"model"``; default with ``delay``.

    Returns
    -------
    SeedRC or ModelRC
    """
    if law == "seed":
        return SeedRC(dt, gains)
    if law == "model":
        if settings is None:
            settings = ModelRCSettings(delay=int(delay))
        return ModelRC(cycle, dt, settings)
    raise ValueError(f"unknown law {law!r} (known: seed, model)")


def cycle_reference(cycle: Cycle, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and desired ``(q, q̇)`` of one cycle, as a plant records them.

    The same grid and reference as :class:`~repetita.learning.scara_plant.ScaraPlant`
    (``t_k = k dt``, k = 0 … N−1), without building a simulated plant.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle; its period must be a whole number of samples.
    dt : float
        Sample time, s.

    Returns
    -------
    t : ndarray, shape (N,)
        s.
    reference : ndarray, shape (N, 2n)
        Desired joint angles (rad) and velocities (rad/s).
    """
    n_samples = samples_per_period(cycle.period, dt)
    t = np.arange(n_samples) * dt
    q, qd, _ = cycle.joint_at(t)
    return t, np.hstack([q, qd])


def nominal_feedforward(cycle: Cycle, dt: float) -> np.ndarray:
    """The nominal model's input held over each sample, (N, m): the usual first cycle.

    The inverse-dynamics input at the middle of each hold interval, as
    :meth:`~repetita.learning.scara_plant.ScaraPlant.initial_feedforward`
    (second-order accurate in ``dt`` under a zero-order hold).

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the nominal model.
    dt : float
        Sample time, s.

    Returns
    -------
    ndarray, shape (N, m)
        In the arm's input unit (V for the SCARA).
    """
    t, _ = cycle_reference(cycle, dt)
    return cycle.zoh_input(t, dt)


def run_repetitive(
    cycle: Cycle,
    *,
    law: str = "model",
    plant_params=None,
    cycles: int = 40,
    open_loop_cycles: int = 6,
    perturbation=None,
    recover_tol: float = 1e-3,
    gains: SeedRCGains | None = None,
    settings: ModelRCSettings | None = None,
    progress: bool = False,
) -> RepetitiveResult:
    """Learn the open-loop input of ``cycle`` on the simulated SCARA, then run it open-loop.

    1. Learning: ``cycles`` cycles of repetitive control with ``law`` through
       :func:`~repetita.learning.api.run_learning` (stops on divergence and
       keeps the best input).
    2. Open loop, the feedback off: the learned input alone, once continuing
       on the learned motion for :data:`OPEN_LOOP_SETTLE_CYCLES` cycles (the
       last is the reference) and once from the start state offset by
       ``perturbation`` (seed 000 Fig. 4). The perturbed run lasts at least
       ``open_loop_cycles``, at least the predicted recovery plus
       :data:`OPEN_LOOP_MARGIN` cycles, and goes on until the arm is back
       within ``recover_tol``, up to :data:`OPEN_LOOP_MAX_CYCLES` (or
       ``open_loop_cycles`` if larger). The recovery it reports then does not
       depend on ``open_loop_cycles``.

    Parameters
    ----------
    cycle : Cycle
        Desired cycle on the nominal model.
    law : {"seed", "model"}
    plant_params : ScaraPlantParams, optional
        Default: the documented default mismatch and sensors. Its ``engine``
        picks the simulator (:func:`~repetita.learning.scara_plant.make_scara_plant`).
    cycles : int
        Learning cycles.
    open_loop_cycles : int
        Least number of cycles of the perturbed open-loop run.
    perturbation : sequence of 2n floats, optional
        ``(Δq, Δq̇)`` in rad and rad/s; default :func:`default_perturbation`
        (:data:`DEFAULT_PERTURBATION` on the SCARA).
    recover_tol : float
        Distance from the unperturbed motion counted as recovered, m.
    gains, settings
        Learner settings (see :class:`SeedRCGains`, :class:`ModelRCSettings`).
        With ``law="model"``, no ``settings`` and a plant that carries a
        payload, the model law is told that payload as its nominal one
        (``ModelRCSettings(delay=sensor delay, payload=plant payload)``).
    progress : bool
        Show a progress bar on stderr.
    """
    from repetita.learning.api import run_learning
    from repetita.learning.scara_plant import make_scara_plant

    if open_loop_cycles < 1:
        raise ValueError("open_loop_cycles must be at least 1")
    plant = make_scara_plant(cycle, plant_params)
    carried = plant.params.payload
    if law == "model" and settings is None and carried is not None:
        # The model law is told the payload the plant file declares, as its
        # nominal one (the task's [payload] mass is the same statement).
        settings = ModelRCSettings(delay=int(plant.params.sensor.delay), payload=carried)
    learner = make_learner(law, plant, cycle, gains=gains, settings=settings)
    history = run_learning(
        plant,
        learner,
        cycles,
        progress=_progress_text if progress else False,
        description=f"rc {law}, cycle",
        pass_name="cycle",
    )
    errors = np.array([tr.extras["pick_place_error"] for tr in history.trials])
    ff = history.feedforward
    # Open loop, unperturbed: continue from where learning left the arm; the
    # first cycles settle any transient left by the last update. A fixed
    # number, so that the reference the recovery is measured against does not
    # depend on how long the perturbed run is.
    settle = [plant.run(ff, i) for i in range(OPEN_LOOP_SETTLE_CYCLES)]
    steady = settle[-1]
    n = cycle.arm.n
    pert = np.asarray(default_perturbation(n) if perturbation is None else perturbation, float)
    if pert.shape != (2 * n,):
        raise ValueError(f"perturbation needs {2 * n} numbers (Δq, Δq̇) of the {n} joints")
    # What the cycle's linearisation predicts for the same start, and how large
    # a start offset it takes back within the tolerance in two cycles: the
    # bound the cycle, not the learning, puts on the recovery. The model law
    # has identified the plant's stiffness, damping and gain, so its corrected
    # model predicts the plant better than the nominal one.
    model_cycle = getattr(learner, "model_cycle", cycle)
    # With the identified Coulomb friction, linearised: at the dwells it holds
    # the arm (module repetita.learning.friction).
    system = getattr(learner, "model_system", None)
    known = getattr(getattr(learner, "settings", None), "payload", None)
    frictionless = None
    if known is not None and system is not None:
        # A payload the model knows: the recovery is the hybrid cycle's, in
        # velocity coordinates (the switches are no jumps there), with the
        # identified friction and without it.
        from repetita.robust.payload import payload_system

        system = payload_system(
            model_cycle,
            known,
            coulomb=learner.estimate.coulomb,
            friction_velocity=learner.settings.friction_velocity,
        )
        frictionless = payload_system(model_cycle, known)
    fl = floquet(model_cycle if system is None else system)
    velocity = None if frictionless is None else system
    cap = max(open_loop_cycles, OPEN_LOOP_MAX_CYCLES)
    predicted = predict_recovery(
        model_cycle, pert, tol=recover_tol, cycles=cap, floquet_result=fl, velocity_system=velocity
    )
    radius = recovery_radius(
        model_cycle,
        RECOVERY_RADIUS_CYCLES,
        tol=recover_tol,
        floquet_result=fl,
        velocity_system=velocity,
    )
    without = None
    if system is not None:
        without = predict_recovery(
            model_cycle, pert, tol=recover_tol, cycles=cap, velocity_system=frictionless
        )
    ref_ee = plant.reference_end_effector
    idx = [plant.pick_index, plant.place_index]
    steady_ee = steady.extras["end_effector"][idx]
    # The perturbed run lasts at least the requested cycles and the predicted
    # recovery plus a margin, and goes on until the arm is back within the
    # tolerance (up to the cap): its figure then does not depend on how many
    # cycles were asked for.
    pred_k = predicted.cycles_to_recover
    n_open = min(
        cap, max(open_loop_cycles, (cap if pred_k is None else pred_k) + 1 + OPEN_LOOP_MARGIN)
    )
    plant.reset(plant.reference[0] + pert)
    runs, deviation = [], []
    while len(runs) < n_open or (
        cycles_to_recover(deviation, recover_tol) is None and len(runs) < cap
    ):
        tr = plant.run(ff, len(runs))
        runs.append(tr)
        deviation.append(np.linalg.norm(tr.extras["end_effector"][idx] - steady_ee, axis=1))
    runs, deviation = tuple(runs), np.array(deviation)
    ol = np.array([tr.extras["pick_place_error"] for tr in runs])
    recovered = cycles_to_recover(deviation, recover_tol)
    predicted = dataclasses.replace(predicted, deviation=predicted.deviation[: len(runs)])
    if without is not None:
        without = dataclasses.replace(without, deviation=without.deviation[: len(runs)])
    message = history.message
    if recovered is None:
        message += f"; open loop not back within {1e3 * recover_tol:g} mm in {len(runs)} cycles"
    else:
        message += f"; open loop back within {1e3 * recover_tol:g} mm after {recovered} cycles"
    return RepetitiveResult(
        law=law,
        history=history,
        feedforward=ff,
        t=plant.t,
        reference=plant.reference,
        reference_end_effector=ref_ee,
        pick_error=errors[:, 0],
        place_error=errors[:, 1],
        open_loop=runs,
        open_loop_pick_error=ol[:, 0],
        open_loop_place_error=ol[:, 1],
        cycles_to_recover=recovered,
        recover_tol=float(recover_tol),
        deviation=deviation,
        steady_error=np.asarray(steady.extras["pick_place_error"]),
        perturbation=pert,
        predicted=predicted,
        radius=radius,
        prediction_model=(
            "nominal"
            if model_cycle is cycle
            else (
                "identified"
                if system is None
                else "identified with friction" + ("" if frictionless is None else " and payload")
            )
        ),
        success=history.success,
        message=message,
        predicted_without_friction=without,
    )


def _progress_text(trial) -> str:
    """The progress bar's text after a learning cycle: the gripper errors in mm."""
    pick, place = trial.extras["pick_place_error"]
    return f"pick error {1e3 * pick:.2f} mm, place error {1e3 * place:.2f} mm"


def state_rms_errors(trials, n: int) -> dict[str, list[float]]:
    """RMS over each cycle of the measured joint-angle and joint-velocity errors.

    The measured output of a repetitive-control cycle is ``(q, q̇)``; the two
    are reported apart, each in its own unit (the JSON convention: SI, the
    unit in the key).

    Parameters
    ----------
    trials : sequence of Trial
        The cycles, outputs ``(q1..qn, q̇1..q̇n)``.
    n : int
        Joints.

    Returns
    -------
    dict
        ``rms_angle_error_rad`` and ``rms_velocity_error_rad_s``, one value per cycle.
    """
    return {
        "rms_angle_error_rad": [tr.rms_of(slice(0, n)) for tr in trials],
        "rms_velocity_error_rad_s": [tr.rms_of(slice(n, 2 * n)) for tr in trials],
    }


def write_repetitive(
    result: RepetitiveResult, outdir, cycle: Cycle, plant_params=None, *, plots=True
):
    """Write the learned input, the history and the figures to ``outdir``, atomically.

    Files: ``learned_input.csv`` (a cycle CSV with the learned input, zero-order
    hold at the sample rate), ``history.json`` and ``history.csv`` (pick and
    place error per cycle, learning and open loop), ``settings.json`` (the
    resolved plant settings), and with ``plots`` ``tracking.png`` (Fig. 3),
    ``workspace.png`` (Fig. 4), ``errors.png`` (Fig. 5), ``input.png``,
    ``recovery.png`` (measured against predicted open-loop recovery) and
    ``animation.html`` (the arm after the knock, for the folder's report).

    Parameters
    ----------
    result : RepetitiveResult
    outdir : str or path-like
        Folder for the files (created if needed).
    cycle : Cycle
        The desired cycle; its joints are written with the learned input.
    plant_params : ScaraPlantParams, optional
        The plant that was run, for ``settings.json``; default the default plant.
    plots : bool
        Also write the figures.

    Returns
    -------
    list of Path
    """
    import dataclasses
    import io as _io
    from pathlib import Path

    from repetita.formats import write_cycle_csv
    from repetita.io import atomic_write_text, csv_cell, save_figure, write_json
    from repetita.learning.scara_plant import ScaraPlantParams

    out = Path(outdir)
    params = ScaraPlantParams() if plant_params is None else plant_params
    q, qd, qdd = cycle.joint_at(result.t)
    learned = Cycle(
        cycle.arm,
        cycle.period,
        result.t,
        q,
        qd,
        qdd,
        result.feedforward,
        cycle.rest,
        "input",
        "zoh",
    )
    files = [write_cycle_csv(out / "learned_input.csv", learned, input_only=True)]
    summary = result.to_dict()
    summary.update(state_rms_errors(result.history.trials, cycle.arm.n))
    files.append(write_json(out / "history.json", summary))
    buf = _io.StringIO()
    buf.write("cycle,phase,pick_error_m,place_error_m\n")
    n = len(result.pick_error)
    for k in range(n):
        pick, place = csv_cell(result.pick_error[k]), csv_cell(result.place_error[k])
        buf.write(f"{k + 1},learning,{pick},{place}\n")
    for k in range(len(result.open_loop_pick_error)):
        pick = csv_cell(result.open_loop_pick_error[k])
        place = csv_cell(result.open_loop_place_error[k])
        buf.write(f"{n + k + 1},open_loop,{pick},{place}\n")
    files.append(atomic_write_text(out / "history.csv", buf.getvalue()))
    files.append(
        write_json(out / "settings.json", {"law": result.law, "plant": dataclasses.asdict(params)})
    )
    if plots:
        from repetita.plots.recovery import recovery_plot
        from repetita.plots.repetitive import error_plot, input_plot, tracking_plot, workspace_plot

        files.append(save_figure(tracking_plot(result), out / "tracking.png"))
        files.append(save_figure(workspace_plot(result), out / "workspace.png"))
        files.append(save_figure(error_plot(result), out / "errors.png"))
        files.append(save_figure(input_plot(result), out / "input.png"))
        files.append(
            save_figure(
                recovery_plot(
                    result.predicted,
                    measured=result.deviation,
                    title=f"SCARA, {result.law} law: open-loop recovery after the knock "
                    f"(prediction on the {model_words(result.prediction_model)})",
                ),
                out / "recovery.png",
            )
        )
        from repetita.report.animate import repetitive_animation, write_animation_html

        files.append(
            write_animation_html(
                repetitive_animation(result, cycle),
                out / "animation.html",
                alt="the learned input run open-loop after the knock",
            )
        )
    return files


def run_repetitive_demo(
    cycle: Cycle, outdir, progress: bool = False, *, cycles: int = 40, open_loop_cycles: int = 10
):
    """The learning part of ``repetita demo``: both laws on the default plant.

    Runs :func:`run_repetitive` with the seed law and with the model law (same
    plant, same sensor noise) for ``cycles`` cycles each, then ``open_loop_cycles``
    with the feedback off, writes each one's
    files with :func:`write_repetitive` to ``outdir/rc-seed`` and
    ``outdir/rc-model``, and returns ``{"seed": result, "model": result}``.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the nominal model.
    outdir : str or path-like
        Parent folder of ``rc-seed`` and ``rc-model``.
    progress : bool
        Progress bars on stderr.
    cycles : int
        Learning cycles per law.
    open_loop_cycles : int
        Open-loop cycles after learning.

    Returns
    -------
    dict of str to RepetitiveResult
    """
    from pathlib import Path

    out = Path(outdir)
    results = {}
    for law in ("seed", "model"):
        res = run_repetitive(
            cycle, law=law, cycles=cycles, open_loop_cycles=open_loop_cycles, progress=progress
        )
        write_repetitive(res, out / f"rc-{law}", cycle)
        results[law] = res
    return results
