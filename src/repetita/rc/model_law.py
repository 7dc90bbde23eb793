"""Repetitive control of the open-loop input (seed 000 §2.4, §3.4) and a
model-based learner on the cycle's own linearisation.

Both learners implement :class:`~repetita.plants.protocol.Learner` and run
against a plant with ``resets = False`` through
:func:`~repetita.trials.run_learning`: after each cycle, the input of
the next cycle is computed from the errors the sensors saw.

:class:`SeedRC` is the law of eqs. 13–20 with the gains of Table 2.
:class:`ModelRC` is a norm-optimal update on the lifted cycle map: the
zero-order-hold discretisation of the linearisation ``A(t) = ∂f/∂x`` along the
desired cycle (:mod:`repetita.floquet`) gives the response of one cycle's
sampled positions to an input change and to the state the cycle starts in.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as cs
import numpy as np

from repetita.cycles import Cycle
from repetita.floquet import PeriodicSystem
from repetita.models.mjcf_export import Payload
from repetita.plants.protocol import Trial
from repetita.rc.identify import MismatchEstimate, identify_mismatch
from repetita.rc.lifted import LiftedCycle, _basis_support, _lower_inverse, lifted_cycle
from repetita.signals.bounded import bounded_step, input_bound_vector, project

__all__ = ["ModelRC", "ModelRCSettings"]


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
        sample (:mod:`repetita.rc.payload_lift`): the identification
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
    linearisation with the friction, :mod:`repetita.rc.friction`) and
    of the recovery prediction, but not of the update's map
    (:attr:`ModelRCSettings.lift_friction` says why).

    Only positions are used: the encoder velocity is a filtered difference of
    the same positions, so it adds lag and no information.

    With an input bound ``ū`` the step is the bounded least-squares one: the same cost
    minimised subject to ``|u_{c+1}| ≤ ū`` at every sample
    (:func:`~repetita.signals.bounded.bounded_step`), solved only when the unbounded step
    would leave the bound. The step actually taken is then known exactly, so the estimate
    of the next start state (which uses the last ``δw``) stays right; clipping the input
    afterwards would break it.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle (nominal model).
    dt : float
        Sample time, s.
    settings : ModelRCSettings
    lifted : LiftedCycle, optional
        Reuse a lifted map built before.
    input_bound : float or sequence of float, optional
        ``ū`` per actuator, V or Nm; None learns without one.
    """

    def __init__(
        self,
        cycle: Cycle,
        dt: float,
        settings: ModelRCSettings | None = None,
        lifted=None,
        input_bound=None,
    ):
        self.input_bound = None if input_bound is None else np.asarray(input_bound, float)
        self.settings = ModelRCSettings() if settings is None else settings
        s = self.settings
        self.cycle = cycle
        self.dt = float(dt)
        self.n = cycle.arm.n
        self.estimate: MismatchEstimate | None = None
        # The corrected model's linearisation with its identified Coulomb
        # friction (repetita.rc.friction), once identified.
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
        self._normal = H + lam * np.eye(H.shape[0])
        self._inv_chol = _lower_inverse(np.linalg.cholesky(self._normal))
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
            from repetita.rc.payload_lift import held_samples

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
        corrected = Cycle(
            arm, c.period, c.t, c.q, c.qd, c.qdd, c.u, c.rest, c.kind, c.input_hold, c.input_bound
        )
        from repetita.rc.friction import friction_system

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
        u = np.asarray(trial.feedforward, float)
        m = u.shape[1]
        bound = input_bound_vector(self.input_bound, m)
        nxt = u + self._input_change(dw, m)
        if bound is not None and np.any(np.abs(nxt) > bound):
            # The same cost, ½ zᵀ (H + λI) z + rhsᵀ z, with u + β B z inside the bound.
            z = bounded_step(self._normal, rhs, s.gain * self._basis_matrix(m), u, bound)
            dw = s.gain * z
            # Round-off of the solver (its tolerance, relative 1e-8) may leave a sample a
            # hair outside; the projection moves it by no more than that.
            nxt = project(u + self._input_change(dw, m), bound)
        self._last = (dq, dw)
        return nxt

    def _input_change(self, dw: np.ndarray, m: int) -> np.ndarray:
        """``basis @ δw`` as an input change (N, m), over the few hats of each sample."""
        # The dense basis is 2 MB; the hats are a few per sample.
        rows, knots, weights = self._hats
        W = dw.reshape(-1, m)
        return np.column_stack(
            [np.bincount(rows, weights * W[knots, i], minlength=self.N) for i in range(m)]
        )

    def _basis_matrix(self, m: int):
        """The basis as a sparse (N m, n_w) map from ``δw`` to the input's samples, row-major."""
        import scipy.sparse as sp

        rows, knots, weights = self._hats
        r = (rows[:, None] * m + np.arange(m)).ravel()
        c = (knots[:, None] * m + np.arange(m)).ravel()
        v = np.repeat(weights, m)
        return sp.csr_matrix((v, (r, c)), shape=(self.N * m, self._normal.shape[0]))
