"""A sweep folder of many synthetic design jobs, written by the sweep's own table code.

The rows are the real jobs of a pick × place grid (their keys, inputs and
specification key from :mod:`repetita.sweep.spec`), with figures drawn at
random instead of computed: what a 10,000-job sweep leaves for its report,
in seconds. 2 % of the jobs are errors.
"""

from __future__ import annotations

import json
import random
from pathlib import Path


def synthetic_sweep(out: Path, n: int, seed: int = 0) -> Path:
    """Write ``results.*`` and ``summary.json`` of ``n`` synthetic design jobs into ``out``."""
    from repetita.sweep.run import _row, sweep_summary
    from repetita.sweep.spec import sweep_from_mapping
    from repetita.sweep.table import ResultsTable

    side = max(1, int(n**0.5))
    spec = sweep_from_mapping(
        {
            "kind": "design",
            "vary": {
                "waypoints.pick.q": [[0.3 + 0.001 * i, 0.1] for i in range(side)],
                "waypoints.place.q": [[-0.2, -1.2 + 0.001 * j] for j in range(n // side)],
            },
        },
        "synthetic",
    )
    jobs = spec.jobs()
    out.mkdir(parents=True, exist_ok=True)
    table = ResultsTable(out, spec.key, {j.key for j in jobs})
    rng = random.Random(seed)
    for job in jobs:
        ok = rng.random() > 0.02
        figures = {
            "status": "ok" if ok else "error",
            "error": "" if ok else "InputError: input_bound 5: the moves cannot be made",
            "spectral_radius": rng.uniform(0.5, 0.6),
            "max_abs_input[1]": 4.99,
            "max_abs_input[2]": 4.98,
            "period": 3.2,
            "iterations": rng.randint(20, 80),
            "elapsed_s": rng.uniform(1.0, 3.0),
            "worker": "host:1",
        }
        table.add(_row(job, figures, f"jobs/{job.key}", spec.key))
    table.flush()
    summary = sweep_summary("design", table.rows, 0) | {"spec": spec.key}
    (out / "summary.json").write_text(json.dumps(summary, default=str), encoding="utf-8")
    return out
