"""``repetita report DIR``: write ``report.html`` of an existing results folder again.

The page is built from the folder's files (JSON, figures, ``manifest.json``,
``animation.html``); nothing is recomputed, so it takes a fraction of a
second. Sub-folders that hold results get their own report first, so that
the folder's page can link to them.
"""

from __future__ import annotations

from pathlib import Path

from repetita.errors import InputError

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``report`` sub-command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``repetita``; the new parser's ``func`` runs the
        command and returns the exit status.
    """
    p = sub.add_parser(
        "report",
        help="write report.html of an existing results folder (nothing is recomputed)",
        description=(
            "Build report.html from the files a command wrote into DIR: what was run, the "
            "summary table, every figure with its caption, and the differences from the "
            "papers. Sub-folders with results get their own report, linked from DIR's."
        ),
    )
    p.add_argument("folder", type=Path, metavar="DIR", help="results folder")
    p.set_defaults(func=run)


def run(args) -> int:
    """Check the folder and write its reports; returns the exit status."""
    import os

    folder = Path(args.folder)
    if not folder.exists():
        raise InputError(f"{folder}: no such folder")
    if not folder.is_dir():
        raise InputError(f"{folder}: is a file; give the results folder")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{folder}: folder is not writable")
    from repetita.report import write_reports
    from repetita.report.folder import changed_files, has_results, read_folder

    if not has_results(folder):
        # An empty or unrelated folder would get a page about nothing.
        raise InputError(
            f"{folder}: holds no results (no JSON or figure files); give a folder that a "
            "repetita command wrote with --outdir"
        )
    top = read_folder(folder)
    notes = [f"unreadable, left out: {', '.join(top.unreadable)}"] if top.unreadable else []
    changed = changed_files(top)
    if changed:
        notes.append(f"changed since the run (SHA-256 not the manifest's): {', '.join(changed)}")
    written = write_reports(folder)
    import sys

    for note in notes:
        sys.stderr.write(f"note: {folder}: {note}\n")
    sys.stderr.write(f"wrote {len(written)} report(s); open {written[-1]}\n")
    return 0
