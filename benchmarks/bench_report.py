"""What the reports and animations add to ``repetita demo`` (target: ≤ 20 %), and their size.

For each demo (``scara``, ``redundant``) the command is run once in a
subprocess (wall time T_cmd, which includes everything). Then, in this
process and on the same machine:

* T_report: ``write_reports`` of the demo's folder, exactly the last step of
  the command (it reads the files and writes every ``report.html``);
* T_anim: the animations the command made, made again from the same data:
  for the seed-000 demo the designed cycle (read back from
  ``design/cycle.csv``) and one repetitive-control run (two in the demo), for
  the seed-002 demo one ILC run (six in the demo), each rendered to the HTML
  player as the command does.

The overhead is (T_report + T_anim) / (T_cmd − T_report − T_anim): the share
the report adds to the command without it. Also printed: the size of the
largest ``report.html`` (target ≤ 5 MB) and of all pages together.

Run: ``python benchmarks/bench_report.py``
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _timed(func, repeat=3):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - t0)
    return best


def _run_demo(which: str, out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "repetita", "demo", which, "-o", str(out)],
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - t0


def _scara_animations(out: Path) -> float:
    from repetita.formats import read_cycle_csv
    from repetita.models import scara
    from repetita.rc.run import run_repetitive
    from repetita.report.animate import animation_html, cycle_animation, repetitive_animation

    cycle = read_cycle_csv(out / "design" / "cycle.csv", scara())
    t_cycle = _timed(lambda: animation_html(cycle_animation(cycle)))
    # A short learning run: the animation shows the open-loop cycles only, so its
    # cost does not depend on the number of learning cycles.
    rc = run_repetitive(cycle, law="model", cycles=2, open_loop_cycles=10)
    t_rc = _timed(lambda: animation_html(repetitive_animation(rc, cycle)))
    print(f"  animation, designed cycle: {t_cycle:.3f} s; one RC run: {t_rc:.3f} s (x2 in demo)")
    return t_cycle + 2 * t_rc


def _redundant_animations(out: Path) -> float:
    from repetita.ilc.run import run_ilc
    from repetita.models import deluca3r
    from repetita.paths import example_path
    from repetita.plants.model_ilc import RedundantArmPlant

    res = run_ilc(RedundantArmPlant(deluca3r(), example_path("straight")), "deluca", trials=10)
    from repetita.report.animate import animation_html
    from repetita.writers.ilc import ilc_animation

    t = _timed(lambda: animation_html(ilc_animation(res)))
    print(f"  animation, one ILC run: {t:.3f} s (x6 in demo)")
    return 6 * t


def main() -> None:
    from repetita.report import write_reports

    with tempfile.TemporaryDirectory() as tmp:
        for which, animations in (
            ("scara", _scara_animations),
            ("redundant", _redundant_animations),
        ):
            out = Path(tmp) / which
            t_cmd = _run_demo(which, out)
            t_report = _timed(lambda out=out: write_reports(out))
            print(f"== repetita demo {which}: command {t_cmd:.2f} s wall")
            print(f"  reports (write_reports of the folder): {t_report:.3f} s")
            t_anim = animations(out)
            extra = t_report + t_anim
            base = t_cmd - extra
            sizes = sorted((p.stat().st_size, p) for p in out.rglob("report.html"))
            print(
                f"  overhead: reports {t_report:.2f} s + animations {t_anim:.2f} s = {extra:.2f} s "
                f"against {base:.2f} s without them: ratio {extra / base:.3f} (target <= 0.20)"
            )
            print(
                f"  report.html: {len(sizes)} files, largest {sizes[-1][0] / 1e6:.2f} MB "
                f"({sizes[-1][1].relative_to(out)}; target <= 5 MB per page), "
                f"all pages together {sum(s for s, _ in sizes) / 1e6:.2f} MB"
            )


if __name__ == "__main__":
    main()
