"""Every public class, function and method has a numpydoc docstring.

Modelled on python-control's ``docstrings_test.py``: for each module of the
package, every class and function named in ``__all__`` and defined in that
module (plus the ``register`` function of each CLI sub-command) must have a
docstring, and a callable with parameters beyond ``self``/``cls`` must have a
numpydoc ``Parameters`` section that names every parameter of its signature
(``**overrides`` may be written with or without its stars) and nothing else.
Public methods of public classes are held to the same rule, and so are the
constructor arguments of a class that writes its own ``__init__`` (documented
in the class docstring, as numpydoc asks).

The section parser is deliberately small (numpydoc is not a dependency): a
section is a title line underlined with dashes, and an entry is a line at the
section's own indentation, ``name : type`` or ``a, b : type``.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re

import pytest

import repetita

#: Modules never imported here: ``__main__`` runs the command line.
SKIP_MODULES = {"repetita.__main__"}

_UNDERLINE = re.compile(r"^\s*-{3,}\s*$")


def _module_names() -> list[str]:
    names = [repetita.__name__]
    for info in pkgutil.walk_packages(repetita.__path__, prefix="repetita."):
        if info.name not in SKIP_MODULES:
            names.append(info.name)
    return sorted(names)


def _sections(doc: str) -> dict[str, list[str]]:
    """Split a cleaned docstring into ``{title: body lines}``."""
    lines = doc.splitlines()
    sections: dict[str, list[str]] = {}
    title = None
    i = 0
    while i < len(lines):
        if i + 1 < len(lines) and lines[i].strip() and _UNDERLINE.match(lines[i + 1]):
            title = lines[i].strip()
            sections[title] = []
            i += 2
            continue
        if title is not None:
            sections[title].append(lines[i])
        i += 1
    return sections


def _documented_names(body: list[str]) -> set[str]:
    """Parameter names of a numpydoc ``Parameters`` section body."""
    indents = [len(line) - len(line.lstrip()) for line in body if line.strip()]
    if not indents:
        return set()
    base = min(indents)
    names: set[str] = set()
    for line in body:
        if not line.strip() or len(line) - len(line.lstrip()) != base:
            continue
        head = line.split(" : ", 1)[0] if " : " in line else line
        if head.rstrip().endswith(":"):
            head = head.rstrip()[:-1]
        for name in head.split(","):
            names.add(name.strip().lstrip("*"))
    return names


def _parameters(func) -> list[inspect.Parameter]:
    """The parameters a docstring must name: all but a method's ``self``/``cls``."""
    try:
        params = list(inspect.signature(func).parameters.values())
    except (TypeError, ValueError):  # builtins without a signature
        return []
    in_class = "." in func.__qualname__.replace(".<locals>.", "")
    if in_class and params and params[0].name in ("self", "cls"):
        params = params[1:]
    return params


def _check_callable(func, doc: str | None, where: str) -> list[str]:
    """Problems with the docstring ``doc`` of the callable ``func``."""
    if not doc or not doc.strip():
        return [f"{where}: no docstring"]
    params = _parameters(func)
    if not params:
        return []
    sections = _sections(inspect.cleandoc(doc))
    if "Parameters" not in sections:
        return [f"{where}: no Parameters section for {[p.name for p in params]}"]
    documented = _documented_names(sections["Parameters"])
    problems = []
    missing = [p.name for p in params if p.name not in documented]
    if missing:
        problems.append(f"{where}: Parameters section does not name {missing}")
    # A documented name the signature lacks is a stale docstring.
    stale = sorted(documented - {p.name for p in params})
    if stale:
        problems.append(f"{where}: Parameters section names {stale}, not in the signature")
    return problems


def _unwrap(member):
    if isinstance(member, staticmethod | classmethod):
        return member.__func__
    return member


def _own_methods(cls) -> list[tuple[str, object]]:
    """Public functions written in the body of ``cls`` (not generated)."""
    methods = []
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        func = _unwrap(member)
        if inspect.isfunction(func) and func.__qualname__.startswith(cls.__qualname__ + "."):
            methods.append((name, func))
        elif isinstance(member, property) and member.fget is not None:
            methods.append((name, member))
    return methods


def _public_objects() -> list[tuple[str, str]]:
    """``(module, name)`` of every object this test checks."""
    found = []
    for module_name in _module_names():
        module = importlib.import_module(module_name)
        names = list(getattr(module, "__all__", ()))
        if module_name.startswith("repetita.cli.") and hasattr(module, "register"):
            names.append("register")
        for name in dict.fromkeys(names):
            obj = getattr(module, name, None)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            if obj.__module__ != module_name:
                continue  # re-exported: checked where it is defined
            found.append((module_name, name))
    return found


OBJECTS = _public_objects()


def test_every_module_is_found():
    """The walk reaches the sub-packages, so an empty parametrisation cannot pass."""
    modules = {m for m, _ in OBJECTS}
    for expected in ("repetita.cycles", "repetita.design.run", "repetita.robust.api"):
        assert expected in modules
    assert "repetita.__main__" not in _module_names()


def test_every_module_has_all():
    """STYLE: every module states its public names."""
    missing = [
        name for name in _module_names() if not hasattr(importlib.import_module(name), "__all__")
    ]
    assert missing == []


@pytest.mark.parametrize(("module_name", "name"), OBJECTS, ids=[f"{m}.{n}" for m, n in OBJECTS])
def test_docstring(module_name, name):
    obj = getattr(importlib.import_module(module_name), name)
    where = f"{module_name}.{name}"
    problems: list[str] = []
    if inspect.isfunction(obj):
        problems += _check_callable(obj, obj.__doc__, where)
    else:
        if not obj.__doc__ or not obj.__doc__.strip():
            problems.append(f"{where}: no docstring")
        init = vars(obj).get("__init__")
        if (
            inspect.isfunction(init)
            and not dataclasses.is_dataclass(obj)
            and init.__qualname__.startswith(obj.__qualname__ + ".")
        ):
            # numpydoc: constructor arguments are documented in the class docstring
            # (or in ``__init__``'s own docstring).
            doc = inspect.cleandoc(obj.__doc__ or "") + "\n" + inspect.cleandoc(init.__doc__ or "")
            problems += _check_callable(init, doc, f"{where}.__init__")
        for method_name, member in _own_methods(obj):
            if isinstance(member, property):
                if not member.__doc__ or not member.__doc__.strip():
                    problems.append(f"{where}.{method_name}: no docstring")
                continue
            problems += _check_callable(member, member.__doc__, f"{where}.{method_name}")
    assert problems == [], "\n".join(problems)


# -- the checker itself: it must flag what it is meant to flag ---------------------------


def _documented(a, b=1, **overrides):
    """A documented function.

    Parameters
    ----------
    a, b : int
        Two numbers.
    **overrides
        Anything else.
    """


def _half_documented(a, b):
    """Only one parameter documented.

    Parameters
    ----------
    a : float
        A number, m.

    Returns
    -------
    b : float
    """


def _stale(a):
    """A renamed parameter.

    Parameters
    ----------
    x : float
    """


def _undocumented(a):
    pass


class _Method:
    def run(self, feedforward, index=0):
        """One trial.

        Parameters
        ----------
        feedforward : ndarray, shape (N, m)
        index : int
        """


def test_checker_accepts_a_complete_docstring():
    assert _check_callable(_documented, _documented.__doc__, "f") == []
    assert _check_callable(_Method.run, _Method.run.__doc__, "m") == []


def test_checker_flags_missing_stale_and_absent_docs():
    # A name in another section (Returns) does not count as documented.
    assert _check_callable(_half_documented, _half_documented.__doc__, "f") == [
        "f: Parameters section does not name ['b']"
    ]
    assert _check_callable(_stale, _stale.__doc__, "f") == [
        "f: Parameters section does not name ['a']",
        "f: Parameters section names ['x'], not in the signature",
    ]
    assert _check_callable(_undocumented, None, "f") == ["f: no docstring"]
