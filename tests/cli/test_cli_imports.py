"""What each command imports: help needs no numerics, results need no plotting."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.cli.helpers import _env

#: Modules whose import costs more than the work of a short command.
HEAVY = (
    "numpy",
    "scipy",
    "casadi",
    "matplotlib",
    "scipy.signal",
    "scipy.stats",
    "scipy.interpolate",
    "scipy.integrate",
    "scipy.ndimage",
)


def _loaded_after(code: str, *args) -> dict:
    """Run ``code`` in a fresh interpreter; the HEAVY modules it left in sys.modules."""
    probe = (
        f"import json, sys\n{code}\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe, *map(str, args)],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    *out, last = proc.stdout.strip().splitlines()
    return {"loaded": json.loads(last), "stdout": "\n".join(out)}


def _run_main(*argvs, quiet: bool = False, status: int = 0) -> str:
    """Code that runs ``repetita.cli.main`` on each argv and checks it exits ``status``."""
    return (
        "import contextlib, io\n"
        "from repetita.cli import main\n"
        f"for argv in {list(argvs)!r}:\n"
        f"    with contextlib.redirect_stdout(io.StringIO() if {quiet} else sys.stdout):\n"
        "        try:\n"
        "            status = main(argv)\n"
        "        except SystemExit as exc:\n"
        "            status = exc.code\n"
        f"    assert status == {status}, (argv, status)\n"
    )


def test_package_and_cli_modules_import_no_numerics():
    """The top level of every CLI module, and what they import at the top, is stdlib only."""
    from repetita.cli import COMMANDS

    modules = ["repetita", "repetita.errors", "repetita.cli", "repetita.cli._common"]
    modules += [f"repetita.cli.{name}" for name in COMMANDS]
    modules += ["repetita.cli.learn_rc", "repetita.cli.learn_ilc"]
    code = "import importlib\n" + "".join(f"importlib.import_module({m!r})\n" for m in modules)
    assert _loaded_after(code)["loaded"] == []


def test_help_of_every_command_imports_no_numpy():
    from repetita.cli import COMMANDS

    argvs = [["--help"]] + [[name, "--help"] for name in COMMANDS]
    argvs += [["learn", "rc", "--help"], ["learn", "ilc", "--help"]]
    code = _run_main(*argvs, quiet=True)
    assert _loaded_after(code)["loaded"] == []


def test_python_m_repetita_help_imports_no_numpy():
    """The documented way in, ``python -m repetita --help``, through runpy."""
    code = (
        "import contextlib, io, runpy, sys\n"
        "sys.argv = ['repetita', '--help']\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        runpy.run_module('repetita', run_name='__main__')\n"
        "    except SystemExit as exc:\n"
        "        assert exc.code == 0, exc.code\n"
    )
    assert "numpy" not in _loaded_after(code)["loaded"]


@pytest.fixture(scope="module")
def cycle_csv(tmp_path_factory, seed_cycle):
    from repetita.formats import write_cycle_csv

    path = tmp_path_factory.mktemp("imports") / "cycle.csv"
    write_cycle_csv(path, seed_cycle)
    return path


def test_floquet_json_imports_no_plotting_and_no_unused_scipy(cycle_csv):
    res = _loaded_after(_run_main(["floquet", str(cycle_csv), "--json"]))
    assert json.loads(res["stdout"])["stable"] is True
    for name in ("matplotlib", "scipy.signal", "scipy.stats", "scipy.interpolate"):
        assert name not in res["loaded"], name
    assert "numpy" in res["loaded"]  # the probe does see what a command uses


def test_learn_rc_json_imports_no_signal_processing_or_plotting():
    argv = ["learn", "rc", "--law", "model", "--cycles", "2", "--no-plots", "--json"]
    # Two cycles are judged not converged (exit 4, `success: false`); the whole run,
    # open loop and recovery included, still goes through, which is what is probed here.
    res = _loaded_after(_run_main(argv, status=4))
    data = json.loads(res["stdout"])
    assert data["law"] == "model" and data["success"] is False
    for name in ("matplotlib", "scipy.signal", "scipy.stats", "scipy.ndimage"):
        assert name not in res["loaded"], name


def test_optimize_no_plots_writes_no_figure_and_imports_no_matplotlib(tmp_path):
    out = tmp_path / "design"
    res = _loaded_after(_run_main(["optimize", "--no-plots", "--json", "--outdir", str(out)]))
    assert json.loads(res["stdout"])["spectral_radius"] < 1
    assert "matplotlib" not in res["loaded"]
    # The cycle, its summary and task; the manifest and the report page (no figures in it).
    assert sorted(p.name for p in out.iterdir()) == [
        "cycle.csv",
        "cycle.json",
        "cycle.task.toml",
        "manifest.json",
        "report.html",
    ]
