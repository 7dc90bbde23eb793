"""Robot descriptions shipped with repetita and with the ``example-robot-data`` package.

``example-robot-data`` (the ``robots`` extra) installs its URDFs under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots`` and has no
Python module to find them, so :func:`example_robot_dir` looks there.
"""

from __future__ import annotations

import site
import sys
import sysconfig
from pathlib import Path

from repetita.errors import InputError, needs_extra

__all__ = ["EXAMPLE_ROBOTS", "bundled_robot", "example_robot", "example_robot_dir"]

#: Arms of ``example-robot-data`` that repetita uses, by short name.
EXAMPLE_ROBOTS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "so101": "so_arm_description/urdf/so101.urdf",
}

_SUFFIX = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


def example_robot_dir() -> Path | None:
    """The ``robots`` folder of ``example-robot-data``, or None when it is not installed.

    Returns
    -------
    pathlib.Path or None
    """
    roots = [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
    roots += [*getattr(site, "getsitepackages", list)(), site.getusersitepackages()]
    roots += [p for p in sys.path if p.endswith("site-packages")]
    for root in dict.fromkeys(roots):
        folder = Path(root) / _SUFFIX
        if folder.is_dir():
            return folder
    return None


def example_robot(name: str) -> Path:
    """The URDF of an ``example-robot-data`` arm: ``ur5``, ``panda`` or ``so101``.

    Parameters
    ----------
    name : str
        A key of :data:`EXAMPLE_ROBOTS`.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        On an unknown name, or when the package is not installed (the message
        says how to install it).
    """
    if name not in EXAMPLE_ROBOTS:
        raise InputError(f"unknown example robot '{name}' (known: {', '.join(EXAMPLE_ROBOTS)})")
    folder = example_robot_dir()
    path = None if folder is None else folder / EXAMPLE_ROBOTS[name]
    if path is None or not path.is_file():
        # Its URDF is read through Pinocchio: name that extra too when it is missing.
        from importlib.util import find_spec

        if find_spec("pinocchio") is None:
            raise InputError(
                needs_extra(f"the {name} model", "Pinocchio and example-robot-data", "urdf,robots")
            )
        raise InputError(needs_extra(f"the {name} model", "example-robot-data", "robots"))
    return path


def bundled_robot(name: str) -> Path:
    """A robot file shipped in ``repetita/data/robots`` (e.g. ``scara.urdf``, ``scara.toml``).

    Parameters
    ----------
    name : str
        File name.

    Returns
    -------
    pathlib.Path
    """
    path = Path(__file__).resolve().parent.parent / "data" / "robots" / name
    if not path.is_file():
        raise InputError(f"no bundled robot file '{name}'")
    return path
