"""Strict TOML loading: unknown keys are errors, with the file and key named."""

from __future__ import annotations

import dataclasses
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from repetita.errors import InputError
from repetita.io import read_input_text

__all__ = ["check_keys", "dataclass_from_mapping", "load_toml", "require_finite"]


def load_toml(path: str | os.PathLike) -> dict[str, Any]:
    """Read a TOML file, raising :class:`InputError` on a missing or malformed file.

    Parameters
    ----------
    path : str or path-like
        The TOML file.

    Returns
    -------
    dict
        The parsed document (``tomllib``).
    """
    path = Path(path)
    text = read_input_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML ({exc})") from None


def check_keys(mapping: Mapping[str, Any], allowed, where: str) -> None:
    """Raise :class:`InputError` naming the first key of ``mapping`` not in ``allowed``.

    Parameters
    ----------
    mapping : mapping
        The table read from TOML.
    allowed : iterable of str
        The known keys; they are listed in the error message.
    where : str
        Location named in the message (file and table).
    """
    allowed = set(allowed)
    for key in mapping:
        if key not in allowed:
            known = ", ".join(sorted(allowed))
            raise InputError(f"{where}: unknown key '{key}' (known: {known})")


def require_finite(value: Any, where: str) -> float:
    """Return ``value`` as a finite float, or raise :class:`InputError`.

    Parameters
    ----------
    value : object
        Anything ``float()`` accepts; NaN and ±inf are rejected.
    where : str
        Location named in the message (file and key).

    Returns
    -------
    float
    """
    if isinstance(value, bool):
        # float(True) is 1.0: a TOML `true` where a number belongs is a mistake, not 1.
        raise InputError(f"{where}: expected a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{where}: expected a number, got {value!r}") from None
    if out != out or out in (float("inf"), float("-inf")):
        raise InputError(f"{where}: expected a finite number, got {value!r}")
    return out


def dataclass_from_mapping(cls, mapping: Mapping[str, Any], where: str, **overrides):
    """Build the frozen dataclass ``cls`` from a mapping, rejecting unknown keys.

    Lists are turned into tuples so that the result stays hashable.

    Parameters
    ----------
    cls : type
        A dataclass; its field names are the allowed keys.
    mapping : mapping
        The table read from TOML.
    where : str
        Location named in error messages.
    **overrides
        Fields set in code on top of ``mapping`` (for example an already
        built nested dataclass). They pass through to ``cls``, so an unknown
        name is an error like an unknown key.

    Returns
    -------
    object
        An instance of ``cls``.

    Raises
    ------
    InputError
        On an unknown key, or when ``cls`` rejects the values.
    """
    names = {f.name for f in dataclasses.fields(cls)}
    check_keys(mapping, names, where)
    kwargs = {k: tuple(v) if isinstance(v, list) else v for k, v in mapping.items()}
    kwargs.update(overrides)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError, ArithmeticError) as exc:  # OverflowError: int(inf)
        raise InputError(f"{where}: {exc}") from None
