"""The results table of a sweep: one row per job, Parquet with a CSV beside it.

The table is rewritten whole, atomically, after each batch of finished jobs
(:func:`repetita.io.atomic_write`): at every moment ``results.parquet`` and
``results.csv`` hold complete rows of the jobs finished by the last write,
readable by pyarrow, pandas or a spreadsheet, even if the sweep is interrupted.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = ["LEADING_COLUMNS", "ResultsTable", "input_columns"]

#: Columns first in every table.
LEADING_COLUMNS = ("key", "index", "kind", "status", "error")
#: Columns last in every table.
TRAILING_COLUMNS = ("elapsed_s", "worker", "folder", "finished", "inputs")


def input_columns(inputs: dict) -> dict:
    """The varied inputs as plain cells: a list of numbers becomes ``key[1]``, ``key[2]``, ...

    Parameters
    ----------
    inputs : dict
        Key to value of one job.

    Returns
    -------
    dict
    """
    out = {}
    for k, v in inputs.items():
        if isinstance(v, list) and all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in v
        ):
            for i, x in enumerate(v, start=1):
                out[f"{k}[{i}]"] = x
        elif isinstance(v, list | dict):
            out[k] = json.dumps(v)
        else:
            out[k] = v
    return out


class ResultsTable:
    """The rows of a sweep's ``results.parquet``, loaded if it exists.

    Parameters
    ----------
    outdir : path-like
        The sweep's results folder.
    """

    def __init__(self, outdir: str | os.PathLike):
        import pyarrow.parquet as pq

        self.outdir = Path(outdir)
        self.parquet = self.outdir / "results.parquet"
        self.csv = self.outdir / "results.csv"
        self.rows: list[dict] = []
        if self.parquet.exists():
            try:
                self.rows = pq.read_table(self.parquet).to_pylist()
            except Exception as exc:
                from repetita.errors import InputError

                raise InputError(
                    f"{self.parquet}: cannot read the earlier results ({exc})"
                ) from None
        self._dirty = False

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
        return {r["key"] for r in self.rows if statuses is None or r.get("status") in statuses}

    def add(self, row: dict) -> None:
        """Add (or replace, by key) one row; written by the next :meth:`flush`.

        Parameters
        ----------
        row : dict
            With at least ``key``.
        """
        self.rows = [r for r in self.rows if r.get("key") != row["key"]] + [row]
        self._dirty = True

    def columns(self) -> list[str]:
        """Column names in table order."""
        seen = dict.fromkeys(LEADING_COLUMNS)
        for r in self.rows:
            seen.update(dict.fromkeys(k for k in r if k not in TRAILING_COLUMNS))
        seen.update(dict.fromkeys(TRAILING_COLUMNS))
        return list(seen)

    def to_arrow(self):
        """The rows as a :class:`pyarrow.Table` (a column of mixed types becomes text)."""
        import pyarrow as pa

        arrays = {}
        for c in self.columns():
            values = [r.get(c) for r in self.rows]
            try:
                arrays[c] = pa.array(values)
            except (pa.ArrowInvalid, pa.ArrowTypeError):
                arrays[c] = pa.array([None if v is None else str(v) for v in values])
        return pa.table(arrays)

    def flush(self) -> None:
        """Write ``results.parquet`` and ``results.csv`` atomically if rows changed."""
        if not self._dirty:
            return
        import pyarrow.csv as pcsv
        import pyarrow.parquet as pq

        from repetita.io import atomic_write

        self.rows.sort(key=lambda r: (r.get("index") is None, r.get("index") or 0, r["key"]))
        table = self.to_arrow()
        # The sweep's journal of finished rows: written on a Ctrl-C too, so that
        # a resumed sweep skips them (it only adds rows, it replaces none).
        atomic_write(self.parquet, lambda p: pq.write_table(table, p), bookkeeping=True)
        atomic_write(self.csv, lambda p: pcsv.write_csv(table, p), bookkeeping=True)
        self._dirty = False
