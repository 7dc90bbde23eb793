"""Cycle design on a spatial chain: the SCARA read from URDF designs as the preset does."""

from __future__ import annotations

import dataclasses

import pytest

pytest.importorskip("pinocchio")

from repetita.design import default_task, design
from repetita.models import load_params
from repetita.models.robot_data import bundled_robot


def test_seed_task_on_the_urdf_scara_gives_the_preset_design():
    task = default_task()
    chain_task = dataclasses.replace(task, params=load_params(bundled_robot("scara.toml")))
    preset = design(task)
    chain = design(chain_task)
    assert preset.success and chain.success
    # The two models agree to round-off (test_engines.py); IPOPT then takes the same
    # steps (54 iterations each, measured) and stops at its tolerance: ρ agrees to
    # far better than 1e-7 (measured 2e-10).
    assert chain.spectral_radius == pytest.approx(preset.spectral_radius, rel=1e-7)
