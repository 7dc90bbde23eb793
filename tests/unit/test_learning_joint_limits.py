"""A learning transient that crosses a joint limit of the model stops the run (exit 4)."""

import dataclasses

import numpy as np
import pytest

from repetita.cycles import rest_to_rest
from repetita.errors import DivergenceError
from repetita.models.arm import Arm
from repetita.models.chain import chain_from_planar
from repetita.models.presets import scara_params
from repetita.plants.joint_limits import JointLimitCrossed, JointLimits, first_crossing
from repetita.rc.run import run_repetitive

#: Upper limit of joint 2 (its angle θ2 = q2 − q1 relative to link 1, rad): above the
#: cycle's 1.0 rad, below the 1.223 rad that the model law's fifth cycle reaches on the
#: default plant (measured; cycles 1–4 peak at 0.90, 0.99, 1.148 and 1.007 rad).
UPPER = 1.18


@pytest.fixture(scope="module")
def limited_cycle():
    params = chain_from_planar(scara_params())
    joints = list(params.joints)
    joints[1] = dataclasses.replace(joints[1], upper=UPPER)
    arm = Arm(dataclasses.replace(params, joints=tuple(joints)))
    return rest_to_rest(arm, [[0.3, 1.2], [1.0, 2.0]], dwell=0.2, move=0.6, dt=0.002)


def test_first_crossing_names_joint_sample_and_value():
    lim = JointLimits(("a", "b"), np.eye(2), np.array([-1.0, -1.0]), np.array([1.0, 1.0]),
                      np.array([np.inf, 3.0]))  # fmt: skip
    t = np.arange(5) * 0.01
    q = np.zeros((5, 2))
    q[3, 0] = 1.2  # position crossing at sample 3
    qd = np.zeros((5, 2))
    qd[2, 1] = -3.5  # speed crossing earlier, at sample 2
    hit = first_crossing(lim, t, q, qd)
    assert (hit.joint, hit.sample, hit.kind, hit.value, hit.limit) == ("b", 2, "speed", -3.5, -3.0)
    assert first_crossing(lim, t, q, None).sample == 3
    assert first_crossing(None, t, q, qd) is None
    assert issubclass(JointLimitCrossed, DivergenceError)  # the CLI's exit 4


def test_a_learning_transient_across_a_joint_limit_stops_the_run(limited_cycle):
    theta2 = limited_cycle.q[:, 1] - limited_cycle.q[:, 0]
    assert theta2.max() < UPPER  # the cycle itself is within the limit
    try:
        res = run_repetitive(limited_cycle, law="model", cycles=8, open_loop_cycles=1)
    except JointLimitCrossed as exc:  # the kept input crossed too, run on
        pytest.fail(f"the kept input should stay within the limit: {exc}")
    h = res.history
    # Cycle 5 crosses: it is not kept, nothing past the crossing is written as valid.
    assert not res.success and h.stopped_at == 5 and len(h.trials) == 4
    assert h.crossing.joint == "joint2" and h.crossing.value > UPPER
    assert "joint 'joint2'" in res.message and "cycle 5" in res.message
    assert res.to_dict()["joint_limit_crossing"]["joint"] == "joint2"


def test_soft_limits_note_the_crossing_and_go_on(limited_cycle):
    res = run_repetitive(
        limited_cycle, law="model", cycles=6, open_loop_cycles=1, joint_limits="soft"
    )
    assert len(res.history.trials) == 6 and res.history.crossing.joint == "joint2"
    assert "joint limits soft" in res.message
