"""The seed law of repetitive control (seed 000, §3.3): PD on the state error,
windowed and filtered, with the gains of Table 2 or the rule for n joints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from repetita.models.arm import Arm
from repetita.plants.protocol import Trial
from repetita.signals.bounded import input_bound_vector, project
from repetita.signals.windows import apply_window, parabolic_window

__all__ = ["SeedRC", "SeedRCGains"]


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
      :func:`~repetita.signals.windows.parabolic_window`),
    * ``α(k) = max(0, 1 − t_k / t_RCfinal)``, ``t_k`` the time since learning
      began (§3.4).

    Eq. 15 is garbled in the extracted text (``e(k−p+i) − x̄(k−2p+i)``); since
    ``x̄`` and ``e`` both denote the error (eq. 16), it is read as the change of
    the error between the last two cycles. For the first cycle there is no
    earlier one and the D term is zero. The state is ``(q, q̇)`` with
    velocities: Table 2 gives P13 and P24 in Vs/rad.

    With an input bound ``ū`` the update is projected onto ``|u_j| ≤ ū_j`` (the projected
    form of eq. 13: the nearest input the actuator can give). The seed has no bound in its
    law; its amplifier saturates instead, and an unprojected update then keeps adding to
    an input the plant never receives.

    Parameters
    ----------
    dt : float
        Sample time, s.
    gains : SeedRCGains
    input_bound : float or sequence of float, optional
        ``ū`` per actuator, V or Nm; None learns without one.
    """

    def __init__(self, dt: float, gains: SeedRCGains | None = None, input_bound=None):
        self.dt = float(dt)
        self.gains = SeedRCGains() if gains is None else gains
        self.input_bound = None if input_bound is None else np.asarray(input_bound, float)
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
        bound = input_bound_vector(self.input_bound, du.shape[1])
        return project(trial.feedforward + a[:, None] * du, bound)
