"""The results folder of an ILC run: its animation, and the seed-002 demo.

The animation lives here rather than on :class:`~repetita.ilc.result.ILCResult`
so that the numeric layers never import :mod:`repetita.report`.
"""

from __future__ import annotations

from repetita.ilc.run import run_ilc
from repetita.plants.cartesian import SingularityAvoidance
from repetita.plants.model_ilc import RedundantArmPlant

__all__ = ["DEMO_CASES", "ilc_animation", "run_redundant_demo", "write_ilc_animation"]


def _arm_label(result) -> str:
    """ "3R arm" for the planar arm of the seed, else the arm's name."""
    return "3R arm" if result.plant.task_dim == 2 else result.plant.arm.params.name


def ilc_animation(result):
    """The end effector converging trial by trial, the arm at each trial's end.

    Parameters
    ----------
    result : ILCResult

    Returns
    -------
    matplotlib.animation.FuncAnimation
        From :func:`repetita.report.animate.ilc_animation`.
    """
    from repetita.report.animate import ilc_animation as animate

    return animate(
        result.history,
        result.plant.arm,
        title=f"{_arm_label(result)}, {result.name}, {result.method}: trial by trial",
    )


def write_ilc_animation(result, path):
    """Write :func:`ilc_animation` as the HTML player a report embeds.

    Parameters
    ----------
    result : ILCResult
    path : path-like
        Usually ``animation.html`` in the run's folder.

    Returns
    -------
    Path
    """
    from repetita.report.animate import write_animation_html

    return write_animation_html(ilc_animation(result), path, alt="the end effector, trial by trial")


#: The runs of :func:`run_redundant_demo`, in order.
DEMO_CASES = (
    "straight",
    "parabola",
    "singular_off",
    "singular_on",
    "straight_norm_optimal",
    "parabola_norm_optimal",
)


def run_redundant_demo(outdir, trials: int = 10, progress: bool = False, cases=DEMO_CASES) -> dict:
    """Run the three examples of seed 002 and save their figures under ``outdir``.

    Examples: the straight line (eq. 31, Figs. 5–13), the parabola (eq. 32,
    Figs. 14–16) and the singularity case (§5, Figs. 17–18) without and with
    the avoidance term (33)–(34), all with the seed's learner (eq. 19); then
    the straight line and the parabola again with norm-optimal ILC on the
    lifted linearisation, for comparison. Each run writes ``<example>/*.png``
    and ``<example>/result.json``.

    Parameters
    ----------
    outdir : path-like
    trials : int
    progress : bool
        Progress bars on stderr.
    cases : sequence of str
        Which runs of :data:`DEMO_CASES` to make.

    Returns
    -------
    dict
        Per run (plain JSON types): the CLI JSON summary plus
        ``min_manipulability`` and ``peak_joint_speed`` of the last trial.
    """
    from pathlib import Path

    from repetita.io import save_figure, to_jsonable, write_json
    from repetita.models import deluca3r
    from repetita.paths import example_path

    arm = deluca3r()
    runs = {
        "straight": (example_path("straight"), None, "deluca"),
        "parabola": (example_path("parabola"), None, "deluca"),
        "singular_off": (example_path("singular"), None, "deluca"),
        "singular_on": (example_path("singular"), SingularityAvoidance(), "deluca"),
        "straight_norm_optimal": (example_path("straight"), None, "norm-optimal"),
        "parabola_norm_optimal": (example_path("parabola"), None, "norm-optimal"),
    }
    unknown = set(cases) - set(runs)
    if unknown:
        raise ValueError(f"unknown demo cases: {', '.join(sorted(unknown))}")
    out = {}
    for key in cases:
        path, avoid, method = runs[key]
        res = run_ilc(
            RedundantArmPlant(arm, path, avoidance=avoid),
            method,
            trials=trials,
            progress=progress,
            name=key,
        )
        d = Path(outdir) / key
        for stem, fig in res.figures().items():
            save_figure(fig, d / f"{stem}.png")
        write_ilc_animation(res, d / "animation.html")
        summary = res.summary() | {
            "path": path.name,
            "method": method,
            "min_manipulability": float(res.min_manipulability[-1]),
            "peak_joint_speed": float(res.peak_joint_speed[-1]),
        }
        write_json(d / "result.json", summary)
        out[key] = to_jsonable(summary)
    return out
