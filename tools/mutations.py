"""The mutation check: does the suite fail when a realistic bug is put into the code?

Run: ``python tools/mutations.py`` (all mutations), ``--only NAME …`` for some,
``--list`` to see the table, ``--jobs 2`` to run two at a time.

Each mutation is one exact text replacement ``(file, old, new)``, written as a
bug a developer could plausibly make: a sign, a factor, an index one off, a
term left out. For each, the tree (``src/``, ``tests/``, ``docs/``,
``examples/`` and ``pyproject.toml``) is copied to a temporary folder, the
replacement is applied there, and the mutation's fast test subset runs on the
copy (``PYTHONPATH`` points at the copy's ``src/``, so the working tree is
never touched). A mutation is *killed* when that subset fails and *survives*
when it passes. Before any mutation the same subsets run on the unmutated
copy, which must pass: otherwise every mutation would look killed.

The ``core`` mutations (models, floquet, robust, design, learning) must all be
killed: the script exits 1 when one survives. Mutations elsewhere are listed
too; a survivor there is reported with the reason given in
``docs/architecture.md`` ("Test tiers and the mutation check").

An ``old`` text that is not found exactly once in its file is an error (exit
2): the table has gone stale with the code and must be updated, not skipped.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COPIED = ("src", "tests", "docs", "examples", "pyproject.toml", "README.md")


@dataclass(frozen=True)
class Mutation:
    """One bug: replace ``old`` by ``new`` in ``path``; ``tests`` must then fail."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]
    core: bool = True


def _m(name, path, old, new, *tests, core=True):
    return Mutation(name, path, old, new, tuple(tests), core)


# -- test subsets -------------------------------------------------------------------------------
T_FLOQUET = ("tests/invariants/test_floquet.py", "tests/unit/test_floquet_expm.py")
T_MODELS = ("tests/unit/test_models.py", "tests/invariants/test_engines.py")
T_ROBUST = (
    "tests/invariants/test_robust_soundness.py",
    "tests/invariants/test_robust_audit.py",
    "tests/unit/test_robust_certificate.py",
)
T_DESIGN = ("tests/invariants/test_design_surrogate.py", "tests/published/test_design_seed.py")
T_ILC = (
    "tests/published/test_ilc_deluca_examples.py",
    "tests/published/test_ilc_convergence.py",
    "tests/unit/test_ilc_filters.py",
)
T_RC = (
    "tests/published/test_rc_seed000_learning.py",
    "tests/invariants/test_rc_reference.py",
)

# -- the numeric core, except learning ----------------------------------------------------------
FLOQUET = "src/repetita/floquet.py"
PLANAR = "src/repetita/models/planar.py"
PARAMS = "src/repetita/models/params.py"
CERT = "src/repetita/robust/certificate.py"
AUDIT = "src/repetita/robust/audit.py"
UNC = "src/repetita/robust/uncertainty.py"
SPECTRAL = "src/repetita/design/spectral.py"

CORE = [
    _m("magnus-commutator-sign", FLOQUET, "(A2 @ A1 - A1 @ A2)", "(A1 @ A2 - A2 @ A1)", *T_FLOQUET),
    _m(
        "magnus-gauss-node",
        FLOQUET,
        "ga = t0 + h * (0.5 - _SQ3 / 6)",
        "ga = t0 + h * (0.5 - _SQ3 / 3)",
        *T_FLOQUET,
    ),
    _m(
        "transition-product-order",
        FLOQUET,
        "Phi[k + 1] = S @ Phi[k]",
        "Phi[k + 1] = Phi[k] @ S",
        *T_FLOQUET,
    ),
    _m(
        "expm-taylor-coefficient",
        FLOQUET,
        "E = eye + (X @ E) / k",
        "E = eye + (X @ E) / (k + 1)",
        *T_FLOQUET,
    ),
    _m(
        "expm-one-squaring-short",
        FLOQUET,
        "for _ in range(s):",
        "for _ in range(s - 1):",
        *T_FLOQUET,
    ),
    _m(
        "rest-step-half-length",
        FLOQUET,
        "omega[constant] = Am * hh[constant]",
        "omega[constant] = 0.5 * Am * hh[constant]",
        *T_FLOQUET,
    ),
    _m(
        "periodic-interpolation-weights-swapped",
        FLOQUET,
        "return (1 - w) * vals[idx] + w * vals[idx + 1]",
        "return w * vals[idx] + (1 - w) * vals[idx + 1]",
        *T_FLOQUET,
        "tests/invariants/test_robust_audit.py",
    ),
    _m(
        "mass-matrix-without-link-inertia",
        PLANAR,
        "M += lk.mass * (Jc.T @ Jc) + lk.inertia * (Jphi.T @ Jphi)",
        "M += lk.mass * (Jc.T @ Jc)",
        *T_MODELS,
    ),
    _m(
        "spring-energy-without-half",
        PLANAR,
        "V += 0.5 * lk.stiffness * (q[i] - lk.rest_angle) ** 2",
        "V += lk.stiffness * (q[i] - lk.rest_angle) ** 2",
        *T_MODELS,
    ),
    _m(
        "centre-of-mass-at-link-end",
        PLANAR,
        "coms.append(joints[-1] + lk.com * e)",
        "coms.append(joints[-1] + lk.length * e)",
        *T_MODELS,
    ),
    _m(
        "damping-sign-in-drift",
        PLANAR,
        "cs.vertcat(qdot, -dHdq - damp(qdot))",
        "cs.vertcat(qdot, -dHdq + damp(qdot))",
        *T_MODELS,
    ),
    _m(
        "damping-sign-in-inverse-dynamics",
        PLANAR,
        "return pdot + dHdq_at + damp(qd)",
        "return pdot + dHdq_at - damp(qd)",
        *T_MODELS,
    ),
    _m(
        "back-emf-kt-not-squared",
        PARAMS,
        "return self.kt**2 * self.gear**2 / self.resistance",
        "return self.kt * self.gear**2 / self.resistance",
        *T_MODELS,
    ),
    _m("relative-angles-not-summed", PLANAR, "acc = acc + q[i]", "acc = q[i]", *T_MODELS),
    _m(
        "c4-at-half-the-vertices",
        CERT,
        "eps = np.minimum(plus.min(axis=0), minus.min(axis=0))",
        "eps = plus.min(axis=0)",
        *T_ROBUST,
    ),
    _m(
        "lyapunov-trapezoid-weight",
        CERT,
        "@ kron[k] + 0.5 * h[k] * Qf[:, k]",
        "@ kron[k] + h[k] * Qf[:, k]",
        *T_ROBUST,
    ),
    _m(
        "stein-equation-transpose",
        CERT,
        "lhs = np.eye(nn) - np.kron(PhiT, PhiT).T",
        "lhs = np.eye(nn) - np.kron(PhiT, PhiT)",
        *T_ROBUST,
    ),
    _m(
        "definiteness-tests-the-largest-eigenvalue",
        CERT,
        "ok = w[:, 0] > _DEFINITE_RTOL * scale",
        "ok = w[:, -1] > _DEFINITE_RTOL * scale",
        *T_ROBUST,
    ),
    _m(
        "vertex-signs-all-positive",
        UNC,
        "return np.hstack([np.ones((rest.shape[0], 1)), rest])",
        "return np.hstack([np.ones((rest.shape[0], 1)), np.abs(rest)])",
        *T_ROBUST,
    ),
    _m(
        "audit-misses-a-vertex",
        AUDIT,
        'indexing="ij")).reshape(m, -1).T\n',
        'indexing="ij")).reshape(m, -1).T[:-1]\n',
        *T_ROBUST,
    ),
    _m(
        "audit-vertices-without-bounds",
        AUDIT,
        "if c.rho(eps * s * b) >= 1.0]",
        "if c.rho(eps * s) >= 1.0]",
        *T_ROBUST,
    ),
    _m(
        "surrogate-exponent-not-a-power-of-two",
        SPECTRAL,
        "return cs.log(cs.sumsqr(P)) / (2.0 * 2**squarings)",
        "return cs.log(cs.sumsqr(P)) / (2.0 * squarings)",
        *T_DESIGN,
    ),
    _m(
        "surrogate-value-root",
        SPECTRAL,
        "** (1.0 / k))",
        "** (0.5 / k))",
        *T_DESIGN,
    ),
]

# -- learning: one table, so that a move of these files is one edit per row ---------------------
# (file, name, old, new, tests)
LEARNING_TABLE = [
    (
        "src/repetita/ilc/laws.py",
        "eq19-memory-filter-left-out",
        "v = learned + self.beta.apply(trial.feedforward)",
        "v = learned + trial.feedforward",
        T_ILC,
    ),
    (
        "src/repetita/ilc/filters.py",
        "eq30-gain-halved",
        "    gain: float = 0.5\n",
        "    gain: float = 0.25\n",
        T_ILC,
    ),
    (
        "src/repetita/ilc/filters.py",
        "wcam-response-without-the-2",
        "return (a[0] + 2.0 * cos @ a[1:]) / (2 * self.order + 1)",
        "return (a[0] + cos @ a[1:]) / (2 * self.order + 1)",
        (*T_ILC, "tests/unit/test_ilc_filter_design.py"),
    ),
    (
        "src/repetita/ilc/filters.py",
        "tustin-zero-sign",
        "b = self.gain * np.array([cz + 1.0, 1.0 - cz]) / d",
        "b = self.gain * np.array([cz + 1.0, cz - 1.0]) / d",
        T_ILC,
    ),
    (
        "src/repetita/ilc/filters.py",
        "lead-lag-recursion-sign",
        "y[i] = b0 * x[i] + b1 * x_prev - a1 * y_prev",
        "y[i] = b0 * x[i] + b1 * x_prev + a1 * y_prev",
        T_ILC,
    ),
    (
        "src/repetita/ilc/filters.py",
        "lead-one-sample-more",
        "return round(self.lead / dt)",
        "return round(self.lead / dt) + 1",
        T_ILC,
    ),
    (
        "src/repetita/ilc/laws.py",
        "advance-delays-instead",
        "return np.concatenate([x[k:], np.repeat(x[-1:], k, axis=0)], axis=0)",
        "return np.concatenate([np.repeat(x[:1], k, axis=0), x[:-k]], axis=0)",
        ("tests/unit/test_ilc_learners.py", "tests/published/test_ilc_convergence.py"),
    ),
    (
        "src/repetita/cycle_samples.py",
        "rc-reference-one-sample-late",
        "q, qd, _ = cycle.joint_at(t)\n    return t, np.hstack([q, qd])",
        "q, qd, _ = cycle.joint_at(t + dt)\n    return t, np.hstack([q, qd])",
        T_RC,
    ),
    (
        "src/repetita/rc/seed_law.py",
        "seed-gain-schedule-one-cycle-late",
        "a = self.alpha(trial.index + 1, len(e))",
        "a = self.alpha(trial.index, len(e))",
        T_RC,
    ),
    (
        "src/repetita/rc/run.py",
        "model-law-without-delay-compensation",
        "law, cycle, plant.dt, delay=plant.params.sensor.delay, gains=gains, settings=settings",
        "law, cycle, plant.dt, delay=0, gains=gains, settings=settings",
        T_RC,
    ),
    (
        "src/repetita/rc/seed_law.py",
        "seed-d-term-sign",
        "du += apply_window(e - self._last_error, self.window)",
        "du += apply_window(self._last_error - e, self.window)",
        T_RC,
    ),
    (
        "src/repetita/signals/windows.py",
        "window-runs-backwards",
        "start = (first + i) % n",
        "start = (first - i) % n",
        (*T_RC, "tests/unit/test_rc_windows.py"),
    ),
    (
        "src/repetita/rc/identify.py",
        "identification-delay-sign",
        "q = np.roll(np.asarray(q_meas, float), -delay, axis=0)",
        "q = np.roll(np.asarray(q_meas, float), delay, axis=0)",
        T_RC,
    ),
]
LEARNING = [_m(name, path, old, new, *tests) for path, name, old, new, tests in LEARNING_TABLE]

# -- outside the core: the bugs in the CLI, the report, cycles and sweeps ---------------
ELSEWHERE = [
    _m(
        "resampled-n-plus-one-samples",
        "src/repetita/cycles.py",
        "t = np.arange(n_samples) * (self.period / n_samples)",
        "t = np.arange(n_samples + 1) * (self.period / (n_samples + 1))",
        "tests/invariants/test_cycle_resampling.py",
        core=False,
    ),
    _m(
        "learn-rc-prints-metres-as-mm",
        "src/repetita/cli/learn_rc.py",
        'f"{1e3 * result.pick_error[k]:.2f}",\n            f"{1e3 * result.place_error[k]:.2f}",',
        'f"{result.pick_error[k]:.2f}",\n            f"{result.place_error[k]:.2f}",',
        "tests/invariants/test_shown_numbers.py::test_learn_rc_table_equals_the_json_in_mm",
        core=False,
    ),
    _m(
        "report-radius-in-metres-as-mm",
        "src/repetita/report/tables.py",
        'r.num("open_loop.recovery_radius.radius_m", ".2f", 1e3)',
        'r.num("open_loop.recovery_radius.radius_m", ".2f")',
        "tests/invariants/test_shown_numbers.py::test_report_cells_equal_the_json_at_the_labels_scale",
        core=False,
    ),
    _m(
        "sweep-key-without-the-base-file",
        "src/repetita/sweep/spec.py",
        '"base": {k: v for k, v in self.base.items() if k != "name"},\n            "task": task,',
        '"base": {k: v for k, v in self.base.items() if k not in ("name", "text")},\n'
        '            "task": task,',
        "tests/invariants/test_sweep_keys.py",
        core=False,
    ),
]

MUTATIONS = CORE + LEARNING + ELSEWHERE


# -- running ------------------------------------------------------------------------------------
def _copy_tree(dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", "*.egg-info")
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, dest / name)


def _apply(tree: Path, mut: Mutation) -> None:
    path = tree / mut.path
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace(mut.old, mut.new, 1), encoding="utf-8")


def check_table(mutations) -> list[str]:
    """Each ``old`` must occur exactly once in its file and differ from ``new``."""
    problems = []
    for mut in mutations:
        path = ROOT / mut.path
        if not path.exists():
            problems.append(f"{mut.name}: no file {mut.path}")
            continue
        count = path.read_text(encoding="utf-8").count(mut.old)
        if count != 1 or mut.old == mut.new:
            problems.append(f"{mut.name}: the old text occurs {count} times in {mut.path}")
        for test in mut.tests:
            if not (ROOT / test.split("::")[0]).exists():
                problems.append(f"{mut.name}: no test file {test}")
    return problems


def _pytest(tree: Path, tests, timeout: float) -> tuple[int | None, str]:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), MPLBACKEND="Agg")
    env.pop("CI", None)
    cmd = [sys.executable, "-m", "pytest", "-o", "addopts=", "-q", "-x", "-p", "no:cacheprovider"]
    try:
        proc = subprocess.run(
            [*cmd, *tests], cwd=tree, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return None, "timeout"
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    return proc.returncode, lines[-1] if lines else proc.stderr.strip()[-200:]


def run_one(mut: Mutation, timeout: float) -> tuple[Mutation, str, str, float]:
    """``(mutation, outcome, pytest's last line, seconds)``; outcome killed/survived/error."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="repetita-mut-") as tmp:
        tree = Path(tmp)
        _copy_tree(tree)
        _apply(tree, mut)
        code, last = _pytest(tree, mut.tests, timeout)
    if code is None:
        outcome = "killed"  # a mutation that makes the tests hang is caught too
    elif code == 1:
        outcome = "killed"
    elif code == 0:
        outcome = "survived"
    else:
        outcome = "error"  # collection error, usage error: not a verdict on the tests
    return mut, outcome, last, time.perf_counter() - start


def baseline(mutations, timeout: float) -> tuple[int | None, str]:
    """The union of the subsets on the unmutated copy (must pass)."""
    tests = sorted({t for m in mutations for t in m.tests})
    with tempfile.TemporaryDirectory(prefix="repetita-mut-") as tmp:
        tree = Path(tmp)
        _copy_tree(tree)
        return _pytest(tree, tests, timeout * 4)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run these mutations only")
    parser.add_argument("--list", action="store_true", help="print the table and stop")
    parser.add_argument("--jobs", type=int, default=1, help="mutations run at once (default 1)")
    parser.add_argument("--timeout", type=float, default=600.0, help="s per mutation")
    parser.add_argument("--no-baseline", action="store_true", help="skip the unmutated run")
    args = parser.parse_args(argv)
    chosen = MUTATIONS
    if args.only:
        known = {m.name for m in MUTATIONS}
        unknown = sorted(set(args.only) - known)
        if unknown:
            print(f"error: unknown mutation {unknown[0]!r} (see --list)", file=sys.stderr)
            return 2
        chosen = [m for m in MUTATIONS if m.name in args.only]
    problems = check_table(chosen)
    if problems:
        print("error: the mutation table is stale: " + "; ".join(problems), file=sys.stderr)
        return 2
    if args.list:
        for m in chosen:
            print(f"{'core' if m.core else 'other':5s} {m.name:45s} {m.path}")
        return 0
    if not args.no_baseline:
        code, last = baseline(chosen, args.timeout)
        if code != 0:
            print(f"error: the unmutated tree fails its tests ({last})", file=sys.stderr)
            return 2
        print(f"baseline: {last}", flush=True)
    results = []
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for mut, outcome, last, secs in pool.map(lambda m: run_one(m, args.timeout), chosen):
            results.append((mut, outcome))
            tier = "core" if mut.core else "other"
            print(f"{outcome:8s} {tier:5s} {mut.name:45s} {secs:5.0f} s  {last}", flush=True)
    errors = [m.name for m, o in results if o == "error"]
    core = [(m, o) for m, o in results if m.core]
    core_survivors = [m.name for m, o in core if o == "survived"]
    other_survivors = [m.name for m, o in results if not m.core and o == "survived"]
    print(
        f"core: {len(core) - len(core_survivors)} of {len(core)} killed, "
        f"{len(core_survivors)} survived"
        + (f" ({', '.join(core_survivors)})" if core_survivors else "")
    )
    if other_survivors:
        print("elsewhere survived: " + ", ".join(other_survivors))
    if errors:
        print("errors (no verdict): " + ", ".join(errors))
        return 2
    return 1 if core_survivors else 0


if __name__ == "__main__":
    sys.exit(main())
