"""What a results folder holds: its manifest, JSON results, figures and sub-folders.

Nothing is recomputed: a report is built from the files the command wrote.
The reader tolerates folders from any command and any layout; it only looks
at what is there.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["FigureFile", "ResultsFolder", "read_folder"]

#: File names a report never shows as results (its own output).
REPORT_NAME = "report.html"
#: The animation player a command may leave for its report (:mod:`repetita.report.animate`).
ANIMATION_NAME = "animation.html"
#: A sweep's table and the folder of its jobs' files (:mod:`repetita.sweep`).
SWEEP_TABLE, SWEEP_JOBS = "results.csv", "jobs"


@dataclass(frozen=True)
class FigureFile:
    """One figure of a folder, in the smaller of the formats present.

    Parameters
    ----------
    stem : str
        File name without suffix.
    path : Path
        The file that is embedded (``.svg`` or ``.png``).
    """

    stem: str
    path: Path


@dataclass(frozen=True)
class ResultsFolder:
    """The readable content of one results folder.

    Parameters
    ----------
    path : Path
        The folder.
    manifest : dict or None
        ``manifest.json`` (schema 1) when present and readable.
    data : dict of str to object
        Every readable ``*.json`` other than the manifest, by file name.
    figures : list of FigureFile
        Figures (``.png``/``.svg``), one per stem.
    animations : list of Path
        ``animation.html`` and ``*.animation.html`` players, sorted.
    subfolders : list of Path
        Sub-folders that hold results (JSON files or figures), sorted; a sweep's
        ``jobs/`` is not one.
    unreadable : list of str
        JSON files that could not be parsed (named in the report).
    """

    path: Path
    manifest: dict | None
    data: dict
    figures: list
    animations: list
    subfolders: list
    unreadable: list = field(default_factory=list)


#: The first bytes of every PNG file (its signature).
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _is_png(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            return f.read(len(_PNG_SIGNATURE)) == _PNG_SIGNATURE
    except OSError:
        return False


def changed_files(folder: ResultsFolder) -> list[str]:
    """Files the manifest lists whose SHA-256 differs from the file's now, or that are gone.

    The report pages themselves are left out: rebuilding them is the point.

    Parameters
    ----------
    folder : ResultsFolder

    Returns
    -------
    list of str
        Paths relative to the folder, as the manifest lists them.
    """
    from repetita.manifest import file_entry

    listed = (folder.manifest or {}).get("files")
    out = []
    for entry in listed if isinstance(listed, list) else []:
        if not (isinstance(entry, dict) and isinstance(entry.get("path"), str)):
            continue
        if Path(entry["path"]).name == REPORT_NAME:
            continue  # the pages are what `repetita report` writes again, not results
        path = folder.path / entry["path"]
        if not path.is_file():
            out.append(f"{entry['path']} (gone)")
        elif file_entry(path)["sha256"] != entry.get("sha256"):
            out.append(entry["path"])
    return out


def has_results(folder: Path) -> bool:
    """Whether ``folder`` or a sub-folder holds a result (JSON or figure), not only a report.

    Parameters
    ----------
    folder : Path

    Returns
    -------
    bool
    """
    return _has_results(folder)


def _has_results(folder: Path) -> bool:
    return any(
        p.suffix in (".json", ".png", ".svg") and not p.name.startswith(".")
        for p in folder.iterdir()
        if p.is_file()
    ) or any(_has_results(p) for p in folder.iterdir() if p.is_dir())


def read_folder(path) -> ResultsFolder:
    """Read the manifest, JSON files and figures of a results folder.

    Parameters
    ----------
    path : path-like
        An existing folder.

    Returns
    -------
    ResultsFolder

    Raises
    ------
    NotADirectoryError
        When ``path`` is not a folder.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise NotADirectoryError(str(folder))
    manifest = None
    data: dict = {}
    unreadable = []
    by_stem: dict[str, list[Path]] = {}
    for p in sorted(folder.iterdir()):
        if not p.is_file() or p.name.startswith("."):
            continue
        if p.suffix == ".json":
            try:
                obj = json.loads(p.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError):
                unreadable.append(p.name)
                continue
            if p.name == "manifest.json":
                if isinstance(obj, dict):
                    manifest = obj
                else:
                    # [1, 2, 3] is no manifest, and not the absence of one either.
                    unreadable.append(f"{p.name} (not a JSON object)")
            else:
                data[p.name] = obj
        elif p.suffix == ".png" and not _is_png(p):
            unreadable.append(f"{p.name} (not a PNG image)")
        elif p.suffix in (".png", ".svg"):
            by_stem.setdefault(p.stem, []).append(p)
    # The smaller file is embedded; an SVG's text is embedded as is, a PNG in base64 (4/3).
    figures = [
        FigureFile(
            stem,
            min(paths, key=lambda p: p.stat().st_size * (4 / 3 if p.suffix == ".png" else 1)),
        )
        for stem, paths in by_stem.items()
    ]
    anims = sorted(p for p in folder.glob("*" + ANIMATION_NAME) if p.is_file())
    subfolders = [p for p in sorted(folder.iterdir()) if p.is_dir() and not p.name.startswith(".")]
    if (folder / SWEEP_TABLE).is_file():
        # A sweep's jobs are rows of its table, linked from its page, not stages of it.
        subfolders = [p for p in subfolders if p.name != SWEEP_JOBS]
    subfolders = [p for p in subfolders if _has_results(p)]
    return ResultsFolder(
        folder,
        manifest,
        data,
        figures,
        anims,
        subfolders,
        unreadable,
    )
