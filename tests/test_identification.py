"""Identification from bench data (issue 14, part 2): sea_design.estimation.

References, none of them the fitter's model code (the modified z-transform of
``zoh_plant`` and the controller read off its step):

* ``simulate_locked`` — solve_ivp of eq. (1) with the held command and the
  delay as a continuous-time shift (tests/identification_reference.py),
  itself checked against the closed-form step response;
* ``aliased_response`` — the aliasing sum over the continuous H(jω);
* the virtual bench (expm plant + DiscreteController, stepped sines) for
  closed-loop records;
* the certified α_max of the truth (tune_pd + passivity.alpha_max).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from identification_reference import (
    EXCITATIONS,
    aliased_response,
    excitation,
    random_actuators,
    simulate_locked,
)
from tolerances import TOL

from sea_design.errors import InvalidParameter, NotIdentifiable
from sea_design.estimation import (
    FrequencyRecord,
    TimeSeriesRecord,
    identify_actuator,
    open_loop_response,
    torque_prediction,
)
from sea_design.model.actuator import Actuator
from sea_design.passivity.certify import alpha_max
from sea_design.tuning.pd import tune_pd

RATE = 1000.0
PLANT = ("jm", "bm", "k", "delay")


def _error(name: str, est: float, true: float) -> float:
    return abs(est - true) if name == "delay" else abs(est / true - 1.0)


LIMIT = {
    "jm": TOL.identify_jm_k_rel,
    "k": TOL.identify_jm_k_rel,
    "bm": TOL.identify_bm_rel,
    "delay": TOL.identify_delay_abs,
    "d_filter_hz": TOL.identify_jm_k_rel,
}


# ---------------------------------------------------------------------------
# the references agree with the closed form and with the fitter's prediction
# ---------------------------------------------------------------------------
def test_reference_simulator_matches_the_closed_form_step():
    jm, bm, k, d = 0.9851, 1.9702, 1534.0, 2.4e-3
    n = 400
    y = simulate_locked(jm, bm, k, d, np.ones((1, n)), RATE)[0]
    t = np.arange(n) / RATE - d
    sig = bm / (2 * jm)
    wd = math.sqrt(k / jm - sig**2)
    tp = np.clip(t, 0.0, None)
    g = 1.0 - np.exp(-sig * tp) * (np.cos(wd * tp) + sig / wd * np.sin(wd * tp))
    g[t < 0] = 0.0
    assert np.max(np.abs(y - g)) <= TOL.identify_reference_rel * np.max(np.abs(g))


@pytest.mark.parametrize("delay", [0.0, 1e-3, 2.37e-3, 3.5e-3, 4.999e-3])
def test_prediction_matches_the_solve_ivp_reference(delay):
    rng = np.random.default_rng(3)
    n = 600
    u = 10.0 * excitation("steps", n, RATE, rng)
    act = dict(jm=0.4, bm=0.9, k=2500.0)
    ref = simulate_locked(act["jm"], act["bm"], act["k"], delay, u[None], RATE)[0]
    got = torque_prediction(act["jm"], act["bm"], act["k"], delay, u, RATE)[0]
    assert np.max(np.abs(got - ref)) <= TOL.identify_reference_rel * np.max(np.abs(ref))


@pytest.mark.parametrize("delay", [0.0, 0.7e-3, 3e-3, 12.3e-3])
def test_open_loop_response_matches_the_aliasing_sum(delay):
    w = 2 * np.pi * np.geomspace(0.2, 490.0, 40)
    got = open_loop_response(0.9851, 1.9702, 1534.0, delay, w, RATE)
    ref = aliased_response(0.9851, 1.9702, 1534.0, delay, w, RATE)
    assert np.max(np.abs(got / ref - 1.0)) <= TOL.identify_aliasing_rel


def test_prediction_is_continuous_in_the_delay_across_whole_samples():
    rng = np.random.default_rng(4)
    u = excitation("multisine", 500, RATE, rng)
    for whole in (1, 2, 3):
        a = torque_prediction(1.0, 2.0, 1500.0, whole / RATE - 1e-9, u, RATE)[0]
        b = torque_prediction(1.0, 2.0, 1500.0, whole / RATE + 1e-9, u, RATE)[0]
        assert np.max(np.abs(a - b)) <= 1e-5 * np.max(np.abs(a))


# ---------------------------------------------------------------------------
# 100 simulated records with known truth
# ---------------------------------------------------------------------------
N_RECORDS = 100
N_SAMPLES = 2000


@pytest.fixture(scope="module")
def records():
    """100 locked-output records from solve_ivp: different actuators, excitations, noise."""
    rng = np.random.default_rng(2024)
    truth = random_actuators(N_RECORDS, rng)
    kinds = [EXCITATIONS[i % len(EXCITATIONS)] for i in range(N_RECORDS)]
    u = np.array([rng.uniform(5, 50) * excitation(kd, N_SAMPLES, RATE, rng) for kd in kinds])
    y = simulate_locked(truth["jm"], truth["bm"], truth["k"], truth["delay"], u, RATE)
    t = np.arange(N_SAMPLES) / RATE
    out = []
    for i in range(N_RECORDS):
        level = rng.uniform(0.002, 0.02) * np.std(y[i])  # 0.2 ... 2 % of the signal
        tau = y[i] + level * rng.standard_normal(N_SAMPLES) + rng.normal(0.0, 0.5)
        theta = (y[i] + level * rng.standard_normal(N_SAMPLES)) / truth["k"][i]
        theta = theta + rng.normal(0.0, 1e-4)  # encoder offset
        out.append(
            {
                "truth": {p: float(truth[p][i]) for p in PLANT},
                "u": u[i],
                "tau": tau,
                "theta": theta,
                "t": t,
                "kind": kinds[i],
                "design": (rng.uniform(3, 6), rng.uniform(0.8, 1.2), rng.uniform(1, 2)),
            }
        )
    return out


@pytest.fixture(scope="module")
def one_record():
    """One chirp record (solve_ivp) with a deflection channel and its fit."""
    rng = np.random.default_rng(99)
    tr = {"jm": 0.7, "bm": 2.5, "k": 2100.0, "delay": 2.7e-3}
    n = 1000
    u = 30.0 * excitation("chirp", n, RATE, rng)
    y = simulate_locked(tr["jm"], tr["bm"], tr["k"], tr["delay"], u[None], RATE)[0]
    level = 0.01 * np.std(y)
    t = np.arange(n) / RATE
    tau = y + level * rng.standard_normal(n)
    theta = (y + level * rng.standard_normal(n)) / tr["k"]
    rec = {"truth": tr, "t": t, "u": u, "tau": tau, "theta": theta}
    return rec, identify_actuator(TimeSeriesRecord(t, u, tau, theta))


@pytest.fixture(scope="module")
def fits(records):
    return [
        identify_actuator(TimeSeriesRecord(r["t"], r["u"], r["tau"], r["theta"])) for r in records
    ]


def _redesigned_alpha(act: Actuator, design: tuple[float, float, float], fn: float) -> float:
    wd_ratio, zd, wq_ratio = design
    gains = tune_pd(act, wd_ratio * fn, zd)
    return alpha_max(act.without_delays(), gains, wq_ratio * fn, 1 / math.sqrt(2)).alpha


@pytest.mark.slow
def test_hundred_records_errors_within_the_acceptance_limits(records, fits):
    worst = {p: 0.0 for p in PLANT}
    for rec, fit in zip(records, fits):
        for p in PLANT:
            worst[p] = max(worst[p], _error(p, fit.estimate[p], rec["truth"][p]))
    for p in PLANT:
        assert worst[p] <= LIMIT[p], (p, worst[p])


@pytest.mark.slow
def test_hundred_records_intervals_cover_the_truth(records, fits):
    marginal = {p: 0 for p in PLANT}
    joint = 0
    for rec, fit in zip(records, fits):
        inside = True
        for p in PLANT:
            lo, hi = fit.intervals[p]
            marginal[p] += lo <= rec["truth"][p] <= hi
            blo, bhi = fit.box[p]
            inside &= blo <= rec["truth"][p] <= bhi
        joint += inside
    for p in PLANT:
        assert marginal[p] / N_RECORDS >= TOL.identify_coverage_min, (p, marginal[p])
    assert joint / N_RECORDS >= TOL.identify_coverage_min, joint
    # the model is right and the noise white: the whiteness test (at 1 %) refuses the
    # box for the robust certificate about once in 100 records, and not much more often
    # (4 or more of 100 at 1 %: probability 1.8 %)
    refused = sum(not f.white for f in fits)
    assert refused <= 3, refused
    assert all(f.confidence == 0.95 for f in fits)


@pytest.mark.slow
def test_hundred_records_redesign_gives_the_true_alpha_max(records, fits):
    for rec, fit in zip(records, fits):
        tr = rec["truth"]
        true_act = Actuator(tr["jm"], tr["bm"], tr["k"])
        fn = math.sqrt(tr["k"] / tr["jm"]) / (2 * math.pi)
        a_true = _redesigned_alpha(true_act, rec["design"], fn)
        a_fit = _redesigned_alpha(fit.actuator(), rec["design"], fn)
        assert abs(a_fit - a_true) <= TOL.identify_alpha_rel * a_true, (a_true, a_fit)


@pytest.mark.slow
def test_torque_only_records_with_a_known_k(records):
    for rec in records[:20]:
        tr = rec["truth"]
        fit = identify_actuator(TimeSeriesRecord(rec["t"], rec["u"], rec["tau"]), k=tr["k"])
        assert fit.fixed == ("k",) and fit.std_error["k"] == 0.0
        assert fit.box["k"] == (tr["k"], tr["k"])
        for p in PLANT:
            assert _error(p, fit.estimate[p], tr[p]) <= LIMIT[p], (p, rec["kind"])


def test_ratios_do_not_depend_on_the_assumed_k(one_record):
    """With a wrong known k, j_m and b_m scale with it: j_m/k, b_m/k and T_d do not change."""
    rec = one_record[0]
    r1 = identify_actuator(TimeSeriesRecord(rec["t"], rec["u"], rec["tau"]), k=1000.0)
    r2 = identify_actuator(TimeSeriesRecord(rec["t"], rec["u"], rec["tau"]), k=3000.0)
    for p in ("jm", "bm"):
        assert r2.estimate[p] / 3000.0 == pytest.approx(r1.estimate[p] / 1000.0, rel=1e-6)
    assert r2.estimate["delay"] == pytest.approx(r1.estimate["delay"], rel=1e-6)


def test_alpha_max_and_tuning_depend_on_the_ratios_only():
    """The claim behind a known-k fit: scaling (j_m, b_m, k) changes neither gains nor α_max."""
    a = Actuator(0.9851, 1.9702, 1534.0)
    for c in (0.3, 7.0):
        b = Actuator(c * a.jm, c * a.bm, c * a.k)
        ga, gb = tune_pd(a, 30.0, 1.0), tune_pd(b, 30.0, 1.0)
        assert (gb.kp, gb.kd) == pytest.approx((ga.kp, ga.kd), rel=TOL.solver_rel)
        aa = alpha_max(a, ga, 10.0).alpha
        ab = alpha_max(b, gb, 10.0).alpha
        assert ab == pytest.approx(aa, abs=TOL.alpha_abs + TOL.solver_rel)


# ---------------------------------------------------------------------------
# closed-loop records from the virtual bench (expm plant, the controller of the C)
# ---------------------------------------------------------------------------
def _bench_design(act: Actuator, d_filter_hz: float | None = None, alpha: float = 0.5):
    from sea_design.discrete.design import discretize
    from sea_design.model.gains import DobFilter

    return discretize(act, tune_pd(act, 30.0, 1.0), alpha, DobFilter(10.0), RATE, d_filter_hz)


def test_closed_loop_bench_time_series_with_a_known_k():
    from sea_design.bench.simulation import simulate
    from sea_design.discrete.controller import DiscreteController

    act = Actuator(0.9851, 1.9702, 1534.0, 1e-3, 2e-3, 225.0)
    rng = np.random.default_rng(7)
    n = 3000
    tau_d = 5.0 * excitation("multisine", n, RATE, rng)
    res = simulate(act, DiscreteController(_bench_design(act)), tau_d, RATE, noise_std=0.05, seed=1)
    assert not np.any(res.saturated)
    rec = TimeSeriesRecord(res.t, res.tau_command, res.tau_measured)
    fit = identify_actuator(rec, k=act.k)
    truth = {"jm": act.jm, "bm": act.bm, "k": act.k, "delay": act.total_delay}
    for p in PLANT:
        assert _error(p, fit.estimate[p], truth[p]) <= LIMIT[p], p
        lo, hi = fit.box[p]
        assert lo <= truth[p] <= hi, p


def _bench_frequency_response(act: Actuator, true_controller, f_hz: np.ndarray) -> np.ndarray:
    """τ_k as read / τ_d by stepped sines on the virtual bench (phasors of the settled periods)."""
    from sea_design.bench.identify import sine_sweep
    from sea_design.bench.simulation import simulate
    from sea_design.discrete.controller import DiscreteController

    ctl = DiscreteController(true_controller)

    def run(freq: float, amp: float, n: int):
        t = np.arange(n) / RATE
        tau_d = amp * np.sin(2 * np.pi * freq * t)
        r = simulate(act, ctl, tau_d, RATE)
        return tau_d, r.tau_measured

    # 20 periods settle the DOB loop's slow mode to ~1e-4; 10 are fitted
    return sine_sweep(run, f_hz, 5.0, RATE, periods=30, drop_first=20).response


@pytest.mark.slow
def test_closed_loop_frequency_response_with_the_d_filter():
    """The controller in design.json says 250 Hz; the one that ran had a 150 Hz D filter."""
    act = Actuator(1.1, 1.6, 1534.0, 1e-3, 2e-3)
    nominal = Actuator(0.9851, 1.9702, 1534.0)
    design = _bench_design(nominal)
    running = _bench_design(nominal, d_filter_hz=150.0)
    f = np.geomspace(4.0, 300.0, 20)
    h = _bench_frequency_response(act, running, f)
    fit = identify_actuator(FrequencyRecord(f, h), k=act.k, controller=design, fit_d_filter=True)
    truth = {"jm": act.jm, "bm": act.bm, "delay": act.total_delay, "d_filter_hz": 150.0}
    for p, v in truth.items():
        assert _error(p, fit.estimate[p], v) <= LIMIT[p], (p, fit.estimate[p])
        lo, hi = fit.box[p]
        assert lo <= v <= hi, p
    assert fit.kind == "closed-loop frequency response"
    assert fit.d_filter_tau == pytest.approx(1 / (2 * np.pi * fit.estimate["d_filter_hz"]))
    assert fit.to_dict()["d_filter_tau_s"] == fit.d_filter_tau
    # the D filter matters here: the true plant with design.json's 250 Hz misses the data
    # by far more than the refit does
    from sea_design.estimation import ClosedLoopModel

    nominal_d = ClosedLoopModel(design).response(
        act.jm, act.bm, act.k, act.total_delay, 2 * np.pi * f
    )
    assert np.max(np.abs(np.log(nominal_d / h))) > 100 * fit.residual_rms["log_response"]


# ---------------------------------------------------------------------------
# frequency responses (format B)
# ---------------------------------------------------------------------------
def test_open_loop_frequency_responses_with_noise():
    rng = np.random.default_rng(11)
    count = 6
    truth = random_actuators(count, rng)
    f = np.geomspace(0.5, 120.0, 40)
    hits = 0
    for i in range(count):
        tr = {p: float(truth[p][i]) for p in PLANT}
        h = aliased_response(tr["jm"], tr["bm"], tr["k"], tr["delay"], 2 * np.pi * f, RATE)
        noisy = h * np.exp(0.01 * rng.standard_normal(f.size) + 0.01j * rng.standard_normal(f.size))
        fit = identify_actuator(FrequencyRecord(f, noisy), k=tr["k"], rate_hz=RATE)
        for p in PLANT:
            assert _error(p, fit.estimate[p], tr[p]) <= LIMIT[p], (i, p)
            lo, hi = fit.intervals[p]
            hits += lo <= tr[p] <= hi or p == "k"
    assert hits / (count * 4) >= TOL.identify_coverage_min


def test_noise_free_frequency_response_is_reproduced_exactly():
    tr = {"jm": 0.5, "bm": 3.0, "k": 4000.0, "delay": 4.2e-3}
    f = np.geomspace(1.0, 200.0, 30)
    h = aliased_response(tr["jm"], tr["bm"], tr["k"], tr["delay"], 2 * np.pi * f, RATE)
    fit = identify_actuator(FrequencyRecord(f, h), k=tr["k"], rate_hz=RATE)
    for p in PLANT:
        assert _error(p, fit.estimate[p], tr[p]) <= TOL.identify_exact_rel * max(1.0, tr[p])


# ---------------------------------------------------------------------------
# not identifiable: say which parameter
# ---------------------------------------------------------------------------
def _steady_sine(freq: float, n: int = 3000):
    """A settled sine: its exact steady state from the aliasing-sum response (no transient)."""
    t = np.arange(n) / RATE
    w = 2 * np.pi * freq
    h = aliased_response(0.9851, 1.9702, 1534.0, 3e-3, np.array([w]), RATE)[0]
    u = 10.0 * np.sin(w * t)
    y = 10.0 * abs(h) * np.sin(w * t + np.angle(h))
    rng = np.random.default_rng(5)
    return t, u, y + 0.05 * rng.standard_normal(n)


def test_a_single_steady_sine_does_not_determine_damping_and_delay():
    t, u, y = _steady_sine(2.0)
    with pytest.raises(NotIdentifiable) as exc:
        identify_actuator(TimeSeriesRecord(t, u, y), k=1534.0)
    assert "bm" in exc.value.parameters and "not identifiable" in str(exc.value)
    assert "resonance" in str(exc.value)


def test_constant_input_names_every_parameter():
    t = np.arange(500) / RATE
    with pytest.raises(NotIdentifiable) as exc:
        identify_actuator(TimeSeriesRecord(t, np.full(500, 3.0), np.full(500, 3.0)), k=1.0)
    assert set(exc.value.parameters) == set(PLANT)
    assert "constant" in str(exc.value)


def test_torque_alone_does_not_determine_k():
    rng = np.random.default_rng(1)
    t = np.arange(500) / RATE
    u = excitation("steps", 500, RATE, rng)
    with pytest.raises(NotIdentifiable) as exc:
        identify_actuator(TimeSeriesRecord(t, u, u))
    assert exc.value.parameters == ("k",) and "theta_m" in str(exc.value)
    with pytest.raises(NotIdentifiable):
        identify_actuator(FrequencyRecord([1.0, 2.0, 3.0], [1.0, 1.0, 1.0]), rate_hz=RATE)


def test_bad_options_are_invalid_parameters():
    rng = np.random.default_rng(1)
    t = np.arange(500) / RATE
    u = excitation("steps", 500, RATE, rng)
    rec = TimeSeriesRecord(t, u, u)
    with pytest.raises(InvalidParameter, match="confidence"):
        identify_actuator(rec, k=1.0, confidence=1.0)
    with pytest.raises(InvalidParameter, match="rate_hz"):
        identify_actuator(rec, k=1.0, rate_hz=500.0)
    with pytest.raises(InvalidParameter, match="fit_d_filter"):
        identify_actuator(rec, k=1.0, fit_d_filter=True)
    with pytest.raises(InvalidParameter, match="rate_hz"):
        identify_actuator(FrequencyRecord([1.0, 2.0, 3.0], [1.0, 1.0, 1.0]), k=1.0)


def test_result_plugs_into_the_model_and_the_robust_box(one_record):
    rec, fit = one_record
    unc = fit.uncertainty()
    assert set(unc) == set(PLANT)
    for p in PLANT:
        lo, hi = unc[p]
        assert lo <= fit.estimate[p] <= hi
        assert (fit.intervals[p][0] >= lo) and (fit.intervals[p][1] <= hi)
    corner = Actuator(unc["jm"][0], unc["bm"][0], unc["k"][1], unc["delay"][1])  # eq. (1)
    assert corner.total_delay == unc["delay"][1]
    act = fit.actuator(name="x", tau_max=100.0)
    assert (act.ti, act.to, act.tau_max) == (fit.estimate["delay"], 0.0, 100.0)
    d = fit.to_dict()
    assert d["uncertainty"]["jm"] == list(unc["jm"]) and len(d["covariance"]) == 4
    for p in PLANT:
        assert _error(p, fit.estimate[p], rec["truth"][p]) <= LIMIT[p], p
