"""Tests of the DOB filter synthesis (sea_design.synthesis, issue 8).

The figures are checked against implementations written here from the
paper's equations (eqs. 4, 5, 7, 15), not against the library's own
evaluation or the optimiser's objective.
"""

from __future__ import annotations

import json
import math

import mpmath as mp
import numpy as np
import pytest
import reference_models as ref
from tolerances import TOL  # tests/ is on sys.path via tests/conftest.py

import sea_design as sd
from sea_design.cli import main
from sea_design.synthesis import DEFAULT_BASIS, SectionBasis, certify_q, parse_band, synthesize_q

TWO_PI = 2.0 * math.pi
ACT = sd.Actuator.symbitron()
BAND = (0.1, 10.0)


# -- independent models (written from the paper's equations) -------------------------------
def zc_nominal(g, w):
    return ref.zc_nominal(ACT, g, w)


def delta_h(g, w):
    return ref.delta_h(ACT, g, w)


q_of, butterworth = ref.q_of, ref.butterworth


# -- fixtures ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def gains():
    return sd.tune_pd(ACT, 30.0, 1.0)


@pytest.fixture(scope="module")
def design(gains):
    return synthesize_q(ACT, gains, BAND, 0.5)


# -- the certificate is real -----------------------------------------------------------------
def test_certified_and_structure(design):
    assert design.certified and design.certificate.passive and design.robust.ok
    num, den = design.numerator, design.denominator
    assert num[-1] == den[-1]  # Q(0) = 1 exactly (the default dc_gain)
    assert design.q_dc == 1.0 and design.scale == 1.0
    assert len(den) - len(np.trim_zeros(num, "f")) >= 2  # relative degree >= 2
    assert np.all(np.roots(den).real < 0)


def test_re_z_dense_grid_float(design, gains):
    """Complex128 evaluation on 200 001 points: Re Z >= 0 up to float rounding."""
    w = np.geomspace(1e-3, 1e6, 200_001)
    zc = zc_nominal(gains, w)
    z = zc * (1.0 - q_of(design.numerator, design.denominator, w))
    assert np.all(z.real >= -TOL.double_rel * np.abs(zc))


def test_re_z_mpmath_near_the_touch(design, gains):
    """50-digit evaluation around the frequency where Re Z comes closest to 0: exactly >= 0."""
    w = np.geomspace(1e-2, 2e3, 20_001)
    z = zc_nominal(gains, w) * (1.0 - q_of(design.numerator, design.denominator, w))
    w0 = w[int(np.argmin(z.real / np.abs(z)))]
    mp.mp.dps = 50
    n = [mp.mpf(float(c)) for c in design.num]
    d = [mp.mpf(float(c)) for c in design.den]
    J, B, K, KP, KD = (mp.mpf(v) for v in (ACT.jm, ACT.bm, ACT.k, gains.kp, gains.kd))
    worst = mp.inf
    grid = np.concatenate([np.geomspace(w0 / 1.05, w0 * 1.05, 400), np.geomspace(1e-3, 1e-1, 50)])
    for wi in grid:
        s = mp.mpc(0, float(wi))
        zc = K * (J * s + B) / (J * s * s + (B + K * KD) * s + K * (1 + KP))
        worst = min(worst, mp.re(zc * (1 - mp.polyval(n, s) / mp.polyval(d, s))))
    assert worst >= TOL.exact


def test_robustness_dense_grid(design, gains):
    w = np.geomspace(1e-3, 1e6, 200_001)
    mag = np.abs(q_of(design.numerator, design.denominator, w) * delta_h(gains, w))
    assert mag.max() <= design.robustness * (1.0 + TOL.double_rel)
    assert design.robust.max_grid <= design.robustness


def test_improvement_ratio_independent(design, gains):
    """Target: >= 3x lower worst-case |Z| over 0.1-10 Hz than Butterworth at alpha_max."""
    w = np.geomspace(TWO_PI * BAND[0], TWO_PI * BAND[1], 4001)
    alpha = sd.alpha_max(ACT.without_delays(), gains, 10.0).alpha
    zc = zc_nominal(gains, w)
    worst_b = np.abs(zc * (1.0 - alpha * butterworth(w))).max()
    worst_s = np.abs(zc * (1.0 - q_of(design.numerator, design.denominator, w))).max()
    assert worst_b / worst_s >= 3.0
    assert design.improvement == pytest.approx(worst_b / worst_s, rel=TOL.double_rel)
    # a denser grid does not reveal a higher synthesised peak that would break the target
    wd = np.geomspace(TWO_PI * BAND[0], TWO_PI * BAND[1], 100_001)
    peak = np.abs(zc_nominal(gains, wd) * (1.0 - q_of(design.numerator, design.denominator, wd)))
    assert worst_b / peak.max() >= 3.0
    # and the objective is not what was reported: the table comes from the coefficients
    syn = design.comparison[2]
    assert syn.worst_abs_z == pytest.approx(worst_s, rel=TOL.double_rel)
    assert syn.abs_z_1hz == pytest.approx(
        abs(zc_nominal(gains, [TWO_PI])[0] * (1 - q_of(design.num, design.den, [TWO_PI])[0])),
        rel=TOL.double_rel,
    )


def test_table_rows_pd_and_butterworth(design, gains):
    pd, bw, _ = design.comparison
    w = np.geomspace(TWO_PI * BAND[0], TWO_PI * BAND[1], 4001)
    assert pd.worst_abs_z == pytest.approx(np.abs(zc_nominal(gains, w)).max(), rel=TOL.double_rel)
    assert pd.max_q_dh == 0.0 and pd.passive_certified and bw.passive_certified
    assert design.butterworth_alpha == sd.alpha_max(ACT.without_delays(), gains).alpha


# -- the certifier rejects what is not passive -----------------------------------------------
def test_certifier_rejects_full_butterworth(gains):
    """alpha = 1 Butterworth (paper: not passive) is rejected; a real dip exists where claimed."""
    wq = TWO_PI * 10.0
    c = certify_q(ACT, gains, [wq * wq], [1.0, math.sqrt(2.0) * wq, wq * wq])
    assert c.stable and not c.re_nonnegative and not c.passive
    assert c.sign_change_omegas
    w = np.geomspace(1e-3, 1e4, 100_001)
    z = zc_nominal(gains, w) * (1.0 - butterworth(w))
    assert z.real.min() < 0.0
    # Re Z > 0 as w -> inf, so it is negative exactly where an odd number of the claimed
    # sign-change roots lie above w (checked away from the roots themselves)
    roots = np.array(c.sign_change_omegas)
    away = np.all(np.abs(np.log(w[:, None] / roots[None, :])) > 1e-3, axis=1)
    predicted_negative = (np.sum(roots[None, :] > w[:, None], axis=1) % 2) == 1
    assert np.array_equal((z.real < 0)[away], predicted_negative[away])


def test_certifier_agrees_with_alpha_max(gains):
    r = sd.alpha_max(ACT.without_delays(), gains)
    wq = TWO_PI * 10.0
    den = [1.0, math.sqrt(2.0) * wq, wq * wq]
    assert certify_q(ACT, gains, [r.alpha * wq * wq], den).passive
    assert not certify_q(ACT, gains, [r.alpha_upper * wq * wq], den).passive


def test_certifier_rejects_inflated_synthesis(design, gains):
    """1.05 Q of the synthesised filter dips below zero (near its touch point): rejected."""
    num = 1.05 * design.numerator
    c = certify_q(ACT, gains, num, design.denominator)
    assert not c.passive and c.sign_change_omegas
    w = np.geomspace(min(c.sign_change_omegas) / 1.01, max(c.sign_change_omegas) * 1.01, 20_001)
    z = zc_nominal(gains, w) * (1.0 - q_of(num, design.denominator, w))
    assert z.real.min() < 0.0


def test_certifier_rejects_unstable(gains):
    c = certify_q(ACT, gains, [0.0, 1.0], [1.0, -1.0, 4.0])
    assert not c.stable and not c.passive


# -- representations --------------------------------------------------------------------------
def test_as_control_and_sos(design):
    w = np.geomspace(1e-2, 1e5, 2001)
    q = q_of(design.numerator, design.denominator, w)
    tf = design.as_control()
    assert np.allclose(tf(1j * w), q, rtol=TOL.double_rel, atol=0)
    sos = design.q_sos()
    assert sos.shape == (DEFAULT_BASIS.size, 6)
    h = np.ones_like(q)
    s = 1j * w
    for b0, b1, b2, a0, a1, a2 in sos:
        h = h * (b0 * s * s + b1 * s + b2) / (a0 * s * s + a1 * s + a2)
    assert np.max(np.abs(h - q)) <= 1e3 * TOL.double_rel * np.max(np.abs(q))
    assert design.to_dict()["sos"] == sos.tolist()
    json.dumps(design.to_dict())


# -- options and fallback ---------------------------------------------------------------------
def test_fallback_scaling_is_certified():
    """No refinement round allowed: a design whose first round dips is scaled and certified."""
    g = sd.tune_pd(ACT, 20.0, 0.7)
    r = synthesize_q(ACT, g, BAND, 0.5, max_rounds=0, compare=False)
    assert r.scale < 1.0 and r.certified and any("scaled" in n for n in r.notes)
    assert r.q_dc == pytest.approx(r.scale, rel=TOL.double_rel)
    again = certify_q(ACT, g, r.num, r.den)
    assert again.passive


def test_free_dc_gain_and_integral(gains):
    r = synthesize_q(ACT, gains, BAND, 0.5, objective="integral", dc_gain=None, compare=False)
    assert r.certified and 0.0 <= r.q_dc <= 1.0 and r.dc_gain is None


def test_custom_basis(gains):
    b = SectionBasis.log_spaced(6, 0.05, 200.0)
    r = synthesize_q(ACT, gains, BAND, 0.3, basis=b)
    assert r.certified and len(r.den) == 13
    assert r.comparison[2].max_q_dh <= 0.3


@pytest.mark.parametrize(
    "kw",
    [
        dict(band_hz=(10.0, 0.1)),
        dict(band_hz=(0.0, 10.0)),
        dict(robustness=0.0),
        dict(objective="median"),
        dict(dc_gain=1.5),
    ],
)
def test_bad_arguments(gains, kw):
    with pytest.raises(ValueError):
        synthesize_q(ACT, gains, **kw)


@pytest.mark.parametrize("text", ["10:0.1", "0:10", "abc", "1:2:3", "-1:5", "nan:3"])
def test_parse_band_rejects(text):
    with pytest.raises(ValueError):
        parse_band(text)


def test_parse_band_ok():
    assert parse_band("0.1:10") == (0.1, 10.0)


# -- CLI --------------------------------------------------------------------------------------
def test_cli_ok_json(capsys):
    assert main(["synthesize-q", "--wd", "30", "--zd", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    d = out["designs"][0]
    assert d["certified"] and d["improvement"] >= 3.0 and d["robust"]["max_grid"] <= 0.5


@pytest.mark.parametrize("band", ["10:0.1", "0:10", "x", "1:2:3"])
def test_cli_bad_band_exit_2(band, capsys):
    assert main(["synthesize-q", "--wd", "30", "--zd", "1", "--band", band]) == 2
    assert "band" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        ["--wd", "20", "--zd", "1.5"],
        ["--wd", "30", "--zd", "1", "--objective", "max"],
        ["--wd", "30", "--zd", "1", "--q0", "2"],
        ["--wd", "30", "--zd", "1", "--robustness", "0"],
        ["--zd", "1"],
    ],
)
def test_cli_bad_input_exit_2(argv):
    assert main(["synthesize-q", *argv]) == 2


@pytest.mark.slow
def test_cli_text_and_markdown(tmp_path, capsys):
    md = tmp_path / "q.md"
    assert main(["synthesize-q", "--wd", "40", "--zd", "0.7", "--markdown", str(md)]) == 0
    out = capsys.readouterr().out
    assert "synthesized Q" in out and "proven" in out
    text = md.read_text()
    assert "| 40 | 0.7 | synthesized Q |" in text and "What limits it" in text
