"""What each figure of a results folder shows and how to read it.

The registry maps a figure's file name (without its folder, ``.png`` or
``.svg``) to a title and a caption. Names are matched as :mod:`fnmatch`
patterns in the order given, so ``cycle.joints`` (``repetita optimize -o
cycle.csv``) and ``mycycle.joints`` both find the ``*.joints`` entry. A figure
without an entry is still shown, with a caption saying so.
"""

from __future__ import annotations

from dataclasses import dataclass
from fnmatch import fnmatch

__all__ = ["CAPTIONS", "KEY_FIGURES", "Caption", "caption_for", "figure_order", "key_figure"]


@dataclass(frozen=True)
class Caption:
    """Title and caption of one kind of figure.

    Parameters
    ----------
    pattern : str
        :mod:`fnmatch` pattern of the file stem, e.g. ``"*.joints"``.
    title : str
        Short heading.
    text : str
        What the figure shows and how to read it (plain text).
    """

    pattern: str
    title: str
    text: str


#: Every figure the commands write, in the order a report shows them.
CAPTIONS: tuple[Caption, ...] = (
    Caption(
        "*.joints",
        "Joint motion of the designed cycle",
        "Joint angles (top) and velocities (bottom) over one period: the optimised cycle solid, "
        "the quintic rest-to-rest cycle it started from dashed. Grey bands are the dwells at "
        "pick and place, where the arm stands still. The optimised cycle keeps the dwells and "
        "changes only the moves between them.",
    ),
    Caption(
        "*.workspace",
        "Gripper path of the designed cycle",
        "The gripper's path in the plane over one period (red), with the arm drawn in the middle "
        "of each dwell and the waypoints named. The dashed grey path is the quintic start.",
    ),
    Caption(
        "*.input",
        "Motor voltages of the designed cycle",
        "The feedforward voltage of each motor over one period. Dashed lines are the bound ±ū "
        "the design must respect; grey bands are the dwells. A curve touching the bound means "
        "the bound is active at the optimum.",
    ),
    Caption(
        "*.multipliers",
        "Floquet multipliers: is the cycle open-loop stable?",
        "Each cross is an eigenvalue of the monodromy matrix Φ(T). The cycle is open-loop "
        "stable when every cross lies inside the unit circle (solid); the dotted circle has the "
        "radius of the largest one, ρ. A deviation from the cycle shrinks by about ρ per period.",
    ),
    Caption(
        "multipliers",
        "Floquet multipliers of the hybrid cycle with the payload",
        "Each cross is an eigenvalue of the monodromy of the cycle with the payload picked "
        "and placed (the jumps at pick and place included). The cycle is open-loop stable when "
        "every cross lies inside the unit circle.",
    ),
    Caption(
        "paper",
        "Robustness: the seed's certificate (Algorithm 1)",
        "The largest model error ε the certificate tolerates at each time of the cycle, with "
        "ε = 1 the whole uncertainty box. The certified margin ε_x (dashed) is the lowest point "
        "(dot). The dotted red line is the smallest ε at which the audit found an unstable "
        "system: a certificate is sound when its ε_x lies below that line.",
    ),
    Caption(
        "optimized",
        "Robustness: the optimised certificate",
        "As for the seed's certificate, with the periodic Lyapunov matrix optimised for the "
        "largest ε_x. The closer ε_x comes to the audit's line, the less margin is lost to the "
        "certificate itself.",
    ),
    Caption(
        "lyapunov",
        "Robustness: the Lyapunov certificate",
        "As for the seed's certificate, with the Lyapunov matrix of the full system instead of "
        "the reduced one.",
    ),
    Caption(
        "errors",
        "Repetitive control: gripper error at pick and place, cycle by cycle",
        "Gripper error at the pick (blue) and the place (red) in every cycle, log scale. In the "
        "shaded part the input is learned; after the vertical line learning is off and the "
        "learned input runs open-loop from a knocked start (hollow markers). A good result falls "
        "steeply while learning and comes back down after the knock.",
    ),
    Caption(
        "recovery",
        "Open-loop recovery: measured against predicted",
        "How far the gripper is from the learned motion in each open-loop cycle after the knock "
        "(markers: the simulated plant; lines: the linear prediction from the cycle's Floquet "
        "analysis; dotted: ρᵏ). The horizontal line is the 1 mm tolerance and the dashed "
        "vertical line the predicted cycle at which both points are back within it.",
    ),
    Caption(
        "montecarlo_recovery",
        "Monte Carlo: open-loop recovery of the sampled plants",
        "For the plants drawn from the uncertainty box scaled by ε, how many cycles each "
        "took to come back within the tolerance of the pick and the place, and how far off "
        "each ended. Plants that never came back are counted apart.",
    ),
    Caption(
        "tracking",
        "Repetitive control: desired and learned joint motion (seed 000, Fig. 3)",
        "Joint angles and velocities of the last learning cycle (blue) against the desired "
        "cycle (red dashed). Where the curves coincide the learned input reproduces the motion.",
    ),
    Caption(
        "workspace",
        "Repetitive control: recovery in the workspace (seed 000, Fig. 4)",
        "The gripper's path over the first open-loop cycles after the knock (blue, the dot is "
        "the knocked start) against the desired path (red dashed). The blue path closing onto "
        "the red one is the open-loop stability of the cycle at work.",
    ),
    Caption(
        "input",
        "Repetitive control: learned input, cycle by cycle",
        "The voltage of each motor in every learning cycle, coloured from the first cycle "
        "(dark) to the last (yellow); black is the input kept at the end. Curves that stop "
        "changing mean the learning has settled.",
    ),
    Caption(
        "rms",
        "ILC: RMS path error per trial (seed 002, Figs. 6 and 14)",
        "RMS error of the end effector over each trial, log scale: the total (black) and its "
        "tangential and normal parts along the path. Two orders of magnitude down in ten "
        "trials is the seed's claim; each decade down is a tenfold smaller error.",
    ),
    Caption(
        "paths",
        "ILC: desired and executed paths (seed 002, Figs. 5 and 14)",
        "The desired path (thick grey) and the end effector's path in selected trials. Later "
        "trials should lie closer to the desired path.",
    ),
    Caption(
        "arm_first",
        "ILC: the arm in the first trial (seed 002, Figs. 7 and 15)",
        "Stroboscopic view of the arm during trial 1, later postures darker: the desired path "
        "red, the end effector blue. Before learning the feedback alone lags behind the path.",
    ),
    Caption(
        "arm_last",
        "ILC: the arm in the last trial (seed 002, Figs. 8 and 17–18)",
        "As the first trial, for the last one: the end effector (blue) should now cover the "
        "desired path (red).",
    ),
    Caption(
        "feedback_*",
        "ILC: feedback force per trial (seed 002, Figs. 9–10)",
        "The Cartesian feedback force u′ in one task direction, one curve per selected trial. "
        "As the feedforward is learned, the feedback has less to correct and shrinks.",
    ),
    Caption(
        "learned_*",
        "ILC: learned force per trial (seed 002, Figs. 11–12 and 16)",
        "The learned feedforward force v in one task direction, one curve per selected trial. "
        "It grows to take over the work the feedback did in trial 1.",
    ),
    Caption(
        "torques",
        "ILC: motor torques of the last trial (seed 002, Fig. 13)",
        "The torque of each joint motor in the last trial, u_θ = Tᵀu.",
    ),
    Caption(
        "nyquist",
        "ILC: convergence condition (seed 002, eq. 10)",
        "The curve β̂ − α̂w over frequency for each task direction, at the start configuration. "
        "Learning converges when every curve stays inside the dotted unit circle; its largest "
        "distance from the origin is roughly the error's shrink factor per trial.",
    ),
    Caption(
        "filters",
        "ILC: designed learning filter (seed 002, §3.2)",
        "Per-trial factor |F(β̂ − α̂w)| against frequency for the designed filter and eq. 30, "
        "per direction and for the full 2×2 loop. Below the red line at 1 the error shrinks; "
        "the grey band is where the design minimised it.",
    ),
    Caption(
        "certificate",
        "Robustness certificate",
        "The largest model error ε tolerated at each time of the cycle, its minimum ε_x and the "
        "audit's first unstable ε.",
    ),
)


#: The figure that best sums up a stage, in order of preference: an index page
#: shows it next to the link to the stage.
KEY_FIGURES = ("*.multipliers", "multipliers", "optimized", "paper", "lyapunov", "errors", "rms")


def key_figure(stems) -> str | None:
    """The stem among ``stems`` that sums up its folder (:data:`KEY_FIGURES`), if any.

    Parameters
    ----------
    stems : iterable of str
        Figure file stems of one folder.

    Returns
    -------
    str or None
    """
    stems = sorted(stems)
    for pattern in KEY_FIGURES:
        for stem in stems:
            if fnmatch(stem, pattern):
                return stem
    return None


def caption_for(stem: str) -> Caption:
    """The registered caption of a figure file stem, or a generic one.

    Parameters
    ----------
    stem : str
        File name without folder and suffix, e.g. ``"cycle.joints"``.

    Returns
    -------
    Caption
    """
    for cap in CAPTIONS:
        if fnmatch(stem, cap.pattern):
            return cap
    return Caption(stem, stem, "No caption is registered for this figure.")


def figure_order(stem: str) -> int:
    """Position of a figure in a report: registry order, unknown figures last.

    Parameters
    ----------
    stem : str
        File name without folder and suffix.

    Returns
    -------
    int
    """
    for k, cap in enumerate(CAPTIONS):
        if fnmatch(stem, cap.pattern):
            return k
    return len(CAPTIONS)
