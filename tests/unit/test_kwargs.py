"""Every public ``**kwargs`` function rejects an unknown keyword.

As python-control's ``kwargs_test.py``: the functions that take ``**kwargs``
(``**overrides``, ``**changes``) are found by introspection over every
module's ``__all__``, and each must have a call in :data:`CALLS` here, which
passes a bogus keyword and expects :class:`TypeError` (or
:class:`~repetita.errors.InputError`, the error of the TOML readers). A new
``**kwargs`` function without an entry fails :func:`test_every_kwargs_function_is_tested`.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import repetita
from repetita.errors import InputError


def _kwargs_functions() -> set[str]:
    """Dotted names of public functions and methods that take ``**kwargs``."""
    found = set()
    for info in pkgutil.walk_packages(repetita.__path__, prefix="repetita."):
        if info.name == "repetita.__main__":
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name, None)
            if getattr(obj, "__module__", None) != info.name:
                continue
            candidates = [(name, obj)] if inspect.isfunction(obj) else []
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    func = getattr(member, "__func__", member)
                    written_here = getattr(func, "__qualname__", "").startswith(
                        obj.__qualname__ + "."
                    )
                    if inspect.isfunction(func) and written_here and not attr.startswith("_"):
                        candidates.append((f"{name}.{attr}", func))
            for qualname, func in candidates:
                params = inspect.signature(func).parameters.values()
                if any(p.kind is p.VAR_KEYWORD for p in params):
                    found.add(f"{info.name}.{qualname}")
    return found


@dataclasses.dataclass(frozen=True)
class _Settings:
    gain: float = 1.0


def _dataclass_from_mapping():
    from repetita.config import dataclass_from_mapping

    dataclass_from_mapping(_Settings, {"gain": 2.0}, "settings", bogus=1)


def _design():
    from repetita.design import default_task, design

    design(default_task(), bogus=1)


def _run_design(tmp_path):
    from repetita.design import default_task
    from repetita.writers.design import run_design

    run_design(default_task(), tmp_path, bogus=1)


def _nominal():
    from repetita.plants.rc_params import ScaraPlantParams

    ScaraPlantParams.nominal(bogus=1)


def _with_params():
    from repetita.models import scara

    scara().with_params(bogus=1)


def _with_link():
    from repetita.models import scara

    scara().params.with_link(0, bogus=1)


def _with_joint():
    from repetita.models.chain import chain_from_planar
    from repetita.models.presets import scara_params

    chain_from_planar(scara_params()).with_joint(0, bogus=1)


def _with_body():
    from repetita.models.chain import chain_from_planar
    from repetita.models.presets import scara_params

    chain_from_planar(scara_params()).with_body(0, bogus=1)


def _seed_gains_for_arm():
    from repetita.models.presets import scara
    from repetita.rc.seed_law import SeedRCGains

    SeedRCGains.for_arm(scara(), bogus=1)


#: One call with a bogus keyword per ``**kwargs`` function.
CALLS = {
    "repetita.config.dataclass_from_mapping": _dataclass_from_mapping,
    "repetita.design.run.design": _design,
    "repetita.writers.design.run_design": _run_design,
    "repetita.rc.seed_law.SeedRCGains.for_arm": _seed_gains_for_arm,
    "repetita.plants.rc_params.ScaraPlantParams.nominal": _nominal,
    "repetita.models.arm.Arm.with_params": _with_params,
    "repetita.models.params.ArmParams.with_link": _with_link,
    "repetita.models.chain.ChainParams.with_body": _with_body,
    "repetita.models.chain.ChainParams.with_joint": _with_joint,
}


def test_every_kwargs_function_is_tested():
    assert _kwargs_functions() == set(CALLS)


@pytest.mark.parametrize("name", sorted(CALLS))
def test_unknown_keyword_is_rejected(name, tmp_path):
    call = CALLS[name]
    args = (tmp_path,) if "tmp_path" in inspect.signature(call).parameters else ()
    with pytest.raises((TypeError, InputError), match="bogus"):
        call(*args)
    # Nothing was written before the keyword was rejected.
    assert list(tmp_path.iterdir()) == []
