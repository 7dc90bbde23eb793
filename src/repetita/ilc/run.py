"""The ILC runner: a law by name, and :func:`run_ilc` over any reset plant."""

from __future__ import annotations

import numpy as np

from repetita.ilc.result import ILCResult
from repetita.models import Arm
from repetita.plants.model_ilc import RedundantArmPlant
from repetita.settled import DEFAULT_WINDOW, judge_window

__all__ = ["DEFAULT_REDUCTION", "METHODS", "make_learner", "run_ilc"]

#: Default target of a run: the window's RMS error at most this times trial 1's.
DEFAULT_REDUCTION = 0.1


#: Learning laws by CLI name.
METHODS = ("deluca", "deluca-designed", "p", "pd", "norm-optimal")


def make_learner(method: str, plant: RedundantArmPlant, model: Arm | None = None):
    """The learner ``method`` for ``plant``, with documented defaults.

    ``deluca``: eq. 19 with the data of eq. 30; ``deluca-designed``: eq. 19
    with α̂_j designed from W(s) (eq. 26) by
    :func:`~repetita.ilc.filter_design.design_lead_lag` (default band
    and bounds) and the flat second-order WCAM as β̂ and outer filter
    (:func:`~repetita.ilc.filters.wcam_flat`); ``p``/``pd``: gains
    equal to the feedback's K_P (and K_V), one sample of lead;
    ``norm-optimal``: the lifted linearisation along the trial without
    feedforward, q = 1, r = 1e-8 N⁻², computed on ``model`` (an arm with
    the same kinematics; default the plant's ``model_plant`` when it has
    one, as the plants of :func:`~repetita.plants.factory.make_ilc_plant`
    do, else the plant's own arm, i.e. an exact model).

    ``deluca-designed`` designs for the worst case over the loop of eq. 26
    linearised at ``q0`` and along the nominal trial without feedforward
    (:func:`~repetita.ilc.filter_design.design_for_plant`), all on
    ``model``. The seed linearises at one point; with eq. 27's filters a
    design at ``q0`` alone made example 2 and the circle diverge, because
    the loop changes along the path (docs/ilc.md).

    Parameters
    ----------
    method : {"deluca", "deluca-designed", "p", "pd", "norm-optimal"}
        The learning law (:data:`METHODS`).
    plant : RedundantArmPlant
        The plant to learn on; gives the gains and, for norm-optimal and
        deluca-designed, the path, gains, start, sample time and avoidance
        of the model.
    model : Arm, optional
        Arm on which norm-optimal ILC computes its lifted model and
        deluca-designed its linearised loops; ignored by the other laws.

    Returns
    -------
    Learner
        A :class:`~repetita.ilc.laws.DeLucaLearner`,
        :class:`~repetita.ilc.laws.PLearner`,
        :class:`~repetita.ilc.laws.PDLearner` or
        :class:`~repetita.ilc.laws.NormOptimalLearner`.

    Raises
    ------
    ValueError
        For an unknown method.
    """
    from repetita.ilc.laws import DeLucaLearner, NormOptimalLearner, PDLearner, PLearner

    g = plant.gains
    if method == "deluca":
        return DeLucaLearner()
    if method == "p":
        return PLearner(gain=g.kp)
    if method == "pd":
        return PDLearner(kp=g.kp, kd=g.kv)
    if method in ("norm-optimal", "deluca-designed"):
        # A plant that is not its own model carries the model's compiled plant.
        nominal = getattr(plant, "model_plant", plant)
        if model is not None:
            nominal = RedundantArmPlant(
                model,
                plant.path,
                plant.gains,
                plant.q0,
                dt=plant.dt,
                substeps=plant.substeps,
                avoidance=plant.avoidance,
            )
        if method == "norm-optimal":
            from repetita.ilc.lifted import lifted_trial_map

            return NormOptimalLearner(lifted_trial_map(nominal), weight=1.0, effort=1e-8)
        from repetita.ilc.filter_design import design_for_plant

        return design_for_plant(nominal).learner()
    raise ValueError(f"unknown method {method!r} (known: {', '.join(METHODS)})")


def _progress_text(trial) -> str:
    """The progress bar's text after an ILC trial: its RMS path error in mm."""
    return f"RMS path error {1e3 * trial.rms_error:.3g} mm"


def run_ilc(
    plant: RedundantArmPlant,
    method="deluca",
    trials: int = 10,
    *,
    learner=None,
    progress: bool = False,
    name: str | None = None,
    reduction: float = DEFAULT_REDUCTION,
    window: int = DEFAULT_WINDOW,
    joint_limits: str = "hard",
) -> ILCResult:
    """Run ``trials`` trials of Cartesian ILC on ``plant``.

    Parameters
    ----------
    plant : RedundantArmPlant
    method : {"deluca", "deluca-designed", "p", "pd", "norm-optimal"} or Learner
        Learning law by name (see :func:`make_learner`; ignored when ``learner``
        is given), or the law itself (any
        :class:`~repetita.plants.protocol.Learner`): ``run_ilc(plant, learner, trials)``.
    trials : int
    learner : Learner, optional
    progress : bool
        Show a progress bar over the trials on stderr.
    name : str, optional
        Label; default the path name.
    reduction : float
        The learning's target: the RMS error over trial 1's must keep at or below this
        over the last ``window`` trials (:data:`DEFAULT_REDUCTION`, one order of
        magnitude; seed 002's Fig. 6 shows two, ``0.01``).
    window : int
        Trials over which convergence is judged (:func:`repetita.settled.judge_window`):
        the window's max within ``reduction``, no burst, no growth, else ``success``
        is False.
    joint_limits : {"hard", "soft"}
        A crossing of the model file's joint position or speed limits stops the run
        (``"hard"``, default, as a real arm stops: the crossing trial is not kept, and
        ``success`` is False) or is only noted in the message and
        ``history.crossing`` (``"soft"``, for studies); see
        :func:`~repetita.trials.run_learning`.

    Returns
    -------
    ILCResult

    Raises
    ------
    JointLimitCrossed
        With hard limits, when trial 1 already crosses: no trial is valid (exit 4).
    """
    from repetita.trials import run_learning

    if not isinstance(method, str):
        # run_ilc(plant, learner, trials): any law with update(trial) -> feedforward.
        learner, method = method, type(method).__name__
    learner = learner if learner is not None else make_learner(method, plant)
    if getattr(plant, "torque_limit", None) is not None:
        from repetita.ilc.bounded import WithinTorqueLimit

        # Every update within the actuators' limit, whatever the law (module ilc.bounded).
        learner = WithinTorqueLimit(learner, plant)
    hist = run_learning(
        plant,
        learner,
        trials,
        progress=_progress_text if progress else False,
        description=f"ilc {name or plant.path.name}, trial",
        joint_limits=joint_limits,
    )
    if not hist.trials:
        from repetita.plants.joint_limits import JointLimitCrossed

        raise JointLimitCrossed(hist.message)
    comp = np.array([np.sqrt(np.mean(tr.extras["path_error"] ** 2, axis=0)) for tr in hist.trials])
    rms = hist.rms_error
    verdict = judge_window(
        rms / rms[0] if rms[0] > 0 else rms,
        window=window,
        target=reduction,
        what="RMS error over trial 1's",
        pass_name="trial",
    )
    message = hist.message
    if hist.success and not verdict.converged:
        message += "; not converged: " + verdict.reason
    return ILCResult(
        name=name or plant.path.name,
        method=method,
        plant=plant,
        history=hist,
        rms_error=rms,
        rms_tangential=comp[:, 0],
        rms_normal=comp[:, 1],
        rms_binormal=comp[:, 2] if comp.shape[1] == 3 else None,
        final_over_initial=float(rms[-1] / rms[0]),
        success=hist.success and verdict.converged,
        message=message,
        learner=learner,
        verdict=verdict,
    )
