"""What both MuJoCo plants share: the import of MuJoCo with its install hint, the integrator."""

from __future__ import annotations

from repetita.errors import InputError, needs_extra

__all__ = ["require_mujoco"]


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
    return mujoco
