"""Certified passivity of eq. (7) with delays and a D filter on a band (issue 4).

References are computed differently from the implementation:

* the exact delay-free path (flint/Arb root isolation, :mod:`sea_design.passivity.rational`);
* dense grids (>= 1e6 points) of ``sea_design.model.transfer.dob_impedance`` and, for α, the
  per-frequency root of Re[(1 − αQ) Z_c conj(1 + αQΔ_H)] = 0 from the complex responses
  Q, Z_c, Δ_H of ``sea_design.model.transfer`` (never the module's polynomials);
* eq. (7) written out in mpmath at 50 digits for counterexample frequencies;
* the classical delay margin PM/ω_c of the PD loop for the stability verdict.
"""

from __future__ import annotations

import math

import flint
import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tolerances import TOL

import sea_design as sd
from sea_design.model.gains import DobFilter, PDGains
from sea_design.model.transfer import (
    controlled_impedance,
    dob_filter_response,
    dob_impedance,
    model_error,
)
from sea_design.numerics.interval import combo_enclosure, icos_sin, jet
from sea_design.passivity.delayed import (
    ALPHA_TOL,
    alpha_max_delay,
    check_delay,
    delay_model,
    stability,
)
from sea_design.passivity.rational import check_rational, rational_model

SYMB = sd.Actuator.symbitron()
SYMB0 = sd.Actuator.symbitron(delays=False)
Q10 = DobFilter(10.0)
NYQUIST = math.pi * 1000.0  # 1 kHz controller
CONDITIONS = [(w, z) for w in (20.0, 30.0, 40.0, 50.0) for z in (0.7, 1.1)]


def _gains(wd: float, zd: float) -> sd.PDDesign:
    return sd.tune_pd(SYMB0, wd, zd)


def _with_delay(td: float) -> sd.Actuator:
    return sd.Actuator(SYMB.jm, SYMB.bm, SYMB.k, ti=td / 3, to=2 * td / 3)


def mp_re_z(act, gains, alpha: float, q: DobFilter, w: float) -> mp.mpf:
    """Re Z_DOB(jw) from eq. (7) (with eqs. (4), (5)) at 50 digits."""
    mp.mp.dps = 50
    s = mp.mpc(0, w)
    jm, bm, k = (mp.mpf(v) for v in (act.jm, act.bm, act.k))
    kp, kd, tf = mp.mpf(gains.kp), mp.mpf(gains.kd), mp.mpf(getattr(gains, "d_filter_tau", 0.0))
    c = kp + kd * s / (tf * s + 1)
    den = jm * s * s + bm * s + k * (1 + mp.exp(-s * act.total_delay) * c)
    zc = k * (jm * s + bm) / den
    hc = k * mp.exp(-s * act.ti) * (1 + c) / den
    hn = k * (1 + kp + kd * s) / (jm * s * s + (bm + k * kd) * s + k * (1 + kp))
    dh = mp.exp(-s * act.to) * hc / hn - 1
    qq = mp.mpf(q.q0) / (s * s + mp.mpf(q.q1) * s + mp.mpf(q.q0))
    return mp.re((1 - alpha * qq) * zc / (1 + alpha * qq * dh))


def grid_alpha(act, gains, q: DobFilter, w: np.ndarray) -> tuple[float, float, float]:
    """α_max on a grid: min over w of the first α > 0 with Re Z(jw; α) = 0.

    Re Z ∝ Re[(1 − αQ) Z_c conj(1 + αQΔ)] = c0 + c1 α + c2 α² at each w, from the complex
    responses of ``sea_design.model.transfer``. Returns (α_grid, w at the min, grid error bound).
    """
    qr = dob_filter_response(q, w)
    zc = controlled_impedance(act, gains, w)
    qd = qr * model_error(act, gains, w)
    c0 = zc.real
    c1 = (zc * np.conj(qd) - qr * zc).real
    c2 = -(qr * zc * np.conj(qd)).real
    if np.any(c0 < 0):
        return 0.0, float(w[np.argmin(c0)]), 0.0
    disc = c1 * c1 - 4 * c0 * c2
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        r1, r2 = (-c1 - sq) / (2 * c2), (-c1 + sq) / (2 * c2)
        lin = -c0 / c1
    roots = np.where(
        np.abs(c2) > 1e-14 * np.abs(c1),
        np.fmin(np.where(r1 > 0, r1, np.inf), np.where(r2 > 0, r2, np.inf)),
        np.where(lin > 0, lin, np.inf),
    )
    roots = np.where(np.isnan(roots), np.inf, roots)
    i = int(np.argmin(roots))
    a = float(min(roots[i], 1.0))
    if a >= 1.0 or (0 < i < w.size - 1 and not np.all(np.isfinite(roots[i - 1 : i + 2]))):
        return a, float(w[i]), 0.0
    curv = abs(roots[i - 1] - 2 * roots[i] + roots[i + 1]) if 0 < i < w.size - 1 else 0.0
    return a, float(w[i]), float(curv) + 1e-12  # ½ α'' (h/2)² ≤ curvature·(1/8) < curv


# -- the model --------------------------------------------------------------------------


@pytest.mark.parametrize("td,tau", [(3e-3, 0.0), (3e-3, 1e-3), (0.0, 5e-4)])
def test_model_polynomials_match_transfer(td, tau):
    act = _with_delay(td)
    g = PDGains(3.0, 0.08, d_filter_tau=tau)
    q = DobFilter(10.0, 0.6)
    w = np.geomspace(1e-2, 1e4, 500)
    m = delay_model(act, g, q)
    for a in (0.0, 0.63, 1.0):
        ref = dob_impedance(act, g, w, a, q)
        assert np.max(np.abs(m.z(w, a) / ref - 1)) < 1e3 * TOL.double_rel
        t = m.trig(flint.fmpq(*float(a).as_integer_ratio()))
        re = t["f"].float_eval(w) / t["dsq"].float_eval(w)
        assert np.max(np.abs(re - ref.real) / np.abs(ref)) < 1e4 * TOL.double_rel


def test_delay_free_model_reduces_to_eq28():
    g = _gains(30.0, 1.1)
    sc = sd.as_scipy(SYMB0, g, "Z_dob", alpha=0.4, q=Q10)
    w = np.geomspace(1e-2, 1e4, 300)
    ref = np.polyval(sc.num, 1j * w) / np.polyval(sc.den, 1j * w)
    assert np.max(np.abs(delay_model(SYMB0, g, Q10).z(w, 0.4) / ref - 1)) < 1e3 * TOL.double_rel


# -- interval enclosures --------------------------------------------------------------------


@settings(max_examples=60)
@given(st.floats(0.0, 3000.0), st.floats(1e-6, 50.0), st.floats(0.0, 1.0))
def test_enclosure_contains_mpmath_values(a, width, alpha):
    """The certified enclosure on [a, b] contains Re(N conj D) at 50 digits at 5 points."""
    m = delay_model(SYMB, _gains(30.0, 0.7), Q10)
    t = m.trig(flint.fmpq(*float(alpha).as_integer_ratio()))["f"]
    b = a + width
    (lo, hi), (plo, phi) = combo_enclosure(
        [jet(t, even=True)], [(1.0, 1.0)], np.array([a]), np.array([b])
    )
    mp.mp.dps = 50
    T = mp.mpf(int(t.T.p)) / int(t.T.q)

    def ev(x):
        x = mp.mpf(x)
        p = [
            sum(mp.mpf(int(c.p)) / int(c.q) * x**i for i, c in enumerate(poly.coeffs()))
            for poly in (t.u, t.c, t.s)
        ]
        return p[0] + p[1] * mp.cos(x * T) + p[2] * mp.sin(x * T)

    for x in np.linspace(a, b, 5):
        assert lo[0] <= ev(x) <= hi[0]
    assert plo[0] <= ev(0.5 * (a + b)) <= phi[0]


@given(st.floats(0.0, 100.0), st.floats(0.0, 10.0))
def test_cos_sin_enclosure(t0, width):
    (clo, chi), (slo, shi) = icos_sin((np.array([t0]), np.array([t0 + width])))
    mp.mp.dps = 30
    for x in np.linspace(t0, t0 + width, 33):
        assert clo[0] <= mp.cos(x) <= chi[0] and slo[0] <= mp.sin(x) <= shi[0]
    for k in range(0, 70):  # interior extrema
        x = k * math.pi / 2
        if t0 < x < t0 + width:
            assert clo[0] <= mp.cos(mp.pi * k / 2) <= chi[0]
            assert slo[0] <= mp.sin(mp.pi * k / 2) <= shi[0]


# -- (1) T = 0, τ_f = 0: agreement with the exact delay-free α_max ----------------------------


@pytest.mark.parametrize(
    "wd,zd,zq", [(20.0, 0.7, 0.7071), (30.0, 1.1, 0.7071), (50.0, 0.7, 0.7071), (40.0, 1.1, 1.0)]
)
def test_grid_agrees_with_exact_delay_free(wd, zd, zq):
    g = _gains(wd, zd)
    q = DobFilter(10.0, zq)
    exact = sd.alpha_max(SYMB0, g, 10.0, zq)  # routed to passivity_rational
    assert exact.certificate.model == "eq. (28) delay-free"
    r = alpha_max_delay(SYMB0, g, q, NYQUIST)
    assert r.certified
    assert r.alpha <= exact.alpha_upper  # never above the true alpha_max
    assert r.alpha >= exact.alpha - ALPHA_TOL
    assert r.alpha_upper >= exact.alpha  # the counterexample is genuine
    assert r.alpha_upper - r.alpha <= ALPHA_TOL


def test_deficit_matches_exact_delay_free():
    g = _gains(40.0, 0.7)
    q = Q10
    a = 0.6
    m = rational_model(SYMB0.jm, SYMB0.bm, SYMB0.k, g.kp, g.kd, q.omega_q, q.damping)
    ex = check_rational(m, a)
    c = check_delay(SYMB0, g, a, q, NYQUIST)
    assert not ex.passive and not c.passive and c.certified and c.deficit_certified
    assert c.deficit >= -ex.min_re * (1 - TOL.grid_rel)  # an upper bound of the true deficit
    assert c.deficit <= ex.deficit * (1 + 1e-3)


# -- (2) Symbitron with delays against a dense grid ---------------------------------------------


@pytest.mark.parametrize(
    "wd,zd",  # the fast tier keeps one condition
    [c if c == (30.0, 1.1) else pytest.param(*c, marks=pytest.mark.slow) for c in CONDITIONS],
)
def test_symbitron_with_delays_dense_grid(wd, zd):
    g = _gains(wd, zd)
    w = np.linspace(0.0, NYQUIST, 1_000_001)
    a_grid, _, _ = grid_alpha(SYMB, g, Q10, w)
    r = alpha_max_delay(SYMB, g, Q10, NYQUIST)
    assert r.certified
    # not passive at alpha = 0: no passive alpha, and the grid sees Re Z < 0 there too
    assert r.status == "none-passive" and r.alpha is None and r.alpha_upper is None
    assert a_grid == 0.0
    re0 = dob_impedance(SYMB, g, w, 0.0, Q10).real
    c = check_delay(SYMB, g, 0.0, Q10, NYQUIST)
    dense_min = float(re0.min())
    assert abs(c.min_re - dense_min) <= TOL.grid_rel * abs(dense_min)
    assert c.certified and c.deficit_certified
    assert -c.details["re_lower_bound"] == c.deficit >= -dense_min  # rigorous: below all samples
    assert r.details["no_alpha_passive"]


@pytest.mark.parametrize(
    "act,band,wd,zd",
    [
        # Table I delays on a 50 Hz band
        pytest.param(SYMB, 2 * math.pi * 50.0, 30.0, 1.1, marks=pytest.mark.slow),
        # shorter delays on the Nyquist band
        pytest.param(_with_delay(3e-4), NYQUIST, 30.0, 1.1, marks=pytest.mark.slow),
        (_with_delay(1e-4), NYQUIST, 50.0, 0.7),
    ],
)
def test_positive_alpha_with_delays_dense_grid(act, band, wd, zd):
    g = _gains(wd, zd)
    w = np.linspace(0.0, band, 1_000_001)
    a_grid, w_grid, err = grid_alpha(act, g, Q10, w)
    assert 0.0 < a_grid < 1.0
    r = alpha_max_delay(act, g, Q10, band)
    assert r.certified
    assert r.alpha <= a_grid + err
    assert r.alpha >= a_grid - err - ALPHA_TOL
    assert abs(r.omega_critical - w_grid) < 1e-2 * w_grid
    assert dob_impedance(act, g, w, r.alpha, Q10).real.min() >= -TOL.grid_rel * 1e-3


# -- (3) adversarial: lightly damped Q, narrow negative band -------------------------------------


@pytest.mark.slow
def test_narrow_negative_band_is_found():
    g = _gains(30.0, 1.1)
    q = DobFilter(10.0, 0.02)
    m = rational_model(SYMB0.jm, SYMB0.bm, SYMB0.k, g.kp, g.kd, q.omega_q, q.damping)
    exact = sd.alpha_max(SYMB0, g, 10.0, 0.02)
    a = exact.alpha_upper * (1 + 1e-6)
    ex = check_rational(m, a)
    assert not ex.passive
    w1, w2 = ex.statement.split("w = ")[1].split(" rad/s")[0].split(", ")
    w1, w2 = float(w1), float(w2)
    assert w2 - w1 < 1e-5 * NYQUIST  # far narrower than the 64-interval start grid
    c = check_delay(SYMB0, g, a, q, NYQUIST)
    assert c.certified and not c.passive
    assert w1 <= c.details["counterexample_rad_s"] <= w2
    below = check_delay(SYMB0, g, exact.alpha * (1 - 1e-6), q, NYQUIST)
    assert below.certified and below.passive
    r = alpha_max_delay(SYMB0, g, q, NYQUIST)
    assert exact.alpha - ALPHA_TOL <= r.alpha <= exact.alpha_upper


@pytest.mark.slow
def test_narrow_dip_with_delay_confirmed_in_mpmath():
    act, g, q = _with_delay(1e-4), _gains(30.0, 1.1), DobFilter(10.0, 0.02)
    r = alpha_max_delay(act, g, q, NYQUIST)
    assert r.certified and 0 < r.alpha < 1
    c = check_delay(act, g, r.alpha_upper + 1e-7, q, NYQUIST)
    assert c.certified and not c.passive
    assert mp_re_z(act, g, r.alpha_upper + 1e-7, q, c.details["counterexample_rad_s"]) < 0
    # a coarse grid misses the dip: 64 uniform samples are all positive
    w = np.linspace(0.0, NYQUIST, 65)
    assert dob_impedance(act, g, w, r.alpha_upper + 1e-7, q).real.min() > 0


# -- (4) just above / just below α_max --------------------------------------------------------


@pytest.mark.parametrize("act,band", [(_with_delay(3e-4), NYQUIST), (SYMB, 2 * math.pi * 50.0)])
def test_above_and_below_alpha_max(act, band):
    g = _gains(40.0, 0.7)
    r = alpha_max_delay(act, g, Q10, band)
    assert r.certified and 0 < r.alpha < 1
    above = check_delay(act, g, r.alpha_upper + 1e-6, Q10, band)
    assert above.certified and not above.passive and above.deficit > 0
    w_cex = above.details["counterexample_rad_s"]
    assert mp_re_z(act, g, r.alpha_upper + 1e-6, Q10, w_cex) < 0
    assert mp_re_z(act, g, r.alpha_upper, Q10, r.omega_critical) < 0
    below = check_delay(act, g, r.alpha - 1e-6, Q10, band)
    assert below.certified and below.passive and below.deficit == 0.0
    assert below.details["re_lower_bound"] >= 0.0 and below.details["stability"] == "stable"


# -- (5) D filter ---------------------------------------------------------------------------------


@pytest.mark.parametrize("act,tau", [(SYMB0, 2e-3), (_with_delay(3e-4), 1e-3)])
def test_d_filter(act, tau):
    base = _gains(30.0, 1.1)
    g = PDGains(base.kp, base.kd, d_filter_tau=tau)
    w = np.linspace(0.0, NYQUIST, 1_000_001)
    a_grid, _, err = grid_alpha(act, g, Q10, w)
    a_nofilter, _, _ = grid_alpha(act, base, Q10, w)
    assert abs(a_grid - a_nofilter) > 1e-3  # the filter matters
    r = sd.alpha_max(act, g, 10.0, omega_max=NYQUIST)  # public API routes here (D filter)
    assert r.certificate.model == "eq. (7) with delays"
    assert r.certified
    if r.status == "none-passive":  # not passive even at alpha = 0 (the grid agrees)
        assert r.alpha is None and a_grid == 0.0
    else:
        assert a_grid - err - ALPHA_TOL <= r.alpha <= a_grid + err


# -- stability ------------------------------------------------------------------------------------


@pytest.mark.parametrize("wd,zd", [(50.0, 0.7), (30.0, 1.1)])
def test_stability_flips_at_the_delay_margin(wd, zd):
    """At α = 0, D = Dq h_n Den_T: stable iff T_d is below the PD loop's delay margin PM/ω_c."""
    from scipy.optimize import brentq

    g = _gains(wd, zd)

    def loop(x):
        s = 1j * x
        return SYMB.k * (g.kp + s * g.kd) / (SYMB.jm * s * s + SYMB.bm * s + SYMB.k)

    w = np.geomspace(1.0, 1e5, 100001)
    cross = np.flatnonzero(np.diff(np.sign(np.abs(loop(w)) - 1)))
    assert cross.size == 1  # a single gain crossover: the margin formula applies
    wc = brentq(lambda x: abs(loop(x)) - 1, w[cross[0]], w[cross[0] + 1])
    t_margin = (math.pi + np.angle(loop(wc))) / wc
    assert stability(delay_model(_with_delay(0.98 * t_margin), g, Q10), 0.0).status == "stable"
    unstable = stability(delay_model(_with_delay(1.02 * t_margin), g, Q10), 0.0)
    assert unstable.status == "unstable" and unstable.rhp_zeros == 2
    c = check_delay(_with_delay(1.02 * t_margin), g, 0.0, Q10, NYQUIST)
    assert c.certified and not c.passive and c.deficit == math.inf


# -- public API (its speed is measured in benchmarks/, not asserted here) ---------------------


def test_public_api():
    g = _gains(30.0, 1.1)
    c = sd.check_passivity(SYMB, g, 0.5, sample_rate_hz=1000.0)
    assert c.certificate.model == "eq. (7) with delays"
    assert c.certificate.band == (0.0, NYQUIST)
    assert c.certified and not c.passive and c.deficit_certified
    assert c.certificate.details["intervals"] >= 0 and "stability" in c.certificate.details
    r = sd.alpha_max(_with_delay(3e-4), g, sample_rate_hz=1000.0)
    assert r.certified and r.certificate.margin <= ALPHA_TOL
