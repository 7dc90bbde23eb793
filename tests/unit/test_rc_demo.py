"""The library entry point used by ``repetita demo``."""

import json

import numpy as np

from repetita.writers.rc import run_repetitive_demo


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


def test_history_splits_the_rms_error_into_angles_and_velocities(tmp_path):
    """history.json reports angle (rad) and velocity (rad/s) errors apart; in quadrature
    they make the Euclidean RMS of the whole state error (mean of a sum of squares)."""
    import json

    from repetita.cycles import seed_cycle
    from repetita.plants.rc_params import ScaraPlantParams
    from repetita.rc.run import run_repetitive
    from repetita.writers.rc import write_repetitive

    cycle = seed_cycle()
    res = run_repetitive(cycle, law="model", cycles=3, open_loop_cycles=1)
    write_repetitive(res, tmp_path, cycle, ScaraPlantParams(), plots=False)
    h = json.loads((tmp_path / "history.json").read_text())
    a, v = np.array(h["rms_angle_error_rad"]), np.array(h["rms_velocity_error_rad_s"])
    assert len(a) == len(v) == 3 and "rms_error" not in h
    # Rounding of two sums of squares: 1e-12 relative.
    np.testing.assert_allclose(np.hypot(a, v), res.history.rms_error, rtol=1e-12)
    # The model law learns: both parts fall from the nominal input's cycle.
    assert a[-1] < 0.1 * a[0] and v[-1] < 0.5 * v[0]
