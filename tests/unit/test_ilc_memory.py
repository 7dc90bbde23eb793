"""The memory estimate of an ILC run and the refusal, before any work, of a run that
cannot fit (issue 23)."""

import subprocess
import sys

import numpy as np
import pytest

from repetita.ilc.memory import check_ilc_memory, estimate_ilc_memory


def test_estimate_is_linear_in_the_samples_and_the_trials():
    # Every part grows with N (no N² term is left): doubling N doubles each part,
    # and the trials' part doubles with the trials.
    a = estimate_ilc_memory(3, 2, 4001, 8, 10, "norm-optimal")
    b = estimate_ilc_memory(3, 2, 8002, 8, 10, "norm-optimal")
    c = estimate_ilc_memory(3, 2, 4001, 8, 20, "norm-optimal")
    for part in ("reference", "trials", "law"):
        assert getattr(b, part) == 2 * getattr(a, part)
    assert c.trials == 2 * a.trials and c.reference == a.reference
    assert estimate_ilc_memory(3, 2, 4001, 8, 10, "deluca").law == 0


def test_refusal_names_the_size_and_the_limit():
    est = estimate_ilc_memory(7, 3, 2_400_001, 8, 10, "norm-optimal")
    with pytest.raises(ValueError, match=r"2,400,001 samples .* over the limit of 1 GiB") as info:
        check_ilc_memory(est, limit=2**30)
    assert "\n" not in str(info.value)
    check_ilc_memory(est, limit=est.total)  # at the limit it runs


def _long_line_csv(tmp_path, duration):
    t = np.array([0.0, duration / 3, 2 * duration / 3, duration])
    f = tmp_path / "long.csv"
    rows = "\n".join(f"{a:.17g},{0.5 + 0.1 * a / duration:.17g},0.2" for a in t)
    f.write_text("t,x,y\n" + rows + "\n")
    return f


def test_a_path_that_cannot_fit_is_refused_before_the_work(tmp_path):
    # The 1e6 s path of issue 23 (4e7 samples), killed at 20.5 GB before: now one
    # line and exit 2 before the plant is built, on any machine (it asks for
    # hundreds of GiB), and nothing is written.
    out = tmp_path / "out"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "repetita",
            "learn",
            "ilc",
            "--path",
            str(_long_line_csv(tmp_path, 1e6)),
            "--outdir",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "40,000,001 samples" in lines[0] and "Traceback" not in r.stderr
    assert not out.exists()


def test_the_limit_can_be_set_and_the_refusal_comes_first(tmp_path):
    # A 10 s path under a 1 MB limit: refused at once, as a 1e6 s path would be.
    import os

    env = dict(os.environ, REPETITA_MEMORY_LIMIT="1e6")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "repetita",
            "learn",
            "ilc",
            "--path",
            str(_long_line_csv(tmp_path, 10.0)),
            "--method",
            "norm-optimal",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert r.returncode == 2 and "over the limit of 0.000931 GiB" in r.stderr
