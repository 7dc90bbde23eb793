"""Plots of Cartesian iterative learning control (seed 002, Figs. 5–18).

Every function takes ``ax=None`` and returns the figure; none calls show().
"""

from __future__ import annotations

import numpy as np

from repetita.plots._common import draw_arm, figure_axes, outside_legend

__all__ = [
    "arm_motion_plot",
    "filter_design_plot",
    "force_plot",
    "ilc_paths_plot",
    "ilc_rms_plot",
    "joint_torque_plot",
    "nyquist_plot",
]

_COMPONENTS = ("tangential", "normal")


def _pick(history, trials):
    n = len(history.trials)
    if trials is None:
        trials = [k for k in (0, 2, 4, 9) if k < n] or [0]
        if n - 1 not in trials:
            trials.append(n - 1)
    return [history.trials[k] for k in trials if k < n]


def ilc_rms_plot(history, ax=None):
    """RMS tangential and normal error per trial, log scale (Fig. 6).

    Also draws the RMS of the error norm (``history.rms_error``).

    Parameters
    ----------
    history : LearningHistory
        Trials of :class:`~repetita.plants.model_ilc.RedundantArmPlant`;
        each needs ``extras["path_error"]`` (N, 2), m.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 4.2))
    e = np.array([np.sqrt(np.mean(tr.extras["path_error"] ** 2, axis=0)) for tr in history.trials])
    k = np.arange(1, len(e) + 1)
    ax.semilogy(k, history.rms_error, "ko-", label="total")
    for j, name in enumerate(_COMPONENTS):
        ax.semilogy(k, e[:, j], "s--" if j else "^--", label=name)
    ax.set_xlabel("trial")
    ax.set_ylabel("RMS error (m)")
    ax.grid(True, which="both", alpha=0.3)
    outside_legend(ax)
    return fig


def ilc_paths_plot(history, trials=None, ax=None):
    """Desired and executed end-effector paths of selected trials (Figs. 5, 14).

    Parameters
    ----------
    history : LearningHistory
        Trials whose ``y`` and ``y_ref`` are end-effector positions (N, 2), m.
    trials : sequence of int, optional
        0-based trial indices to draw (indices past the last trial are
        skipped); default trials 1, 3, 5 and 10 where they exist, and the last.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 4.2))
    sel = _pick(history, trials)
    ref = sel[0].y_ref
    ax.plot(ref[:, 0], ref[:, 1], "k-", lw=2.5, alpha=0.35, label="desired")
    for tr in sel:
        ax.plot(tr.y[:, 0], tr.y[:, 1], "-", label=f"trial {tr.index + 1}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    outside_legend(ax)
    return fig


def arm_motion_plot(arm, trial, every: int = 2, ax=None):
    """Stroboscopic view of the arm during one trial (Figs. 7, 8, 15, 17, 18).

    Later postures are drawn darker; the last sample is always drawn.

    Parameters
    ----------
    arm : Arm
        The arm (its ``link_points``).
    trial : Trial
        A trial with ``extras["q"]`` (N, n), rad, and end-effector ``y`` and
        ``y_ref`` (N, 2), m.
    every : int
        Draw the arm at every ``every``-th sample.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 4.2))
    q = trial.extras["q"]
    pts = arm.link_points(q)
    idx = list(range(0, len(q), max(1, every)))
    if idx[-1] != len(q) - 1:
        idx.append(len(q) - 1)
    for j, k in enumerate(idx):
        shade = 0.75 - 0.65 * j / max(1, len(idx) - 1)
        draw_arm(ax, pts[k], color=str(round(shade, 3)), lw=1.5)
    ax.plot(trial.y_ref[:, 0], trial.y_ref[:, 1], "r-", lw=1, label="desired")
    ax.plot(trial.y[:, 0], trial.y[:, 1], "b-", lw=1, label="end effector")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"trial {trial.index + 1}", fontsize=9)
    outside_legend(ax)
    return fig


def force_plot(
    history, signal: str = "feedback", component: int = 0, trials=None, names=_COMPONENTS, ax=None
):
    """Feedback force ``u'`` or learned force ``v`` of one task component (Figs. 9–12, 16).

    Parameters
    ----------
    history : LearningHistory
        Trials with task-frame forces ``feedback`` and ``feedforward`` (N, 2), N.
    signal : {"feedback", "feedforward"}
        Which force: the feedback ``u'`` or the learned ``v``.
    component : int
        0 tangential (x without rotation), 1 normal (y).
    trials : sequence of int, optional
        0-based trial indices to draw (indices past the last trial are
        skipped); default trials 1, 3, 5 and 10 where they exist, and the last.
    names : pair of str
        Labels of the two components.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        For another ``signal``.
    """
    if signal not in ("feedback", "feedforward"):
        raise ValueError("signal must be 'feedback' or 'feedforward'")
    fig, ax = figure_axes(ax, figsize=(7.5, 4.2))
    for tr in _pick(history, trials):
        ax.plot(tr.t, getattr(tr, signal)[:, component], label=f"trial {tr.index + 1}")
    name = "feedback force u'" if signal == "feedback" else "learned force v"
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{name}, {names[component]} (N)")
    ax.grid(True, alpha=0.3)
    outside_legend(ax)
    return fig


def joint_torque_plot(trial, ax=None, limit=None, active=()):
    """Motor torques ``u_θ = Tᵀ u`` of one trial (Fig. 13), with the actuators' limit.

    Parameters
    ----------
    trial : Trial
        A trial with ``extras["torques"]`` (N, n), N m.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.
    limit : ndarray, shape (n,), optional
        The plant's torque limit, N m: drawn dashed in each joint's colour.
    active : sequence of dict
        The runs of samples on the limit (``ILCResult.input_dict()["active"]``: 1-based
        ``actuator``, ``first_sample``, ``last_sample``), marked on the curves.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 4.2))
    tau = trial.extras["torques"]
    for j in range(tau.shape[1]):
        (line,) = ax.plot(trial.t, tau[:, j], label=f"joint {j + 1}")
        if limit is None:
            continue
        c = line.get_color()
        for sign in (1, -1):
            ax.axhline(sign * limit[j], color=c, ls="--", lw=0.8)
        for run in active:
            if run["actuator"] == j + 1:
                k = slice(run["first_sample"], run["last_sample"] + 1)
                ax.plot(trial.t[k], tau[k, j], "o", color=c, ms=3)
    if limit is not None:
        ax.plot([], [], "k--", lw=0.8, label="torque limit")
        ax.plot([], [], "ko", ms=3, label="on the limit")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("motor torque (N m)")
    ax.grid(True, alpha=0.3)
    outside_legend(ax)
    return fig


def nyquist_plot(analysis, ax=None):
    """Nyquist curves of ``β̂ − α̂ w`` per task direction, with the unit circle (eq. 10).

    Parameters
    ----------
    analysis : ConvergenceAnalysis
        From :func:`repetita.ilc.convergence.convergence_analysis`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.0, 4.6))
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(th), np.sin(th), "k:", lw=1, label="unit circle: |·| = 1")
    for j, name in enumerate(analysis.names):
        c = analysis.contraction[:, j]
        ax.plot(c.real, c.imag, label=f"{name}: max {analysis.max_contraction[j]:.3f}")
    ax.set_aspect("equal")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title("eq. 10: β̂ − α̂w over frequency, per direction", fontsize=10)
    outside_legend(ax)
    return fig


def filter_design_plot(design, ax=None):
    """Per-trial factor |F(β̂ − α̂w)| against frequency: designed α̂ and eq. 30, with the band.

    Parameters
    ----------
    design : FilterDesign
        From :func:`repetita.ilc.filter_design.design_lead_lag`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_axes(ax, figsize=(7.5, 4.2))
    ax.axvspan(*design.band, color="0.9", label="design band")
    for j, name in enumerate(design.names):
        (line,) = ax.plot(design.omega, design.contraction[:, j], label=f"designed, {name}")
        ax.plot(
            design.omega,
            design.reference_contraction[:, j],
            ":",
            color=line.get_color(),
            label=f"eq. 30, {name}",
        )
    ax.plot(design.omega, design.spectral, "k-", lw=0.8, label="designed, full 2×2 W")
    ax.plot(design.omega, design.reference_spectral, "k:", lw=0.8, label="eq. 30, full 2×2 W")
    ax.axhline(1.0, color="r", lw=0.8)
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("per-trial factor")
    ax.set_xlim(0, design.omega[-1])
    ax.grid(True, alpha=0.3)
    outside_legend(ax, fontsize=7)
    return fig
