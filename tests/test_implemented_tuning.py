"""Tuning on the implemented loop (issue 12) against references computed another way.

* the NLP's loop formula (Tustin blocks at s = j c tan(ωT/2), prewarp and D
  filter in closed form) against the realization read off the controller's
  step (SampledLoop);
* the tuned designs against an independent closed-loop simulation written in
  the tests (RK4 on eq. 1 with the hold and the delays as switch instants,
  fractional delays included; the reference controller of the C), whose
  impulse response's DTFT gives bandwidth and peak;
* the exact stability verdict against eigenvalues, and ``schur_stable``
  against NumPy roots;
* the refusals against a direct search along the bandwidth contour with
  SampledLoop (not the tuner's model).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_models import impulse_metrics, simulate_locked_rk4
from scipy.optimize import brentq, minimize_scalar
from tolerances import TOL

import sea_design as sd
from sea_design.discrete import DiscreteController, default_d_filter_hz, discretize
from sea_design.errors import InfeasibleDesign, InvalidParameter
from sea_design.model.gains import DobFilter, PDGains
from sea_design.model.sampled import sampled_loop, zoh_plant
from sea_design.model.transfer import controlled_plant
from sea_design.numerics.exact import schur_stable
from sea_design.tuning import (
    LoopModel,
    closed_loop_polynomial,
    delay_free_peak_db,
    gain_problem,
    hn_bandwidth,
    measured_bandwidth,
    target_peak_db,
)
from sea_design.tuning.implemented_nlp import ALPHA_TOL
from sea_design.tuning.stability import loop_is_stable, loop_verdict

TABLE_I = sd.Actuator.symbitron()  # T_i = 1 ms, T_o = 2 ms
Q = DobFilter(10.0)


def _reference(pd, act=TABLE_I, seconds=3.0):
    """Bandwidth and peak of the exported design by the independent RK4 simulation."""
    design = discretize(act, pd, pd.alpha, Q, pd.rate_hz)
    n = int(seconds * pd.rate_hz)
    imp = np.zeros(n)
    imp[0] = 1.0  # 1 N m for one sample: far from the torque limit (checked)
    tk, u = simulate_locked_rk4(act, DiscreteController(design), imp, pd.rate_hz, substeps=10)
    assert np.max(np.abs(u)) < act.tau_max
    assert np.max(np.abs(tk[-50:])) < 1e-12 * np.max(np.abs(tk))  # decayed: the DTFT is complete
    return impulse_metrics(tk, pd.rate_hz)


# -- the model the NLP is written on --------------------------------------------------------


@pytest.mark.parametrize(
    "rate, alpha, fd", [(1000.0, 0.7, None), (1000.0, 0.0, 180.0), (1500.0, 0.5, None)]
)
def test_loop_formula_matches_the_controller_realization(rate, alpha, fd):
    rng = np.random.default_rng(12)
    for _ in range(4):
        kp, kd = rng.uniform(0.0, 5.0), rng.uniform(0.01, 0.15)
        model = LoopModel.of(TABLE_I, rate, alpha, Q, fd)
        design = discretize(TABLE_I, PDGains(kp, kd), alpha, Q, rate, fd)
        assert float(model.d_filter(kp, kd)) == pytest.approx(design.d_filter_hz, rel=1e-13)
        w = 2 * np.pi * np.geomspace(0.1, 0.45 * rate, 40)
        ref = sampled_loop(design, TABLE_I).torque_response(w)
        got = model.response(kp, kd, w).value()
        np.testing.assert_allclose(got, ref, rtol=TOL.loop_formula_rel, atol=0)


def test_one_model_on_many_grids_keeps_each_grids_own_plant_values():
    """The plant's NumPy values are kept per grid: one model evaluated on grids of the same
    shape and on a grid again, each against the realization (a key that ignored the values
    or the period would return another grid's plant)."""
    rng = np.random.default_rng(21)
    model = LoopModel.of(TABLE_I, 1000.0, 0.6, Q)
    design = discretize(TABLE_I, PDGains(1.2, 0.05), 0.6, Q, 1000.0)
    loop = sampled_loop(design, TABLE_I)
    grids = [2 * np.pi * np.sort(rng.uniform(0.1, 450.0, 30)) for _ in range(3)]
    for w in grids + grids[:1] + [2 * np.pi * np.geomspace(1.0, 400.0, 7)]:
        got = model.response(1.2, 0.05, w).value()
        np.testing.assert_allclose(got, loop.torque_response(w), rtol=TOL.loop_formula_rel, atol=0)
    scalar = float(grids[0][3])
    got = model.response(1.2, 0.05, scalar).value()
    np.testing.assert_allclose(
        got, loop.torque_response(np.array([scalar]))[0], rtol=TOL.loop_formula_rel
    )
    other = LoopModel.of(TABLE_I, 2000.0, 0.6, Q)  # another period: its own plant
    d2 = discretize(TABLE_I, PDGains(1.2, 0.05), 0.6, Q, 2000.0)
    np.testing.assert_allclose(
        other.response(1.2, 0.05, grids[0]).value(),
        sampled_loop(d2, TABLE_I).torque_response(grids[0]),
        rtol=TOL.loop_formula_rel,
    )


def test_prewarp_closed_form_is_the_bandwidth_of_hn():
    rng = np.random.default_rng(3)
    for kd in [0.0, *rng.uniform(0.0, 0.3, 6)]:
        kp = rng.uniform(0.0, 20.0)
        w = hn_bandwidth(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, kp, kd)
        assert w == pytest.approx(measured_bandwidth(TABLE_I, kp, kd), rel=TOL.double_rel)


def test_default_d_filter_rule_written_generically():
    for f_bw, rate in [(10.0, 1000.0), (60.0, 1000.0), (30.0, 300.0), (300.0, 1000.0)]:
        model = LoopModel.of(TABLE_I, rate, 0.0, Q)
        from sea_design.tuning.loop_model import default_d_filter

        assert default_d_filter(f_bw, rate) == default_d_filter_hz(f_bw, rate)
        del model


def test_delay_free_peak_closed_form_against_a_dense_search():
    act0 = TABLE_I.without_delays()
    for wd, zd in [(20.0, 0.7), (30.0, 1.0), (50.0, 1.5), (40.0, 1.3)]:
        g = sd.tune_pd(act0, wd, zd)
        w = np.geomspace(0.1, 1e4, 20001)
        m = np.abs(controlled_plant(act0, g, w))
        i = int(np.argmax(m))
        r = minimize_scalar(
            lambda x, g=g: -abs(controlled_plant(act0, g, x)[()]),
            bounds=(w[i - 1], w[i + 1]),
            method="bounded",
            options={"xatol": 1e-10},
        )
        ref = 20 * math.log10(max(m[i], -r.fun))
        assert delay_free_peak_db(act0, g.kp, g.kd) == pytest.approx(ref, abs=1e-9)
        assert target_peak_db(TABLE_I, wd, zd) == delay_free_peak_db(act0, g.kp, g.kd)
    # heavily damped plant with K_D = 0: no peak above DC
    heavy = sd.Actuator(1.0, 200.0, 1000.0)
    assert delay_free_peak_db(heavy, 0.5, 0.0) == 0.0
    w = np.geomspace(0.01, 1e4, 5001)
    assert np.max(np.abs(controlled_plant(heavy, PDGains(0.5, 0.0), w))) <= 1.0 + 1e-12


# -- exact stability ------------------------------------------------------------------------


def test_schur_stable_against_numpy_roots():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(400):
        n = int(rng.integers(1, 10))
        r = rng.uniform(0.2, 1.3, n) * np.exp(1j * rng.uniform(0.0, np.pi, n))
        r = np.where(rng.uniform(size=n) < 0.3, r.real + 0j, r)
        roots = np.concatenate([r, np.conj(r[np.abs(r.imag) > 0])])
        c = np.real(np.poly(roots))
        rho = np.max(np.abs(np.roots(c)))
        if abs(rho - 1.0) < 1e-6:
            continue
        assert schur_stable(list(c)) == (rho < 1.0)
        checked += 1
    assert checked > 300
    assert schur_stable([1.0, 0.0, 0.0]) and not schur_stable([1.0, -1.0])


@pytest.mark.parametrize(
    "gains, alpha, act",
    [
        (PDGains(0.52, 0.056), 0.74, TABLE_I),
        (PDGains(30.0, 0.2), 0.0, TABLE_I),  # unstable with the 3 ms delay
        (PDGains(30.0, 0.2), 0.0, TABLE_I.without_delays()),
        (PDGains(2.83, 0.0979), 0.6485, TABLE_I),
    ],
)
def test_characteristic_polynomial_is_that_of_the_realization(gains, alpha, act):
    design = discretize(act, gains, alpha, Q, 1000.0)
    loop = sampled_loop(design, act)
    a = loop.closed_loop_matrix()
    chi = closed_loop_polynomial(design, zoh_plant(act, 1000.0, act.ti + act.to))
    assert len(chi) - 1 == a.shape[0]
    ev = np.linalg.eigvals(a)
    # the exact polynomial's roots (Arb isolation, not float roots of expanded coefficients,
    # which misplace the clustered roots near z = 1 by ~1e-5) are the matrix's eigenvalues
    import flint

    roots = flint.fmpq_poly(list(reversed(chi))).complex_roots()
    zs = np.array(
        [complex(r.real.mid()) + 1j * float(r.imag.mid()) for r, m in roots for _ in range(m)]
    )
    assert zs.size == ev.size
    for z in zs:
        assert np.min(np.abs(ev - z)) < 1e-7 * max(1.0, abs(z))
    cert = sd.certify_loop_stability(design, act)
    assert cert.stable == (np.max(np.abs(ev)) < 1.0)
    assert cert.degree == a.shape[0]
    assert loop_is_stable(design, act) == (np.max(np.abs(ev)) < 1.0)  # the refusals' check
    # the tuning's check: the same proof without the realization
    assert loop_verdict(design, act) == (np.max(np.abs(ev)) < 1.0, a.shape[0])


# -- the tuning -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "wd, zd, alpha, rate",
    [
        (30.0, 1.0, 0.7, 1000.0),
        (20.0, 0.7, "max", 1000.0),
        (40.0, 0.9, 0.0, 1000.0),
        (30.0, 1.0, 0.7, 1500.0),  # T_i = 1.5 samples: the modified z-transform
        (30.0, 0.9, "max", 2500.0),  # T_i = 2.5, T_o = 5 samples
    ],
)
def test_implemented_gains_meet_the_demand_on_an_independent_simulation(wd, zd, alpha, rate):
    pd = sd.tune_pd(TABLE_I, wd, zd, method="implemented", rate_hz=rate, alpha=alpha, q=Q)
    bw, peak = _reference(pd)
    assert bw == pytest.approx(wd, rel=TOL.implemented_reference_rel)
    assert peak == pytest.approx(
        target_peak_db(TABLE_I, wd, zd), abs=TOL.implemented_reference_db_abs
    )
    # the design's own measurement (SampledLoop) is the same loop
    assert pd.bandwidth_hz_achieved == pytest.approx(bw, rel=TOL.implemented_reference_rel)
    assert pd.peak_db_achieved == pytest.approx(peak, abs=TOL.implemented_reference_db_abs)
    assert pd.stability.stable and pd.stability.spectral_radius < 1.0
    assert pd.method == "implemented" and pd.rate_hz == rate
    assert (pd.ti, pd.to) == (TABLE_I.ti, TABLE_I.to)


def test_the_design_is_what_discretize_makes_of_the_returned_gains():
    pd = sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.7)
    design = discretize(TABLE_I, pd, pd.alpha, Q, 1000.0)
    assert design.d_filter_hz == pytest.approx(pd.d_filter_hz, rel=1e-14)
    loop = sampled_loop(design, TABLE_I)
    assert loop.bandwidth_hz() == pytest.approx(pd.bandwidth_hz_achieved, rel=1e-12)
    assert loop.peak_db() == pytest.approx(pd.peak_db_achieved, abs=1e-10)
    # the prewarp of discretize is the bandwidth of H_n of these gains, as the NLP assumed
    assert design.prewarp_hz * 2 * math.pi == pytest.approx(
        hn_bandwidth(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, pd.kp, pd.kd), rel=1e-12
    )


def test_alpha_fixed_point_is_covered_by_the_gains_certificate():
    pd = sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha="max")
    am = sd.alpha_max(TABLE_I.without_delays(), PDGains(pd.kp, pd.kd), 10.0).alpha
    assert pd.alpha <= am <= pd.alpha + ALPHA_TOL
    assert pd.alpha_max == pytest.approx(am, abs=1e-15)
    assert pd.alpha_iterations >= 1


def _contour_peak(kp, wd=30.0, alpha=0.7):
    """SampledLoop: K_D with the first -3 dB crossing at wd for this K_P, and the peak."""

    def loop(kd):
        return sampled_loop(discretize(TABLE_I, PDGains(kp, kd), alpha, Q, 1000.0), TABLE_I)

    kd = brentq(lambda kd: loop(kd).bandwidth_hz() - wd, 0.02, 0.09, xtol=1e-12)
    return loop(kd).peak_db()


def test_infeasible_peak_names_the_lowest_reachable_and_it_is_reachable():
    with pytest.raises(InfeasibleDesign) as exc:
        sd.tune_pd(TABLE_I, 30.0, 1.3, method="implemented", rate_hz=1000.0, alpha=0.7)
    e = exc.value
    assert e.constraint == "peak" and "kp >= 0" in str(e)
    low = e.details["lowest_peak_db"]
    assert f"{low:+.4f}" in str(e)
    assert low > target_peak_db(TABLE_I, 30.0, 1.3)
    # a direct search along the contour (SampledLoop, not the tuner's model) finds nothing lower
    for kp in (0.0, 0.05, 0.2, 0.5):
        assert _contour_peak(kp) >= low - 1e-6
    assert _contour_peak(0.0) == pytest.approx(low, abs=1e-6)
    # ... and the nearest feasible demand is met
    pd = sd.tune_pd(
        TABLE_I, 30.0, 1.3, method="implemented", rate_hz=1000.0, alpha=0.7, peak_db=low + 0.002
    )
    assert pd.peak_db_achieved == pytest.approx(low + 0.002, abs=1e-6)
    assert pd.bandwidth_hz_achieved == pytest.approx(30.0, rel=1e-9)
    with pytest.raises(InfeasibleDesign):
        sd.tune_pd(
            TABLE_I, 30.0, 1.3, method="implemented", rate_hz=1000.0, alpha=0.7, peak_db=low - 0.01
        )


def test_gain_limits_bind_and_are_named():
    with pytest.raises(InfeasibleDesign) as exc:
        sd.tune_pd(TABLE_I, 30.0, 0.7, method="implemented", rate_hz=1000.0, alpha=0.7, kp_max=0.5)
    assert exc.value.constraint == "peak" and "kp <= kp_max" in str(exc.value)
    assert exc.value.details["highest_peak_db"] < target_peak_db(TABLE_I, 30.0, 0.7)
    pd = sd.tune_pd(TABLE_I, 30.0, 0.9, method="implemented", rate_hz=1000.0, alpha=0.7, kp_max=2.0)
    assert pd.kp <= 2.0


def test_free_d_filter_lowers_the_noise_gain():
    kw = dict(method="implemented", rate_hz=1000.0, alpha=0.7)
    fixed = sd.tune_pd(TABLE_I, 30.0, 1.0, **kw)
    free = sd.tune_pd(TABLE_I, 30.0, 1.0, d_filter_hz="free", **kw)
    noise = lambda d: d.kp + d.kd * 2 * math.pi * d.d_filter_hz  # C(s -> inf)
    assert noise(free) < noise(fixed)
    assert 60.0 - 1e-9 <= free.d_filter_hz <= 400.0 + 1e-9
    bw, peak = _reference(free)
    assert bw == pytest.approx(30.0, rel=TOL.implemented_reference_rel)
    assert peak == pytest.approx(free.peak_db, abs=TOL.implemented_reference_db_abs)


def test_gain_problem_extends_to_the_implemented_method():
    wd = 2 * math.pi * 30.0
    prob = gain_problem(TABLE_I, wd, 1.0, "implemented", rate_hz=1000.0, alpha=0.7, q=Q)
    x, stats = prob.solve_x(tol=1e-10)
    assert stats["success"]
    pd = sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.7)
    assert x[0] == pytest.approx(pd.kp, rel=1e-6)
    assert x[1] * prob.kd_scale == pytest.approx(pd.kd, rel=1e-6)


@pytest.mark.parametrize(
    "kw",
    [
        dict(rate_hz=200.0),  # below 10 x the demand
        dict(rate_hz=1000.0, d_filter_hz=600.0),
        dict(rate_hz=1000.0, alpha=1.0),
        dict(rate_hz=1000.0, peak_db=-1.0),
        dict(),  # no rate
        dict(rate_hz=1000.0, d_filter_hz="loose"),
    ],
)
def test_bad_input_is_refused_with_the_field(kw):
    with pytest.raises(InvalidParameter):
        sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", **kw)


def test_unreachable_bandwidth_is_refused():
    slow = sd.Actuator(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, 4e-3, 8e-3)
    with pytest.raises(InfeasibleDesign) as exc:
        sd.tune_pd(slow, 50.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.0)
    assert exc.value.constraint in ("bandwidth", "peak", "stability")


def test_other_methods_keep_their_results_and_refuse_implemented_keywords():
    a = sd.tune_pd(TABLE_I, 30.0, 1.0)
    assert a.rate_hz is None and "rate_hz" not in a.to_dict()
    with pytest.raises(InvalidParameter):
        sd.tune_pd(TABLE_I, 30.0, 1.0, rate_hz=1000.0)


@pytest.mark.parametrize(
    ("rate_hz", "ti", "to", "jm_bm", "bandwidth_hz", "damping"),
    [
        (1000.0, 0.001, 0.002, 1.0, 30.0, 0.9),  # Table I at 1 kHz with its delays
        (1000.0, 0.001, 0.002, 0.2, 40.0, 0.7),
        (1000.0, 0.001, 0.002, 5.0, 20.0, 1.1),
        (2000.0, 0.0005, 0.001, 2.0, 50.0, 0.8),
        (1000.0, 0.0, 0.0, 0.5, 30.0, 1.0),  # no delays
        (1000.0, 0.001, 0.002, 0.2, 27.5, 0.7),  # refused (peak): the same refusal
    ],
)
def test_warm_started_alpha_fixed_point_equals_the_full_solve(
    rate_hz, ti, to, jm_bm, bandwidth_hz, damping
):
    """The α fixed point's warm steps (NLP from the previous gains, no scan) give the gains
    (or the refusal) of the full solve at every step, the reference computed the old way."""
    from sea_design.tuning.implemented import _alpha_fixed_point
    from sea_design.tuning.implemented_nlp import make_demand
    from sea_design.tuning.paper import tune_paper

    act = sd.Actuator(jm_bm * TABLE_I.bm, TABLE_I.bm, TABLE_I.k, ti, to, TABLE_I.tau_max)
    dm = make_demand(act, bandwidth_hz, damping, rate_hz, DobFilter(10.0), None, None, None, None)
    paper = tune_paper(act.without_delays(), bandwidth_hz, damping)
    out = []
    for warm in (True, False):
        try:
            sol, alpha, alpha_max, _ = _alpha_fixed_point(dm, paper.kp, paper.kd, warm=warm)
            assert sol.checked is not None and sol.checked[1][0]
            assert 0.0 <= alpha_max - alpha <= ALPHA_TOL
            out.append((sol.kp, sol.kd, alpha))
        except InfeasibleDesign as exc:
            out.append((exc.constraint, str(exc)))
    warm_r, cold_r = out
    assert isinstance(cold_r[0], str) == (bandwidth_hz == 27.5)  # the refused case refuses
    if isinstance(cold_r[0], str):
        assert warm_r == cold_r
    else:
        assert not isinstance(warm_r[0], str), warm_r
        for w, c in zip(warm_r, cold_r):
            assert w == pytest.approx(c, rel=TOL.warm_start_gains_rel)


def test_alpha_fixed_point_solves_again_checked_when_accepted_gains_are_unstable(monkeypatch):
    """The warm fixed point checks no full solve's gains until it accepts them; when the
    accepted gains fail the check (forced here, once), it solves in full at that α with
    the check and checks every full solve from then on, and still ends on the reference's
    gains (``warm=False``: every full solve checked)."""
    import sea_design.tuning.implemented as implemented
    from sea_design.tuning.implemented_nlp import make_demand
    from sea_design.tuning.paper import tune_paper

    dm = make_demand(TABLE_I, 30.0, 0.9, 1000.0, DobFilter(10.0), None, None, None, None)
    paper = tune_paper(TABLE_I.without_delays(), 30.0, 0.9)
    cold, a_cold, _, _ = implemented._alpha_fixed_point(dm, paper.kp, paper.kd, warm=False)
    checks: list[bool] = []
    fails = [True]
    real_solve, real_check = implemented.solve_demand, implemented.check_solution

    def solve(*args, check: bool = True):
        checks.append(check)
        return real_solve(*args, check=check)

    def check_once_unstable(dm_, alpha, sol):
        if fails:  # the first check only: as if the accepted gains had lost stability
            fails.pop()
            return None
        return real_check(dm_, alpha, sol)

    monkeypatch.setattr(implemented, "solve_demand", solve)
    monkeypatch.setattr(implemented, "check_solution", check_once_unstable)
    sol, a, a_max, _ = implemented._alpha_fixed_point(dm, paper.kp, paper.kd, warm=True)
    assert checks[0] is False and checks[-1] is True and len(checks) >= 2
    assert sol.checked is not None and sol.checked[1][0]
    assert 0.0 <= a_max - a <= ALPHA_TOL
    assert (sol.kp, sol.kd, a) == pytest.approx(
        (cold.kp, cold.kd, a_cold), rel=TOL.warm_start_gains_rel
    )


@pytest.mark.parametrize(
    ("jm_bm", "bandwidth_hz", "damping", "alpha"),
    [
        (1.0, 30.0, 0.9, "max"),
        (0.2, 40.0, 0.7, "max"),
        (5.0, 20.0, 1.1, 0.6),
        (0.2, 27.5, 0.7, "max"),
    ],
)
def test_implemented_controller_is_the_tuned_design_discretized(
    jm_bm, bandwidth_hz, damping, alpha
):
    """``implemented_controller`` (a map's tuning, without the re-measurement) is the
    controller of ``tune_pd(method="implemented")`` discretized by ``discretize``, or the
    same refusal."""
    from sea_design.tuning.implemented import implemented_controller

    act = sd.Actuator(jm_bm * TABLE_I.bm, TABLE_I.bm, TABLE_I.k, TABLE_I.ti, TABLE_I.to)
    kw = {"rate_hz": 1000.0, "alpha": alpha, "q": Q}
    try:
        pd = sd.tune_pd(act, bandwidth_hz, damping, method="implemented", **kw)
    except InfeasibleDesign as exc:
        assert bandwidth_hz == 27.5  # the refused case refuses, with the same message
        with pytest.raises(InfeasibleDesign) as got:
            implemented_controller(act, bandwidth_hz, damping, **kw)
        assert str(got.value) == str(exc) and got.value.constraint == exc.constraint
        return
    assert bandwidth_hz != 27.5  # the refused case does refuse
    design = implemented_controller(act, bandwidth_hz, damping, **kw)
    assert design == discretize(act, pd, pd.alpha, Q, 1000.0)
    assert (design.kp, design.kd, design.alpha) == (pd.kp, pd.kd, pd.alpha)


def test_unchecked_full_solve_is_the_checked_one_without_its_check():
    """``solve_demand(check=False)`` returns the first start's solution unchecked: where that
    solution is stable, the gains of the checked solve (the reference), ``checked`` None."""
    from sea_design.tuning.implemented_nlp import make_demand, solve_demand

    dm = make_demand(TABLE_I, 30.0, 0.9, 1000.0, DobFilter(10.0), None, None, None, None)
    checked = solve_demand(dm, 0.7, 0.36, 0.056)
    unchecked = solve_demand(dm, 0.7, 0.36, 0.056, check=False)
    assert checked.checked is not None and checked.checked[1][0]
    assert unchecked.checked is None
    assert (unchecked.kp, unchecked.kd, unchecked.peak_hz) == (
        checked.kp,
        checked.kd,
        checked.peak_hz,
    )


@pytest.mark.parametrize(
    ("jm_bm", "bandwidth_hz", "damping", "alpha"),
    [(1.0, 30.0, 0.9, 0.7), (0.2, 40.0, 0.7, 0.5), (5.0, 20.0, 1.1, 0.8), (1.0, 45.0, 1.0, 0.0)],
)
def test_newton_on_the_equalities_finds_the_gains_ipopt_finds(jm_bm, bandwidth_hz, damping, alpha):
    """From the scan's start, Newton's method on the three equalities (the fast path) and
    IPOPT (the reference) end on the same gains and peak frequency."""
    from sea_design.tuning.implemented_nlp import _scan, _solve, _start, make_demand
    from sea_design.tuning.paper import tune_paper

    act = sd.Actuator(jm_bm * TABLE_I.bm, TABLE_I.bm, TABLE_I.k, TABLE_I.ti, TABLE_I.to)
    dm = make_demand(act, bandwidth_hz, damping, 1000.0, Q, None, None, None, None)
    model = dm.model(alpha)
    paper = tune_paper(act.without_delays(), bandwidth_hz, damping)
    sc = _scan(dm, model, paper.kp, paper.kd)
    n = int(np.argmin(np.abs(sc.peak_db - dm.peak_db)))
    x0 = _start(dm, sc, n, "match", model)
    fast, fast_stats = _solve(dm, model, "match", x0, sc.guards_hz(n))
    ref, ref_stats = _solve(dm, model, "match", x0, sc.guards_hz(n), newton=False)
    assert fast_stats["return_status"] == "Newton" and ref_stats["return_status"] != "Newton"
    assert fast is not None and ref is not None
    for a, b in ((fast.kp, ref.kp), (fast.kd, ref.kd), (fast.peak_hz, ref.peak_hz)):
        assert a == pytest.approx(b, rel=TOL.nlp_rel)
    # the equalities hold on the loop as measured, not only on the NLP's model
    loop = sampled_loop(_design(dm, fast, alpha), act)
    assert loop.bandwidth_hz() == pytest.approx(bandwidth_hz, rel=TOL.nlp_rel)
    assert loop.peak_db() == pytest.approx(dm.peak_db, abs=1e-6)


def _design(dm, sol, alpha):
    gains = PDGains(sol.kp, sol.kd, 1.0 / (2 * math.pi * sol.d_filter_hz))
    return discretize(dm.actuator, gains, alpha, dm.q, dm.rate_hz)


def test_newton_x_accepts_only_what_ipopt_would():
    """GainProblem.newton_x on the paper's square problem: IPOPT's root; None outside the
    bounds, with a violated inequality, or when the equalities are not square."""
    from dataclasses import replace

    from sea_design.tuning.problem import paper_gain_problem, solve_gains_nlp

    wd = 2 * math.pi * 30.0
    act = TABLE_I.without_delays()
    prob = paper_gain_problem(act, wd, 1.0, "corrected")
    kp, kd = solve_gains_nlp(act, wd, 1.0, "corrected")
    got = prob.newton_x(x0=prob.x0, tol=1e-12)
    assert got is not None and got[1]["return_status"] == "Newton"
    assert got[0][0] == pytest.approx(kp, rel=TOL.nlp_rel)
    assert got[0][1] * prob.kd_scale == pytest.approx(kd, rel=TOL.nlp_rel)
    assert prob.newton_x(x0=prob.x0, ubx=[0.5 * kp, math.inf], tol=1e-12) is None
    bounded = replace(prob, g=[*prob.g, prob.x[0]], lbg=[0.0, 0.0, -math.inf],
                      ubg=[0.0, 0.0, 0.5 * kp], _solvers={})  # fmt: skip
    assert bounded.newton_x(x0=prob.x0, tol=1e-12) is None
    loose = replace(prob, lbg=[0.0, -math.inf], _solvers={})  # one equality, two unknowns
    assert loose.newton_x(x0=prob.x0, tol=1e-12) is None


@pytest.mark.parametrize(
    ("jm_bm", "bandwidth_hz", "damping", "alpha"), [(0.2, 20.0, 0.7, 0.7), (0.2, 25.0, 0.8, 0.72)]
)
def test_a_refusals_lowest_peak_on_the_kp_bound_is_ipopts(
    jm_bm, bandwidth_hz, damping, alpha, monkeypatch
):
    """The lowest reachable peak from the scan's K_P = 0 point: Newton's method with the
    bound active (the fast path) ends where IPOPT (the reference) does; the same point is
    refused as the highest peak's (the bound's multiplier has the other sign) and from a
    start off the bound; the refusal's text is the same without the fast path."""
    from sea_design.tuning.implemented_nlp import (
        _bounds,
        _params,
        _scan,
        _solve,
        _start,
        _template,
        make_demand,
    )
    from sea_design.tuning.problem import GainProblem

    act = sd.Actuator(jm_bm * TABLE_I.bm, TABLE_I.bm, TABLE_I.k, TABLE_I.ti, TABLE_I.to)
    dm = make_demand(act, bandwidth_hz, damping, 1000.0, Q, None, None, None, None)
    model = dm.model(alpha)
    sc = _scan(dm, model, 1.0, 0.01)
    assert np.all(sc.peak_db > dm.peak_db)  # refused: every contour point peaks higher
    n = int(np.argmin(sc.peak_db))
    x0 = _start(dm, sc, n, "lowest", model)
    assert x0[0] == 0.0  # the start sits on K_P >= 0
    fast, fast_stats = _solve(dm, model, "lowest", x0, sc.guards_hz(n))
    ref, ref_stats = _solve(dm, model, "lowest", x0, sc.guards_hz(n), newton=False)
    assert fast_stats["return_status"] == "Newton" and ref_stats["return_status"] != "Newton"
    assert fast is not None and ref is not None
    assert fast.kp == 0.0 and ref.kp == pytest.approx(0.0, abs=1e-9)
    for a, b in ((fast.kd, ref.kd), (fast.peak_hz, ref.peak_hz), (fast.level_db, ref.level_db)):
        assert a == pytest.approx(b, rel=TOL.nlp_rel)
    lbx, ubx = _bounds(dm, "highest")
    p_value = _params(dm, model, x0[-1], sc.guards_hz(n))
    highest = _template(dm.structure(model, "highest"))
    assert highest.newton_x(x0=x0, p_value=p_value, lbx=lbx, ubx=ubx, active=(0,)) is None
    lowest = _template(dm.structure(model, "lowest"))
    lbx, ubx = _bounds(dm, "lowest")
    off = [1e-3, *x0[1:]]
    assert lowest.newton_x(x0=off, p_value=p_value, lbx=lbx, ubx=ubx, active=(0,)) is None

    def tune() -> str:
        with pytest.raises(InfeasibleDesign) as e:
            sd.tune_pd(act, bandwidth_hz, damping, method="implemented", rate_hz=1000.0, q=Q)
        return str(e.value)

    fast_text = tune()
    newton_x = GainProblem.newton_x
    monkeypatch.setattr(
        GainProblem,
        "newton_x",
        lambda self, **kw: None if kw.get("active") else newton_x(self, **kw),
    )
    assert tune() == fast_text
