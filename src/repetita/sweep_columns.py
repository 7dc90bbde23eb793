"""The columns of a sweep's results table: names with their units, and the best-by figures.

Plain data and string functions, standard library only, read by the sweep that
writes the table (:mod:`repetita.sweep.table`, :mod:`repetita.sweep.run`) and by
the report that shows it (:mod:`repetita.report.sweep_page`), which sits below the
sweep in the layers and so cannot import it.
"""

from __future__ import annotations

import json
import re

__all__ = ["BEST_BY", "INPUT_KEYS", "UNITS", "column_name", "input_columns"]

#: Units of keys by their last part (the field of a dotted key, or a figure's name), in
#: the notation of the JSON keys: ``Nm_rad`` is Nm/rad, ``rad_s`` rad/s.
UNITS = {
    "q": "rad",
    "xy": "m",
    "dwell": "s",
    "move": "s",
    "period": "s",
    "t_min": "s",
    "max_step": "s",
    "dt": "s",
    "extra_stiffness": "Nm_rad",
    "stiffness": "Nm_rad",
    "coulomb": "Nm",
    "coulomb_velocity": "rad_s",
    "friction": "Nm",
    "friction_velocity": "rad_s",
    "knock_q": "rad",
    "knock_qd": "rad_s",
    "q0": "rad",
    "payload_mass": "kg",
}
#: Keys in the unit of the arm's input (V for a voltage-driven arm, else Nm).
INPUT_KEYS = ("input_bound", "max_abs_input")
#: Unit suffixes a key may already end in.
_HAS_UNIT = re.compile(r"_(m|s|rad|rad_s|kg|V|Nm|Nm_rad|Hz)$")


def column_name(key: str, input_unit: str = "V") -> str:
    """A table column's name: the key with its unit appended, if it has one and lacks it.

    ``friction_nm`` (Nm in a JSON key) becomes ``friction_Nm``, so that it does not
    read as nanometres.

    Parameters
    ----------
    key : str
        A varied key (``waypoints.pick.q``) or a figure's name (``period``), with an
        optional ``[i]`` element index.
    input_unit : str
        Unit of the arm's input: ``"V"`` or ``"Nm"``.

    Returns
    -------
    str
    """
    m = re.fullmatch(r"(.*?)(\[\d+\])?", key)
    base, index = m.group(1), m.group(2) or ""
    base = re.sub(r"_nm$", "_Nm", base)
    if _HAS_UNIT.search(base):
        return base + index
    last = base.rsplit(".", 1)[-1].removeprefix("options.")
    unit = input_unit if last in INPUT_KEYS else UNITS.get(last)
    return f"{base}_{unit}{index}" if unit else base + index


def input_columns(inputs: dict, input_unit: str = "V") -> dict:
    """The varied inputs as plain cells: a list of numbers becomes ``key[1]``, ``key[2]``, ...

    Parameters
    ----------
    inputs : dict
        Key to value of one job.
    input_unit : str
        Unit of the arm's input (:func:`column_name`).

    Returns
    -------
    dict
        Column name (with its unit) to value.
    """
    out = {}
    for k, v in inputs.items():
        if isinstance(v, list) and all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in v
        ):
            for i, x in enumerate(v, start=1):
                out[column_name(f"{k}[{i}]", input_unit)] = x
        elif isinstance(v, list | dict):
            out[column_name(k, input_unit)] = json.dumps(v)
        else:
            out[column_name(k, input_unit)] = v
    return out


#: For each kind, the figures whose best rows the summary lists, and whether lower is better.
BEST_BY = {
    "design": (("spectral_radius", True), ("eps_x", False)),
    "certify": (("eps_x", False), ("spectral_radius", True)),
    "montecarlo": (("fraction_recovered", False), ("fraction_settled", False)),
    "learn-rc": (("pick_error_m", True), ("place_error_m", True)),
    "learn-ilc": (("rms_error_m", True),),
    "noop": (),
}
