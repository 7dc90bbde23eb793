"""Where a run differs from the seeds' published numbers, and why.

Each comparison names the figure it concerns, this run's number (read from
the folder's JSON), the published one, the reason, and the page of ``docs/``
where the reason is measured. The reasons are the project's own findings,
measured by the benchmarks and tests the docs name.
"""

from __future__ import annotations

from dataclasses import dataclass

from repetita.report.tables import is_number, lookup, number_text

__all__ = ["SEED_ARMS", "Comparison", "comparisons"]

#: The arms of the seeds (``Arm.params.name``): only their results have published figures.
SEED_ARMS = ("scara", "deluca3r")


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


def _rho(rho) -> Comparison:
    return Comparison(
        "spectral radius of the designed cycle",
        ("*.multipliers", "*.joints"),
        _fmt(rho),
        "0.70 (seed 000 §4.1, piecewise-linear input of 20 pieces)",
        "The design runs on this project's model of the seed's SCARA (Table 1 data). On that "
        "model both parametrisations, joint space and the seed's piecewise-linear input, reach "
        "ρ ≈ 0.525 (0.5249 and 0.5252), so the lower value is not due to the parametrisation: "
        "the seed's figure is for its own arm and optimiser and is not reproduced exactly.",
        (("design.md", "Results on the seed task (SCARA, our model)"),),
    )


def _verdict(eps, eps_unstable) -> str:
    if not isinstance(eps, int | float):
        return ""
    if eps_unstable is None:
        return (
            " The audit, which shares no assumption with any certificate, found no unstable "
            "system up to its limit."
        )
    if eps < eps_unstable:
        return (
            " The audit, which shares no assumption with any certificate, found its first "
            "unstable system above ε_x, so this margin is sound."
        )
    return " The audit found an unstable system at or below ε_x: this certificate is UNSOUND."


def _eps(method, eps, eps_unstable) -> Comparison:
    if method != "paper":
        return Comparison(
            f"certified margin ε_x ({method} certificate)",
            (method,),
            _fmt(eps) + f" (audit: first unstable ε {_fmt(eps_unstable)})",
            "none: the seed has only Algorithm 1",
            "This certificate is the project's own; it optimises the periodic Lyapunov matrix "
            "instead of taking it from the reduced monodromy, so it certifies more than "
            "Algorithm 1 on the same cycle." + _verdict(eps, eps_unstable),
            (("robustness.md", 'method="optimized" (default)'),),
        )
    return Comparison(
        f"certified margin ε_x ({method} certificate)",
        (method,),
        _fmt(eps) + f" (audit: first unstable ε {_fmt(eps_unstable)})",
        "0.038 (seed 000 §4.1, for its designed cycle)" if method == "paper" else "none",
        "The seed's 0.038 is the margin of its own cycle. The demo certifies the cycle it has "
        "just designed, whose largest multiplier is about 0.525 instead of 0.70: a cycle that "
        "contracts faster tolerates a larger model error. On the seed's 3.2 s rest-to-rest "
        "cycle the same Algorithm 1 gives 0.078 (optimised certificate 0.084, audit 0.085). "
        + _verdict(eps, eps_unstable)
        + " The published reduction can be unsound with a coarse tolerance; the audit is there "
        "to catch that.",
        (
            ("robustness.md", "Figures (benchmarks/bench_robust.py)"),
            ("robustness.md", "Why the published reduction can be unsound"),
            ("design.md", "Results on the seed task (SCARA, our model)"),
        ),
    )


def _recovery(law, cycles, predicted, radius) -> Comparison:
    return Comparison(
        f"open-loop recovery after the knock ({law} law)",
        ("recovery", "errors", "workspace"),
        f"{_fmt(cycles, 'd')} cycles to 1 mm (predicted {_fmt(predicted, 'd')}); "
        f"2-cycle radius {_fmt(radius, '.2f', 1e3, 'mm')}",
        "≈ 2 cycles (seed 000 §4.2, Fig. 4)",
        "Recovery is a property of the cycle, not of the learning: with the feedback off the "
        "deviation shrinks by the cycle's Floquet multipliers, 0.43–0.62 on this arm. The knock "
        "(0.1, −0.1) rad moves the gripper 1.75 cm; back to 1 mm in 2 cycles would need ρ ≤ "
        "0.24, and the joint-1 spring against the back-EMF damping alone decays only by about "
        "0.50 per cycle. The plant's Coulomb friction, which no model here contains, holds small "
        "deviations in the dwells, so the plant (0.49 per cycle) is a little slower than the "
        "prediction on the identified model (0.43). The largest knock that does come back "
        "within 1 mm in 2 cycles is the radius shown.",
        (("repetitive.md", "Results (default plant)"),),
    )


def _rc_errors(law, pick40, place40, window=None) -> Comparison:
    """The errors after 40 cycles; ``window`` = (pick max, place max) over cycles 31–40, m."""
    ours = f"pick {_fmt(pick40, '.2f', 1e3, 'mm')}, place {_fmt(place40, '.2f', 1e3, 'mm')}"
    if window is None:
        verdict = "The seed law's level is judged on the last cycles (repetitive.md)."
    else:
        ours += (
            f" (cycles 31–40: max {_fmt(window[0], '.2f', 1e3, 'mm')} / "
            f"{_fmt(window[1], '.2f', 1e3, 'mm')})"
        )
        reached = window[0] <= 0.01 and window[1] <= 0.025
        verdict = "Over cycles 31–40 (their max, not one cycle) the " + (
            "seed law reaches the published level." if reached else "run stays above it."
        )
    return Comparison(
        f"gripper error after 40 learning cycles ({law} law)",
        ("errors",),
        ours,
        "about 10 mm (pick) and 25 mm (place) with the seed law (seed 000 Fig. 5)",
        verdict + " The model law (not in the seed) identifies "
        "the plant's mismatch after one cycle and updates with a norm-optimal step on the lifted "
        "cycle, which is why it is orders of magnitude lower.",
        (("repetitive.md", "The laws"),),
    )


def _ilc(name, ratio, method, trials) -> Comparison:
    seedlike = method in (None, "deluca")
    if seedlike:
        why = (
            "Eq. 19 with the seed's data (30) converges more slowly than the seed reports: the "
            "heavily damped loop makes w small and lagging where the error lives, so the per-"
            "trial factor is 0.5–0.8, and the WCAM filters forget a little every trial, which "
            "leaves the error floor of eq. 11 (0.014 and 0.045 of trial 1). No reading of the "
            "text examined reaches 1/100 in ten trials. The designed filter (learn ilc --method "
            "deluca-designed) and norm-optimal ILC do."
        )
    else:
        why = (
            f"{method} is not the seed's law; it is run for comparison and reaches the seed's "
            "two orders of magnitude."
        )
    return Comparison(
        f"ILC error reduction ({name}, {method or 'deluca'})",
        ("rms",),
        f"last / first RMS {_fmt(ratio, '.3g')} after {trials} trials",
        "≈ 0.01, two orders of magnitude in ten trials (seed 002 Figs. 6, 14)",
        why,
        (("ilc.md", "Results"), ("ilc.md", "Readings examined")),
    )


def _singular(name, hmin) -> Comparison:
    return Comparison(
        f"manipulability on the singular example ({name})",
        ("arm_last",),
        f"min H(q) {_fmt(hmin, '.3f')}",
        "without the avoidance term the arm collapses to a singular posture (seed 002 Fig. 17)",
        "The collapse is not reproduced: the example's path stays 0.567–0.62 m from the base "
        "and the 3R arm is singular only at 0.5 or 1.5 m, so with and without the avoidance "
        "term the manipulability stays about the same.",
        (("ilc.md", "Results"),),
    )


def _ilc_method(name: str, data: dict):
    method = data.get("method")
    if method is None and name.endswith("norm_optimal"):
        method = "norm-optimal"
    return method


def comparisons(data: dict, folder_name: str = "") -> list[Comparison]:
    """The comparisons with the seeds that a folder's JSON files call for.

    Parameters
    ----------
    data : dict of str to object
        Parsed JSON files by file name.
    folder_name : str
        The folder's own name (names an ILC run when its JSON does not).

    Returns
    -------
    list of Comparison
    """
    out: list[Comparison] = []
    for obj in data.values():
        # The seeds' figures are for their own arms: another arm's run has nothing to match.
        if not isinstance(obj, dict) or obj.get("arm", "scara") not in SEED_ARMS:
            continue
        if "design" in obj and ("learning" in obj or "robustness" in obj):
            out.append(_rho(lookup(obj, "design.spectral_radius")))
            for m, r in (obj.get("robustness") or {}).items():
                out.append(_eps(m, r.get("eps_x"), lookup(r, "audit.eps_unstable")))
            for law, r in (obj.get("learning") or {}).items():
                w = r.get("window_max_m_cycles31_40")
                out.append(
                    _rc_errors(
                        law, r.get("pick_error_m_cycle40"), r.get("place_error_m_cycle40"), w
                    )
                )
                out.append(
                    _recovery(
                        law,
                        r.get("open_loop_cycles_to_recover"),
                        r.get("open_loop_predicted_cycles_to_recover"),
                        r.get("recovery_radius_m"),
                    )
                )
        elif obj and all(isinstance(v, dict) and "rms_error_m" in v for v in obj.values()):
            for name, r in obj.items():
                out += _ilc_comparisons(name, r)
        elif "parametrization" in obj and "spectral_radius" in obj:
            out.append(_rho(obj.get("spectral_radius")))
        elif "eps_x" in obj and "method" in obj:
            out.append(_eps(obj["method"], obj.get("eps_x"), lookup(obj, "audit.eps_unstable")))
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
                )
            )
        elif "rms_error_m" in obj and "final_over_initial" in obj:
            out += _ilc_comparisons(obj.get("path") or folder_name, obj, folder_name)
    return out


def _ilc_comparisons(name: str, r: dict, folder_name: str = "") -> list[Comparison]:
    method = _ilc_method(folder_name or name, r)
    out = []
    if "singular" in name or "singular" in folder_name:
        if "min_manipulability" in r:
            out.append(_singular(folder_name or name, r["min_manipulability"]))
    else:
        out.append(_ilc(name, r.get("final_over_initial"), method, len(r.get("rms_error_m") or [])))
    return out
