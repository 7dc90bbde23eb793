"""Learning that stays converged: the ILC laws for 200 trials on three plants.

Seed 002's examples ``straight`` (eq. 31) and ``parabola`` (eq. 32) on the 3R arm
(data 28–29), learned with each law on

* ``nominal``: the plant is the model (``repetita learn ilc`` without ``--plant``);
* ``mismatched``: ``benchmarks/data/deluca3r_ilc_plant.toml``, link masses and inertias
  ±10 % (the model-based laws keep linearising the nominal arm);
* ``noisy``: ``benchmarks/data/deluca3r_ilc_noisy.toml``, the mismatched arm on MuJoCo with
  a 1 kHz digital feedback that reads quantised encoders with white noise of 1e-4 rad
  (drawn anew every trial), a filtered differenced velocity and one step of delay.

Two more plants take the noisy one apart (not run by default): ``mujoco``, the mismatched
arm on MuJoCo with the feedback reading the true state, and ``encoders``, the same with the
quantised, delayed encoders but no white noise.

Per run it prints the RMS error over trial 1's at trials 10, 50 and the last, the smallest
ratio and its trial, the non-repeatable part of the error (the learned feedforward replayed
``--repeats`` times: RMS of each trial's path error about their mean, over trial 1's RMS;
0 on a deterministic plant), the window's figures (last ``--window`` trials: median, max,
trend per trial, burst, growth; :func:`repetita.settled.judge_window` as ``run_ilc``
applies it), the verdict, how many of all the windows of the run (each full window from
trials 11–20 on, judged the same way) burst and grow, the band of the ratio after trial
20, and the largest joint torque |τ| over all trials and over the last one. The laws are
the two that docs/ilc.md recommends, ``norm-optimal`` and ``deluca-designed``, and the
seed's ``deluca`` (eq. 19, data 30) for comparison.

``--diagnose`` takes the noisy plant's floor apart instead (docs/ilc.md, "Over 200 trials"):
how much a small constant change of the feedforward moves a trial with and without the
encoders; over trials 51–80 of each recommended law on the encoder plant, the part of the
error that repeats and the part that changes from trial to trial, with the share of the
latter's power below 2 Hz and the time where it is largest; the same for
``deluca-designed`` with the encoders changed one part at a time (no quantisation, ten times
finer, no delay); and the gain with which
``deluca-designed`` passes a disturbance that is new every trial, on the loop of eq. 26 at
q0.

Run: ``python benchmarks/bench_ilc_long.py [--trials 200] [--laws deluca,deluca-designed,
norm-optimal] [--plants nominal,mismatched,noisy] [--examples straight,parabola]
[--json OUT.json] [--diagnose]``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from repetita.config import load_toml
from repetita.errors import InputError
from repetita.ilc.run import METHODS, run_ilc
from repetita.models import deluca3r
from repetita.paths import example_path
from repetita.plants.factory import make_ilc_plant
from repetita.plants.ilc_params import ILCPlantParams, ilc_plant_params_from_mapping
from repetita.settled import DEFAULT_WINDOW, judge_window

DATA = Path(__file__).resolve().parent / "data"

#: The plant files of the long runs; ``None`` is the model itself.
PLANT_FILES = {
    "nominal": None,
    "mismatched": DATA / "deluca3r_ilc_plant.toml",
    "noisy": DATA / "deluca3r_ilc_noisy.toml",
}

#: Plants that take ``noisy`` apart: what it is without the noise, and without the sensor.
DIAGNOSTIC = ("mujoco", "encoders")

#: Trials at which the RMS ratio is printed (and the last one).
MILESTONES = (10, 50)


def plant_params(name: str) -> ILCPlantParams | None:
    """The settings of plant ``name`` (:data:`PLANT_FILES`, :data:`DIAGNOSTIC`).

    The files are read as ``repetita learn ilc --plant`` reads them; the diagnostic plants
    are the noisy one with its sensor changed.
    """
    if name in DIAGNOSTIC:
        noisy = plant_params("noisy")
        sensor = None if name == "mujoco" else dataclasses.replace(noisy.sensor, position_noise=0)
        return dataclasses.replace(noisy, sensor=sensor)
    path = PLANT_FILES[name]
    return None if path is None else ilc_plant_params_from_mapping(load_toml(path), str(path))


def non_repeatable(plant, feedforward: np.ndarray, repeats: int) -> float:
    """RMS of the path error about its mean over ``repeats`` trials of one feedforward, m.

    Parameters
    ----------
    plant : RedundantArmPlant or MujocoRedundantPlant
        A plant with a noisy sensor draws new noise every trial; any other repeats itself.
    feedforward : ndarray, shape (N, 2)
        Task-frame feedforward force, N.
    repeats : int
        Trials run, at least 2.

    Returns
    -------
    float
        The part of the error that no learning from past trials can remove.
    """
    errs = np.array([plant.run(feedforward, index=k).extras["path_error"] for k in range(repeats)])
    return float(np.sqrt(np.mean(np.sum((errs - errs.mean(axis=0)) ** 2, axis=2))))


def long_run(
    example: str, plant: str, law: str, trials: int, window: int, repeats: int = 10
) -> dict:
    """One run of ``law`` for ``trials`` trials, and its figures.

    Parameters
    ----------
    example : {"straight", "parabola"}
        Seed 002's example path.
    plant : str
        A key of :data:`PLANT_FILES`.
    law : str
        A method of :data:`repetita.ilc.run.METHODS`.
    trials, window : int
        Trials run, and the last ones judged.
    repeats : int
        Replays of the learned feedforward for :func:`non_repeatable` (after the run).

    Returns
    -------
    dict
        ``ratio`` (RMS error over trial 1's per trial, shape (trials,)), ``tangential`` and
        ``normal`` (the same per task component), ``rms_first_m``, ``window`` (the verdict's
        dict), ``windows_judged`` / ``windows_bursting`` / ``windows_growing`` (every
        window of ``window`` trials from trials ``window + 1``–``2 window`` on, counted),
        ``band`` (smallest and largest ratio after trial ``2 window``),
        ``max_abs_torque_nm`` (per joint, over all trials) and ``max_abs_torque_last_nm``
        (last trial), ``non_repeatable`` (over trial 1's RMS),
        ``wall_s`` (building the law and the run, not the replays).
    """
    t0 = time.perf_counter()
    p = make_ilc_plant(deluca3r(), example_path(example), params=plant_params(plant))
    r = run_ilc(p, law, trials, window=window)
    wall = time.perf_counter() - t0
    first = float(r.rms_error[0])
    spread = non_repeatable(p, r.history.feedforward, repeats)
    ratio = r.rms_error / first
    # Every full window from trials w+1..2w on, judged as run_ilc judges the last one.
    cuts = [judge_window(ratio[:k], window=window) for k in range(2 * window, ratio.size + 1)]
    peak = np.max([np.max(np.abs(tr.extras["torques"]), axis=0) for tr in r.history.trials], 0)
    return {
        "example": example,
        "plant": plant,
        "law": law,
        "trials": len(r.rms_error),
        "rms_first_m": first,
        "ratio": ratio.tolist(),
        "windows_judged": len(cuts),
        "windows_bursting": sum(v.bursting for v in cuts),
        "windows_growing": sum(v.growing for v in cuts),
        "band": [float(ratio[2 * window :].min()), float(ratio[2 * window :].max())]
        if ratio.size > 2 * window
        else None,
        "tangential": (r.rms_tangential / first).tolist(),
        "normal": (r.rms_normal / first).tolist(),
        "window": r.verdict.to_dict("ratio"),
        "success": bool(r.success),
        "message": r.message,
        "max_abs_torque_nm": peak.tolist(),
        "max_abs_torque_last_nm": r.max_abs_input.tolist(),
        "non_repeatable": spread / first,
        "wall_s": wall,
    }


def sensitivity(plant, dv: float) -> float:
    """RMS change of a trial without learning when the feedforward moves by ``dv``, m.

    Parameters
    ----------
    plant : RedundantArmPlant or MujocoRedundantPlant
    dv : float
        Constant added to every sample and direction of the zero feedforward, N.

    Returns
    -------
    float
    """
    ff = plant.initial_feedforward()
    e0 = plant.run(ff).extras["path_error"]
    e1 = plant.run(ff + dv).extras["path_error"]
    return float(np.sqrt(np.mean(np.sum((e1 - e0) ** 2, axis=1))))


def spread(
    example: str, plant: str | ILCPlantParams, law: str, trials: int = 80, last: int = 30
) -> dict:
    """The repeating and the changing part of the error over the last ``last`` trials.

    Parameters
    ----------
    example, law : str
        As for :func:`long_run`.
    plant : str or ILCPlantParams
        A plant's name, as for :func:`long_run`, or its settings.
    trials, last : int
        Trials run, and the last ones looked at.

    Returns
    -------
    dict
        ``repeatable`` (RMS of the mean error over the ``last`` trials) and ``changing``
        (RMS about that mean), both over trial 1's RMS; ``low`` (share of the changing part's
        power below 2 Hz, per task direction); ``t_max`` (s, where its spread is largest).
    """
    params = plant_params(plant) if isinstance(plant, str) else plant
    p = make_ilc_plant(deluca3r(), example_path(example), params=params)
    r = run_ilc(p, law, trials)
    e = np.array([tr.extras["path_error"] for tr in r.history.trials[-last:]])
    mean = e.mean(axis=0)
    dev = e - mean
    power = (np.abs(np.fft.rfft(dev, axis=1)) ** 2).mean(axis=0)
    low = np.fft.rfftfreq(e.shape[1], p.dt) < 2.0
    per_sample = np.sqrt(np.sum(dev**2, axis=2)).mean(axis=0)
    first = r.rms_error[0]
    return {
        "repeatable": float(np.sqrt(np.mean(np.sum(mean**2, axis=1))) / first),
        "changing": float(np.sqrt(np.mean(np.sum(dev**2, axis=2))) / first),
        "low": (power[low].sum(axis=0) / power.sum(axis=0)).tolist(),
        "t_max": float(p.t[np.argmax(per_sample)]),
    }


def noise_gain(example: str) -> tuple[np.ndarray, np.ndarray]:
    """Gain of ``deluca-designed`` on a disturbance new every trial, per frequency.

    On the loop of eq. 26 at q0 (the nominal model), with T = W⁽ⁿ⁾(β̂ − α̂w) the per-trial
    factor and W⁽ⁿ⁾α̂w what the learning feeds back of the disturbance, a disturbance
    white from trial to trial reaches the learned signal with the gain
    (1 + |W⁽ⁿ⁾α̂w|² / (1 − |T|²))^½.

    Parameters
    ----------
    example : str
        Seed 002's example path.

    Returns
    -------
    omega : ndarray, shape (K,)
        rad/s, up to Nyquist.
    gain : ndarray, shape (K, 2)
        Per task direction (tangential, normal).
    """
    from repetita.ilc.convergence import convergence_analysis
    from repetita.ilc.loop import linearised_loop
    from repetita.ilc.run import make_learner

    p = make_ilc_plant(deluca3r(), example_path(example))
    loop = linearised_loop(p.arm, p.gains, p.q0, p.phi_ref[0])
    ca = convergence_analysis(loop, make_learner("deluca-designed", p), p.dt)
    fed = ca.smoothing[:, None] * ca.alpha * ca.w
    return ca.omega, np.sqrt(1 + np.abs(fed) ** 2 / (1 - np.abs(ca.filtered) ** 2))


def diagnose(examples) -> None:
    """Print the figures that take the noisy plant's floor apart (see the module doc)."""
    for name in ("mujoco", "encoders"):
        p = make_ilc_plant(deluca3r(), example_path(examples[0]), params=plant_params(name))
        moved = ", ".join(f"{dv:g} N: {sensitivity(p, dv):.2e} m" for dv in (1e-6, 1e-4, 1e-2))
        print(f"{examples[0]}, {name}: a constant change of v moves the trial by {moved}")
    for law in ("deluca-designed", "norm-optimal"):
        s = spread(examples[0], "encoders", law)
        low = "/".join(f"{v:.2f}" for v in s["low"])
        print(
            f"{examples[0]}, encoders, {law}, trials 51-80: repeatable {s['repeatable']:.1e}, "
            f"changing {s['changing']:.1e} of trial 1; below 2 Hz {low} (tangential/normal) "
            f"of the changing part's power; largest at t = {s['t_max']:.3f} s"
        )
    # Which part of the sensor: no quantisation, ten times finer, no delay.
    enc = plant_params("encoders")
    for label, change in (
        ("encoders without quantisation", {"counts_per_rev": 0}),
        ("encoders of 20000 counts", {"counts_per_rev": 20000}),
        ("encoders without delay", {"delay": 0}),
    ):
        sensor = dataclasses.replace(enc.sensor, **change)
        s = spread(examples[0], dataclasses.replace(enc, sensor=sensor), "deluca-designed")
        print(
            f"{examples[0]}, {label}, deluca-designed, trials 51-80: repeatable "
            f"{s['repeatable']:.1e}, changing {s['changing']:.1e} of trial 1"
        )
    for example in examples:
        omega, gain = noise_gain(example)
        k = gain.argmax(axis=0)
        print(
            f"{example}: deluca-designed passes a new disturbance with gain at most "
            f"{gain.max(axis=0).round(2)} at {omega[k].round(1)} rad/s (tangential, normal)"
        )


def row(run: dict) -> str:
    """One line of the table: milestones, smallest ratio, window, verdict, torques."""
    ratio = np.asarray(run["ratio"])
    n = ratio.size
    at = " ".join(f"{ratio[k - 1]:8.1e}" if k <= n else f"{'-':>8}" for k in (*MILESTONES, n))
    best = int(np.argmin(ratio))
    w = run["window"]
    state = (
        "bursting" if w["bursting"] else "growing" if w["growing"] else
        "converged" if w["converged"] else "not within"
    )  # fmt: skip
    band = "-" if run["band"] is None else "{:.1e}-{:.1e}".format(*run["band"])
    counts = f"{run['windows_bursting']}/{run['windows_growing']}/{run['windows_judged']}"
    torque = "/".join(f"{v:.1f}" for v in run["max_abs_torque_nm"])
    last = "/".join(f"{v:.1f}" for v in run["max_abs_torque_last_nm"])
    return (
        f"{run['example']:9s} {run['plant']:10s} {run['law']:15s} {at} "
        f"{ratio[best]:8.1e} @{best + 1:<4d} {run['non_repeatable']:8.1e} "
        f"{w['median_ratio']:8.1e} {w['max_ratio']:8.1e} "
        f"{w['trend_ratio_per_pass']:+9.1e} {state:10s} {counts:>11s} {band:15s} "
        f"{torque:16s} {last:16s} "
        f"{run['wall_s']:6.1f}"
    )


def header(trials: int) -> str:
    """The table's column names."""
    cols = " ".join(f"{'t' + str(k):>8}" for k in (*MILESTONES, trials))
    return (
        f"{'example':9s} {'plant':10s} {'law':15s} {cols} {'smallest':>8} {'@':5s} {'non-rep':>8} "
        f"{'w median':>8} {'w max':>8} {'w trend':>9} {'verdict':10s} {'burst/grow':>11s} "
        f"{'band':15s} "
        f"{'max|tau| all Nm':16s} {'max|tau| last Nm':16s} {'wall s':>6}"
    )


def _names(text: str, known, what: str) -> list[str]:
    """The comma-separated ``text`` as a list, each one of ``known``; else InputError."""
    names = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in names if s not in known]
    if bad or not names:
        raise InputError(f"unknown {what} {', '.join(bad) or '(none)'} (known: {', '.join(known)})")
    return names


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--window", type=int, default=DEFAULT_WINDOW)
    ap.add_argument("--laws", default="deluca,deluca-designed,norm-optimal")
    ap.add_argument("--plants", default="nominal,mismatched,noisy")
    ap.add_argument("--examples", default="straight,parabola")
    ap.add_argument("--repeats", type=int, default=10, help="replays for the non-repeatable part")
    ap.add_argument("--json", type=Path, help="write every run's figures per trial here")
    ap.add_argument("--diagnose", action="store_true", help="take the noisy plant's floor apart")
    args = ap.parse_args(argv)
    if args.trials < 2 or args.window < 1 or args.repeats < 2:
        print(
            "error: --trials and --repeats must be at least 2, --window at least 1", file=sys.stderr
        )
        return 2
    try:
        laws = _names(args.laws, METHODS, "law")
        plants = _names(args.plants, (*PLANT_FILES, *DIAGNOSTIC), "plant")
        examples = _names(args.examples, ("straight", "parabola"), "example")
        for name in plants:
            plant_params(name)  # a bad plant file stops here, before any run
    except InputError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    if args.diagnose:
        diagnose(examples)
        print(f"total wall {time.perf_counter() - t0:.0f} s")
        return 0
    print(header(args.trials))
    runs = []
    for example in examples:
        for plant in plants:
            for law in laws:
                runs.append(long_run(example, plant, law, args.trials, args.window, args.repeats))
                print(row(runs[-1]), flush=True)
    print(f"total wall {time.perf_counter() - t0:.0f} s")
    if args.json is not None:
        args.json.write_text(json.dumps(runs, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
