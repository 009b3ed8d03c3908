"""Identification with Coulomb friction and a torque offset (issue 23: a box a user can trust).

The records come from ``friction_reference.simulate_friction`` — RK4 with
bisection on the velocity reversals and the stick condition, the input delay
T_i and an output delay T_o kept apart — written apart from the fitter (closed-form
matrix exponentials, ``sea_design.estimation.friction``). On 30 records with
0.1–0.3 N·m of Coulomb friction and a torque offset:

* with ``friction="coulomb"`` the 95 % intervals cover the truth in ≥ 90 %
  of the records, per parameter, and the box is handed over unless the fit
  fails its whiteness test (then it is refused, with the reason);
* with the linear model the same records fail the whiteness test and the box
  is refused for the robust certificate (not silently handed over), and the
  CLI exits 2 naming the flag, unless accepted explicitly.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from friction_reference import simulate_friction
from identification_reference import EXCITATIONS, excitation, random_actuators
from tolerances import TOL

from sea_design.cli import main
from sea_design.errors import BoxRefused, InvalidParameter
from sea_design.estimation import FrequencyRecord, TimeSeriesRecord, identify_actuator
from sea_design.estimation.covariance import andrews_lag, newey_west
from sea_design.estimation.friction import coulomb_torque_prediction
from sea_design.passivity.certify import alpha_max
from sea_design.tuning.pd import tune_pd

RATE = 1000.0
N_RECORDS = 30
N_SAMPLES = 2000
PLANT = ("jm", "bm", "k", "delay")
FITTED = PLANT + ("tau_c", "offset")


def _records() -> list[dict]:
    rng = np.random.default_rng(2323)
    truth = random_actuators(N_RECORDS, rng)
    out = []
    for i in range(N_RECORDS):
        kind = EXCITATIONS[i % len(EXCITATIONS)]
        u = rng.uniform(5.0, 20.0) * excitation(kind, N_SAMPLES, RATE, rng)
        tau_c = rng.uniform(0.1, 0.3)
        tau_0 = rng.uniform(-0.5, 0.5)
        n_out = int(rng.integers(0, 3))
        t_in = max(float(truth["delay"][i]) - n_out / RATE, 0.2e-3)
        jm, bm, k = (float(truth[p][i]) for p in ("jm", "bm", "k"))
        y, th = simulate_friction(jm, bm, k, tau_c, tau_0, t_in, n_out, u, RATE)
        level = rng.uniform(0.002, 0.02) * np.std(y)
        tau = y + level * rng.standard_normal(N_SAMPLES)  # the torque sensor is zeroed
        theta = th + level / k * rng.standard_normal(N_SAMPLES) + rng.normal(0.0, 1e-3)
        out.append(
            {
                "truth": {
                    "jm": jm,
                    "bm": bm,
                    "k": k,
                    "delay": t_in + n_out / RATE,
                    "tau_c": tau_c,
                    "offset": tau_0,
                },
                "record": TimeSeriesRecord(np.arange(N_SAMPLES) / RATE, u, tau, theta),
                "kind": kind,
            }
        )
    return out


@pytest.fixture(scope="module")
def records():
    return _records()


@pytest.fixture(scope="module")
def friction_fits(records):
    return [identify_actuator(r["record"], friction="coulomb", offset=True) for r in records]


@pytest.fixture(scope="module")
def linear_fits(records):
    return [identify_actuator(r["record"]) for r in records]


def _covers(fit, name: str, truth: float) -> bool:
    lo, hi = fit.intervals[name]
    return lo <= truth <= hi


# ---------------------------------------------------------------------------
# the prediction against the independent simulator
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("kind", EXCITATIONS)
def test_friction_prediction_matches_the_reference_simulator(kind):
    rng = np.random.default_rng(7)
    u = 8.0 * excitation(kind, 1500, RATE, rng)
    jm, bm, k, tau_c, tau_0 = 0.4, 0.9, 2500.0, 0.3, 0.2
    ref, _ = simulate_friction(jm, bm, k, tau_c, tau_0, 0.37e-3, 2, u, RATE)
    # the offset is a shift of the spring's zero: the fitter starts at k theta' = tau_0
    got = coulomb_torque_prediction(jm, bm, k, tau_c, 2.37e-3, u, RATE, tau_0) - tau_0
    assert np.max(np.abs(got - ref)) <= 1e3 * TOL.identify_reference_rel * np.max(np.abs(ref))
    # and the friction matters here (the check can fail): far from the linear model
    lin = coulomb_torque_prediction(jm, bm, k, 0.0, 2.37e-3, u, RATE)
    assert np.max(np.abs(lin - ref)) > 1e-3 * np.max(np.abs(ref))


def test_sticking_motor_holds_its_deflection():
    # a small command inside the friction band never moves the motor (in both codes)
    u = np.full(300, 0.2)
    ref, _ = simulate_friction(1.0, 2.0, 1500.0, 0.3, 0.0, 1e-3, 0, u, RATE)
    got = coulomb_torque_prediction(1.0, 2.0, 1500.0, 0.3, 1e-3, u, RATE)
    assert np.all(ref == 0.0) and np.all(got == 0.0)


# ---------------------------------------------------------------------------
# 30 records with friction: coverage with the friction model, refusal without
# ---------------------------------------------------------------------------
def test_friction_model_intervals_cover_the_truth(records, friction_fits):
    covered = {p: 0 for p in FITTED}
    for rec, fit in zip(records, friction_fits):
        assert fit.friction == "coulomb" and fit.parameters[-2:] == ("tau_c", "offset")
        if not fit.white:  # refused, with the reason
            with pytest.raises(BoxRefused, match="Ljung-Box"):
                fit.uncertainty()
        for p in FITTED:
            covered[p] += _covers(fit, p, rec["truth"][p])
    for p in FITTED:
        assert covered[p] / N_RECORDS >= TOL.identify_coverage_min, (p, covered)


def test_friction_model_box_is_handed_over_and_covers(records, friction_fits):
    handed = [(r, f) for r, f in zip(records, friction_fits) if f.white]
    # white noise and the right model: the whiteness test refuses about 1 %
    assert len(handed) >= N_RECORDS - 2, len(handed)
    inside = sum(
        all(lo <= r["truth"][p] <= hi for p, (lo, hi) in f.uncertainty().items()) for r, f in handed
    )
    assert inside / len(handed) >= TOL.identify_coverage_min, inside


def test_linear_model_box_is_refused_on_friction_records(records, linear_fits):
    for rec, fit in zip(records, linear_fits):
        assert not fit.white, (rec["kind"], fit.whiteness_p)
        with pytest.raises(BoxRefused) as err:
            fit.uncertainty()
        assert err.value.test == "Ljung-Box" and err.value.p_value == fit.whiteness_p
        assert "friction='coulomb'" in str(err.value) and "accept_coloured" in str(err.value)
        assert fit.to_dict()["uncertainty"] is None and fit.to_dict()["box_refused"]
        assert fit.covariance_method == "newey-west"
        # accepted explicitly: the (HAC) box
        assert fit.uncertainty(accept_coloured=True) == {p: fit.box[p] for p in PLANT}


def test_linear_model_is_biased_where_the_friction_model_is_not(
    records, linear_fits, friction_fits
):
    def worst(fits, p):
        return max(
            abs(f.estimate[p] - r["truth"][p]) / (1.0 if p == "delay" else r["truth"][p])
            for r, f in zip(records, fits)
        )

    # the audit's finding reproduced (b_m tens of %, the delay a fraction of a ms) ...
    assert worst(linear_fits, "bm") > 0.1
    # ... and gone with the friction model (the identification limits of issue 14)
    assert worst(friction_fits, "bm") <= TOL.identify_bm_rel
    assert worst(friction_fits, "jm") <= TOL.identify_jm_k_rel
    assert worst(friction_fits, "k") <= TOL.identify_jm_k_rel
    assert worst(friction_fits, "delay") <= TOL.identify_delay_abs


N_ROBUST = 10


def _robust_and_true_alpha(fit, truth: dict, accept: bool) -> tuple[float, float]:
    """Robust α_max on the fit's box vs α_max of the true plant (DOB on the fitted model)."""
    act = fit.actuator().without_delays()
    fn = math.sqrt(truth["k"] / truth["jm"]) / (2 * math.pi)
    gains = tune_pd(act, 4.0 * fn, 1.0)
    box = {p: v for p, v in fit.uncertainty(accept_coloured=accept).items() if p != "delay"}
    robust = alpha_max(act, gains, 1.5 * fn, uncertainty=box).alpha
    point = {p: (truth[p], truth[p]) for p in ("jm", "bm", "k")}
    return robust, alpha_max(act, gains, 1.5 * fn, uncertainty=point).alpha


def test_robust_alpha_on_the_friction_box_stays_below_the_true_limit(
    records, friction_fits, linear_fits
):
    over_linear = 0
    for rec, fit, lin in list(zip(records, friction_fits, linear_fits))[:N_ROBUST]:
        if fit.white:
            robust, true = _robust_and_true_alpha(fit, rec["truth"], accept=False)
            assert robust <= true * (1.0 + 1e-9), (rec["kind"], robust, true)
        # the linear model's box, accepted by force: the audit's finding, α above the limit
        robust, true = _robust_and_true_alpha(lin, rec["truth"], accept=True)
        over_linear += robust > true
    assert over_linear >= N_ROBUST - 2, over_linear


# ---------------------------------------------------------------------------
# widening, options, the Newey-West estimator
# ---------------------------------------------------------------------------
def test_widen_accepts_and_widens(linear_fits):
    fit = linear_fits[0]
    box = fit.uncertainty(widen=3.0)
    for p in ("jm", "bm", "k"):
        x, (lo, hi), (blo, bhi) = fit.estimate[p], box[p], fit.box[p]
        assert math.isclose(x - lo, 3.0 * (x - blo)) and math.isclose(hi - x, 3.0 * (bhi - x))
    with pytest.raises(InvalidParameter, match="widen"):
        fit.uncertainty(widen=0.5)


def test_options_are_checked(records):
    rec = records[0]["record"]
    with pytest.raises(InvalidParameter, match="friction"):
        identify_actuator(rec, friction="viscous")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter, match="covariance_method"):
        identify_actuator(rec, covariance_method="bootstrap")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter, match="offset"):
        identify_actuator(rec, offset="yes")  # type: ignore[arg-type]
    response = FrequencyRecord([1.0, 2.0, 5.0], [1.0, 1.1, 1.5])
    for option in ({"friction": "coulomb"}, {"offset": True}, {"covariance_method": "newey-west"}):
        with pytest.raises(InvalidParameter, match="time series only"):
            identify_actuator(response, k=1.0, rate_hz=RATE, **option)  # type: ignore[arg-type]


def test_newey_west_matches_the_long_run_variance_of_an_ar1_mean():
    # the mean of an AR(1) series: var = s^2/(1-rho)^2 / N asymptotically; a
    # Monte-Carlo reference (a different computation) checks the HAC estimate
    rng = np.random.default_rng(11)
    rho, n, reps = 0.8, 4000, 200
    means, est = [], []
    for _ in range(reps):
        e = rng.standard_normal(n)
        x = np.empty(n)
        x[0] = e[0] / math.sqrt(1 - rho**2)
        for i in range(1, n):
            x[i] = rho * x[i - 1] + e[i]
        means.append(x.mean())
        cov, lag = newey_west(np.ones((1, n, 1)), (x - x.mean())[None])
        est.append(cov[0, 0])
        assert 5 <= lag <= n // 4
    mc = float(np.var(means))
    assert 0.75 <= float(np.mean(est)) / mc <= 1.25, (np.mean(est), mc)
    assert andrews_lag(rng.standard_normal((n, 2))) <= 5  # white scores: a short lag


# ---------------------------------------------------------------------------
# the CLI
# ---------------------------------------------------------------------------
def _csv(path, rec: TimeSeriesRecord) -> None:
    rows = np.column_stack([rec.t, rec.u, rec.tau_k, rec.theta_m])
    np.savetxt(path, rows, delimiter=",", header="t,u,tau_k,theta_m", comments="")


def test_cli_refuses_to_write_the_box_and_names_the_flag(records, tmp_path, capsys):
    data = tmp_path / "bench.csv"
    _csv(data, records[1]["record"])
    out = tmp_path / "act.toml"
    assert main(["identify", str(data), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--friction coulomb" in err[0] and "--accept-coloured" in err[0]
    assert not out.exists()
    assert main(["identify", str(data), "-o", str(out), "--accept-coloured"]) == 0
    assert "[uncertainty]" in out.read_text() and "box_accepted" in out.read_text()
    wide = tmp_path / "wide.toml"
    assert main(["identify", str(data), "-o", str(wide), "--widen", "2"]) == 0
    assert "accepted explicitly: --widen 2" in capsys.readouterr().out
    assert "widen = 2.0" in wide.read_text()


def test_cli_friction_json(records, tmp_path, capsys):
    data = tmp_path / "bench.csv"
    rec = records[1]
    _csv(data, rec["record"])
    assert main(["identify", str(data), "--friction", "coulomb", "--offset", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    api = identify_actuator(rec["record"], friction="coulomb", offset=True)
    assert doc["friction"] == "coulomb" and doc["offset_model"] is True
    assert doc["estimate"]["tau_c"] == pytest.approx(api.estimate["tau_c"], rel=1e-9)
    assert doc["std_error"]["offset"] == pytest.approx(api.std_error["offset"], rel=1e-9)
    assert (doc["uncertainty"] is None) == (not api.white)
    assert main(["identify", str(data), "--friction", "coulomb", "--offset"]) == 0
    text = capsys.readouterr().out
    assert "tau_c" in text and "offset" in text
