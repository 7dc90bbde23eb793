"""Running the real command in a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys


def run_cli(*args, cwd=None, timeout=300):
    """Run ``python -m repetita ARGS``; returns the CompletedProcess (text)."""
    return subprocess.run(
        [sys.executable, "-m", "repetita", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env=_env(),
    )


def _env():
    import os

    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env.setdefault("COLUMNS", "120")
    return env


def run_json(*args, cwd=None):
    """Run with ``--json`` expected to succeed; returns the parsed object."""
    proc = run_cli(*args, cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def assert_bad_input(proc, fragment: str):
    """Exit status 2, one line on stderr naming the problem, no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert fragment in lines[0], lines[0]
