"""Robust implemented tuning (issue 23): one (K_P, K_D) for a box of plants and delays.

The tuner minimizes the worst violation over its scenarios and verifies on its
own sampled plants. The tests draw their own plants (another seed, other
points), measure every one on SampledLoop, and a subset by an independent
RK4 simulation of the exported (Python) controller on eq. (1) with the hold
and the delays as switch instants (``reference_models``), read by a DTFT.

Table I, 30 Hz, zeta_d = 1, 1 kHz, alpha = 0.6, +-10 % j_m, +-30 % b_m, +-5 % k,
T_d in [2.8, 3.2] ms: the +-5 % band is refused (no gains get below ~23 %: at
K_P ~ 0.4 the loop's bandwidth follows the plant's natural frequency), so the
feasible case is a +-25 % band.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from reference_models import impulse_metrics, simulate_locked_rk4
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main
from sea_design.discrete import DiscreteController, discretize
from sea_design.errors import InfeasibleDesign, InvalidParameter
from sea_design.model.gains import DobFilter, PDGains
from sea_design.model.sampled import sampled_loop
from sea_design.passivity.certify import alpha_max as certified_alpha_max
from sea_design.passivity.robust_box import UncertaintyBox
from sea_design.tuning.robust import PEAK_TOL_DB, box_with_delay

ACT = sd.Actuator.symbitron()
WD, ZD, RATE, ALPHA = 30.0, 1.0, 1000.0, 0.6
UNC = {"jm": 0.1, "bm": 0.3, "k": 0.05}
DELAY = (2.8e-3, 3.2e-3)
BAND = 0.25
Q = DobFilter(10.0)
TEST_SEED = 20261223  # not the tuner's seed (0), and the tuner's set has other points


def _plant(jm: float, bm: float, k: float, td: float) -> sd.Actuator:
    f = ACT.ti / ACT.total_delay
    return replace(ACT, jm=jm, bm=bm, k=k, ti=td * f, to=td * (1.0 - f))


def _test_plants(n: int = 200) -> list[sd.Actuator]:
    """The 16 corners of the (j_m, b_m, k, T_d) box and ``n`` uniform plants (test seed)."""
    box = box_with_delay(ACT, UNC, DELAY)
    ivs = [box.jm, box.bm, box.k, box.delay]
    corners = [_plant(*c) for c in itertools.product(*ivs)]
    rng = np.random.default_rng(TEST_SEED)
    lo, hi = np.array([i[0] for i in ivs]), np.array([i[1] for i in ivs])
    rand = [_plant(*(lo + (hi - lo) * u)) for u in rng.random((n, 4))]
    return corners + rand


def _design(d: sd.PDDesign):
    return discretize(ACT, PDGains(d.kp, d.kd, d.d_filter_tau), d.alpha, Q, RATE)


def _measure(d: sd.PDDesign, plants: list[sd.Actuator]) -> np.ndarray:
    """(|f_bw/f_d - 1|, peak dB, spectral radius) of each plant on SampledLoop."""
    des = _design(d)
    rows = []
    for p in plants:
        loop = sampled_loop(des, p)
        rows.append((abs(loop.bandwidth_hz() / WD - 1.0), loop.peak_db(), loop.spectral_radius()))
    return np.array(rows)


@pytest.fixture(scope="module")
def robust() -> sd.PDDesign:
    return sd.tune_pd(
        ACT, WD, ZD, method="implemented", rate_hz=RATE, alpha=ALPHA, uncertainty=UNC,
        delay_s=DELAY, bandwidth_band=BAND,
    )  # fmt: skip


@pytest.fixture(scope="module")
def nominal() -> sd.PDDesign:
    return sd.tune_pd(ACT, WD, ZD, method="implemented", rate_hz=RATE, alpha=ALPHA)


def test_robust_gains_meet_the_band_on_the_tests_own_plants(robust):
    rec = robust.robust
    assert rec is not None and rec.verified_plants >= 200 and rec.scenario_count >= 17
    assert rec.worst_violation <= 1.0 and "verified on 241 sampled plants" in rec.guarantee
    # the box proof (tests/test_robust_tuning_proof.py checks it against SampledLoop)
    proven = rec.proof is not None and rec.proof.proven
    assert ("proven for every plant" in rec.guarantee) == proven
    target = rec.peak_target_db
    m = _measure(robust, _test_plants(200))
    assert np.all(m[:, 2] < 1.0), f"unstable on {int(np.sum(m[:, 2] >= 1.0))} plants"
    assert m[:, 0].max() <= BAND, f"worst bandwidth error {m[:, 0].max():.4f} > {BAND}"
    assert m[:, 1].max() <= target + PEAK_TOL_DB, f"worst peak {m[:, 1].max():+.4f} dB"
    # the tuner's own verification record is of the same size as the test's findings
    assert m[:, 0].max() <= rec.worst_bandwidth_error + 1e-9
    # the nominal-plant fields stay those of the nominal plant
    nom = sampled_loop(_design(robust), ACT)
    assert robust.bandwidth_hz_achieved == pytest.approx(nom.bandwidth_hz(), rel=TOL.double_rel)
    assert robust.stability.stable


def test_robust_gains_on_an_independent_rk4_simulation(robust):
    """20 plants with delays on the RK4 substep grid (T_d a multiple of 0.1 ms)."""
    rng = np.random.default_rng(TEST_SEED + 1)
    box = box_with_delay(ACT, UNC, DELAY)
    des = _design(robust)
    ctl = DiscreteController(des)
    n = 2500
    imp = np.zeros(n)
    imp[0] = 1.0
    worst_bw, worst_pk = 0.0, -np.inf
    for _ in range(20):
        jm, bm, k = (lo + (hi - lo) * rng.random() for lo, hi in (box.jm, box.bm, box.k))
        td = 1e-4 * rng.integers(28, 33)
        p = _plant(jm, bm, k, td)
        tk, u = simulate_locked_rk4(p, ctl, imp, RATE, substeps=30)
        assert np.max(np.abs(u)) < ACT.tau_max  # linear
        bw, pk = impulse_metrics(tk, RATE)
        loop = sampled_loop(des, p)
        # two computations of the same loop agree ...
        assert bw == pytest.approx(loop.bandwidth_hz(), rel=TOL.implemented_reference_rel)
        assert pk == pytest.approx(loop.peak_db(), abs=TOL.implemented_reference_db_abs)
        worst_bw, worst_pk = max(worst_bw, abs(bw / WD - 1.0)), max(worst_pk, pk)
    # ... and the simulated plants meet the band and the peak
    assert worst_bw <= BAND
    assert worst_pk <= robust.robust.peak_target_db + PEAK_TOL_DB


def test_nominal_gains_fail_the_band_somewhere_in_the_box(nominal, robust):
    m = _measure(nominal, _test_plants(200))
    worst_bw, worst_pk = m[:, 0].max(), m[:, 1].max()
    # measured: 26.3 % at (jm_lo, bm_lo, k_hi, 3.2 ms), +1.663 dB at (jm_hi, bm_lo, k_lo, 3.2 ms)
    assert worst_bw > BAND, f"nominal worst bandwidth error {worst_bw:.4f}"
    assert worst_pk > nominal.peak_db + PEAK_TOL_DB, f"nominal worst peak {worst_pk:+.4f} dB"
    assert worst_bw == pytest.approx(0.263, abs=0.005)
    assert worst_pk == pytest.approx(1.663, abs=0.01)
    # and the robust gains differ from the nominal ones
    assert (robust.kp, robust.kd) != (nominal.kp, nominal.kd)


def test_the_5_percent_band_is_refused_naming_the_binding_plant():
    with pytest.raises(InfeasibleDesign) as ei:
        sd.tune_pd(
            ACT, WD, ZD, method="implemented", rate_hz=RATE, alpha=ALPHA, uncertainty=UNC,
            delay_s=DELAY,
        )  # fmt: skip
    exc = ei.value
    assert exc.constraint == "robust"
    assert "binding plant" in str(exc) and exc.details["violation"] > 1.0
    box = box_with_delay(ACT, UNC, DELAY)
    p = _plant(exc.details["jm"], exc.details["bm"], exc.details["k"], exc.details["delay_s"])
    for key, iv in (("jm", box.jm), ("bm", box.bm), ("k", box.k), ("delay_s", box.delay)):
        assert iv[0] <= exc.details[key] <= iv[1]
    # re-measured independently of the tuner: the refused gains miss the band there
    d = sd.PDDesign(exc.details["kp"], exc.details["kd"], 0.0, WD, 0.0, ZD, 0.0, "x", "x", ACT,
                    alpha=ALPHA)  # fmt: skip
    err = _measure(d, [p])[0, 0]
    assert err > 0.05
    assert exc.details["worst_bandwidth_error"] > 0.05


def test_box_parsing_is_the_robust_alpha_box():
    rel = box_with_delay(ACT, UNC, DELAY)
    ab = box_with_delay(
        ACT, {"jm": rel.jm, "bm": rel.bm, "k": rel.k}, DELAY
    )  # absolute intervals, SI
    assert rel == ab
    assert rel == UncertaintyBox.from_spec(ACT, {**UNC, "delay": DELAY})
    with pytest.raises(InvalidParameter, match="delay_s"):
        box_with_delay(ACT, {**UNC, "delay": DELAY}, DELAY)
    with pytest.raises(InvalidParameter, match="uncertainty"):
        box_with_delay(ACT, {"jm": -0.1}, None)
    with pytest.raises(InvalidParameter, match="bandwidth_band"):
        sd.tune_pd(ACT, WD, ZD, method="implemented", rate_hz=RATE, alpha=ALPHA,
                   uncertainty=UNC, bandwidth_band=1.5)  # fmt: skip


def test_without_a_box_nothing_changes(nominal):
    assert nominal.robust is None and "robust" not in nominal.to_dict()
    with pytest.raises(InvalidParameter, match="keywords"):
        sd.tune_pd(ACT, WD, ZD, method="implemented", rate_hz=RATE, bandwidth_band=0.1)


def test_cli_robust_json_and_bad_delay(capsys):
    rc = main(
        ["gains", "--wd", "30", "--zd", "1", "--method", "implemented", "--rate", "1000",
         "--alpha", "0.6", "--uncertainty", "jm=10%,bm=30%,k=5%", "--delay-ms", "2.8:3.2",
         "--bandwidth-band", "25%", "--json"]
    )  # fmt: skip
    assert isinstance(rc, int) and rc == 0
    out = capsys.readouterr().out
    rec = json.loads(out)  # exactly one object
    r = rec["robust"]
    assert r["verified_plants"] >= 200 and r["bandwidth_band"] == BAND
    assert r["box"]["delay"] == pytest.approx(list(DELAY))
    assert r["worst_bandwidth_error"] <= BAND
    for bad in ("3.2:2.8", "abc", "2.8", "-1:3"):
        rc = main(["gains", "--wd", "30", "--zd", "1", "--method", "implemented", "--rate",
                   "1000", "--delay-ms", bad])  # fmt: skip
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1 and "--delay-ms" in err[0], err
    rc = main(["gains", "--wd", "30", "--zd", "1", "--delay-ms", "2.8:3.2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--method implemented" in err[0]


def test_a_failed_verification_enlarges_the_scenarios_and_re_solves(monkeypatch):
    """With the centre as the only scenario the first minimax misses the corners: the
    verification must add its worst plants and re-solve until the band holds."""
    import sea_design.tuning.robust as rb

    def centre_only(box):
        return np.array([[0.5 * sum(getattr(box, k)) for k in ("jm", "bm", "k", "delay")]])

    monkeypatch.setattr(rb, "_scenarios", centre_only)
    d = sd.tune_pd(
        ACT, WD, ZD, method="implemented", rate_hz=RATE, alpha=ALPHA, uncertainty=UNC,
        delay_s=DELAY, bandwidth_band=BAND,
    )  # fmt: skip
    rec = d.robust
    assert rec.rounds >= 2 and rec.scenario_count == rec.rounds  # one plant added per re-solve
    assert rec.worst_violation <= 1.0
    m = _measure(d, _test_plants(50))
    assert m[:, 0].max() <= BAND and m[:, 1].max() <= rec.peak_target_db + PEAK_TOL_DB


@pytest.mark.slow
def test_alpha_max_keeps_alpha_within_the_robust_gains_certificate():
    d = sd.tune_pd(
        ACT, WD, ZD, method="implemented", rate_hz=RATE, uncertainty=UNC, delay_s=DELAY,
        bandwidth_band=BAND,
    )  # fmt: skip
    assert d.alpha_max is not None and 0.0 < d.alpha <= d.alpha_max
    # the certificate recomputed from the returned gains
    r = certified_alpha_max(ACT.without_delays(), PDGains(d.kp, d.kd), 10.0,
                            Q.damping)  # fmt: skip
    assert r.alpha is not None and d.alpha <= r.alpha
    assert d.robust.worst_violation <= 1.0
