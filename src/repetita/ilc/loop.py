"""The linearised closed loop of an ILC plant: task frame, Cartesian PD and the
arm's mass matrix at a posture (seed 002, eqs. 12-16).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.models import Arm
from repetita.paths import task_rotation
from repetita.plants.cartesian import CartesianGains, arm_joint_damping, task_dimension

__all__ = ["LinearisedLoop", "frame_matrix", "linearised_loop", "task_names"]


@dataclass(frozen=True)
class LinearisedLoop:
    """The closed loop of eq. 25 linearised at rest at ``q̄`` (seed 002, eq. 26).

    Written for d task coordinates: d = 2 on a planar arm (the seed's), d = 3
    on a spatial chain (the three position rows of the tip Jacobian, R the
    path's frame with rows tangent, normal, binormal).

    Attributes
    ----------
    q : ndarray, shape (n,)
        Linearisation configuration q̄, rad.
    J : ndarray, shape (d, n)
        J̄ = J(q̄).
    B : ndarray, shape (n, n)
        B̄ = B(q̄), the inertia matrix.
    R : ndarray, shape (d, d)
        Task rotation R̄ (identity without rotation).
    KP, KV : ndarray, shape (d, d)
        Diagonal task-frame gains.
    KD : ndarray, shape (n, n)
        Joint damping of the law in the arm's coordinates (eq. 24).
    stiffness : ndarray, shape (n, n), optional
        The arm's own ``∂²V/∂q²`` at q̄ (springs and gravity), N m/rad;
        None: none (the seed's arm, eq. 26 as printed).
    damping : ndarray, shape (n, n), optional
        The arm's own joint damping on q̇ (``Arm.D``), N m s/rad; None: none.
    gain : ndarray, shape (n, n), optional
        The arm's input gain ``G`` of ``ṗ = … + G u`` (``Arm.G``); None: I.
    """

    q: np.ndarray
    J: np.ndarray
    B: np.ndarray
    R: np.ndarray
    KP: np.ndarray
    KV: np.ndarray
    KD: np.ndarray
    stiffness: np.ndarray | None = None
    damping: np.ndarray | None = None
    gain: np.ndarray | None = None

    @property
    def dim(self) -> int:
        """Number of task coordinates d."""
        return self.J.shape[0]

    def _z(self, s):
        KPh = self.R.T @ self.KP @ self.R
        KVh = self.R.T @ self.KV @ self.R
        n = self.B.shape[0]
        G = np.eye(n) if self.gain is None else self.gain
        D = np.zeros((n, n)) if self.damping is None else self.damping
        K = np.zeros((n, n)) if self.stiffness is None else self.stiffness
        Z = (
            np.multiply.outer(s**2, self.B)
            + np.multiply.outer(s, G @ (self.J.T @ KVh @ self.J + self.KD) + D)
            + G @ self.J.T @ KPh @ self.J
            + K
        )
        return Z, KPh, KVh, G

    def W(self, omega) -> np.ndarray:
        """``W(jω)`` from Δp_d to Δp in world axes (eq. 26), shape (K, d, d).

        ``W(s) = J̄ [s² B̄ + s (J̄ᵀ K̂_V J̄ + K_D) + J̄ᵀ K̂_P J̄]⁻¹ J̄ᵀ (s K̂_V + K̂_P)``
        with ``K̂ = R̄ᵀ K R̄``, at ``s = jω``. An arm with its own springs,
        gravity, damping or input gain adds its ``∂²V/∂q²`` to the bracket's
        constant term, its damping to the ``s`` term, and ``G`` in front of
        every term of the law (``G Jᵀ``); all are zero (G = I) on the seed's arm.

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            Dimensionless (m/m).
        """
        s = 1j * np.atleast_1d(np.asarray(omega, float))
        Z, KPh, KVh, G = self._z(s)
        rhs = G @ self.J.T @ (np.multiply.outer(s, KVh) + KPh)
        return self.J @ np.linalg.solve(Z, rhs)

    def W_task(self, omega) -> np.ndarray:
        """``R̄ W R̄ᵀ``: task-frame reference to task-frame position, shape (K, d, d).

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            Dimensionless (m/m).
        """
        return self.R @ self.W(omega) @ self.R.T

    def P_task(self, omega) -> np.ndarray:
        """Task-frame feedforward force ``v`` to task-frame position, shape (K, d, d), m/N.

        ``P(s) = R̄ J̄ Z(s)⁻¹ G J̄ᵀ R̄ᵀ`` with ``Z(s)`` the bracket of eq. 26, so
        that ``P C = W_task``.

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            m/N.
        """
        s = 1j * np.atleast_1d(np.asarray(omega, float))
        Z, _, _, G = self._z(s)
        return self.R @ self.J @ np.linalg.solve(Z, G @ self.J.T @ self.R.T)

    def C_task(self, omega) -> np.ndarray:
        """Feedback ``K_P + jω K_V`` in the task frame, shape (K, d, d), N/m.

        Parameters
        ----------
        omega : float or array_like, shape (K,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (K, d, d)
            N/m.
        """
        s = 1j * np.atleast_1d(np.asarray(omega, float))
        return np.multiply.outer(s, self.KV) + self.KP


def task_names(d: int, rotate: bool = True) -> tuple[str, ...]:
    """Names of the d task directions: tangential, normal(, binormal), or x, y(, z).

    Parameters
    ----------
    d : int
        Task dimension, 2 or 3.
    rotate : bool
        True: the path's frame (Fig. 3); False: world axes.

    Returns
    -------
    tuple of str
    """
    return (("tangential", "normal", "binormal") if rotate else ("x", "y", "z"))[:d]


def frame_matrix(phi, d: int, rotate: bool = True) -> np.ndarray:
    """The task rotation R̄ of one sample from the law's frame input, shape (d, d).

    Parameters
    ----------
    phi : float or array_like, shape (9,) or (3, 3)
        Planar (d = 2): the tangent angle, rad (:func:`task_rotation`).
        Spatial (d = 3): the rows tangent, normal, binormal of the path's
        frame, row-major (a row of ``CartesianPath.sample``'s φ) or as a matrix.
    d : int
        Task dimension, 2 or 3.
    rotate : bool
        False: the identity (the law without rotation).

    Returns
    -------
    ndarray, shape (d, d)

    Raises
    ------
    ValueError
        When ``phi`` does not fit ``d``, or a spatial frame is not a rotation.
    """
    if not rotate:
        return np.eye(d)
    if d == 2:
        phi = np.asarray(phi, float)
        if phi.size != 1:
            raise ValueError("a planar frame is one tangent angle")
        return task_rotation(phi.reshape(1))[0]
    R = np.asarray(phi, float)
    if d != 3 or R.size != 9:
        raise ValueError("a spatial frame is a 3x3 rotation (9 numbers)")
    R = R.reshape(3, 3)
    # A frame that is not orthonormal would make K̂ = Rᵀ K R something else than the law's.
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-8):
        raise ValueError("the spatial frame is not a rotation (R Rᵀ ≠ I)")
    return R


def linearised_loop(arm: Arm, gains: CartesianGains, q, phi=0.0) -> LinearisedLoop:
    """Linearise the law of eq. 25 on ``arm`` at rest at ``q`` (eq. 26), d task coordinates.

    The arm's own springs and gravity (``∂²V/∂q²`` at q̄, from the exact
    ``∂f/∂x`` at rest), damping and input gain enter the loop; the seed's
    3R arm has none, and its loop is eq. 26 as printed. The static load at
    q̄ (springs and gravity not balanced there) only enters through second
    derivatives of the tip and is left out, as in the seed's rest linearisation.

    Parameters
    ----------
    arm : Arm
        The arm; gives J̄ = J(q̄) (d × n: 2 rows planar, 3 spatial) and
        B̄ = B(q̄) (its mass matrix).
    gains : CartesianGains
        K_P, K_V, K_D (eq. 24) and the rotation switch.
    q : array_like, shape (n,)
        Linearisation configuration q̄, the arm's coordinates, rad.
    phi : float or array_like, shape (9,) or (3, 3)
        The path frame at the linearisation point (:func:`frame_matrix`):
        tangent angle, rad, on a planar arm; the 3×3 rotation (rows
        tangent, normal, binormal) on a spatial chain. Ignored without rotation.

    Returns
    -------
    LinearisedLoop
    """
    q = np.asarray(q, float)
    d = task_dimension(arm)
    n = arm.n
    A = arm.jacobian(np.concatenate([q, np.zeros(n)]))
    # At p = 0: ∂ṗ/∂q = −∂²V/∂q² (the kinetic and damping terms vanish with p).
    K = -A[n:, :n]
    G = np.asarray(arm.G, float)
    if G.shape != (n, n):
        raise ValueError("the linearised loop needs an input on every joint")
    return LinearisedLoop(
        q=q,
        J=arm.task_jacobian(q),
        B=arm.mass_matrix(q),
        R=frame_matrix(phi, d, gains.rotate),
        KP=np.diag(gains.kp),
        KV=np.diag(gains.kv),
        KD=arm_joint_damping(arm, gains.damping),  # the plant's K_D (eq. 24 for deluca3r)
        stiffness=0.5 * (K + K.T),
        damping=np.asarray(arm.D, float),
        gain=G,
    )
