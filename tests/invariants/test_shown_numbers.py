"""What the commands print and the report shows equals the JSON, in SI, at the label's scale.

The scale is read from each label ("(mm)") and the JSON key's unit suffix
(``_m``) by :mod:`tests.shown`, not from the program: metres printed under a
millimetre header fail, whatever the page or the table claims about itself.
"""

from __future__ import annotations

import json
import re

import pytest
from tests.cli.helpers import run_cli
from tests.shown import assert_shown, check_report_page, expected_scale, rich_table


@pytest.fixture(scope="module")
def rc_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rc") / "out"
    proc = run_cli(
        "learn", "rc", "--law", "model", "--cycles", "3", "--open-loop-cycles", "2", "--outdir", out
    )
    # Three cycles are judged not converged over the window (exit 4); the table, the
    # sentences and the folder are written all the same, and they are what is checked.
    assert proc.returncode == 4, proc.stderr
    return proc.stdout, out


def test_learn_rc_table_equals_the_json_in_mm(rc_run):
    stdout, out = rc_run
    data = json.loads((out / "history.json").read_text())
    header, rows = rich_table(stdout)
    assert header == ["phase", "cycle", "pick error (mm)", "place error (mm)"]
    ol = data["open_loop"]
    n = len(data["pick_error_m"])
    learning, open_loop, settled = set(), 0, 0
    for phase, cycle, pick, place in rows:
        if phase == "learning":
            learning.add(int(cycle))
            k = int(cycle) - 1
            values = data["pick_error_m"][k], data["place_error_m"][k]
            keys = "pick_error_m", "place_error_m"
        elif phase.startswith("open loop") and cycle:
            k = int(cycle) - n - 1
            values = ol["pick_error_m"][k], ol["place_error_m"][k]
            keys = "open_loop.pick_error_m", "open_loop.place_error_m"
            open_loop += 1
        else:
            settled += 1
            assert phase == "open loop, settled"
            values = ol["steady_pick_error_m"], ol["steady_place_error_m"]
            keys = "open_loop.steady_pick_error_m", "open_loop.steady_place_error_m"
        for text, value, key, label in zip((pick, place), values, keys, header[2:]):
            assert_shown(text, value, expected_scale(label, key), f"cycle {cycle} {label}")
    # The first and last learning cycles, every open-loop cycle and the settled run.
    assert {1, n} <= learning
    assert open_loop == len(ol["pick_error_m"]) and settled == 1


def test_learn_rc_sentences_equal_the_json(rc_run):
    stdout, out = rc_run
    ol = json.loads((out / "history.json").read_text())["open_loop"]
    text = " ".join(stdout.split())
    radius = ol["recovery_radius"]
    m = re.search(r"a start at rest up to ([\d.]+) mm off at the gripper", text)
    assert m, text
    assert_shown(m.group(1), radius["radius_m"], 1e3, "recovery radius (mm)")
    m = re.search(r"largest multiplier ([\d.]+)\)", text)
    assert_shown(m.group(1), radius["spectral_radius"], 1.0, "largest multiplier")
    m = re.search(r"back within ([\d.]+) mm of the learned orbit in (\d+) cycles", text)
    assert m, text
    assert_shown(m.group(1), ol["recover_tol_m"], 1e3, "recovery tolerance (mm)")
    assert int(m.group(2)) == ol["cycles_to_recover"]
    # The recovery's reference, and that reference's own distance from the targets.
    m = re.search(r"the learned orbit passes ([\d.]+) / ([\d.]+) mm from the pick / place", text)
    assert m, text
    assert_shown(m.group(1), ol["steady_pick_error_m"], 1e3, "orbit to pick target (mm)")
    assert_shown(m.group(2), ol["steady_place_error_m"], 1e3, "orbit to place target (mm)")


@pytest.fixture(scope="module")
def rc_folder(tmp_path_factory, seed_cycle):
    from repetita.rc.run import run_repetitive
    from repetita.writers.rc import write_repetitive

    out = tmp_path_factory.mktemp("rc-report")
    run = run_repetitive(seed_cycle, law="model", cycles=2, open_loop_cycles=3)
    write_repetitive(run, out, seed_cycle)
    return out


def test_report_cells_equal_the_json_at_the_labels_scale(rc_folder):
    from repetita.report import write_reports

    write_reports(rc_folder)
    n = check_report_page(rc_folder, (rc_folder / "report.html").read_text())
    # The pick/place rows (2 learning cycles and the settled run, two columns each),
    # the recovery cycles measured and predicted, the radius and its multiplier.
    assert n >= 10
