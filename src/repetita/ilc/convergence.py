"""Convergence of an ILC law on the linearised loop: the factor per frequency
and the predicted limit error (seed 002, eqs. 17-19).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.ilc.filters import trial_factors
from repetita.ilc.loop import LinearisedLoop

__all__ = ["ConvergenceAnalysis", "convergence_analysis", "predicted_limit_error"]


@dataclass(frozen=True)
class ConvergenceAnalysis:
    """Condition (10) of seed 002 for the learner of eq. 19 on a linearised loop.

    Attributes
    ----------
    omega : ndarray, shape (K,)
        Frequencies from near 0 to Nyquist π/T_c, rad/s.
    w : ndarray, shape (K, m), complex
        Diagonal elements of the task-frame ``W(jω)`` (eq. 26), the scalar
        loops the filters are designed for (seed 002, §4).
    alpha : ndarray, shape (K, m), complex
        α̂_j as implemented (discrete, with the shift).
    beta, smoothing : ndarray, shape (K,)
        β̂ and the outer W⁽ⁿ⁾ (real, zero phase); smoothing is 1 without it.
    contraction : ndarray, shape (K, m), complex
        ``β̂ − α̂_j w_jj``, the Nyquist curve of condition (10).
    filtered : ndarray, shape (K, m), complex
        ``W⁽ⁿ⁾ (β̂ − α̂_j w_jj)``: the per-trial factor of the implemented eq. 19.
    spectral : ndarray, shape (K,)
        Spectral radius of ``W⁽ⁿ⁾ (β̂ I − diag(α̂) W(jω))``, the full m×m loop (m = d).
    max_contraction, max_filtered : ndarray, shape (m,)
        Maxima over frequency of ``|contraction|`` and ``|filtered|``.
    success : bool
        True when condition (10) holds for the implemented update, i.e.
        ``max_filtered < 1`` in every direction and the coupled spectral
        radius stays below 1.
    message : str
    names : tuple of str
        Names of the task directions.
    """

    omega: np.ndarray
    w: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    smoothing: np.ndarray
    contraction: np.ndarray
    filtered: np.ndarray
    spectral: np.ndarray
    max_contraction: np.ndarray
    max_filtered: np.ndarray
    success: bool
    message: str
    names: tuple[str, ...] = ("tangential", "normal")

    def plot(self, ax=None):
        """Nyquist plot of ``β̂ − α̂ w`` per task direction with the unit circle.

        Delegates to :func:`repetita.plots.ilc.nyquist_plot`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots.ilc import nyquist_plot

        return nyquist_plot(self, ax=ax)


def _learner_responses(learner, omega, dt, m: int = 2):
    """(alpha (K,m), beta (K,), smoothing (K,)) of a DeLucaLearner at ``omega``."""
    alphas = learner._alphas(m)
    alpha = np.column_stack([a.response(omega, dt) for a in alphas])
    beta = learner.beta.response(omega, dt)
    F = (
        learner.smoothing.response(omega, dt)
        if learner.smoothing is not None
        else np.ones_like(omega)
    )
    return alpha, beta, F


def convergence_analysis(
    loop: LinearisedLoop, learner, dt: float, omega=None, names=("tangential", "normal")
) -> ConvergenceAnalysis:
    """Check condition (10), ``|β̂ − α̂ w| < 1``, for ``learner`` on ``loop``.

    Parameters
    ----------
    loop : LinearisedLoop
        From :func:`linearised_loop` (eq. 26).
    learner : DeLucaLearner
        Gives α̂, β̂ and the outer WCAM filter.
    dt : float
        Sample time T_c, s.
    omega : array_like, optional
        Frequencies, rad/s; default 2000 points from 1e-3 to π/T_c.
    names : tuple of str
        Names of the task directions in the message.

    Returns
    -------
    ConvergenceAnalysis
    """
    if omega is None:
        omega = np.linspace(1e-3, np.pi / dt, 2000)
    omega = np.asarray(omega, float)
    Wt = loop.W_task(omega)
    m = Wt.shape[-1]
    if len(names) != m:
        names = tuple(f"direction {j + 1}" for j in range(m))
    w = np.diagonal(Wt, axis1=-2, axis2=-1)
    alpha, beta, F = _learner_responses(learner, omega, dt, m)
    contraction, filtered, spectral = trial_factors(alpha, beta, F, Wt)
    max_c = np.abs(contraction).max(axis=0)
    max_f = np.abs(filtered).max(axis=0)
    ok = bool(np.all(max_f < 1) and spectral.max() < 1)
    msg = (
        "max |β̂ − α̂w| = "
        + ", ".join(f"{c:.3f} ({n})" for c, n in zip(max_c, names))
        + "; with the outer WCAM "
        + ", ".join(f"{c:.3f}" for c in max_f)
        + f"; coupled {spectral.max():.3f}: "
        + ("condition (10) holds" if ok else "condition (10) fails")
    )
    return ConvergenceAnalysis(
        omega, w, alpha, beta, F, contraction, filtered, spectral, max_c, max_f, ok, msg, names
    )


def predicted_limit_error(loop: LinearisedLoop, learner, t, p_ref) -> np.ndarray:
    """The limit error of eq. 11 for a reference sampled on ``t``, task frame, shape (N, d).

    The trial is treated as one period of a repeated motion, as the seed's
    frequency-domain analysis does. To make that period continuous the
    deviation ``p_d − p_d(0)`` is extended by its mirror image (there and
    back); the result is the first half. Per frequency, with the task-frame
    maps of eq. 26 and the implemented filters (F the outer WCAM):

        v = F (α̂ C e + β̂ v),   e = (I − W) r − P v
        ⇒ e∞ = [I + P diag(α̂) C F / (1 − F β̂)]⁻¹ (I − W) r,

    which is eq. 11 with ``β → Fβ̂``, ``α → Fα̂`` (``P C = W``, ``1/(1+pc) = I − W``).
    Where ``1 − Fβ̂ = 0`` the learning is exact (eq. 12) and ``e∞ = 0``.

    Parameters
    ----------
    loop : LinearisedLoop
        From :func:`linearised_loop` (eq. 26).
    learner : DeLucaLearner
        Gives α̂, β̂ and the outer WCAM filter F.
    t : array_like, shape (N,)
        Uniform sample times of the trial, s.
    p_ref : array_like, shape (N, d)
        Desired end-effector positions at ``t``, world axes, m.

    Returns
    -------
    ndarray, shape (N, d)
        The predicted limit error, task frame, m.
    """
    t = np.asarray(t, float)
    dt = float(t[1] - t[0])
    r = (np.asarray(p_ref, float) - p_ref[0]) @ loop.R.T
    ext = np.concatenate([r, r[-2:0:-1]], axis=0)
    M = ext.shape[0]
    spec = np.fft.rfft(ext, axis=0)
    omega = 2 * np.pi * np.fft.rfftfreq(M, dt)
    om = np.maximum(omega, 1e-9)  # W(0) is the limit s → 0; evaluate just above it
    Wt, P, C = loop.W_task(om), loop.P_task(om), loop.C_task(om)
    m = Wt.shape[-1]
    alpha, beta, F = _learner_responses(learner, om, dt, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = F / (1 - F * beta + 0j)
        K = P @ (alpha[:, :, None] * C) * gain[:, None, None]
    out = np.zeros_like(spec)
    for k in range(len(om)):
        if not np.isfinite(gain[k]):
            continue  # 1 − Fβ̂ = 0: the learning is exact there (eq. 12), e∞ = 0
        out[k] = np.linalg.solve(np.eye(m) + K[k], (np.eye(m) - Wt[k]) @ spec[k])
    e = np.fft.irfft(out, n=M, axis=0)
    return e[: r.shape[0]]
