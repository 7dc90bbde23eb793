"""The repetitive-control plant's reference is the cycle at the plant's own clock.

A plant that is exactly the nominal model, fed the nominal model's input from
the cycle's start state, moves along the cycle: its state at sample k must
then equal the reference at sample k, up to the zero-order hold's error. The
cycle is sampled here on its own (``Cycle.joint_at`` at ``t_k = k dt``), not
through the function that builds the plant's reference.
"""

from __future__ import annotations

import numpy as np

from repetita.plants.model_rc import ScaraPlant
from repetita.plants.rc_params import ScaraPlantParams
from repetita.plants.sensors import SensorParams

EXACT = ScaraPlantParams(
    extra_stiffness=(0.0, 0.0),
    damping_scale=(1.0, 1.0),
    gain_scale=(1.0, 1.0),
    coulomb=(0.0, 0.0),
    sensor=SensorParams(counts_per_rev=0.0, delay=0),
)


def test_the_nominal_plant_runs_along_its_reference(seed_cycle):
    plant = ScaraPlant(seed_cycle, EXACT)
    trial = plant.run(plant.initial_feedforward())
    n, dt = seed_cycle.arm.n, plant.dt
    t = np.arange(len(trial.t)) * dt
    q, qd, _ = seed_cycle.joint_at(t)
    np.testing.assert_allclose(trial.t, t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(trial.y_ref, np.hstack([q, qd]), rtol=0, atol=1e-12)
    # What a reference one sample off would cost: the cycle's largest motion in dt.
    q_next, _, _ = seed_cycle.joint_at(t + dt)
    one_sample = np.abs(q_next - q).max()
    # The true motion of the exact plant against the cycle: the held input is the
    # inverse dynamics at mid-interval, second order in dt (measured against one
    # sample's motion: 8e-4), so a tenth of one sample's motion is a bound with a wide
    # margin that a reference (or a clock) one sample off cannot meet.
    assert np.abs(trial.x[:, :n] - q).max() < 0.1 * one_sample
    assert np.abs(trial.y_ref[:, :n] - trial.y[:, :n]).max() < 0.1 * one_sample
