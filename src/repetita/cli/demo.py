"""``repetita demo``: the whole seed-000 story on built-in defaults, in one folder.

``repetita demo`` designs the seed task's cycle (seed 000 §3.3), certifies and
audits its robustness (§2.3, Algorithm 1 and the optimised certificate),
learns its input by repetitive control on the realistic simulated arm (§2.4,
§3.4), and runs the learned input with the feedback off. ``repetita demo
redundant`` runs the three examples of seed 002. ``repetita demo payload``
runs the seed task with a 0.5 kg payload picked and placed
(:mod:`repetita.payload_demo`). ``repetita demo panda`` runs the Franka
Panda: a cycle designed within its torque, joint and speed limits,
certificates with audit, the model law on a mismatched simulated Panda and the
open-loop run (:mod:`repetita.panda_demo`).
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from pathlib import Path

from repetita.cli._common import console

__all__ = ["register"]

#: Parent of the default results folders, one per demonstration.
DEFAULT_OUTDIR = "repetita-out"


def register(sub) -> None:
    """Add the ``demo`` sub-command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita`` (from ``add_subparsers``); the new
        parser's ``func`` runs the command and returns the exit status.
    """
    p = sub.add_parser(
        "demo",
        help=f"run the built-in demonstration; results in {DEFAULT_OUTDIR}/scara, "
        f"{DEFAULT_OUTDIR}/redundant, {DEFAULT_OUTDIR}/payload or {DEFAULT_OUTDIR}/panda",
        description=(
            "scara: design the seed-000 pick-and-place cycle, certify and audit it, learn its "
            "input by repetitive control on a simulated arm with model errors, then run it "
            "open-loop. redundant: the three seed-002 examples of Cartesian ILC. payload: the seed "
            "task with a 0.5 kg payload picked and placed: hybrid Floquet analysis, certificate "
            "with the payload mass uncertain in [0, 1] kg, and the model law with the payload in "
            f"its model on the MuJoCo plant carrying it. panda: the Franka Panda (needs "
            "example-robot-data): a cycle designed within its torque, joint and speed limits, "
            "certificates with audit, the model law on a mismatched simulated Panda, the "
            "open-loop run. The results go to "
            f"{DEFAULT_OUTDIR}/scara, {DEFAULT_OUTDIR}/redundant, {DEFAULT_OUTDIR}/payload or "
            f"{DEFAULT_OUTDIR}/panda unless --outdir is given."
        ),
    )
    p.add_argument(
        "which",
        nargs="?",
        default="scara",
        choices=["scara", "redundant", "payload", "panda"],
        help="scara: the seed-000 pipeline (default); redundant: the seed-002 examples; "
        "payload: the seed task with a payload (needs the mujoco extra); panda: the Franka "
        "Panda (needs example-robot-data)",
    )
    p.add_argument(
        "--cycles",
        type=int,
        default=None,
        metavar="N",
        help="panda only: learning cycles (default 15)",
    )
    p.add_argument(
        "--outdir",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"folder for the results and manifest.json (default: {DEFAULT_OUTDIR}/WHICH, "
        "e.g. repetita-out/scara; earlier results there are replaced)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    """Run the chosen demonstration; returns the exit status."""
    from repetita.cli._common import open_results_folder
    from repetita.errors import InputError, needs_extra
    from repetita.outputs import check_output_dir

    out = Path(DEFAULT_OUTDIR, args.which) if args.outdir is None else Path(args.outdir)
    check_output_dir(out, "--outdir")
    cycles = getattr(args, "cycles", None)
    if cycles is not None and args.which != "panda":
        raise InputError(f"--cycles applies to demo panda, not demo {args.which}")
    if cycles is not None and not 1 <= cycles <= 200:
        raise InputError(f"--cycles must lie in 1 to 200, got {cycles}")
    # Missing extras are found before anything runs or is written.
    from importlib.util import find_spec

    if args.which == "payload" and find_spec("mujoco") is None:
        raise InputError(needs_extra("demo payload", "MuJoCo", "mujoco"))
    if args.which == "panda":
        from repetita.models.robot_data import example_robot_dir

        if example_robot_dir() is None or find_spec("pinocchio") is None:
            raise InputError(
                needs_extra("demo panda", "Pinocchio and example-robot-data", "urdf,robots")
            )
    # The index's title is built from the folder, so that `repetita report` gives the same.
    with open_results_folder(args, out) as folder:
        # Looked up at run time, so that each pipeline can be replaced in tests.
        runs = {"scara": _scara, "redundant": _redundant, "payload": _payload, "panda": _panda}
        if args.which == "panda":
            folder.status = runs["panda"](out, 15 if cycles is None else cycles)
        else:
            folder.status = runs[args.which](out)
    console(stderr=True).print(f"open {out / 'report.html'}")
    return folder.status


@contextmanager
def _design_progress():
    """A transient bar of IPOPT's iterations; yields the design's progress function."""
    from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

    from repetita.progress import stderr_progress

    with stderr_progress(
        TextColumn("  {task.description}"),
        BarColumn(bar_width=None),
        TextColumn("{task.fields[value]}"),
        TimeElapsedColumn(),
        transient=True,
    ) as bar:
        task_id = bar.add_task("iterations", total=None, value="")

        def report(it):
            # The evaluation stage reports no objective value (NaN): show the stage alone.
            value = it.stage if it.value != it.value else f"{it.stage}: objective {it.value:.4g}"
            bar.update(task_id, advance=1, value=value)

        yield report


def _stage(err, text):
    err.print(f"[bold cyan]▸[/bold cyan] {text}")


def _scara(out: Path) -> int:
    from repetita.design import default_task
    from repetita.io import save_figure, write_json
    from repetita.robust import certify
    from repetita.writers.design import run_design
    from repetita.writers.rc import run_repetitive_demo

    err = console(stderr=True)
    err.print(f"[bold]repetita demo[/bold]: the seed-000 pipeline -> {out}/")
    started = time.perf_counter()
    task = default_task()

    _stage(err, "design: minimise the spectral radius of the pick-and-place cycle (IPOPT)")
    with _design_progress() as report:
        design = run_design(task, out / "design", progress=report)
    if not design.success:
        err.print(f"design failed: {design.message}")
        return 1
    cycle = design.cycle

    from repetita.plots.robust import share_eps_scale

    robustness = {}
    for method in ("paper", "optimized"):
        _stage(err, f"certify: {method} certificate against joint stiffness errors, with audit")
        res = certify(cycle, task.uncertainty, method)
        robustness[method] = res
        write_json(out / "robustness" / f"{method}.json", res.to_dict())
    # One ε axis for both, so that the page compares them by eye.
    figures = {m: r.plot() for m, r in robustness.items()}
    share_eps_scale(list(figures.values()))
    for method, fig in figures.items():
        save_figure(fig, out / "robustness" / f"{method}.png")

    _stage(err, "learn: repetitive control on the simulated arm (seed law and model law)")
    learning = run_repetitive_demo(cycle, out / "learning", progress=True)
    elapsed = time.perf_counter() - started

    summary = _summary(design, robustness, learning, elapsed)
    write_json(out / "summary.json", summary)
    _table(summary)
    err.print(
        f"wrote design/, robustness/, learning/, summary.json and manifest.json to {out}/ "
        f"in {elapsed:.1f} s"
    )
    sound = all(r.sound is not False for r in robustness.values())
    return 0 if sound else 3


def _summary(design, robustness, learning, elapsed) -> dict:
    def at(arr, k):
        return float(arr[min(k, len(arr)) - 1]) if len(arr) else None

    rc = {}
    for law, res in learning.items():
        rc[law] = {
            "pick_error_m_cycle10": at(res.pick_error, 10),
            "place_error_m_cycle10": at(res.place_error, 10),
            "pick_error_m_cycle40": at(res.pick_error, 40),
            "place_error_m_cycle40": at(res.place_error, 40),
            # Judged over cycles 31–40, not on cycle 40 alone: (pick max, place max), m.
            "window_max_m_cycles31_40": (
                [float(res.pick_error[30:40].max()), float(res.place_error[30:40].max())]
                if len(res.pick_error) >= 40
                else None
            ),
            "window": None if res.verdict is None else res.verdict.to_dict("m"),
            "first_cycle_within_1mm_for_good": _settled_from(res),
            # The learned input's, and the largest over every learning cycle (V).
            "max_abs_input": [float(v) for v in res.max_abs_input],
            "max_abs_input_learning": [float(v) for v in res.max_abs_input_learning],
            "input_bound": None if res.input_bound is None else list(res.input_bound),
            "success": res.success,
            "open_loop_steady_error_m": res.steady_error,
            "open_loop_cycles_to_recover": res.cycles_to_recover,
            "open_loop_predicted_cycles_to_recover": res.predicted.cycles_to_recover,
            "recovery_radius_m": res.radius.radius,
            "recovery_radius_cycles": res.radius.cycles,
            "prediction_model": res.prediction_model,
            "message": res.message,
        }
    return {
        "design": design.to_dict(),
        "robustness": {m: r.to_dict() for m, r in robustness.items()},
        "learning": rc,
        "elapsed_s": elapsed,
    }


def _settled_from(res) -> int | None:
    """The 1-based cycle from which pick and place stay within 1 mm to the end, or None."""
    import numpy as np

    from repetita.recovery import cycles_to_recover

    k = cycles_to_recover(np.maximum(res.pick_error, res.place_error), 1e-3)
    return None if k is None else k + 1


def _table(summary: dict) -> None:
    from rich.table import Table

    from repetita.rc.result import model_words

    d = summary["design"]
    table = Table(title="seed-000 pipeline: SCARA pick and place")
    table.add_column("stage")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("seed 000", justify="right")
    table.add_row("design", "spectral radius", f"{d['spectral_radius']:.4f}", "0.70")
    table.add_row("", "max |u| [V]", ", ".join(f"{v:.3f}" for v in d["max_abs_input"]), "≤ 5")
    table.add_row("", "optimisation time", f"{d['elapsed_s']:.2f} s", "1 s")
    for method, r in summary["robustness"].items():
        audit = r["audit"] or {}
        eu = audit.get("eps_unstable")
        verdict = "sound" if r["sound"] else ("UNSOUND" if r["sound"] is False else "no audit")
        table.add_row(
            "certify",
            f"ε_x ({method})",
            f"{r['eps_x']:.4f} ({verdict})",
            "0.038" if method == "paper" else "",
        )
        table.add_row("", "audit: unstable at ε", "none found" if eu is None else f"{eu:.4f}", "")
    for law, r in summary["learning"].items():
        mm = 1e3
        table.add_row(
            "learn",
            f"{law} law: pick/place, cycle 10",
            f"{r['pick_error_m_cycle10'] * mm:.2f} / {r['place_error_m_cycle10'] * mm:.2f} mm",
            "",
        )
        table.add_row(
            "",
            f"{law} law: pick/place, cycle 40",
            f"{r['pick_error_m_cycle40'] * mm:.2f} / {r['place_error_m_cycle40'] * mm:.2f} mm",
            "10 / 25 mm" if law == "seed" else "",
        )
        w = r["window_max_m_cycles31_40"]
        if w is not None:
            table.add_row(
                "",
                f"{law} law: pick/place max over cycles 31–40",
                f"{w[0] * mm:.2f} / {w[1] * mm:.2f} mm",
                "10 / 25 mm" if law == "seed" else "",
            )
        table.add_row(
            "",
            f"{law} law: max |u| over all cycles [V]",
            ", ".join(f"{v:.3f}" for v in r["max_abs_input_learning"]),
            "≤ 5",
        )
        rec = r["open_loop_cycles_to_recover"]
        pred = r["open_loop_predicted_cycles_to_recover"]
        table.add_row(
            "open loop",
            f"{law} law: cycles until back within 1 mm (predicted)",
            ("not within the run" if rec is None else str(rec))
            + f" ({'more' if pred is None else pred})",
            "≈ 2",
        )
        table.add_row(
            "",
            f"{law} law: largest start at rest back within 1 mm in "
            f"{r['recovery_radius_cycles']} cycles ({model_words(r['prediction_model'])})",
            f"{r['recovery_radius_m'] * mm:.2f} mm",
            "",
        )
    console().print(table)


def _redundant(out: Path) -> int:
    from rich.table import Table

    from repetita.io import write_json
    from repetita.writers.ilc import run_redundant_demo

    err = console(stderr=True)
    err.print(f"[bold]repetita demo redundant[/bold]: the seed-002 examples -> {out}/")
    results = run_redundant_demo(out, trials=10, progress=True)
    write_json(out / "summary.json", results)
    table = Table(title="seed-002 examples: Cartesian ILC on the 3R arm (10 trials)")
    table.add_column("example")
    table.add_column("RMS error, trial 1", justify="right")
    table.add_column("trial 10", justify="right")
    table.add_column("ratio", justify="right")
    table.add_column("min H(q)", justify="right")
    for name, r in results.items():
        rms = r["rms_error_m"]
        table.add_row(
            name,
            f"{1e3 * rms[0]:.3g} mm",
            f"{1e3 * rms[-1]:.3g} mm",
            f"{r['final_over_initial']:.3g}",
            f"{r['min_manipulability']:.3f}",
        )
    console().print(table)
    err.print(f"wrote one folder per example, summary.json and manifest.json to {out}/")
    return 0


def _payload(out: Path) -> int:
    from rich.table import Table

    from repetita.payload_demo import DEMO_PAYLOAD, run_payload_demo

    err = console(stderr=True)
    err.print(
        f"[bold]repetita demo payload[/bold]: the seed task with {DEMO_PAYLOAD.mass:g} kg "
        f"picked and placed -> {out}/"
    )
    s = run_payload_demo(out, progress=True, stage=lambda text: _stage(err, text))
    if s["status"] == 1:
        err.print(f"design failed: {s['design']['message']}")
        return 1
    h, r, rc = s["hybrid"], s["robustness"]["optimized"], s["learning"]["model"]
    table = Table(title=f"seed task with a {DEMO_PAYLOAD.mass:g} kg payload")
    table.add_column("stage")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("design", "spectral radius (no payload)", f"{s['design']['spectral_radius']:.4f}")
    table.add_row("hybrid", "spectral radius with the payload", f"{h['spectral_radius']:.6f}")
    for m, rho in h["spectral_radius_at_mass_kg"].items():
        table.add_row("", f"  at {m} kg", f"{rho:.6f}")
    eu = (r["audit"] or {}).get("eps_unstable")
    verdict = {True: "sound", False: "UNSOUND", None: "no audit"}[r["sound"]]
    table.add_row("certify", "ε_x (optimized)", f"{r['eps_x']:.4f} ({verdict})")
    table.add_row("", "audit: unstable at ε", "none found" if eu is None else f"{eu:.4f}")
    for p in r["parameters"]:
        unit = "kg" if p["name"] == "payload_mass" else "Nm/rad"
        table.add_row("", f"  certified |{p['name']}|", f"{p['certified']:.4g} {unit}")
    lo, hi = s["certified_payload_mass_kg"]
    table.add_row("", "  certified payload mass", f"{lo:.3g} to {hi:.3g} kg")
    _learning_rows(table, rc, "model law with the payload on MuJoCo")
    console().print(table)
    err.print(
        f"wrote design/, hybrid/, robustness/, learning/, summary.json and manifest.json to "
        f"{out}/ in {s['elapsed_s']:.1f} s"
    )
    return s["status"]


def _learning_rows(table, rc: dict, law: str) -> None:
    """The learning and open-loop rows of a demo's table, in mm, from its summary."""
    mm = 1e3
    table.add_row(
        "learn",
        f"{law}: pick/place, cycle {rc['cycles']}",
        f"{rc['pick_error_m_last'] * mm:.3f} / {rc['place_error_m_last'] * mm:.3f} mm",
    )
    first = rc["first_cycle_within_1mm"]
    table.add_row("", "first cycle within 1 mm", "never" if first is None else str(first))
    rec, pred = rc["open_loop_cycles_to_recover"], rc["open_loop_predicted_cycles_to_recover"]
    table.add_row(
        "open loop",
        "cycles until back within 1 mm (predicted)",
        ("not within the run" if rec is None else str(rec))
        + f" ({'more' if pred is None else pred})",
    )


def _panda(out: Path, cycles: int = 15) -> int:
    from rich.table import Table

    from repetita.panda_demo import run_panda_demo

    err = console(stderr=True)
    err.print(f"[bold]repetita demo panda[/bold]: the Franka Panda -> {out}/")
    with _design_progress() as report:
        s = run_panda_demo(
            out,
            cycles=cycles,
            progress=True,
            stage=lambda text: _stage(err, text),
            design_progress=report,
        )
    d = s["design"]
    if not d["success"]:
        err.print(f"design failed: {d['message']}")
        return s["status"]
    table = Table(title="Franka Panda, designed pick and place")
    table.add_column("stage")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row(
        "design",
        f"spectral radius (Floquet), {d['iterations']} IPOPT iterations",
        f"{d['spectral_radius']:.4f}",
    )
    table.add_row("", "  quintic start", f"{d['quintic_spectral_radius']:.4f}")
    for method, r in s["robustness"].items():
        verdict = {True: "sound", False: "UNSOUND", None: "no audit"}[r["sound"]]
        eu = r["eps_unstable"]
        table.add_row(
            "certify", f"ε_x ({method}, {r['elapsed_s']:.0f} s)", f"{r['eps_x']:.4f} ({verdict})"
        )
        table.add_row("", "  audit: unstable at ε", "none found" if eu is None else f"{eu:.4f}")
    rc = s["learning"]
    _learning_rows(table, rc, "model law")
    console().print(table)
    err.print(
        f"wrote design/, robustness/, learning/, summary.json and manifest.json to {out}/ "
        f"in {s['elapsed_s']:.1f} s"
    )
    return s["status"]
