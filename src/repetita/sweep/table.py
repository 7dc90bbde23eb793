"""The results table of a sweep: one row per job, Parquet with a CSV beside it.

The table is rewritten whole, atomically, while jobs finish
(:func:`repetita.io.atomic_write`): at every moment ``results.parquet`` and
``results.csv`` hold complete rows of the jobs finished by the last write,
readable by pyarrow, pandas or a spreadsheet, even if the sweep is interrupted.

Every row carries the key of its job (``key``) and of its sweep specification
(``spec``). The table holds the rows of one specification: the rows a changed
specification no longer has are moved to ``results-earlier.parquet`` and
``results-earlier.csv`` when it runs, so that ``results.*`` never mixes two
sweeps. Column names carry their unit (``_s``, ``_rad``, ``_V``, ...; none is
a plain number).
"""

from __future__ import annotations

import os
from pathlib import Path

from repetita.sweep_columns import column_name, input_columns

__all__ = [
    "EARLIER_STEM",
    "LEADING_COLUMNS",
    "ResultsTable",
    "column_name",
    "input_columns",
]

#: Columns first in every table.
LEADING_COLUMNS = ("key", "spec", "index", "kind", "status", "error")
#: Columns last in every table.
TRAILING_COLUMNS = ("elapsed_s", "worker", "folder", "finished", "inputs")
#: Stem of the files of the rows of earlier specifications.
EARLIER_STEM = "results-earlier"


def _read(path: Path) -> list[dict]:
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path).to_pylist()
    except Exception as exc:
        from repetita.errors import InputError

        raise InputError(f"{path}: cannot read the earlier results ({exc})") from None


def _columns(rows) -> list[str]:
    seen = dict.fromkeys(LEADING_COLUMNS)
    for r in rows:
        seen.update(dict.fromkeys(k for k in r if k not in TRAILING_COLUMNS))
    seen.update(dict.fromkeys(TRAILING_COLUMNS))
    return list(seen)


def _arrow(rows, columns):
    import pyarrow as pa

    arrays = {}
    for c in columns:
        values = [r.get(c) for r in rows]
        try:
            arrays[c] = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            arrays[c] = pa.array([None if v is None else str(v) for v in values])
    return pa.table(arrays)


def _write(stem: Path, rows: list[dict]) -> None:
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    from repetita.io import atomic_write

    table = _arrow(rows, _columns(rows))
    # The sweep's journal of finished rows: written on a Ctrl-C too, so that
    # a resumed sweep skips them (it only adds rows, it replaces none).
    atomic_write(stem.with_suffix(".parquet"), lambda p: pq.write_table(table, p), bookkeeping=True)
    atomic_write(stem.with_suffix(".csv"), lambda p: pcsv.write_csv(table, p), bookkeeping=True)


class ResultsTable:
    """The rows of a sweep's ``results.parquet``, loaded if it exists.

    Parameters
    ----------
    outdir : path-like
        The sweep's results folder.
    spec : str, optional
        Key of the sweep specification being run (:attr:`SweepSpec.key`).
    keys : collection of str, or dict of str to int, optional
        Keys of its jobs (with their index in its expansion). With ``spec``, the rows
        of other jobs are moved to ``results-earlier.*`` (:attr:`moved` counts them)
        and the rows of its own jobs found from an earlier specification are kept,
        as its own (its key, and the index of the dict).
    """

    def __init__(self, outdir: str | os.PathLike, spec: str | None = None, keys=None):
        # Loaded now, so that the first write is timed as a write, not as an import.
        import pyarrow.csv
        import pyarrow.parquet  # noqa: F401

        self.outdir = Path(outdir)
        self.parquet = self.outdir / "results.parquet"
        self.csv = self.outdir / "results.csv"
        rows = _read(self.parquet) if self.parquet.exists() else []
        # By key: adding a row costs the same with 10,000 rows as with 10.
        self._by_key: dict[str, dict] = {r["key"]: r for r in rows}
        self._dirty = False
        self.moved = 0
        if spec is not None and keys is not None:
            # A kept row takes its place in the current expansion (its index).
            index = keys if isinstance(keys, dict) else {}
            keys = set(keys)
            stale = [r for r in rows if r.get("key") not in keys]
            self._by_key = {
                r["key"]: dict(r, spec=spec, index=index.get(r["key"], r.get("index")))
                for r in rows
                if r.get("key") in keys
            }
            if stale:
                earlier = self.outdir / f"{EARLIER_STEM}.parquet"
                old = _read(earlier) if earlier.exists() else []
                _write(self.outdir / EARLIER_STEM, old + stale)
                self.moved = len(stale)
                self._dirty = True
                self.flush()

    def keys(self, statuses=None) -> set[str]:
        """Keys of the rows, optionally only those with a status in ``statuses``.

        Parameters
        ----------
        statuses : collection of str, optional
            For example ``{"ok", "failed"}``; None for every row.

        Returns
        -------
        set of str
        """
        return {
            k for k, r in self._by_key.items() if statuses is None or r.get("status") in statuses
        }

    def add(self, row: dict) -> None:
        """Add (or replace, by key) one row; written by the next :meth:`flush`.

        Parameters
        ----------
        row : dict
            With at least ``key``.
        """
        self._by_key.pop(row["key"], None)
        self._by_key[row["key"]] = row
        self._dirty = True

    @property
    def rows(self) -> list[dict]:
        """The rows, in the order they were loaded or added (in sweep order after a flush)."""
        return list(self._by_key.values())

    @property
    def dirty(self) -> bool:
        """Whether rows were added since the last :meth:`flush`."""
        return self._dirty

    def columns(self) -> list[str]:
        """Column names in table order."""
        return _columns(self.rows)

    def to_arrow(self):
        """The rows as a :class:`pyarrow.Table` (a column of mixed types becomes text)."""
        return _arrow(self.rows, self.columns())

    def flush(self) -> None:
        """Write ``results.parquet`` and ``results.csv`` atomically if rows changed."""
        if not self._dirty:
            return
        rows = sorted(
            self._by_key.values(),
            key=lambda r: (r.get("index") is None, r.get("index") or 0, r["key"]),
        )
        self._by_key = {r["key"]: r for r in rows}
        _write(self.outdir / "results", rows)
        self._dirty = False
