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

__all__ = [
    "EXAMPLE_PREFIX",
    "EXAMPLE_ROBOTS",
    "bundled_robot",
    "example_robot",
    "example_robot_dir",
]

#: Every serial arm that ``example-robot-data`` 4.x ships, by short name (the
#: file's stem without ``_robot``): the URDFs of its ``robots`` folder whose
#: movable joints form one unbranched chain from a fixed base, and the Panda,
#: whose two fingers branch off the hand (an overlay locks them or names the
#: tip, see ``lock_off_path``). ``tests/unit/test_robot_data.py`` scans the
#: installed package and fails when this table misses one of them.
EXAMPLE_ROBOTS = {
    "borinot_flying_arm_2": "borinot_description/urdf/borinot_flying_arm_2.urdf",
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_continuous": (
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf"
    ),
    "double_pendulum_simple": "double_pendulum_description/urdf/double_pendulum_simple.urdf",
    "finger_edu": "finger_edu_description/robots/finger_edu.urdf",
    "hextilt_flying_arm_5": "hextilt_description/urdf/hextilt_flying_arm_5.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "panda_collision": "panda_description/urdf/panda_collision.urdf",
    "so100": "so_arm_description/urdf/so100.urdf",
    "so101": "so_arm_description/urdf/so101.urdf",
    "talos_left_arm": "talos_data/robots/talos_left_arm.urdf",
    "twodofs": "asr_twodof_description/urdf/TwoDofs.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "ur10_joint_limited": "ur_description/urdf/ur10_joint_limited_robot.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur3_gripper": "ur_description/urdf/ur3_gripper.urdf",
    "ur3_joint_limited": "ur_description/urdf/ur3_joint_limited_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur5_gripper": "ur_description/urdf/ur5_gripper.urdf",
    "ur5_joint_limited": "ur_description/urdf/ur5_joint_limited_robot.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
    "z1": "z1_description/urdf/z1.urdf",
}

#: How a model spec or an overlay names an arm of the package: ``example-robot-data:ur10``.
EXAMPLE_PREFIX = "example-robot-data:"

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
    """The URDF of an ``example-robot-data`` arm, by its short name (:data:`EXAMPLE_ROBOTS`).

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
