"""Running a sweep on Dask: a local cluster, or an existing one by its scheduler address.

:func:`run_sweep` expands the sweep, drops the jobs whose key already has a row
in ``results.parquet`` (rerunning a sweep runs only its new jobs), submits the
rest to Dask (``Client.map``, one task per job, keyed by the content hash), and
as results arrive writes each job's files to ``jobs/<key>/`` and the table
after every batch. A job's exception is a row (:func:`~repetita.sweep.jobs.run_job`);
a worker that dies takes only its running job with it, which the scheduler
runs again on another worker; an interrupt writes the finished rows and stops.
"""

from __future__ import annotations

import os
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path

from repetita.sweep.jobs import run_job
from repetita.sweep.spec import Job, SweepSpec
from repetita.sweep.table import ResultsTable
from repetita.sweep_columns import BEST_BY, column_name, input_columns

__all__ = ["BEST_BY", "SweepResult", "connect", "default_workers", "run_sweep", "sweep_summary"]

#: Least seconds between two writes of the table while results arrive.
FLUSH_SECONDS = 1.0
#: Most seconds a finished row waits for the table to be written.
FLUSH_MAX_SECONDS = 10.0
#: Seconds between two looks for finished jobs when none has finished.
POLL_SECONDS = 0.1


def flush_interval(write_seconds: float) -> float:
    """Seconds to wait before the next write of the table, from what the last one cost.

    At most 5 % of the time goes to writing (20 × the write's cost), but never less
    than :data:`FLUSH_SECONDS` apart nor more than :data:`FLUSH_MAX_SECONDS`.

    Parameters
    ----------
    write_seconds : float

    Returns
    -------
    float
    """
    return min(FLUSH_MAX_SECONDS, max(FLUSH_SECONDS, 20.0 * write_seconds))


def default_workers() -> int:
    """Worker processes of the local cluster: the usable cores."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did.

    Attributes
    ----------
    success : bool
        Every job of the sweep has a row with status ``ok``.
    message : str
    counts : dict of str to int
        Jobs of this sweep by status (``ok``, ``failed``, ``error``), and ``skipped``:
        those already in the table before this run.
    n_jobs : int
    ran : int
        Jobs run by this call.
    summary : dict
        The JSON summary (:func:`sweep_summary`).
    outdir : Path
    elapsed_s : float
    """

    success: bool
    message: str
    counts: dict
    n_jobs: int
    ran: int
    summary: dict = field(default_factory=dict)
    outdir: Path = Path(".")
    elapsed_s: float = 0.0

    def plot(self, ax=None):
        """Counts of jobs by status.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from repetita.plots._common import figure_axes

        fig, ax = figure_axes(ax)
        names = [k for k in ("ok", "failed", "error") if k in self.counts]
        ax.bar(names, [self.counts[k] for k in names], color=["C2", "C1", "C3"][: len(names)])
        ax.set_ylabel("jobs")
        return fig


def sweep_summary(kind: str, rows: list[dict], skipped: int, best: int = 3) -> dict:
    """Counts by status and the best rows of each figure of the kind.

    Parameters
    ----------
    kind : str
    rows : list of dict
        The rows of the sweep's jobs.
    skipped : int
        Jobs found finished before this run.
    best : int
        Rows listed per figure.

    Returns
    -------
    dict
    """
    counts = Counter(r.get("status") for r in rows)
    out = {
        "kind": kind,
        "jobs": len(rows),
        "counts": {k: counts.get(k, 0) for k in ("ok", "failed", "error")},
        "skipped": skipped,
        "best": {},
    }
    for name, lower in BEST_BY.get(kind, ()):
        good = [r for r in rows if r.get("status") == "ok" and r.get(name) is not None]
        good.sort(key=lambda r: r[name], reverse=not lower)
        out["best"][name] = [
            {k: _json_cell(v) for k, v in r.items() if k != "inputs"} for r in good[:best]
        ]
    return out


def _json_cell(value):
    """A table cell as JSON: a timestamp as ISO 8601 text."""
    return value.isoformat(timespec="seconds") if isinstance(value, datetime) else value


def connect(workers: int | None = None, scheduler: str | None = None):
    """A client of the scheduler at ``scheduler``, or of a new local cluster.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster (default :func:`default_workers`).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running scheduler.

    Returns
    -------
    (distributed.Client, LocalCluster or None)
        Close both when done.

    Raises
    ------
    InputError
        When the scheduler cannot be reached.
    """
    import logging

    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            # A scheduler that answers does so in milliseconds; Dask's own
            # default (distributed.comm.timeouts.connect) is 30 s of silence.
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S), None
        except (OSError, TimeoutError, ValueError) as exc:
            from repetita.errors import InputError

            text = " ".join(str(exc).split())
            raise InputError(f"--scheduler {scheduler}: cannot connect ({text})") from None
    n = default_workers() if workers is None else workers
    # A Ctrl-C at a terminal reaches the whole process group. The workers are
    # started with SIGINT ignored (kept across exec), so only this process
    # sees it and stops the sweep; each worker would otherwise print its own
    # KeyboardInterrupt traceback.
    # multiprocessing's resource tracker (a process of its own, started with
    # this interpreter's -W options) cleans up the workers' semaphores after
    # an interrupted sweep, and would print a UserWarning about each as it does.
    if _TRACKER_QUIET not in sys.warnoptions:
        sys.warnoptions.append(_TRACKER_QUIET)
    with _sigint_ignored():
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            # Any free port: the default 8787 collides with every other Dask on the machine.
            dashboard_address=":0",
            scheduler_port=0,
            # Workers log the closing of their connections at shutdown as errors.
            silence_logs=logging.CRITICAL,
        )
    return Client(cluster), cluster


#: Seconds to wait for a ``--scheduler`` to answer.
CONNECT_TIMEOUT_S = 5

#: The warning filter handed to multiprocessing's resource tracker (see connect).
_TRACKER_QUIET = "ignore::UserWarning:multiprocessing.resource_tracker"


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored in the block (and so in the processes it starts), then restored.

    A SIGINT that arrives in the block is lost to this process, so the caller
    checks :func:`repetita.interrupt.seen` afterwards only for earlier ones;
    the block is the cluster's start, under a second.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _close(client, cluster, interrupted: bool) -> None:
    """Close the client and the local cluster; at once after a Ctrl-C.

    A graceful close waits for the workers to finish their running task and
    say goodbye (seconds); after an interrupt the user waits for nothing, and
    the worker processes are ended with the cluster.
    """
    if not interrupted:
        client.close()
        if cluster is not None:
            cluster.close()
        return
    try:
        # The cluster's close ends its workers; the client goes with the process.
        (cluster or client).close(timeout=0.1)
    except Exception:  # a timeout, or a connection already gone
        pass
    if cluster is not None:
        from distributed.deploy.spec import SpecCluster

        # Else distributed's exit hook closes it once more, gracefully (seconds).
        SpecCluster._instances.discard(cluster)


def _write_files(folder: Path, files: dict[str, bytes]) -> None:
    from repetita.io import atomic_write

    for name, data in files.items():
        # Part of the sweep's journal, as its table (see ResultsTable.flush).
        atomic_write(folder / name, lambda p, d=data: p.write_bytes(d), bookkeeping=True)


def run_sweep(
    spec: SweepSpec,
    outdir: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    rerun_errors: bool = False,
    progress: Callable[[int, int, dict], None] | None = None,
    jobs: list[Job] | None = None,
) -> SweepResult:
    """Run the sweep's jobs on Dask, skipping those already in ``outdir``'s table.

    Parameters
    ----------
    spec : SweepSpec
    outdir : path-like
        Results folder: ``results.parquet``, ``results.csv``, ``summary.json``,
        ``jobs/<key>/``.
    workers : int, optional
        Worker processes of the local cluster (default :func:`default_workers`).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running scheduler; no local cluster is started.
    client : distributed.Client, optional
        A client to use as it is (neither started nor closed here).
    rerun_errors : bool
        Also run the jobs whose earlier row has status ``error``.
    progress : callable, optional
        ``progress(done, total, row)`` after each finished job of this run.
    jobs : list of Job, optional
        The expanded jobs, if the caller has them already (``spec.jobs()``).

    Returns
    -------
    SweepResult
    """
    started = time.perf_counter()
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    jobs = spec.jobs() if jobs is None else jobs
    unique = list({j.key: j for j in jobs}.values())
    spec_key = spec.key
    table = ResultsTable(out, spec_key, {j.key: j.index for j in unique})
    keep = {"ok", "failed"} if rerun_errors else None
    done_keys = table.keys(keep)
    todo = [j for j in unique if j.key not in done_keys]
    skipped = len(unique) - len(todo)
    ran = 0
    if todo:
        own = client is None
        cluster = None
        if own:
            client, cluster = connect(workers, scheduler)
        futures = []
        interrupted = False
        try:
            from dask.distributed import as_completed

            keys = [f"repetita-{j.kind}-{j.key}" for j in todo]
            base = todo[0].base
            if "text" in base and base["type"] == "cycle":
                # A cycle CSV is the same for every job: send it to each worker once.
                shared = client.scatter(base, broadcast=True, hash=False)
                slim = {k: v for k, v in base.items() if k != "text"}
                light = [replace(j, base=slim) for j in todo]
                futures = client.map(run_job, light, key=keys, pure=False, base=shared)
            else:
                futures = client.map(run_job, todo, key=keys, pure=False)
            by_key = {f.key: j for f, j in zip(futures, todo)}
            unit = _input_unit(todo[0])
            last, wait = time.perf_counter(), FLUSH_SECONDS
            pending = as_completed(futures)
            while not pending.is_empty():
                batch = pending.next_batch(block=False)
                if not batch:
                    time.sleep(POLL_SECONDS)
                for fut in batch:
                    job = by_key[fut.key]
                    try:
                        row, files = fut.result()
                    except Exception as exc:  # the task itself was lost (e.g. KilledWorker)
                        row = {"status": "error", "error": f"{type(exc).__name__}: {exc}"}
                        files = {}
                    folder = Path("jobs") / job.key
                    if files:
                        _write_files(out / folder, files)
                    row = _row(job, row, str(folder) if files else "", spec_key, unit)
                    table.add(row)
                    ran += 1
                    if progress is not None:
                        progress(ran, len(todo), row)
                # Written while jobs finish, also when none finishes for a while.
                if table.dirty and time.perf_counter() - last >= wait:
                    t0 = time.perf_counter()
                    table.flush()
                    last = time.perf_counter()
                    wait = flush_interval(last - t0)
        except KeyboardInterrupt:
            from repetita import interrupt

            interrupt.taken()  # the finished rows are written undisturbed
            interrupted = True
            raise
        finally:
            # On an interrupt too: every finished row is on disk before we stop.
            table.flush()
            if own:
                _close(client, cluster, interrupted)
            elif futures:
                client.cancel(futures)
    keys = {j.key for j in unique}
    rows = [r for r in table.rows if r["key"] in keys]
    summary = sweep_summary(spec.kind, rows, skipped)
    summary["spec"] = spec_key
    summary["earlier_rows_moved"] = table.moved
    summary["elapsed_s"] = time.perf_counter() - started
    from repetita.io import write_json

    write_json(out / "summary.json", summary)
    counts = dict(summary["counts"], skipped=skipped)
    success = counts["ok"] == len(unique)
    bad = len(unique) - counts["ok"]
    message = f"{counts['ok']} of {len(unique)} jobs ok" + (f", {bad} not" if bad else "")
    if skipped:
        message += f" ({skipped} finished before, skipped)"
    if table.moved:
        message += (
            f"; {table.moved} rows of an earlier sweep specification moved to "
            "results-earlier.parquet and results-earlier.csv"
        )
    return SweepResult(
        success, message, counts, len(unique), ran, summary, out, time.perf_counter() - started
    )


def _input_unit(job: Job) -> str:
    """The unit of the arm's input: V for the seed's SCARA (voltage-driven), else Nm."""
    model = (job.task or {}).get("model") if job.task is not None else job.base.get("model")
    return "V" if model in (None, "scara") else "Nm"


def _row(job: Job, row: dict, folder: str, spec: str = "", unit: str = "V") -> dict:
    """A table row: the job's keys and status, its inputs, its figures, when and where.

    Figure names get their unit (:func:`~repetita.sweep.table.column_name`); a figure
    that repeats a varied input (a design's ``input_bound``) is left out.
    """
    import json

    front = {
        "key": job.key,
        "spec": spec,
        "index": job.index,
        "kind": job.kind,
        "status": row.pop("status"),
        "error": row.pop("error", ""),
    }
    back = {
        "elapsed_s": row.pop("elapsed_s", None),
        "worker": row.pop("worker", ""),
        "folder": folder,
        "finished": datetime.now(UTC),
        "inputs": json.dumps(job.inputs, sort_keys=True),
    }
    varied = {k.rsplit(".", 1)[-1] for k in job.inputs}
    figures = {column_name(k, unit): v for k, v in row.items() if k.split("[", 1)[0] not in varied}
    return front | input_columns(job.inputs, unit) | figures | back
