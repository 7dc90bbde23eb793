"""Feedback gains of Cartesian ILC taken from the arm (issue 19): the rule, its options
in the plant file and on the command line; the seed's arm keeps eq. 29."""

import subprocess
import sys

import numpy as np
import pytest

from repetita.errors import InputError
from repetita.ilc.loop import linearised_loop
from repetita.models import deluca3r
from repetita.paths import straight_path
from repetita.plants.cartesian import CartesianGains, arm_gains, default_gains, select_gains
from repetita.plants.ilc_params import ilc_plant_params_from_mapping


def _poles(loop) -> np.ndarray:
    """Eigenvalues of the linearised closed loop of eq. 26 (state q, q̇), 1/s."""
    n = loop.B.shape[0]
    KP, KV = loop.R.T @ loop.KP @ loop.R, loop.R.T @ loop.KV @ loop.R
    C1 = loop.gain @ (loop.J.T @ KV @ loop.J + loop.KD) + loop.damping
    K0 = loop.gain @ loop.J.T @ KP @ loop.J + loop.stiffness
    A = np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [-np.linalg.solve(loop.B, K0), -np.linalg.solve(loop.B, C1)],
        ]
    )
    return np.linalg.eigvals(A)


def test_loop_poles_scale_with_the_bandwidth_on_an_arm_without_springs():
    # Independent of the rule's formulas: on the 3R arm (no springs, no gravity in
    # the plane) K_P ∝ ω², K_V and K_D ∝ ω, so the characteristic polynomial of
    # s² B + s C + K in s/ω does not depend on ω: every pole scales with ω. The
    # poles come from an eigensolver on the linearised loop, so they agree to
    # its round-off (1e-9 of ω).
    arm, q0 = deluca3r(), straight_path().q0
    ref = None
    for w in (5.0, 10.0, 20.0):
        p = np.sort_complex(_poles(linearised_loop(arm, arm_gains(arm, q0, bandwidth=w), q0)) / w)
        assert p.real.max() < 1e-9  # stable (one pole at 0: the null space has no spring)
        ref = p if ref is None else ref
        assert np.abs(p - ref).max() < 1e-9


def test_task_gains_put_the_heaviest_direction_at_the_bandwidth():
    # K_P = ω² λ_max(Λ), Λ = (J M⁻¹ Jᵀ)⁻¹: a point mass in that direction alone
    # would oscillate at ω, and K_V = 2ζωλ is critical damping of it.
    arm, q0 = deluca3r(), straight_path().q0
    g = arm_gains(arm, q0, bandwidth=8.0, damping_ratio=0.7)
    J, M = arm.task_jacobian(q0), arm.mass_matrix(q0)
    lam = np.linalg.eigvalsh(np.linalg.inv(J @ np.linalg.solve(M, J.T))).max()
    assert g.kp == pytest.approx((64 * lam,) * 2, rel=1e-12)
    assert g.kv == pytest.approx((2 * 0.7 * 8 * lam,) * 2, rel=1e-12)


def test_the_seed_arm_keeps_eq29_unless_asked():
    arm = deluca3r()
    assert select_gains(arm, straight_path().q0) == default_gains(arm) == CartesianGains()
    with pytest.raises(ValueError, match='gains = "arm" only'):
        select_gains(arm, straight_path().q0, bandwidth=5.0)
    with pytest.raises(ValueError, match="bandwidth must be positive"):
        arm_gains(arm, straight_path().q0, bandwidth=0.0)


def test_plant_file_keys():
    p = ilc_plant_params_from_mapping({"gains": "arm", "bandwidth": 5.0}, "p.toml")
    assert (p.gains, p.bandwidth, p.damping_ratio) == ("arm", 5.0, None)
    for bad, needle in (
        ({"gains": "fast"}, "gains must be"),
        ({"bandwidth": 5.0}, 'applies to gains = "arm"'),
        ({"gains": "arm", "damping_ratio": -1.0}, "damping_ratio must be positive, got -1"),
        ({"gains": "arm", "bandwidth": True}, "expected a number, got True"),
    ):
        with pytest.raises(InputError, match=needle):
            ilc_plant_params_from_mapping(bad, "p.toml")


def test_cli_takes_the_gains_from_the_arm_or_refuses_a_stray_option():
    run = [sys.executable, "-m", "repetita", "learn", "ilc", "--example", "straight"]
    r = subprocess.run([*run, "--bandwidth", "5"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--gains arm" in r.stderr
    r = subprocess.run(
        [*run, "--gains", "arm", "--trials", "2", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode in (0, 4), r.stderr  # 4: two trials do not reach the target
    assert "Traceback" not in r.stderr


class _TwoJoints:
    """A 2-joint arm in numbers only: M = diag(1, 1e-4) kg m², J = I, no springs,
    the arm's own damping 0.1 N m s/rad on the light joint."""

    n, task_dim = 2, 2
    D = np.diag([0.0, 0.1])

    class params:
        coordinate_map = np.eye(2)

    def mass_matrix(self, q):
        return np.diag([1.0, 1e-4])

    def task_jacobian(self, q):
        return np.eye(2)

    def jacobian(self, x):
        return np.zeros((4, 4))


def test_joint_damping_adds_what_the_arm_lacks():
    # Target decay 2ζω = 20 1/s on each joint's inertia: 20 and 2e-3 N m s/rad. The
    # light joint's own 0.1 N m s/rad is already 1000 1/s, so the law adds only the
    # token 1e-3 of its target; the heavy joint gets its full 20.
    g = arm_gains(_TwoJoints(), np.zeros(2))
    assert g.damping == pytest.approx((20.0, 2e-6), rel=1e-12)
    # Task: Λ = M here, λ_max = 1 kg: K_P = ω² = 100 N/m, K_V = 2ζω = 20 N s/m.
    assert g.kp == pytest.approx((100.0, 100.0)) and g.kv == pytest.approx((20.0, 20.0))


def test_a_diverged_linearisation_is_one_line_not_a_traceback():
    from repetita.errors import DivergenceError
    from repetita.ilc.lifted import lifted_trial_map

    class _Blown:
        def trial_sensitivities(self, feedforward=None):
            A = np.full((2, 2, 2), np.nan)
            return A, np.zeros((2, 2, 1)), np.zeros((2, 2, 1)), np.zeros((3, 1, 2))

    with pytest.raises(DivergenceError, match="diverged"):
        lifted_trial_map(_Blown())
