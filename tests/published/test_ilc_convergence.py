"""Seed 002, eqs. 10-11 and 26: the convergence condition and the limit error.

The linearised loop of eq. 26 at the start of example 1 predicts whether the
learning of eq. 19 converges (condition 10) and what error remains (eq. 11);
both are checked against the simulated nonlinear arm.
"""

import numpy as np
import pytest

from repetita.ilc.convergence import convergence_analysis, predicted_limit_error
from repetita.ilc.filters import LeadLag
from repetita.ilc.laws import DeLucaLearner
from repetita.ilc.loop import linearised_loop
from repetita.ilc.run import run_ilc
from repetita.models import deluca3r
from repetita.paths import parabola_path, straight_path
from repetita.plants.model_ilc import RedundantArmPlant


@pytest.fixture(scope="module", params=[straight_path, parabola_path], ids=["ex1", "ex2"])
def plant(request):
    return RedundantArmPlant(deluca3r(), request.param())


def _loop(plant, q=None, k=0):
    q = plant.q0 if q is None else q
    return linearised_loop(plant.arm, plant.gains, q, plant.phi_ref[k])


def test_condition10_holds_for_eq30_and_learning_converges(plant):
    ca = convergence_analysis(_loop(plant), DeLucaLearner(), plant.dt)
    assert ca.success and np.all(ca.max_filtered < 1)
    res = run_ilc(plant, trials=10)
    # Never stopped for diverging, and falling every trial (success also asks for 1/10).
    assert res.history.success and np.all(np.diff(res.rms_error) < 0)


def test_condition10_violated_predicts_divergence(plant):
    # k_α = 3: at low frequency β̂ − α̂w ≈ 1 − 3 = −2, outside the unit circle.
    bad = DeLucaLearner(alpha=LeadLag(gain=3.0))
    ca = convergence_analysis(_loop(plant), bad, plant.dt)
    assert not ca.success
    rms = run_ilc(plant, learner=bad, trials=15).rms_error
    assert rms[-1] > 2 * rms.min()


#: Eq. 11's limit error over the simulated one after 40 trials, measured with eqs. 19,
#: 27-30 as printed (docs/ilc.md): the regression figures of this reproduction.
EQ11_RATIO = {"ex1": 0.920, "ex2": 1.767}


def test_eq11_limit_error_against_simulation(plant, request):
    # Eq. 11 with the loop linearised at mid-path on the converged (40th) trial, the
    # motion eq. 11 speaks of. The seed uses eq. 26 only as a design support: the arm
    # moves through configurations with other W(s), so the prediction and the
    # simulation need not agree (ex2: 1.77), but the ratio is a deterministic figure
    # of the law: changing the integration (4 or 16 RK substeps per sample instead of
    # 8) moves it by less than 1e-5, while leaving eq. 19's memory filter β̂ out moves
    # it to 0.52 (ex1) and 0.96 (ex2), and halving k_α to 0.77 (ex1). 2 % covers the
    # third digit of the figure and round-off with a margin of 1000 over the
    # integration error, and fails on any of those changes of the law.
    sim = run_ilc(plant, trials=40)
    mid = (plant.t.size - 1) // 2
    q_mid = sim.history.trials[-1].extras["q"][mid]
    loop = _loop(plant, q_mid, mid)
    pred = predicted_limit_error(loop, DeLucaLearner(), plant.t, plant.p_ref)
    rms_pred = np.sqrt(np.mean(np.sum(pred**2, axis=1)))
    ratio = sim.rms_error[-1] / rms_pred
    assert ratio == pytest.approx(EQ11_RATIO[request.node.callspec.id], rel=0.02)
