"""Compiled CasADi functions, cached on disk.

CasADi evaluates an ``SX`` function in its virtual machine; the same
function written out as C by CasADi's code generator and compiled runs
tens of times faster. For the Panda's ``∂f/∂x`` at 882 points it was 39 ms
interpreted against 1.7 ms compiled (``benchmarks/bench_spatial.py``).

The library is keyed by the SHA-256 of the generated C source (with the
CasADi version and the optimisation flag), so a change of the model, of
repetita or of CasADi gives a new file and a stale one can never be loaded.
It lives in ``$XDG_CACHE_HOME/repetita`` (default ``~/.cache/repetita``);
``REPETITA_CACHE`` names another folder and ``REPETITA_COMPILE=0`` turns
compilation off (the virtual machine gives the same numbers to round-off).
Without a C compiler the functions stay interpreted.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

import casadi as cs

__all__ = ["cache_dir", "compiled_function"]


def cache_dir() -> Path:
    """The folder of cached compiled models.

    Returns
    -------
    pathlib.Path
        ``$REPETITA_CACHE``, else ``$XDG_CACHE_HOME/repetita``, else
        ``~/.cache/repetita`` (not created here).
    """
    if os.environ.get("REPETITA_CACHE"):
        return Path(os.environ["REPETITA_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "repetita"


def _compiler() -> str | None:
    if os.environ.get("REPETITA_COMPILE", "1") == "0":
        return None
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


#: Longest compile, s; beyond it the function stays interpreted.
COMPILE_TIMEOUT_S = 120


def _compile(command: list[str]) -> None:
    """Run the compiler in its own process group, and end the whole group on any exit.

    ``cc`` is a driver: the work is done by its child ``cc1``. Ending only the
    driver (what ``subprocess.run`` does on a timeout or a Ctrl-C) leaves
    ``cc1`` running, with gigabytes of memory for a large arm's source; its
    own group is ended as a whole.
    """
    import signal
    import subprocess

    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    try:
        proc.communicate(timeout=COMPILE_TIMEOUT_S)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # none left after a normal exit
        except ProcessLookupError:
            pass
        proc.wait()
    if proc.returncode:
        raise subprocess.CalledProcessError(proc.returncode, command)


def compiled_function(
    fn: cs.Function, optimisation: str = "-O1", max_source_bytes: int | None = None
) -> cs.Function | None:
    """``fn`` compiled to a shared library, from the cache when it is there.

    Parameters
    ----------
    fn : casadi.Function
        A CasADi function (``SX``, or ``MX`` made of ``SX`` calls).
    optimisation : str
        The compiler's optimisation flag (part of the cache key). ``-O1`` by
        default: the Panda's straight-line arithmetic runs no faster with
        ``-O2``, which takes longer to compile; loops over samples (a plant's
        cycle) gain a few per cent from ``-O2``.
    max_source_bytes : int, optional
        Keep ``fn`` interpreted (return None) when its generated C is longer:
        the compile time grows with the source, and for a caller that runs the
        function only a few hundred times a long compile costs more than it saves.

    Returns
    -------
    casadi.Function or None
        The compiled function (same inputs and outputs), or None when
        compilation is off, no compiler is found or compiling fails; the
        caller then keeps ``fn``.
    """
    cc = _compiler()
    if cc is None:
        return None
    name = fn.name()
    gen = cs.CodeGenerator(f"{name}.c", {"with_header": False})
    gen.add(fn)
    # The source text in memory: on a cache hit nothing is written to disk.
    code = gen.dump().encode()
    if max_source_bytes is not None and len(code) > max_source_bytes:
        return None
    key = hashlib.sha256(code + cs.__version__.encode() + optimisation.encode()).hexdigest()[:24]
    folder = cache_dir()
    lib = folder / f"{name}-{key}.so"
    if not lib.is_file():
        # Only a miss runs the compiler: a command with a warm cache does not import these.
        import subprocess
        import tempfile

        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory() as tmp:
                src = Path(tmp) / f"{name}.c"
                src.write_bytes(code)
                part = Path(tmp) / "lib.so"
                _compile([cc, "-shared", "-fPIC", optimisation, str(src), "-o", str(part), "-lm"])
                # Staged in the cache folder, then renamed: parallel processes
                # may compile the same function at once.
                staged = folder / f".{lib.name}.{os.getpid()}"
                shutil.copyfile(part, staged)
                os.replace(staged, lib)
        except (OSError, subprocess.SubprocessError):
            return None
    try:
        return cs.external(name, str(lib))
    except RuntimeError:
        return None
