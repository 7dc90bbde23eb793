"""Sweeps: many designs, certificates, Monte Carlo checks or learning runs, on Dask.

* :mod:`~repetita.sweep.spec` — the SWEEP.toml file, its grid, cases and random draws;
* :mod:`~repetita.sweep.jobs` — one job: one call of the library function of its command;
* :mod:`~repetita.sweep.table` — the results table (Parquet and CSV);
* :mod:`~repetita.sweep.run` — :func:`run_sweep` on a local or an existing Dask cluster;
* :mod:`~repetita.sweep.plots` — maps over the grid and Monte Carlo histograms.

Needs the ``sweep`` extra (``pip install "repetita[sweep]"``): Dask and pyarrow.
"""

from repetita.sweep.spec import KINDS, Job, SweepSpec, load_sweep, sweep_from_mapping

__all__ = ["KINDS", "Job", "SweepSpec", "load_sweep", "sweep_from_mapping"]
