"""Where a run differs from the seeds' published numbers, and why.

Each comparison names the figure it concerns, this run's number (read from
the folder's JSON), the published one, the reason, and the section of
``docs/`` where the reason is measured (the report carries that section).
Every figure and every comparison a reason states is computed here from the
run's own files; what the project measured on other runs stays in the docs
section cited. A comparison is made only for a seed's arm on that seed's task
(:func:`~repetita.report.runs.seed_task_ran`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from repetita.report.runs import SEED_ARMS, certificates, learning_runs, seed_task_ran
from repetita.report.tables import is_number, lookup, number_text

__all__ = ["SEED_ARMS", "Comparison", "comparisons"]

#: The seed-000 figures compared with (§4.1, §4.2, Fig. 5).
SEED_RHO = 0.70
SEED_EPS_X = 0.038
SEED_PICK_MM, SEED_PLACE_MM = 10.0, 25.0
SEED_RECOVERY_CYCLES = 2
#: The seed-002 claim: two orders of magnitude in ten trials (Figs. 6, 14).
SEED_ILC_RATIO, SEED_ILC_TRIALS = 0.01, 10


@dataclass(frozen=True)
class Comparison:
    """One difference from a seed.

    Parameters
    ----------
    subject : str
        The quantity.
    figures : tuple of str
        Figure stems it concerns.
    ours : str
        This run's value.
    seed : str
        The published value, with its place in the paper.
    why : str
        The reason, in plain words.
    docs : tuple of (str, str)
        ``(page under docs/, section)`` where the reason is measured.
    """

    subject: str
    figures: tuple
    ours: str
    seed: str
    why: str
    docs: tuple


def _fmt(value, fmt=".4g", scale=1.0, unit=""):
    return number_text(value, fmt, scale, unit) if is_number(value) else "not recorded"


def _than(ours, theirs, lower="lower", higher="higher", same="the same as") -> str:
    """``"lower than"`` / ``"higher than"`` / ``"the same as"``, to the shown precision."""
    if math.isclose(ours, theirs, rel_tol=5e-3):
        return same
    return f"{lower} than" if ours < theirs else f"{higher} than"


def _rho(rho, parametrization=None) -> Comparison:
    if is_number(rho):
        change = abs(rho / SEED_RHO - 1.0)
        why = (
            f"This run's cycle has ρ = {rho:.4g}, {_than(rho, SEED_RHO)} the seed's "
            f"{SEED_RHO:.2f} ({100 * change:.0f} % {'lower' if rho < SEED_RHO else 'higher'}), "
            "so a deviation shrinks "
            + ("faster" if rho < SEED_RHO else "more slowly")
            + " per period. The design runs on this project's model of the seed's SCARA "
            "(Table 1 data)"
            + (f" with the {parametrization} parametrisation" if parametrization else "")
            + "; the seed's figure is for its own model and optimiser. The docs section below "
            "compares the parametrisations on this model."
        )
    else:
        why = "This run recorded no spectral radius."
    return Comparison(
        "spectral radius of the designed cycle",
        ("*.multipliers", "*.joints"),
        _fmt(rho),
        "0.70 (seed 000 §4.1, piecewise-linear input of 20 pieces)",
        why,
        (("design.md", "Results on the seed task (SCARA, our model)"),),
    )


def audit_sentence(eps, eps_unstable, audited: bool = True) -> str:
    """What the audit says of a certified ε_x, with the bracket ε_x ≤ margin ≤ ε_unstable.

    Parameters
    ----------
    eps : float or None
        The certified ε_x.
    eps_unstable : float or None
        The audit's smallest unstable ε (None: none found).
    audited : bool
        Whether an audit ran.

    Returns
    -------
    str
    """
    if not is_number(eps):
        return ""
    if not audited:
        return "No audit ran, so nothing confirms this margin."
    if eps_unstable is None:
        return (
            "The audit, which shares no assumption with any certificate, found no unstable "
            "system up to its limit."
        )
    if eps < eps_unstable:
        return (
            f"The audit, which shares no assumption with any certificate, found its first "
            f"unstable plant at ε = {eps_unstable:.4g} of the box, above ε_x: the margin is "
            f"sound, and the true margin lies between {eps:.4g} and {eps_unstable:.4g} "
            f"(ε_x is {100 * eps / eps_unstable:.2g} % of the upper end)."
        )
    return (
        f"The audit found an unstable system at ε = {eps_unstable:.4g}, at or below "
        f"ε_x = {eps:.4g}: this certificate is UNSOUND."
    )


def _eps(method, eps, eps_unstable, rho=None, audited=True) -> Comparison:
    verdict = audit_sentence(eps, eps_unstable, audited)
    if method != "paper":
        return Comparison(
            f"certified margin ε_x ({method} certificate)",
            (method,),
            _fmt(eps) + f" (audit: first unstable ε {_fmt(eps_unstable)})",
            "none: the seed has only Algorithm 1",
            "This certificate is the project's own; it optimises the periodic Lyapunov matrix "
            "instead of taking it from the reduced monodromy. " + verdict,
            (("robustness.md", 'method="optimized" (default)'),),
        )
    if is_number(eps):
        ratio = eps / SEED_EPS_X
        why = (
            f"This run certifies ε_x = {eps:.4g}, {ratio:.3g} times the seed's {SEED_EPS_X}. "
            "The seed's figure is the margin of its own cycle (ρ 0.70); this run certifies the "
            "cycle it ran"
            + (
                f", whose largest multiplier is {rho:.4g}: "
                + (
                    "a cycle that contracts faster tolerates a larger model error. "
                    if rho < SEED_RHO
                    else "a cycle that contracts no faster tolerates no larger model error. "
                )
                if is_number(rho)
                else ". "
            )
            + verdict
            + " The docs sections below measure the certificate on the seed's own cycle, and "
            "why the published reduction can be unsound."
        )
    else:
        why = "This run recorded no certified margin."
    return Comparison(
        f"certified margin ε_x ({method} certificate)",
        (method,),
        _fmt(eps) + f" (audit: first unstable ε {_fmt(eps_unstable)})",
        "0.038 (seed 000 §4.1, for its designed cycle)",
        why,
        (
            ("robustness.md", "Figures (benchmarks/bench_robust.py)"),
            ("robustness.md", "Why the published reduction can be unsound"),
        ),
    )


def _recovery(law, cycles, predicted, radius, *, rho=None, knock_m=None, decay=None):
    """Open-loop recovery against the seed's ≈ 2 cycles, with the reasons this run shows.

    ``rho`` is the prediction model's largest multiplier, ``knock_m`` the
    largest deviation of the gripper in the first open-loop cycle, m, and
    ``decay`` the plant's measured shrink factor per cycle.
    """
    parts = [
        "Recovery is a property of the cycle, not of the learning: with the feedback off the "
        "deviation shrinks by the cycle's Floquet multipliers."
    ]
    if is_number(cycles) and is_number(predicted):
        d = int(cycles) - int(predicted)
        parts.append(
            f"The plant is back within 1 mm after {int(cycles)} cycles, "
            + (
                "as the linearisation predicts."
                if d == 0
                else f"{abs(d)} cycle{'s' if abs(d) > 1 else ''} "
                + ("later" if d > 0 else "sooner")
                + f" than the {int(predicted)} the linearisation predicts."
            )
        )
    elif is_number(predicted):
        parts.append(
            f"The linearisation predicts {int(predicted)} cycles; the plant was not back within "
            "1 mm in the cycles run."
        )
    if is_number(knock_m) and knock_m > 0:
        need = math.sqrt(1e-3 / knock_m) if knock_m > 1e-3 else 1.0
        parts.append(
            f"In the first open-loop cycle after the knock the gripper is up to "
            f"{1e3 * knock_m:.3g} mm off; back to 1 mm {SEED_RECOVERY_CYCLES} cycles later would "
            f"need a shrink factor of at most {need:.2f} per cycle"
            + (f", and the model's largest multiplier is {rho:.3g}" if is_number(rho) else "")
            + (f", the plant's measured mean {decay:.2f}" if is_number(decay) else "")
            + "."
        )
    elif is_number(rho):
        parts.append(f"The prediction model's largest multiplier is {rho:.3g}.")
    if is_number(radius):
        parts.append(
            f"The largest knock that comes back within 1 mm in {SEED_RECOVERY_CYCLES} cycles "
            f"moves the gripper {1e3 * radius:.2f} mm."
        )
    return Comparison(
        f"open-loop recovery after the knock ({law} law)",
        ("recovery", "errors", "workspace"),
        f"{_fmt(cycles, 'd')} cycles to 1 mm (predicted {_fmt(predicted, 'd')}); "
        f"2-cycle radius {_fmt(radius, '.2f', 1e3, 'mm')}",
        "≈ 2 cycles (seed 000 §4.2, Fig. 4)",
        " ".join(parts),
        (("repetitive.md", "Results"),),
    )


def _rc_errors(law, pick, place, cycle=40, window=None) -> Comparison:
    """The errors after ``cycle`` cycles; ``window``: (pick max, place max) over 31–40, m."""
    ours = f"pick {_fmt(pick, '.2f', 1e3, 'mm')}, place {_fmt(place, '.2f', 1e3, 'mm')}"
    if is_number(pick) and is_number(place):
        p, q = 1e3 * pick, 1e3 * place
        level = (
            "at or below the published level at both points"
            if p <= SEED_PICK_MM and q <= SEED_PLACE_MM
            else "above the published level at "
            + " and ".join(
                n
                for n, v, s in (("the pick", p, SEED_PICK_MM), ("the place", q, SEED_PLACE_MM))
                if v > s
            )
        )
        if law == "seed":
            why = f"With the seed's law this run is {level} ({p:.2f} and {q:.2f} mm)."
        else:
            why = (
                f"The {law} law is not in the seed; it is compared with the seed law's published "
                f"level and is {level}: {SEED_PICK_MM / max(p, 1e-9):.3g} and "
                f"{SEED_PLACE_MM / max(q, 1e-9):.3g} times lower at the pick and the place. How "
                "it learns is in the docs section below."
            )
    else:
        why = "This run recorded no error at this cycle."
    if window is not None and all(is_number(v) for v in window):
        ours += (
            f" (cycles 31–40: max {_fmt(window[0], '.2f', 1e3, 'mm')} / "
            f"{_fmt(window[1], '.2f', 1e3, 'mm')})"
        )
        reached = 1e3 * window[0] <= SEED_PICK_MM and 1e3 * window[1] <= SEED_PLACE_MM
        why += " Over cycles 31–40 (their max, not one cycle) the run " + (
            "reaches the published level." if reached else "stays above it."
        )
    return Comparison(
        f"gripper error after {cycle} learning cycles ({law} law)",
        ("errors",),
        ours,
        "about 10 mm (pick) and 25 mm (place) with the seed law (seed 000 Fig. 5)",
        why,
        (("repetitive.md", "The laws"),),
    )


def _ilc(name, ratio, method, rms) -> Comparison:
    trials = len(rms)
    parts = []
    if is_number(ratio):
        parts.append(
            f"In {trials} trials the RMS error fell to {ratio:.3g} of trial 1, "
            + (
                "the seed's two orders of magnitude or better."
                if ratio <= SEED_ILC_RATIO
                else f"{ratio / SEED_ILC_RATIO:.3g} times the seed's 1/100."
            )
        )
    steps = [b / a for a, b in zip(rms, rms[1:]) if is_number(a) and is_number(b) and a > 0]
    if steps:
        parts.append(
            f"The error shrank by a factor {min(steps):.2f}–{max(steps):.2f} per trial"
            + (
                f"; at that rate 1/100 needs {math.ceil(math.log(SEED_ILC_RATIO) / math.log(g))} "
                "trials."
                if (g := (rms[-1] / rms[0]) ** (1 / (trials - 1))) < 1
                else ", so it does not converge to 1/100."
            )
        )
    if method in (None, "deluca"):
        parts.append(
            "This is the seed's law (eq. 19 with its data 30); the docs sections below give the "
            "readings of the text examined and the laws that reach 1/100."
        )
    else:
        parts.append(f"{method} is not the seed's law; it is run for comparison.")
    return Comparison(
        f"ILC error reduction ({name.replace('_', ' ')}, {method or 'deluca'})",
        ("rms",),
        f"last / first RMS {_fmt(ratio, '.3g')} after {trials} trials",
        "≈ 0.01, two orders of magnitude in ten trials (seed 002 Figs. 6, 14)",
        " ".join(parts),
        (("ilc.md", "Results"),),
    )


def _singular(name, hmin, others) -> Comparison:
    parts = [
        f"The smallest manipulability in this run is H = {hmin:.3f} (0 at a singular posture), "
        + (
            "so the arm did not collapse to a singular posture."
            if hmin > 0.01
            else "so the arm came close to a singular posture."
        )
    ]
    for other, h in others:
        parts.append(f"In {other.replace('_', ' ')} it is {h:.3f}.")
    return Comparison(
        f"manipulability on the singular example ({name.replace('_', ' ')})",
        ("arm_last",),
        f"min H(q) {_fmt(hmin, '.3f')}",
        "without the avoidance term the arm collapses to a singular posture (seed 002 Fig. 17)",
        " ".join(parts),
        (("ilc.md", "Results"),),
    )


def _ilc_method(name: str, data: dict):
    method = data.get("method")
    if method is None and name.endswith("norm_optimal"):
        method = "norm-optimal"
    return method


def _open_loop_facts(ol: dict) -> dict:
    """The prediction model's ρ, the first open-loop deviation and the plant's mean decay."""
    dev = [max(d) for d in ol.get("deviation_m") or [] if d and all(map(is_number, d))]
    out = {"rho": lookup(ol, "recovery_radius.spectral_radius")}
    if dev:
        out["knock_m"] = dev[0]
        if len(dev) > 1 and dev[0] > 0 and dev[-1] > 0:
            out["decay"] = (dev[-1] / dev[0]) ** (1 / (len(dev) - 1))
    return out


def comparisons(data: dict, folder_name: str = "", seed=None) -> list:
    """The comparisons with the seeds that a folder's JSON files call for.

    Parameters
    ----------
    data : dict of str to object
        Parsed JSON files by file name.
    folder_name : str
        The folder's own name (names an ILC run when its JSON does not).
    seed : callable, optional
        ``seed(obj)``: whether a file is of a seed's arm on that seed's task
        (default :func:`~repetita.report.runs.seed_task_ran`); the report also
        asks the run a stage belongs to. Another arm's or task's run has nothing
        to match.

    Returns
    -------
    list of Comparison
    """
    out: list[Comparison] = []
    seed = seed_task_ran if seed is None else seed
    for obj in data.values():
        # The seeds' figures are for their own arms and tasks: another run has nothing to match.
        if not isinstance(obj, dict) or not seed(obj):
            continue
        if "design" in obj and ("learning" in obj or "robustness" in obj):
            design = obj.get("design") or {}
            rho = design.get("spectral_radius")
            out.append(_rho(rho, design.get("parametrization")))
            for c in certificates(obj):
                out.append(_eps(c.method, c.eps_x, c.eps_unstable, rho, c.audited))
            for run in learning_runs(obj):
                if 40 in run.errors:
                    pick, place = run.errors[40]
                    w = lookup(obj, f"{run.path}.window_max_m_cycles31_40") if run.path else None
                    out.append(_rc_errors(run.law, lookup(obj, pick), lookup(obj, place), window=w))
                out.append(
                    _recovery(
                        run.law,
                        *(lookup(obj, k) if k else None for k in (run.recover, run.predicted)),
                        lookup(obj, run.radius) if run.radius else None,
                    )
                )
        elif obj and all(isinstance(v, dict) and "rms_error_m" in v for v in obj.values()):
            for name, r in obj.items():
                out += _ilc_comparisons(name, r, others=obj)
        elif "parametrization" in obj and "spectral_radius" in obj:
            out.append(_rho(obj.get("spectral_radius"), obj.get("parametrization")))
        elif "eps_x" in obj and "method" in obj:
            (c,) = certificates(obj)
            out.append(
                _eps(c.method, c.eps_x, c.eps_unstable, obj.get("spectral_radius"), c.audited)
            )
        elif "pick_error_m" in obj and "law" in obj:
            ol = obj.get("open_loop") or {}
            pick, place = obj.get("pick_error_m") or [], obj.get("place_error_m") or []
            if len(pick) >= 40:
                w = (max(pick[30:40]), max(place[30:40]))
                out.append(_rc_errors(obj["law"], pick[39], place[39], w))
            out.append(
                _recovery(
                    obj["law"],
                    ol.get("cycles_to_recover"),
                    ol.get("predicted_cycles_to_recover"),
                    lookup(ol, "recovery_radius.radius_m"),
                    **_open_loop_facts(ol),
                )
            )
        elif "rms_error_m" in obj and "final_over_initial" in obj:
            out += _ilc_comparisons(obj.get("path") or folder_name, obj, folder_name)
    return out


def _ilc_comparisons(name: str, r: dict, folder_name: str = "", others=None) -> list:
    method = _ilc_method(folder_name or name, r)
    out = []
    if "singular" in name or "singular" in folder_name:
        if is_number(r.get("min_manipulability")):
            rest = [
                (k, v["min_manipulability"])
                for k, v in (others or {}).items()
                if "singular" in k and k != name and is_number(v.get("min_manipulability"))
            ]
            out.append(_singular(folder_name or name, r["min_manipulability"], rest))
    else:
        out.append(_ilc(name, r.get("final_over_initial"), method, r.get("rms_error_m") or []))
    return out
