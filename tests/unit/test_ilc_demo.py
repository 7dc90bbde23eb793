"""The redundant-arm demo writes every figure of seed 002 and a summary per example."""

import json

from repetita.writers.ilc import DEMO_CASES, run_redundant_demo

STEMS = (
    "rms",
    "paths",
    "arm_first",
    "arm_last",
    "feedback_tangential",
    "feedback_normal",
    "learned_tangential",
    "learned_normal",
    "torques",
    "nyquist",
)


def test_demo_writes_all_examples(tmp_path):
    # Two of the six runs keep the test short; the others differ only in path and law.
    cases = ("straight", "singular_on")
    out = run_redundant_demo(tmp_path, trials=2, cases=cases)
    assert set(out) == set(cases)
    assert set(DEMO_CASES) >= {"straight", "parabola", "singular_off", "singular_on"}
    for key, summary in out.items():
        saved = json.loads((tmp_path / key / "result.json").read_text())
        assert saved["rms_error_m"] == summary["rms_error_m"] and len(saved["rms_error_m"]) == 2
        assert saved["min_manipulability"] > 0 and saved["peak_joint_speed"] > 0
        for stem in STEMS:
            assert (tmp_path / key / f"{stem}.png").stat().st_size > 0
