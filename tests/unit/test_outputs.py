"""The output-path checks that every command runs before it starts working."""

from __future__ import annotations

import subprocess
import sys

import pytest

from repetita.errors import InputError
from repetita.outputs import PLOT_SUFFIXES, check_output_dir, check_output_file, check_plot_file


def test_plot_suffixes_are_formats_matplotlib_writes(tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.backend_bases import FigureCanvasBase

    known = {f".{k}" for k in FigureCanvasBase.get_supported_filetypes()}
    assert set(PLOT_SUFFIXES) <= known
    # And each one really saves (Pillow-backed formats included).
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    try:
        for suffix in PLOT_SUFFIXES:
            path = tmp_path / f"p{suffix}"
            fig.savefig(path)
            assert path.stat().st_size > 0, suffix
    finally:
        plt.close(fig)


def test_the_checks_import_no_numerics():
    code = "import sys, repetita.outputs; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_output_file(tmp_path):
    (tmp_path / "FILE").write_text("x")
    (tmp_path / "DIR.csv").mkdir()
    # One file goes into an existing folder: a missing one is a typo, not created.
    with pytest.raises(InputError, match="folder .*new/deeper does not exist"):
        check_output_file(tmp_path / "new" / "deeper" / "a.csv")
    with pytest.raises(InputError, match="-o: empty path"):
        check_output_file("")
    with pytest.raises(InputError, match="--outdir: empty path"):
        check_output_dir("")
    assert check_output_file(tmp_path / "FILE")  # an existing file is replaced atomically
    with pytest.raises(InputError, match="FILE is a file, not a folder"):
        check_output_file(tmp_path / "FILE" / "a.csv")
    with pytest.raises(InputError, match="FILE is a file, not a folder"):
        check_output_file(tmp_path / "FILE" / "sub" / "a.csv")
    with pytest.raises(InputError, match="is a folder; -o names a file"):
        check_output_file(tmp_path / "DIR.csv")
    with pytest.raises(InputError, match=r"must end in \.csv"):
        check_output_file(tmp_path / "a.txt", suffixes=(".csv",))
    assert check_output_file(tmp_path / "A.CSV", suffixes=(".csv",))


def test_an_unwritable_place_is_found_by_a_real_write(tmp_path, monkeypatch):
    # Root passes os.access everywhere; a read-only mount or a full quota fails
    # only at the write. The check makes one, as the atomic writers will.
    import tempfile

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(InputError, match=r"cannot write in .*\(Read-only file system\)"):
        check_output_file(tmp_path / "a.csv")
    with pytest.raises(InputError, match="cannot write in"):
        check_output_dir(tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_plot_file(tmp_path):
    assert check_plot_file(tmp_path / "p.PDF")
    assert check_plot_file(tmp_path / "p")  # no suffix: PNG
    with pytest.raises(InputError, match="--plot .*figure format 'txt' is not supported"):
        check_plot_file(tmp_path / "m.txt")


def test_output_dir(tmp_path):
    (tmp_path / "FILE").write_text("x")
    assert check_output_dir(tmp_path) == tmp_path
    assert check_output_dir(tmp_path / "a" / "b")
    with pytest.raises(InputError, match="is a file; --outdir names a folder"):
        check_output_dir(tmp_path / "FILE")
    with pytest.raises(InputError, match="-o .*FILE is a file, not a folder"):
        check_output_dir(tmp_path / "FILE" / "out", "-o")
