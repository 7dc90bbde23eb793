"""Design of α̂ (seed 002, eq. 27) from W(s) (eq. 26): analytic cases and checks.

The designer (``repetita.ilc.filter_design``) is checked against cases
whose best lead-lag is known in closed form, against an independent global
search (scipy's differential evolution), and against the independent
``convergence_analysis`` of ``redundant.py`` for condition (10).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import differential_evolution

from repetita.ilc.convergence import convergence_analysis
from repetita.ilc.filter_design import _Factor, _tustin, default_band, design_lead_lag
from repetita.ilc.filters import LeadLag, wcam_order1
from repetita.ilc.laws import DeLucaLearner
from repetita.ilc.loop import linearised_loop
from repetita.ilc.run import METHODS
from repetita.models import deluca3r
from repetita.paths import straight_path
from repetita.plants.cartesian import CartesianGains

DT = 0.025
W1 = wcam_order1()


def _first_order(tau):
    return lambda om: (1.0 / (1.0 + 1j * om * tau))[:, None]


def _factor(alpha, w, om):
    """|F(β̂ − α̂w)| with F = β̂ = W⁽¹⁾, written out here, independent of the module."""
    F = W1.response(om, DT)
    return np.abs(F * (F - alpha.response(om, DT) * w))


def test_gradient_matches_finite_differences():
    # The optimiser's gradient comes from the Tustin form s' = (2/T)(z−1)/(z+1);
    # central differences of the module's own factor (step 1e-6, error O(h²) ≈ 1e-12
    # relative to terms of order 1) must agree to 1e-7.
    om = np.linspace(0.1, np.pi / DT, 60)
    w = np.stack([1 / (1 + 1j * om * 0.1), 0.5 / (1 + 1j * om * 0.3)])
    F = W1.response(om, DT)
    f = _Factor(F, F, w, _tustin(om, DT), om, 1, DT)
    x = np.array([0.8, np.log(0.2), np.log(0.02)])
    h = 1e-6
    numeric = np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(3)])
    assert np.abs(f.jac(x) - numeric).max() < 1e-7


def test_exact_inverse_plant_recovers_the_lead_lag():
    # w = 1/α*(jω) with α* a lead-lag of the family, discretised as it runs: the family
    # holds c·α* (k = c k*), for which F(β̂ − α̂w) = W⁽¹⁾(W⁽¹⁾ − c). On the band (0, ω_h]
    # W⁽¹⁾ decreases from 1 to u_h, and the best real c equalises the two ends:
    # 1 − c = c u_h − u_h², c = (1 + u_h²)/(1 + u_h). The designer must do at least as
    # well (it may do better with a slightly different α̂), and its α̂ must be α*'s
    # shape: τ_z and τ_p within 3 % (measured 1 % and 0.4 %) and the same shift.
    star = LeadLag(gain=0.8, tau_z=0.3, tau_p=0.05, lead=DT)
    hi = 10.0
    d = design_lead_lag(lambda om: (1 / star.response(om, DT))[:, None], DT, band=(0, hi))
    u_h = W1.response(hi, DT)
    c = (1 + u_h**2) / (1 + u_h)
    a = d.alpha[0]
    assert d.shift == (1,)
    assert d.band_contraction[0] <= (1 - c) * (1 + 1e-3)
    assert a.tau_z == pytest.approx(0.3, rel=0.03)
    assert a.tau_p == pytest.approx(0.05, rel=0.03)
    # k between c k* and k*: the real-gain optimum and the exact inverse (2 % slack
    # for the complex correction the designer may add).
    assert 0.98 * c * 0.8 <= a.gain <= 1.02 * 0.8


@pytest.mark.parametrize("tau", [0.1, 0.3])
def test_first_order_loop_gives_unit_gain_and_zero_at_the_pole(tau):
    # w = 1/(1 + sτ): the ideal α̂ is the inverse, k_α = 1 and τ_z = τ; the pole τ_p
    # cannot vanish (bounded below by T_c/4), and the shift Δ compensates its lag.
    # Tolerances: k within 1 % and τ_z within 5 % (measured 0.04 % and 3.4 %: the
    # residual pole and the discretisation shift the best zero a little).
    d = design_lead_lag(_first_order(tau), DT, band=(0, 10.0))
    a = d.alpha[0]
    assert a.gain == pytest.approx(1.0, rel=0.01)
    assert a.tau_z == pytest.approx(tau, rel=0.05)
    assert d.band_contraction[0] < 0.05  # eq. 30 would give ≥ 0.5 at ω → 0 (k = 0.5)


def test_first_order_design_matches_an_independent_global_search():
    # Differential evolution over the same parameters and shifts, with condition (10)
    # as a penalty, evaluated by the factor written in this file. SLSQP from a few
    # starts is a local method: it must reach the global search's value within 2 %
    # plus 1e-4 (DE's own convergence tolerance on a value near 0.002; measured
    # 0.00224 against 0.00223).
    tau, hi, limit = 0.1, 10.0, 0.95
    w_fn = _first_order(tau)
    om_b = np.linspace(1e-3, hi, 40)
    om_a = np.linspace(1e-3, np.pi / DT, 200)
    wb, wa = w_fn(om_b)[:, 0], w_fn(om_a)[:, 0]
    best = np.inf
    for shift in range(4):

        def cost(x, shift=shift):
            a = LeadLag(x[0], np.exp(x[1]), np.exp(x[2]), shift * DT)
            over = max(0.0, _factor(a, wa, om_a).max() - limit)
            return _factor(a, wb, om_b).max() + 100 * over

        bounds = [(0.05, 2.5), (np.log(1e-3), np.log(2.0)), (np.log(DT / 4), np.log(2.0))]
        res = differential_evolution(cost, bounds, seed=1, tol=1e-8, maxiter=60, polish=True)
        best = min(best, res.fun)
    d = design_lead_lag(w_fn, DT, band=(0, hi), limit=limit)
    assert d.band_contraction[0] <= best * 1.02 + 1e-4


@pytest.fixture(scope="module")
def seed_design():
    # The loop of eq. 26 at the start of example 1: data (28)-(29), q0 = (−π/2, 0, π/2).
    path = straight_path()
    loop = linearised_loop(deluca3r(), CartesianGains(), path.q0, path.sample([0.0])[3][0])
    return loop, design_lead_lag(loop, DT)


def test_condition10_up_to_nyquist_by_convergence_analysis(seed_design):
    # The independent check of redundant.py on 5000 frequencies up to Nyquist, with the
    # designed learner as DeLucaLearner runs it: the diagonal factor stays under the
    # imposed bound (0.95; 1e-3 for the different grid) and the 2×2 radius under 1,
    # and both agree with the design's own report (to 1e-2: grids of 2000 and 5000).
    loop, d = seed_design
    ca = convergence_analysis(loop, d.learner(), DT, omega=np.linspace(1e-3, np.pi / DT, 5000))
    assert ca.success and d.success
    assert np.all(ca.max_filtered <= d.limit + 1e-3)
    assert ca.max_filtered == pytest.approx(d.max_contraction, abs=1e-2)
    assert ca.spectral.max() == pytest.approx(d.max_spectral, abs=1e-2)


def test_design_beats_eq30_in_band_on_the_seed_arm(seed_design):
    # The objective itself, checked by the independent analysis: in the default band
    # the worst factor of eq. 30 is that of convergence_analysis for DeLucaLearner()
    # (measured 0.67/0.83 diagonal), the design's must be below half of it.
    loop, d = seed_design
    om = np.linspace(max(d.band[0], 1e-3), d.band[1], 500)
    seed = convergence_analysis(loop, DeLucaLearner(), DT, omega=om)
    ours = convergence_analysis(loop, d.learner(), DT, omega=om)
    assert np.all(ours.max_filtered < 0.5 * seed.max_filtered)
    assert ours.max_filtered == pytest.approx(d.band_contraction, abs=1e-2)
    assert d.reference_band_contraction == pytest.approx(seed.max_filtered, abs=1e-2)


def test_result_object_learner_and_plot(seed_design):
    _, d = seed_design
    learner = d.learner()
    assert isinstance(learner, DeLucaLearner) and learner.alpha == d.alpha
    assert [a.shift(DT) for a in d.alpha] == list(d.shift)
    assert all(DT / 4 <= a.tau_p <= 2.0 for a in d.alpha)  # the imposed bounds
    fig = d.plot()
    assert len(fig.axes[0].lines) >= 4


def test_default_band_is_where_the_memory_forgets_five_percent():
    # 1 − W⁽¹⁾² = f at cos(ωT) = 2√(1 − f) − 1; the function scans 4001 points to
    # Nyquist, so it must agree to one grid step (π/T/4000 = 0.031 rad/s).
    f = 0.05
    exact = np.arccos(2 * np.sqrt(1 - f) - 1) / DT
    lo, hi = default_band(DT, W1, W1, forgetting=f)
    assert lo == 0.0 and abs(hi - exact) <= np.pi / DT / 4000


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"band": (5.0, 5.0)}, "empty"),
        ({"band": (8.0, 2.0)}, "empty"),
        ({"band": (0.0, 200.0)}, "above Nyquist"),
        ({"dt": 0.0}, "dt must be positive"),
        ({"dt": -0.01}, "dt must be positive"),
        ({"limit": 1.0}, "limit"),
    ],
)
def test_bad_input_names_the_problem(kwargs, match):
    args = {"dt": DT} | kwargs
    dt = args.pop("dt")
    with pytest.raises(ValueError, match=match):
        design_lead_lag(_first_order(0.1), dt, **args)


def test_cli_choices_are_the_methods():
    # The CLI keeps a literal tuple (no CasADi import to build the parser); it must
    # equal METHODS so that every learning law is reachable from the command line.
    from repetita.cli import build_parser

    parser = build_parser()
    learn = next(a for a in parser._subparsers._actions if a.dest == "command").choices["learn"]
    ilc = next(a for a in learn._subparsers._actions if a.dest == "law").choices["ilc"]
    method = next(a for a in ilc._actions if a.dest == "method")
    assert tuple(method.choices) == METHODS
