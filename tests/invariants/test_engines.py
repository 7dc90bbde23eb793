"""The spatial chain model against two independent rigid-body engines.

At random states, repetita's ``Arm`` built from a URDF or MJCF file is compared
with Pinocchio (CRBA, RNEA, ABA, ``computeABADerivatives``, frame kinematics)
and with MuJoCo (``mj_fullM``, ``mj_forward``, ``mj_inverse``, ``mj_jac``), for
the UR5, the Panda and the SO-101 of example-robot-data, a 4-joint MJCF arm with
a skew hinge, a slide and rotated full inertias, and both presets written as
URDF and MJCF (``repetita/data/robots``), whose absolute angles enter through
the coordinate map ``θ = S q``.

Tolerance: 1e-10 relative to the largest entry of the compared quantity. The
three codes evaluate the same equations in different orders (repetita: CRBA
and a symbolic LDLᵀ inside CasADi; Pinocchio: recursive algorithms; MuJoCo:
its own CRB and sparse factorisation, inertias diagonalised to principal
axes), so they agree to round-off, about 1e-15 times the condition number of
M (below 1e5 for these arms). 1e-10 leaves that margin and still catches any
wrong term, frame or sign, which shows up at order one. The one numerical
derivative, of Pinocchio's ``Ṁ q̇`` in ``q`` for the change of state to
``(q, p)``, is a Richardson-extrapolated central difference with error
O(h⁴) ≈ 1e-12 at h = 1e-3.

The tests skip only when example-robot-data is missing (it is in the test
extra, so CI runs them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
mujoco = pytest.importorskip("mujoco")

from mujoco_models import mujoco_model  # noqa: E402  (this folder, put on sys.path by pytest)

from repetita.models import Arm, load_params  # noqa: E402
from repetita.models.presets import deluca3r_params, scara_params  # noqa: E402
from repetita.models.robot_data import bundled_robot, example_robot_dir  # noqa: E402
from repetita.models.robot_files import chain_from_file  # noqa: E402

TOL = 1e-10
DATA = Path(__file__).resolve().parent.parent / "data"

needs_erd = pytest.mark.skipif(
    example_robot_dir() is None, reason="example-robot-data is not installed"
)


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# -- the cases --------------------------------------------------------------------------
def _erd(rel_path):
    return example_robot_dir() / rel_path


def _case(key):
    """(params, path, fmt, locked joint names) for one compared arm."""
    if key == "ur5":
        path = _erd("ur_description/urdf/ur5_robot.urdf")
        return chain_from_file(path), path, "urdf", []
    if key == "panda":
        # Springs, dampers and a tip offset from an overlay; the fingers locked.
        path = _erd("panda_description/urdf/panda.urdf")
        rng = np.random.default_rng(7)
        joints = {f"panda_finger_joint{i}": {"lock": 0.01} for i in (1, 2)}
        for i in range(1, 8):
            joints[f"panda_joint{i}"] = {
                "stiffness": float(rng.uniform(5, 50)),
                "rest": float(rng.uniform(-0.5, 0.5)),
                "damping": float(rng.uniform(0.1, 2.0)),
            }
        params = chain_from_file(
            path, tip="panda_hand_tcp", tip_offset=(0.0, 0.01, 0.05), joints=joints
        )
        return params, path, "urdf", ["panda_finger_joint1", "panda_finger_joint2"]
    if key == "so101":
        path = _erd("so_arm_description/urdf/so101.urdf")
        return chain_from_file(path), path, "urdf", []
    if key == "spatial4":
        path = DATA / "spatial4.xml"
        joints = {"slide": {"stiffness": 40.0, "rest": 0.05, "damping": 3.0}}
        return chain_from_file(path, tip="tool", joints=joints), path, "mjcf", []
    arm, fmt = key.split("-")
    suffix = "urdf" if fmt == "urdf" else "xml"
    path = bundled_robot(f"{arm}.{suffix}")
    preset = scara_params() if arm == "scara" else deluca3r_params()
    joints = {}
    for i, lk in enumerate(preset.links, start=1):
        tab = {"stiffness": lk.stiffness, "rest": lk.rest_angle, "damping": lk.damping}
        if lk.motor is not None:
            m = lk.motor
            tab["motor"] = {"kt": m.kt, "gear": m.gear, "resistance": m.resistance}
            if m.damping is not None:
                tab["motor"]["damping"] = m.damping
        joints[f"joint{i}"] = tab
    params = chain_from_file(
        path, tip="tip", gravity=(0, 0, 0), joints=joints, coordinates="absolute", name=arm
    )
    return params, path, fmt, []


ERD_CASES = ["ur5", "panda", "so101"]
LOCAL_CASES = ["spatial4", "scara-urdf", "scara-mjcf", "deluca3r-urdf", "deluca3r-mjcf"]
CASES = [pytest.param(c, marks=needs_erd) for c in ERD_CASES] + LOCAL_CASES

_built: dict = {}


def _setup(key):
    if key not in _built:
        params, path, fmt, locked = _case(key)
        _built[key] = (params, Arm(params), path, fmt, locked)
    return _built[key]


def _states(arm, k=6, seed=3):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.5, 1.5, (k, arm.n))
    qd = rng.normal(0.0, 1.0, (k, arm.n))
    qdd = rng.normal(0.0, 2.0, (k, arm.n))
    u = rng.normal(0.0, 1.0, (k, arm.m))
    return q, qd, qdd, u


# -- the reference: Pinocchio in the model coordinates ------------------------------------
class PinReference:
    """Pinocchio's dynamics of the same file, mapped to ``q`` by ``θ = S q``.

    Springs, dampers and inputs are plain linear terms of the model; they are
    added here as the generalised force ``τ_q = G u − K (q − r) − D q̇``.
    """

    def __init__(self, params, path, fmt, locked):
        model = (
            pin.buildModelFromUrdf(str(path))
            if fmt == "urdf"
            else pin.buildModelFromMJCF(str(path))
        )
        if locked:
            ids = [model.getJointId(n) for n in locked]
            q0 = pin.neutral(model)
            for i in ids:
                q0[model.joints[i].idx_q] = 0.01
            model = pin.buildReducedModel(model, ids, q0)
        model.gravity.linear = np.array(params.gravity)
        self.model, self.data = model, model.createData()
        self.S = params.coordinate_map
        self.Si = np.linalg.inv(self.S)
        self.K = np.diag([j.stiffness for j in params.joints])
        self.r = np.array([j.rest for j in params.joints])
        self.D = params.damping_matrix
        self.G = params.input_matrix
        self.tip = model.getFrameId(params.tip)
        self.params = params

    def config(self, q):
        """Pinocchio configuration of model coordinates ``q`` (cos/sin for continuous)."""
        th = self.S @ q
        out = pin.neutral(self.model)
        for i in range(1, self.model.njoints):
            jm = self.model.joints[i]
            if jm.nq == 1:
                out[jm.idx_q] = th[jm.idx_v]
            else:
                out[jm.idx_q : jm.idx_q + 2] = np.cos(th[jm.idx_v]), np.sin(th[jm.idx_v])
        return out

    def mass(self, q):
        M = pin.crba(self.model, self.data, self.config(q))
        M = np.triu(M) + np.triu(M, 1).T
        return self.S.T @ M @ self.S

    def tau_theta(self, q, qd, u):
        tau_q = self.G @ u - self.K @ (q - self.r) - self.D @ qd
        return self.Si.T @ tau_q

    def acceleration(self, q, qd, u):
        th_dd = pin.aba(
            self.model, self.data, self.config(q), self.S @ qd, self.tau_theta(q, qd, u)
        )
        return self.Si @ th_dd

    def inverse(self, q, qd, qdd):
        tau = pin.rnea(self.model, self.data, self.config(q), self.S @ qd, self.S @ qdd)
        gu = self.S.T @ tau + self.K @ (q - self.r) + self.D @ qd
        return np.linalg.lstsq(self.G, gu, rcond=None)[0]

    def dM(self, q, w):
        """``K(w) = ∂(M w)/∂q`` from the RNEA derivatives at zero velocity."""
        c = self.config(q)
        dtau, _, _ = pin.computeRNEADerivatives(
            self.model, self.data, c, np.zeros(self.model.nv), self.S @ w
        )
        dg = pin.computeGeneralizedGravityDerivatives(self.model, self.data, c)
        return self.S.T @ (dtau - dg) @ self.S

    def mdot_v(self, q, qd):
        """``Ṁ q̇ = (C + Cᵀ) q̇`` with Pinocchio's Coriolis matrix."""
        C = pin.computeCoriolisMatrix(self.model, self.data, self.config(q), self.S @ qd)
        return self.S.T @ (C + C.T) @ (self.S @ qd)

    def jacobian(self, q, qd, u):
        """``∂f/∂x`` in ``x = (q, p)`` from ``computeABADerivatives`` by the chain rule.

        With ``y = (q, q̇)``: ``ṗ = M q̈ + Ṁ q̇``, so ``∂ṗ/∂q = K(q̈) + M ∂q̈/∂q +
        ∂(Ṁq̇)/∂q`` and ``∂ṗ/∂q̇ = M ∂q̈/∂q̇ + Ṁ + K(q̇)``; then
        ``∂y/∂x = [[I, 0], [−M⁻¹K(q̇), M⁻¹]]``.
        """
        n = len(q)
        c = self.config(q)
        tau = self.tau_theta(q, qd, u)
        pin.computeABADerivatives(self.model, self.data, c, self.S @ qd, tau)
        Minv_th = np.triu(self.data.Minv) + np.triu(self.data.Minv, 1).T
        dq = self.Si @ (self.data.ddq_dq @ self.S + Minv_th @ (-self.Si.T @ self.K))
        dv = self.Si @ (self.data.ddq_dv @ self.S + Minv_th @ (-self.Si.T @ self.D))
        a = self.acceleration(q, qd, u)
        M = self.mass(q)
        Mdot = np.column_stack([self._mdot_col(q, qd, j) for j in range(n)])
        h = 1e-3

        def cd(step):
            return np.column_stack(
                [
                    (self.mdot_v(q + step * e, qd) - self.mdot_v(q - step * e, qd)) / (2 * step)
                    for e in np.eye(n)
                ]
            )

        d_mdotv = (4 * cd(h / 2) - cd(h)) / 3
        pq = self.dM(q, a) + M @ dq + d_mdotv
        pv = M @ dv + Mdot + self.dM(q, qd)
        dy = np.block([[np.zeros((n, n)), np.eye(n)], [pq, pv]])
        Mi = np.linalg.inv(M)
        dydx = np.block([[np.eye(n), np.zeros((n, n))], [-Mi @ self.dM(q, qd), Mi]])
        return dy @ dydx

    def _mdot_col(self, q, qd, j):
        C = pin.computeCoriolisMatrix(self.model, self.data, self.config(q), self.S @ qd)
        return (self.S.T @ (C + C.T) @ self.S)[:, j]

    def tip_pose(self, q):
        c = self.config(q)
        pin.framesForwardKinematics(self.model, self.data, c)
        return self.data.oMf[self.tip]

    def tip_jacobian(self, q):
        """Linear Jacobian of the tip point (with its offset) in world axes, in ``q``."""
        c = self.config(q)
        J = pin.computeFrameJacobian(
            self.model, self.data, c, self.tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return J[:3] @ self.S


def _offset(ref):
    """The overlay's tip offset: repetita's tip minus Pinocchio's frame origin, in the frame."""
    frame = ref.model.frames[ref.tip]
    return np.array(ref.params.tip_rotation).T @ (
        np.array(ref.params.tip_translation) - frame.placement.translation
    )


_refs: dict = {}


def _pin(key):
    if key not in _refs:
        params, _arm, path, fmt, locked = _setup(key)
        _refs[key] = PinReference(params, path, fmt, locked)
    return _refs[key]


@pytest.mark.parametrize("key", CASES)
def test_against_pinocchio(key):
    params, arm, *_ = _setup(key)
    ref = _pin(key)
    q, qd, qdd, u = _states(arm)
    x = arm.state(q, qd)
    M = arm.mass_matrix(q)
    acc = arm.acceleration(x, u)
    inv = arm.inverse_dynamics(q, qd, qdd)
    A = arm.jacobian(x)
    tip = arm.end_effector(q)
    J = arm.task_jacobian(q)
    R = arm.tip_rotation(q)
    for k in range(len(q)):
        assert _rel(M[k], ref.mass(q[k])) < TOL, "M(q)"
        assert _rel(acc[k], ref.acceleration(q[k], qd[k], u[k])) < TOL, "forward dynamics"
        if arm.m == arm.n:
            assert _rel(inv[k], ref.inverse(q[k], qd[k], qdd[k])) < TOL, "inverse dynamics"
        assert _rel(A[k], ref.jacobian(q[k], qd[k], u[k])) < TOL, "∂f/∂x"
        pose = ref.tip_pose(q[k])
        offset = _offset(ref)
        assert _rel(tip[k], pose.translation + pose.rotation @ offset) < TOL, "tip position"
        assert (
            _rel(
                R[k],
                pose.rotation
                @ ref.model.frames[ref.tip].placement.rotation.T
                @ np.array(params.tip_rotation),
            )
            < TOL
        ), "tip rotation"
        Jp = ref.tip_jacobian(q[k])
        # The offset point moves with the frame: v = v_o + ω × (R offset).
        Jw = (
            pin.computeFrameJacobian(
                ref.model,
                ref.data,
                ref.config(q[k]),
                ref.tip,
                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
            )[3:]
            @ ref.S
        )
        lever = pose.rotation @ offset
        Jp = Jp - np.cross(lever, Jw.T).T
        assert _rel(J[k], Jp) < TOL, "tip Jacobian"


# -- MuJoCo ------------------------------------------------------------------------------
def _mujoco_model(key):
    params, _arm, path, fmt, locked = _setup(key)
    return mujoco_model(path, fmt, params, locked)


@pytest.mark.parametrize("key", CASES)
def test_against_mujoco(key):
    params, arm, _path, _fmt, locked = _setup(key)
    if locked:
        # MuJoCo fixes the fingers at 0, so compare an arm locked there too.
        joints = {n: {"lock": 0.0} for n in locked}
        params = chain_from_file(_path, tip=params.tip, joints=joints)
        arm = Arm(params)
    model = _mujoco_model(key)
    data = mujoco.MjData(model)
    assert model.nv == arm.n
    S, Si = params.coordinate_map, np.linalg.inv(params.coordinate_map)
    K = np.diag([j.stiffness for j in params.joints])
    r = np.array([j.rest for j in params.joints])
    D, G = params.damping_matrix, params.input_matrix
    q, qd, qdd, u = _states(arm, seed=5)
    x = arm.state(q, qd)
    M, acc = arm.mass_matrix(q), arm.acceleration(x, u)
    inv, J, pts = arm.inverse_dynamics(q, qd, qdd), arm.task_jacobian(q), arm.link_points(q)
    tip = arm.end_effector(q)
    last_body = model.jnt_bodyid[model.nv - 1]
    for k in range(len(q)):
        data.qpos[:] = S @ q[k]
        data.qvel[:] = S @ qd[k]
        data.qfrc_applied[:] = Si.T @ (G @ u[k] - K @ (q[k] - r) - D @ qd[k])
        mujoco.mj_forward(model, data)
        Mm = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, Mm)
        assert _rel(M[k], S.T @ Mm @ S) < TOL, "M(q)"
        assert _rel(acc[k], Si @ data.qacc) < TOL, "forward dynamics"
        # MuJoCo's anchor of a slide joint is where it starts, before the slide.
        slide = (model.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE)[:, None]
        anchors = data.xanchor + slide * data.xaxis * (S @ q[k])[:, None]
        assert _rel(pts[k][1:-1], anchors) < TOL, "joint positions"
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jacp, jacr, tip[k], last_body)
        assert _rel(J[k], jacp @ S) < TOL, "tip Jacobian"
        if model.nsite:
            assert _rel(tip[k], data.site_xpos[model.nsite - 1]) < TOL, "tip site"
        if arm.m == arm.n:
            data.qacc[:] = S @ qdd[k]
            data.qfrc_applied[:] = 0.0
            mujoco.mj_inverse(model, data)
            gu = S.T @ data.qfrc_inverse + K @ (q[k] - r) + D @ qd[k]
            assert _rel(inv[k], np.linalg.lstsq(G, gu, rcond=None)[0]) < TOL, "inverse dynamics"


@pytest.mark.parametrize("name", ["scara", "deluca3r"])
def test_presets_from_files_match_the_presets(name):
    """The bundled overlays (URDF) give the presets' dynamics to round-off."""
    preset = Arm(scara_params() if name == "scara" else deluca3r_params())
    chain = Arm(load_params(bundled_robot(f"{name}.toml")))
    q, qd, _, _ = _states(preset, k=10, seed=11)
    x = preset.state(q, qd)
    # Same equations, different order of operations: round-off only.
    assert _rel(chain.mass_matrix(q), preset.mass_matrix(q)) < TOL
    assert _rel(chain.f(x), preset.f(x)) < TOL
    assert _rel(chain.jacobian(x), preset.jacobian(x)) < TOL
    assert _rel(chain.end_effector(q)[:, :2], preset.end_effector(q)) < TOL
    assert np.array_equal(chain.B, preset.B)
