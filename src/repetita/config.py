"""Strict TOML loading: unknown keys are errors, with the file and key named."""

from __future__ import annotations

import dataclasses
import os
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from repetita.errors import InputError
from repetita.io import read_input_text

__all__ = ["check_keys", "check_types", "dataclass_from_mapping", "load_toml", "require_finite"]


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


def require_finite(value: Any, where: str, *, text: bool = False) -> float:
    """Return ``value`` as a finite float, or raise :class:`InputError`.

    Parameters
    ----------
    value : object
        A number (int, float, numpy scalar); strings, booleans, NaN and ±inf
        are rejected.
    where : str
        Location named in the message (file and key).
    text : bool
        Accept a number written as text too (a command-line option's value).

    Returns
    -------
    float
    """
    # TOML numbers only: a string "0" or a boolean is a typo, not a number.
    if isinstance(value, bool | bytes) or (isinstance(value, str) and not text):
        raise InputError(f"{where}: expected a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{where}: expected a number, got {value!r}") from None
    if out != out or out in (float("inf"), float("-inf")):
        raise InputError(f"{where}: expected a finite number, got {value!r}")
    return out


def check_types(cls, mapping: Mapping[str, Any], where: str) -> None:
    """Refuse a TOML value whose type is not its field's: nothing is coerced in silence.

    ``substeps = true`` is not 1, ``gravity = ["0", "0", "-9.81"]`` is not a
    vector and ``name = 42`` is not a name; Python's constructors would take
    each of them (``int(True)``, ``float("0")``, an f-string of 42).

    Parameters
    ----------
    cls : type
        A dataclass; its annotations give the expected types.
    mapping : mapping
        The table read from TOML.
    where : str
        Location named in the message (file and table).

    Raises
    ------
    InputError
        Naming the key, the expected kind of value and the value given.
    """
    try:
        hints = typing.get_type_hints(cls)
    except (NameError, TypeError):  # an annotation that cannot be resolved: no check
        return
    for key, value in mapping.items():
        expected = _expected(hints.get(key), value)
        if expected is not None:
            raise InputError(f"{where}: {key}: expected {expected}, got {value!r}")


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _expected(hint, value) -> str | None:
    """What ``hint`` asks for, when ``value`` is not of it; None when it is (or unknown)."""
    if hint is None or hint is Any:
        return None
    origin = typing.get_origin(hint)
    if origin is typing.Union or origin is types.UnionType:
        options = [h for h in typing.get_args(hint) if h is not type(None)]
        found = [_expected(h, value) for h in options]
        return None if any(f is None for f in found) else " or ".join(dict.fromkeys(found))
    if origin is typing.Literal:
        kinds = {type(a) for a in typing.get_args(hint)}
        return (
            None
            if type(value) in kinds
            else "one of " + ", ".join(repr(a) for a in typing.get_args(hint))
        )
    if origin is tuple or hint is tuple:
        if not isinstance(value, list | tuple):
            return "an array"
        items = [a for a in typing.get_args(hint) if a is not Ellipsis]
        if items and all(a is float or a is int for a in items):
            return None if all(_is_number(v) for v in value) else "an array of numbers"
        return None
    simple = {
        float: ("a number", _is_number),
        int: ("a whole number", lambda v: isinstance(v, int) and not isinstance(v, bool)),
        bool: ("true or false", lambda v: isinstance(v, bool)),
        str: ("a string", lambda v: isinstance(v, str)),
    }
    if hint in simple:
        text, ok = simple[hint]
        return None if ok(value) else text
    if dataclasses.is_dataclass(hint):
        return None if isinstance(value, Mapping) else "a table"
    return None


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
    if not isinstance(mapping, Mapping):
        # A number or string where a table belongs (`payload = 0.5`, `flexible = "yes"`).
        raise InputError(f"{where}: expected a table, got {mapping!r}")
    names = {f.name for f in dataclasses.fields(cls)}
    check_keys(mapping, names, where)
    check_types(cls, mapping, where)
    kwargs = {k: tuple(v) if isinstance(v, list) else v for k, v in mapping.items()}
    kwargs.update(overrides)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError, ArithmeticError) as exc:  # OverflowError: int(inf)
        raise InputError(f"{where}: {exc}") from None
