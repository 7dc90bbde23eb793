"""What both MuJoCo plants share: the import of MuJoCo with its install hint, the integrator."""

from __future__ import annotations

from repetita.errors import InputError, needs_extra

__all__ = ["require_mujoco", "went_unstable"]


#: MuJoCo's integrator when the settings name none.
DEFAULT_INTEGRATOR = "implicitfast"


#: The one-line hint when MuJoCo is missing.
INSTALL_HINT = needs_extra("the MuJoCo engine", "the mujoco package", "mujoco")


def require_mujoco():
    """The ``mujoco`` module, imported on first use.

    Returns
    -------
    module

    Raises
    ------
    InputError
        When the package is not installed; the message says how to install it.
    """
    try:
        import mujoco
        import mujoco.rollout  # the plants call the submodule
    except ImportError:
        raise InputError(INSTALL_HINT) from None
    # MuJoCo's own handler prints every warning ("Nan, Inf or huge value in
    # QACC ...") and appends it to MUJOCO_LOG.TXT in the current folder. The
    # plants read the warning counters of their data instead (went_unstable)
    # and report an unstable simulation in their own words.
    mujoco.set_mju_user_warning(_drop_warning)
    return mujoco


def _drop_warning(message: str) -> None:
    """MuJoCo's warning callback: nothing printed, nothing logged to a file."""


#: The warnings of a simulation that MuJoCo restarted from the model's rest
#: state: its later states are not the arm's.
_UNSTABLE = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")


def went_unstable(data) -> bool:
    """Whether MuJoCo found a non-finite or huge state in ``data`` since its last reset.

    MuJoCo then resets the state to the model's rest and goes on, so the
    recorded states look finite but are not a continuation of the motion.

    Parameters
    ----------
    data : mujoco.MjData
        The data a simulation ran on.

    Returns
    -------
    bool
    """
    import mujoco

    return any(data.warning[getattr(mujoco.mjtWarning, w)].number > 0 for w in _UNSTABLE)
