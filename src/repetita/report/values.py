"""Values of a results file as the report reads them: numbers, dotted key paths, display text.

Shared by the tables, the comparisons and the account of what ran
(:mod:`repetita.report.runs`), none of which need import another for them.
"""

from __future__ import annotations

__all__ = ["is_number", "lookup", "number_text"]


def is_number(value) -> bool:
    """Whether a JSON value is a number (``True``/``False`` are not).

    Parameters
    ----------
    value : object

    Returns
    -------
    bool
    """
    return isinstance(value, int | float) and not isinstance(value, bool)


def number_text(value: float, fmt: str = ".4g", scale: float = 1.0, unit: str = "") -> str:
    """A number as displayed: scaled, formatted, with its unit.

    Parameters
    ----------
    value : float
        The JSON value.
    fmt : str
        Format spec; ``"d"`` rounds to an integer count first.
    scale : float
        Display value = value × scale (1000 for m shown in mm).
    unit : str
        Appended after a space, if not empty.

    Returns
    -------
    str
    """
    shown = value * scale
    if fmt == "d":  # integer counts stay integers (scale 1)
        shown = round(shown)
    return format(shown, fmt) + (f" {unit}" if unit else "")


def lookup(obj, path: str):
    """The value at a dotted key path (``"a.b.0"``; integers index lists).

    Parameters
    ----------
    obj : dict or list
        Parsed JSON.
    path : str
        Dotted key path.

    Returns
    -------
    object
        The value, or None when a key is missing.
    """
    for part in path.split("."):
        if isinstance(obj, list):
            try:
                obj = obj[int(part)]
            except (ValueError, IndexError):
                return None
        elif isinstance(obj, dict):
            if part not in obj:
                return None
            obj = obj[part]
        else:
            return None
    return obj
