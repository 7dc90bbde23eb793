"""Encoder quantisation, differenced and filtered velocity, delay."""

import numpy as np
import pytest

from repetita.plants.sensors import SensorModel, SensorParams

DT = 0.002
GEAR = (82.5, 22.5)


def test_rc_sensor_resolution_is_counts_times_gear():
    s = SensorModel(SensorParams(), GEAR, DT)
    np.testing.assert_allclose(s.resolution, 2 * np.pi / (2000 * np.array(GEAR)), rtol=1e-15)
    q = np.array([[0.123456, -0.98765]])
    err = np.abs(s.quantise(q) - q)
    assert np.all(err <= 0.5 * s.resolution + 1e-15)


def test_rc_sensor_velocity_of_a_ramp():
    # A constant speed: the backward difference of the quantised angle averages
    # to the speed, and the Butterworth filter has unit gain at DC. After the
    # filter settles, the estimate is within one quantum per sample of the speed.
    s = SensorModel(SensorParams(delay=0), GEAR, DT)
    speed = np.array([0.7, -1.3])
    t = np.arange(1, 1001) * DT
    s.reset([0.0, 0.0], speed)
    _, v = s.measure(t[:, None] * speed)
    tail = v[200:]
    assert np.all(np.abs(tail.mean(axis=0) - speed) < 0.05 * np.abs(speed))
    assert np.all(np.abs(tail - speed) < s.resolution / DT + 1e-12)


def test_rc_sensor_delay_and_continuity():
    rng = np.random.default_rng(0)
    q = np.cumsum(rng.normal(scale=1e-3, size=(400, 2)), axis=0)
    whole = SensorModel(SensorParams(delay=3), GEAR, DT)
    split = SensorModel(SensorParams(delay=3), GEAR, DT)
    qa, va = whole.measure(q)
    q1, v1 = split.measure(q[:150])
    q2, v2 = split.measure(q[150:])
    # Two calls see one continuous signal: same output as one call.
    np.testing.assert_allclose(np.vstack([q1, q2]), qa, atol=1e-15)
    np.testing.assert_allclose(np.vstack([v1, v2]), va, atol=1e-12)
    # Delay of 3 samples on the quantised angle.
    np.testing.assert_allclose(qa[3:], whole.quantise(q[:-3]), atol=1e-15)


def test_rc_sensor_rejects_bad_settings():
    with pytest.raises(ValueError):
        SensorParams(delay=-1)
    with pytest.raises(ValueError):
        SensorModel(SensorParams(velocity_cutoff=300.0), GEAR, DT)
