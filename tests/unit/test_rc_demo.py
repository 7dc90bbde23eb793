"""The library entry point used by ``repetita demo``."""

import json

from repetita.learning.repetitive import run_repetitive_demo


def test_rc_demo_writes_both_laws(seed_cycle, tmp_path):
    results = run_repetitive_demo(seed_cycle, tmp_path, cycles=3)
    assert set(results) == {"seed", "model"}
    for law in ("seed", "model"):
        folder = tmp_path / f"rc-{law}"
        for name in ("learned_input.csv", "history.json", "history.csv", "settings.json"):
            assert (folder / name).exists(), (law, name)
        for name in ("tracking.png", "workspace.png", "errors.png", "input.png"):
            assert (folder / name).stat().st_size > 1000, (law, name)
        data = json.loads((folder / "history.json").read_text())
        assert data["law"] == law
        assert len(data["pick_error_m"]) == 3
        # Three cycles of learning already shrink the place error of the first cycle.
        assert results[law].place_error[-1] < 0.5 * results[law].place_error[0]
