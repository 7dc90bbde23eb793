"""Build a plant from its parameters, on the engine they name (``engine`` in the plant TOML)."""

from __future__ import annotations

from repetita.cycles import Cycle
from repetita.models.arm import Arm
from repetita.plants.ilc_params import ILCPlantParams, plant_arm
from repetita.plants.model_rc import ScaraPlant
from repetita.plants.rc_params import ScaraPlantParams

__all__ = ["make_ilc_plant", "make_scara_plant"]


def make_ilc_plant(
    model: Arm, path, gains=None, q0=None, params=None, *, dt: float = 0.025, avoidance=None
):
    """The ILC plant of ``params.engine`` with the plant's mismatch against ``model``.

    Parameters
    ----------
    model : Arm
        The nominal model (kinematics and, for the model-based laws, dynamics).
    path : CartesianPath
        Desired end-effector path.
    gains : CartesianGains, optional
    q0 : array_like, shape (n,), optional
        Start configuration at rest; default
        :func:`~repetita.paths.start_configuration` of ``model``, for the plant too.
    params : ILCPlantParams, optional
        Default: no mismatch, compiled engine (the model itself).
    dt : float
        Learning sample time, s.
    avoidance : SingularityAvoidance, optional
        The term of eqs. 33–34 in the feedback.

    Returns
    -------
    RedundantArmPlant or MujocoRedundantPlant
        With the nominal model's plant as ``model_plant``: the one the
        model-based laws linearise.
    """
    from repetita.paths import start_configuration
    from repetita.plants.model_ilc import RedundantArmPlant

    planar = hasattr(model.params, "links")
    if params is None and not planar:
        # A spatial chain without settings runs its model.
        plant = RedundantArmPlant(model, path, gains, q0, dt=dt, avoidance=avoidance)
        plant.model_plant = plant
        return plant
    params = ILCPlantParams() if params is None else params
    if params.engine == "mujoco":
        from repetita.plants.mujoco_ilc import MujocoRedundantPlant

        return MujocoRedundantPlant(
            model, path, gains, q0, params=params, dt=dt, avoidance=avoidance
        )
    substeps = params.substeps or 8
    arm = Arm(plant_arm(model.params, params))
    if q0 is None:
        # The model's start, not the plant arm's rest: both trials start alike.
        q0 = start_configuration(model, path)
    opts = {"dt": dt, "substeps": substeps, "avoidance": avoidance}
    # The actuators' limit is the plant's; the model the laws linearise has none.
    plant = RedundantArmPlant(arm, path, gains, q0, torque_limit=params.torque_limit, **opts)
    plant.model_plant = RedundantArmPlant(model, path, gains, q0, **opts)
    return plant


def make_scara_plant(cycle: Cycle, params: ScaraPlantParams | None = None, x0=None):
    """The simulated SCARA of ``params.engine``: :class:`ScaraPlant` or the MuJoCo plant.

    Parameters
    ----------
    cycle : Cycle
        The desired cycle on the nominal model.
    params : ScaraPlantParams, optional
        Default: the default plant (compiled engine).
    x0 : array_like, shape (4,), optional
        Start ``(q, q̇)``; default the cycle's state at t = 0.

    Returns
    -------
    ScaraPlant or MujocoScaraPlant
        Both implement the :class:`~repetita.plants.protocol.Plant` protocol
        with ``resets = False``.
    """
    params = ScaraPlantParams() if params is None else params
    if params.engine == "mujoco":
        from repetita.plants.mujoco_rc import MujocoScaraPlant

        return MujocoScaraPlant(cycle, params, x0)
    return ScaraPlant(cycle, params, x0)
