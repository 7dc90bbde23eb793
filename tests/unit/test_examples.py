"""The example scripts run and print sane figures (set ``REPETITA_RUN_EXAMPLES=1``).

Each script runs in a subprocess, as a new user would run it. They take
about 5–10 s and 1 s, so they are opt-in, as python-control's
``examples/run_examples.sh``: CI sets the variable.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

pytestmark = pytest.mark.skipif(
    os.environ.get("REPETITA_RUN_EXAMPLES") != "1",
    reason="example scripts run only with REPETITA_RUN_EXAMPLES=1 (about 10 s)",
)

_NUMBER = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"


def _run(script: str, *args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        capture_output=True,
        text=True,
        timeout=120,
        env=os.environ | {"MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def _figure(out: str, label: str) -> list[float]:
    """The numbers printed after ``label =`` (``a / b`` or ``a, b``)."""
    m = re.search(rf"{re.escape(label)} = (.*)", out)
    assert m, f"{label!r} not printed:\n{out}"
    text = m.group(1).split("(")[0]
    return [float(v) for v in re.findall(_NUMBER, text)]


def test_seed000_pipeline(tmp_path):
    from repetita.design import default_task

    out = _run("seed000_pipeline.py", str(tmp_path))
    (rho,) = _figure(out, "spectral radius")
    # Open-loop stable, and at least as good as the seed's own PWL optimum
    # (ρ = 0.70, seed 000 §4.1): the optimiser must not lose to the paper.
    assert 0.0 < rho <= 0.70
    # The design respects the task's input bound (|u_j| ≤ 5 V, seed 000 §4);
    # 1e-6 allows the rounding of the 3 printed decimals only from below.
    bound = np.asarray(default_task().input_bound)
    assert np.all(np.asarray(_figure(out, "max |u|")) <= bound + 1e-6)
    (eps_x,) = _figure(out, "eps_x")
    (eps_unstable,) = _figure(out, "audit eps_unstable")
    # A certificate that claims something, and that the audit does not refute.
    assert 0.0 < eps_x < eps_unstable
    assert "sound = True" in out
    pick = _figure(out, "pick error first/last")
    place = _figure(out, "place error first/last")
    # Learning reduces the place error by more than a factor 10, and the
    # learned input run open-loop is at least as accurate as the seed's
    # hardware result, 2.5 cm (seed 000, abstract and Fig. 4): the simulated
    # plant has mismatch and encoder quantisation but no camera.
    assert place[1] < 0.1 * place[0]
    assert max(pick[1], place[1]) < 0.025
    steady = _figure(out, "steady pick/place error")
    assert max(steady) < 0.025
    assert re.search(r"cycles to recover = \d+", out), out
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["design_joints.png", "eps_bar.png", "multipliers.png", "rc_errors.png"]
    assert all((tmp_path / name).stat().st_size > 1000 for name in pngs)


def test_redundant_ilc():
    out = _run("redundant_ilc.py", "10")
    rows = [
        [float(v) for v in line.split()]
        for line in out.splitlines()
        if re.fullmatch(rf"\s*\d+(\s+{_NUMBER}){{2}}\s*", line)
    ]
    rms = np.array(rows)
    assert rms.shape == (10, 3)
    assert np.array_equal(rms[:, 0], np.arange(1, 11))
    assert np.all(np.isfinite(rms[:, 1:])) and np.all(rms[:, 1:] > 0)
    # Trial 1 runs the same plant with no feedforward under both laws: same error.
    assert rms[0, 1] == rms[0, 2]
    # Trial 1 is the feedback alone (v_0 = 0, seed 002 §5): the arm moves along
    # the line, so its RMS error is below the line's length, |(0.1, 0.4) −
    # (0.5, 0)| = 0.566 m (eq. 31).
    assert rms[0, 1] < np.hypot(0.4, 0.4)
    assert np.all(np.diff(rms[:, 1]) < 0)  # eq. 19 contracts every trial (condition 10)
    assert rms[-1, 2] < rms[-1, 1]  # the exact lifted model learns faster
    for method, col in (("deluca", 1), ("norm-optimal", 2)):
        (ratio,) = _figure(out, f"{method}: trial 10 / trial 1")
        # the printed ratio agrees with the table, to its 4 printed decimals
        assert ratio == pytest.approx(rms[-1, col] / rms[0, col], abs=1e-4)
