"""The model law with the payload in its model: the hybrid cycle's lifted map."""

import numpy as np
import pytest

from repetita.hybrid import hybrid_floquet
from repetita.models.mjcf_export import Payload
from repetita.plants.rc_params import ScaraPlantParams
from repetita.rc.lifted import lifted_cycle
from repetita.rc.model_law import ModelRCSettings
from repetita.rc.run import run_repetitive
from repetita.recovery import cycles_to_recover


def test_lifted_map_with_payload_has_the_hybrid_monodromy(seed_cycle):
    # The lifted map linearises along the desired cycle, hybrid_floquet along
    # the sampled orbit of the held input: they differ by the hold's O(dt²)
    # (measured 3.3e-7 on the entries, 2.3e-7 on ρ). Without the jumps at
    # the switches the map would be that of a different system.
    load = Payload(0.2)
    L = lifted_cycle(seed_cycle, 0.002, payload=load)
    hyb = hybrid_floquet(seed_cycle, load)
    np.testing.assert_allclose(L.monodromy, hyb.monodromy, atol=1e-6)
    rho = np.abs(np.linalg.eigvals(L.monodromy)).max()
    assert rho == pytest.approx(hyb.spectral_radius, rel=1e-6)
    bare = np.abs(np.linalg.eigvals(lifted_cycle(seed_cycle, 0.002).monodromy)).max()
    assert abs(bare - rho) > 1e-3  # the payload is in the map


def test_model_law_learns_a_half_kilogram_payload_it_knows(seed_cycle):
    # 0.5 kg on the MuJoCo plant with the default mismatch and friction: the
    # model law without the payload diverges (measured: at cycle 5); with the
    # payload in its lifted map and identification it is within 1 mm at pick
    # and place for good from cycle 6 (measured), inside the 15.
    load = Payload(0.5)
    plant = ScaraPlantParams(engine="mujoco", payload=load)
    known = run_repetitive(
        seed_cycle,
        law="model",
        plant_params=plant,
        cycles=15,
        settings=ModelRCSettings(payload=load),
    )
    worst = np.maximum(known.pick_error, known.place_error)
    assert not known.history.diverged and len(worst) == 15
    k = cycles_to_recover(worst[:, None], 1e-3)
    assert k is not None and k < 15
    # Told nothing (the plant's payload is otherwise the law's, with the
    # plant's one-sample sensor delay).
    blind = run_repetitive(
        seed_cycle, law="model", plant_params=plant, cycles=15, settings=ModelRCSettings(delay=1)
    )
    assert blind.history.diverged
    for bad in ({"lift_friction": True}, {"identify_after": ()}):
        with pytest.raises(ValueError, match="identify_after with 0"):
            ModelRCSettings(payload=load, **bad)


def test_recovery_on_the_payload_system_is_the_hybrid_one(seed_cycle):
    # The prediction on the velocity-coordinate system of the payload cycle
    # (continuous, along the desired cycle) against one built from
    # hybrid_floquet's monodromy (sampled orbit of the held input, in (q, p),
    # with the jumps), both seen at the pick: the pick comes before the
    # switch's effect, so C(t_pick) Φ(t_pick) is the bare arm's. The hold's
    # O(dt²) (2.3e-7 on ρ, first test) and the exact-versus-linear start
    # offset (|Δ|² ≈ 1e-4 relative) bound the difference; 1e-3 of the first
    # deviation covers both with margin.
    from repetita.cycles import pick_place_times
    from repetita.floquet import floquet
    from repetita.recovery import _output_maps, _state_offset, predict_recovery
    from repetita.robust.payload import payload_system

    load = Payload(0.5)
    pert = np.array([0.01, -0.01, 0.0, 0.0])
    vs = payload_system(seed_cycle, load)
    fl = floquet(vs)
    t_pick = pick_place_times(seed_cycle)[:1]
    pred = predict_recovery(seed_cycle, pert, cycles=8, times=t_pick, velocity_system=vs)
    hyb = hybrid_floquet(seed_cycle, load)
    assert fl.spectral_radius == pytest.approx(hyb.spectral_radius, rel=1e-5)
    C, _ = _output_maps(seed_cycle, t_pick, None)
    dx = _state_offset(seed_cycle, pert)
    expected = []
    for _ in range(8):
        expected.append(np.linalg.norm(C[0] @ dx))
        dx = hyb.monodromy @ dx
    np.testing.assert_allclose(pred.deviation[:, 0], expected, atol=1e-3 * expected[0])
    bare = predict_recovery(seed_cycle, pert, cycles=8, times=t_pick)
    # The payload is visible in the prediction (not the bare arm's).
    assert np.max(np.abs(bare.deviation[:, 0] - expected)) > 1e-2 * expected[0]
