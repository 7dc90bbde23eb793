"""The spectral radius of a system in the uncertainty box and its gradient in δ.

For a constant ``δ`` the monodromy of ``A(t) + Σ_j δ_j Δ_j(t)`` is the product
of the Magnus steps of :func:`repetita.floquet.step_matrices`,
``Φ(T; δ) = F_{K−1} ⋯ F_0``, ``F_k = exp(Ω_k(δ))``, on the same grid, so
:meth:`BoxMonodromy.rho` equals the ``spectral_radius`` of
:func:`repetita.floquet.floquet` on ``usys.perturbed(δ)`` (to round-off).

Away from repeated multipliers of largest modulus, the largest multiplier λ is
a differentiable function of δ. With the right and left eigenvectors
``Φ(T) v = λ v`` and ``wᴴ Φ(T) = λ wᴴ``,

    ∂λ/∂δ_j = wᴴ (∂Φ(T)/∂δ_j) v / (wᴴ v),
    ∂Φ(T)/∂δ_j = Σ_k Φ(T, t_{k+1}) (∂F_k/∂δ_j) Φ(t_k),

and ``∂ρ/∂δ_j = Re(λ̄ ∂λ/∂δ_j) / |λ|``. The derivative of one step,
``∂ exp(Ω)/∂δ_j = ∫₀¹ e^{(1−s)Ω} E e^{sΩ} ds`` with ``E = ∂Ω/∂δ_j``, is only
needed between the two vectors ``b_{k+1}ᴴ = wᴴ Φ(T, t_{k+1})`` and
``a_k = Φ(t_k) v``, so it is a scalar integral in s, taken by 3-point
Gauss–Legendre (exact to ``O(‖Ω‖⁶)``, round-off for the steps of a grid): one
forward and one backward sweep of vectors, whatever the number of parameters.
"""

from __future__ import annotations

import numpy as np

from repetita.floquet import expm_batch, magnus4_exponent, time_grid
from repetita.robust.system import UncertainSystem

__all__ = ["BoxMonodromy"]

# Gauss–Legendre nodes and weights on [0, 1], 3 points; √3 of the Magnus nodes.
_SQ3 = np.sqrt(3.0)
_GL_S = np.array([0.5 - np.sqrt(0.15), 0.5, 0.5 + np.sqrt(0.15)])
_GL_W = np.array([5.0, 8.0, 5.0]) / 18.0


class BoxMonodromy:
    """Monodromies of ``usys`` for constant δ, with ``∇_δ ρ``.

    ``A`` and the ``Δ_j`` are evaluated once at the Gauss points of the grid
    (the midpoint of a rest step, where both are constant); each δ then costs
    one batch of matrix exponentials.

    Parameters
    ----------
    usys : UncertainSystem
    max_step : float, optional
        Largest step on moving intervals, s (that of :func:`repetita.floquet.time_grid`).
    """

    def __init__(self, usys: UncertainSystem, max_step: float | None = None):
        system = usys.system
        t, constant = time_grid(system, max_step)
        h = np.diff(t)
        t0 = t[:-1]
        ga = t0 + h * (0.5 - _SQ3 / 6)
        gb = t0 + h * (0.5 + _SQ3 / 6)
        mid = 0.5 * (t0 + t[1:])
        # A rest step is one exact exp(h A): both nodes at its midpoint make the
        # Magnus commutator vanish, as in step_matrices.
        ga = np.where(constant, mid, ga)
        gb = np.where(constant, mid, gb)
        nodes = np.concatenate([ga, gb])
        K = len(h)
        A = system.A(nodes)
        D = np.asarray(usys.delta_fn(nodes), float)  # (m, 2K, n, n)
        self.A1, self.A2 = A[:K], A[K:]
        self.D1, self.D2 = D[:, :K], D[:, K:]
        self.h = h[:, None, None]
        self.t = t
        self.m, self.n = usys.m, usys.n
        self.evaluations = 0

    def _steps(self, delta):
        delta = np.asarray(delta, float)
        A1 = self.A1 + np.tensordot(delta, self.D1, axes=1)
        A2 = self.A2 + np.tensordot(delta, self.D2, axes=1)
        omega = magnus4_exponent(A1, A2, self.h)
        return A1, A2, omega, expm_batch(omega)

    @staticmethod
    def _product(F):
        P = np.eye(F.shape[-1])
        for Fk in F:
            P = Fk @ P
        return P

    def rho(self, delta) -> float:
        """Spectral radius of the monodromy at one δ.

        Parameters
        ----------
        delta : array_like, shape (m,)
            Parameter errors, physical units.

        Returns
        -------
        float
            ``inf`` if the monodromy overflowed.
        """
        self.evaluations += 1
        mono = self._product(self._steps(delta)[3])
        if not np.all(np.isfinite(mono)):
            return np.inf
        return float(np.max(np.abs(np.linalg.eigvals(mono))))

    def rho_grad(self, delta) -> tuple[float, np.ndarray]:
        """``ρ(δ)`` and ``∂ρ/∂δ``; see the module docstring.

        Parameters
        ----------
        delta : array_like, shape (m,)
            Parameter errors, physical units.

        Returns
        -------
        rho : float
        grad : ndarray, shape (m,)
            Per unit of each δ_j; zeros with ``rho = inf`` if the monodromy overflowed.
        """
        from scipy.linalg import eig

        self.evaluations += 1
        A1, A2, omega, F = self._steps(delta)
        K, n = F.shape[0], self.n
        Phi = np.empty((K + 1, n, n))
        Phi[0] = np.eye(n)
        for k in range(K):
            Phi[k + 1] = F[k] @ Phi[k]
        mono = Phi[-1]
        if not np.all(np.isfinite(mono)):
            return np.inf, np.zeros(self.m)
        lam, wl, vr = eig(mono, left=True, right=True)
        i = int(np.argmax(np.abs(lam)))
        lam_i, v, w = lam[i], vr[:, i], wl[:, i]
        # a_k = Φ(t_k) v; b_k^H = w^H Φ(T, t_k), swept backwards.
        a = Phi @ v
        b = np.empty((K + 1, n), complex)
        b[K] = w.conj()
        for k in range(K - 1, -1, -1):
            b[k] = b[k + 1] @ F[k]
        # ∂Ω_k/∂δ_j, shape (m, K, n, n).
        h = self.h[None]
        D1, D2 = self.D1, self.D2
        E = 0.5 * h * (D1 + D2) + (_SQ3 / 12) * h**2 * (
            D2 @ A1[None] - A1[None] @ D2 + A2[None] @ D1 - D1 @ A2[None]
        )
        # e^{sΩ} a_k and b_{k+1}^H e^{(1−s)Ω} at the Gauss nodes s.
        dlam = np.zeros(self.m, complex)
        for s, wgt in zip(_GL_S, _GL_W):
            Es = expm_batch(s * omega)
            Er = expm_batch((1.0 - s) * omega)
            right = np.einsum("kab,kb->ka", Es, a[:-1])
            left = np.einsum("ka,kab->kb", b[1:], Er)
            dlam += wgt * np.einsum("ka,jkab,kb->j", left, E, right)
        dlam /= w.conj() @ v
        r = float(np.abs(lam_i))
        grad = np.real(np.conj(lam_i) * dlam) / r
        return r, grad
