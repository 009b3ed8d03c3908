"""Certification edge cases (issue 16, items 16-20).

References are computed differently from the implementation:

* α_max of eq. (28) in mpmath at 60 digits from the hand-written Re Z_c and Re(Q Z_c)
  numerators (not the generated split): the minimum of their ratio over the real
  positive stationary points (mpmath ``polyroots``), capped at 1;
* exact ``fractions.Fraction`` arithmetic for the K_D = 0 floor of the corrected
  tuning (the quartic residual at ω_c = σ_n/ζ_d written out in the test) and for
  error-bound claims;
* the exact rational verdict :func:`check_rational` (flint/Arb root isolation) for the
  ends of a bracket, and dense evaluation for the cubic positivity lemma.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tolerances import TOL

import sea_design as sd
from sea_design.model.gains import PDGains
from sea_design.numerics.errbound import ErrorBounded
from sea_design.passivity import rational as pr
from sea_design.passivity import vectorized as av
from sea_design.passivity.certify import ALPHA_STATUSES
from sea_design.passivity.rational import alpha_max_rational, check_rational, normalized_model
from sea_design.sweeps.engine import compute_chunk, sweep
from sea_design.tuning.vectorized import corrected_omega_c

TABLE_I = sd.Actuator.symbitron(delays=False)
SQRT_HALF = 1 / math.sqrt(2)


# -- the independent reference ----------------------------------------------------------------


def _pmul(p, r):
    out = [mp.mpf(0)] * (len(p) + len(r) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(r):
            out[i + j] += a * b
    return out


def _padd(p, r):
    n = max(len(p), len(r))
    p, r = p + [mp.mpf(0)] * (n - len(p)), r + [mp.mpf(0)] * (n - len(r))
    return [a + b for a, b in zip(p, r)]


def _pscale(p, c):
    return [c * a for a in p]


def _pder(p):
    return [i * p[i] for i in range(1, len(p))]


def _peval(p, x):
    return sum(c * x**i for i, c in enumerate(p))


def mp_alpha_max(tau, wc, zd, wq, zq, dps: int = 60):
    """True α_max (capped at 1) of the design, exactly the floats' rational values.

    With s = jω, x = ω², Z_c = (s + b)/(s² + c1 s + c0) and Q = q0/(s² + q1 s + q0):
    Re Z_c ∝ N(x) = (b (c0 − x) + c1 x)((q0 − x)² + q1² x) and
    Re(Q Z_c) ∝ D(x) = q0 [b((q0 − x)(c0 − x) − q1 c1 x) + x (q1 (c0 − x) + c1 (q0 − x))]
    (same positive factor). Z_c (1 − αQ) is passive iff N − αD ≥ 0 on x ≥ 0, so
    α_max = min(1, min N/D over the stationary points with D > 0).
    Returns (α_max, argmin ω or None).
    """
    with mp.workdps(dps):
        # α(ω) is scale-free: measure frequencies in units of lam = sqrt(ω_c ω_q)
        # (exact enough at this precision) so that polyroots sees O(1) numbers
        lam = mp.sqrt(mp.mpf(wc) * mp.mpf(wq))
        b = 1 / (mp.mpf(tau) * lam)
        wc_, wq_ = mp.mpf(wc) / lam, mp.mpf(wq) / lam
        zd_, zq_ = mp.mpf(zd), mp.mpf(zq)
        c0, c1, q0, q1 = wc_ * wc_, 2 * zd_ * wc_, wq_ * wq_, 2 * zq_ * wq_
        lin = [b * c0, c1 - b]  # b (c0 − x) + c1 x, low power first
        dq = [q0 * q0, q1 * q1 - 2 * q0, mp.mpf(1)]  # (q0 − x)² + q1² x
        n = _pmul(lin, dq)
        t1 = _pscale(_padd(_pmul([q0, -1], [c0, -1]), [0, -q1 * c1]), b)
        t2 = _pmul([0, 1], [q1 * c0 + c1 * q0, -q1 - c1])
        d = _pscale(_padd(t1, t2), q0)
        s = _padd(_pmul(_pder(n), d), _pscale(_pmul(n, _pder(d)), -1))
        while s and s[-1] == 0:
            s.pop()
        best, arg = mp.mpf(1), None
        roots = mp.polyroots(list(reversed(s)), maxsteps=400, extraprec=4 * dps)
        for r in roots:
            r = complex(r) if not isinstance(r, mp.mpf) else r
            re_ = mp.re(mp.mpmathify(r))
            im_ = mp.im(mp.mpmathify(r))
            if re_ <= 0 or abs(im_) > mp.mpf(10) ** (-dps // 3) * abs(re_):
                continue
            x = re_
            dv = _peval(d, x)
            if dv > 0:
                v = _peval(n, x) / dv
                if v < best:
                    best, arg = v, x
        return best, (None if arg is None else float(mp.sqrt(arg) * lam))


def exact_alpha_max(tau, wc, zd, wq, zq):
    """The same α_max at any scale: exact rational N, D (as in :func:`mp_alpha_max`),
    the real positive roots of N'D − ND' isolated by Arb at 400 bits and N/D
    evaluated exactly at each root ball's midpoint (an overestimate by
    O(radius²) ≈ 2^-700 relative: N/D ≥ α_max wherever D > 0). Capped designs are
    recognised first by Descartes' rule on N − D (all coefficients positive)."""
    import flint

    fq = [flint.fmpq(*Fraction(v).as_integer_ratio()) for v in (tau, wc, zd, wq, zq)]
    b, c0, c1, q0, q1 = 1 / fq[0], fq[1] ** 2, 2 * fq[2] * fq[1], fq[3] ** 2, 2 * fq[4] * fq[3]
    P = flint.fmpq_poly
    xx = P([0, 1])
    n = (b * (c0 - xx) + c1 * xx) * ((q0 - xx) ** 2 + q1**2 * xx)
    d = q0 * ((q0 - xx) * (b * (c0 - xx) + c1 * xx) + q1 * xx * (c0 - xx - b * c1))
    cap = [c for c in (n - d).coeffs() if c != 0]
    if all(c > 0 for c in cap):  # Descartes: N - D >= 0 on x >= 0, alpha = 1 is passive
        return mp.mpf(1)
    s = n.derivative() * d - n * d.derivative()
    old = flint.ctx.prec
    flint.ctx.prec = 400
    try:
        best = flint.fmpq(1)
        for r, _ in s.complex_roots():
            if not r.imag.is_zero() or not r.real > 0:
                continue
            man, exp = r.real.mid().man_exp()
            xm = flint.fmpq(int(man)) * flint.fmpq(2) ** int(exp)
            if d(xm) > 0:
                best = min(best, n(xm) / d(xm))
    finally:
        flint.ctx.prec = old
    return mp.mpf(int(best.p)) / int(best.q)


def assert_sound(alpha, upper, status, ref, *, what=""):
    """A certified result is on the right side of the true α_max."""
    if status == "capped":
        assert alpha == 1.0 and ref >= 1 - mp.mpf(10) ** -40, what
        return
    assert status == "bracketed", (status, what)
    assert mp.mpf(alpha) <= ref, (alpha, ref, what)
    assert mp.mpf(upper) >= ref, (upper, ref, what)


# -- item 16: K_D = 0 floor and chunk independence ---------------------------------------------


def _points(n, seed):
    rng = np.random.default_rng(seed)
    tau = 10 ** rng.uniform(-3, 3, n)
    wd = 2 * np.pi * 10 ** rng.uniform(0, np.log10(200), n)
    zd = rng.uniform(0.1, 3, n)
    return tau, wd, zd


def test_omega_c_is_bit_identical_whatever_else_is_in_the_chunk():
    tau, wd, zd = _points(600, 1)
    sg = 0.5 / tau
    full, ok_full = corrected_omega_c(wd, zd, sg)
    alone = np.array([corrected_omega_c(wd[i], zd[i], sg[i])[0] for i in range(200)])
    np.testing.assert_array_equal(full[:200], alone)
    rev, _ = corrected_omega_c(wd[::-1], zd[::-1], sg[::-1])
    np.testing.assert_array_equal(full, rev[::-1])
    # a slowly converging partner (far start) must not change the others
    wd2 = np.append(wd[:50], 1e-3)
    zd2, sg2 = np.append(zd[:50], 3.0), np.append(sg[:50], 1e3)
    w2, _ = corrected_omega_c(wd2, zd2, sg2)
    np.testing.assert_array_equal(w2[:50], full[:50])
    assert ok_full.any() and (~ok_full).any()


def test_sweep_outputs_do_not_depend_on_the_chunk_size():
    import xarray as xr

    axes = (np.geomspace(1e-3, 1e3, 6), np.geomspace(1, 200, 6), np.linspace(0.1, 3, 6))
    ref = sweep(*axes, 10.0, 0.3, chunk_size=10_000)
    for cs in (1, 7):
        xr.testing.assert_identical(sweep(*axes, 10.0, 0.3, chunk_size=cs), ref)


def _floor_residual_sign(wd: float, zd: float, sg: float) -> int:
    """Sign of the quartic residual of the corrected tuning at ω_c = σ_n/ζ_d, exactly.

    r(u) = u⁴ + 2(1 + 2ζ²)u² − 16ζ s u + 8 s² − 1, u = ω_c/ω_d, s = σ_n/ω_d
    (derivations/README.md); at u = s/ζ: ζ⁴ r = s⁴ + (2ζ² − 4ζ⁴) s² − ζ⁴.
    """
    z, s = Fraction(zd), Fraction(sg) / Fraction(wd)
    v = s**4 + (2 * z**2 - 4 * z**4) * s**2 - z**4
    return (v > 0) - (v < 0)


def _floor_demands(n, seed, ulps=12):
    """Demands ω_d within a few ulps of the K_D = 0 boundary (residual at the floor = 0)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        tau, z = 10 ** rng.uniform(-3, 3), rng.uniform(0.1, 3)
        sg = 0.5 / tau
        bb = 2 / z**2 - 4
        y = z**4 * (-bb + math.sqrt(bb * bb + 4 / z**4)) / 2  # s² at the boundary
        wd0 = sg / math.sqrt(y)
        for k in range(-ulps, ulps + 1):
            out.append((tau, wd0 * (1 + k * 2.0**-52), z))
    return np.array(out).T


def test_kd_floor_is_decided_exactly_and_omega_c_never_below_it():
    tau, wd, zd = _floor_demands(60, 2)
    sg = 0.5 / tau
    wc, ok = corrected_omega_c(wd, zd, sg)
    exact = np.array([_floor_residual_sign(*v) <= 0 for v in zip(wd, zd, sg)])
    assert exact.any() and (~exact).any()
    np.testing.assert_array_equal(ok, exact)
    for w, z, s, good in zip(wc, zd, sg, ok):
        if good:  # K_D >= 0 exactly: zeta_d omega_c >= sigma_n
            assert Fraction(z) * Fraction(w) >= Fraction(s)
        else:
            assert math.isnan(w)


def test_sweep_points_at_the_kd_floor_are_consistent():
    """kd_feasible => the analysed design has K_D >= 0 exactly and a certified passive α;
    otherwise nothing is claimed (NaN)."""
    from sea_design.sweeps.engine import SweepSpec

    code = {s: i for i, s in enumerate(ALPHA_STATUSES)}
    tau, wd, zd = _floor_demands(12, 3, ulps=6)
    seen = set()
    for j in range(0, tau.size, 13):
        t, z = float(tau[j]), float(zd[j])
        fd = tuple(float(w) / (2 * math.pi) for w in wd[j : j + 13])
        spec = SweepSpec((t,), fd, (z,), 10.0, SQRT_HALF, 1.0, 64)
        out = compute_chunk(spec, 0)
        for i, good in enumerate(out["kd_feasible"]):
            seen.add(bool(good))
            if good:
                wc = out["omega_c"][i]
                assert 2 * Fraction(z) * Fraction(wc) >= 1 / Fraction(t)
                assert out["certified"][i]
                assert out["alpha_status"][i] in (code["bracketed"], code["capped"])
                assert 0.0 < out["alpha_max"][i] <= 1.0
            else:
                assert math.isnan(out["alpha_max"][i]) and not out["certified"][i]
                assert out["alpha_status"][i] == -1
    assert seen == {True, False}


# -- item 17: explicit result states -------------------------------------------------------------


def test_no_passive_alpha_is_its_own_state():
    g = PDGains(kp=3.0, kd=-0.0005)  # K_D < 0: Re Z_c < 0 at high frequency for every alpha
    r = sd.alpha_max(TABLE_I, g, 10.0)
    assert r.status == "none-passive" and r.certified
    assert r.alpha is None and r.alpha_upper is None and r.omega_critical is None
    d = r.to_dict()
    assert d["alpha_max"] is None and d["alpha_status"] == "none-passive"
    assert not sd.check_passivity(TABLE_I, g, 0.0, 10.0).passive


def test_unstable_loop_is_its_own_state():
    g = PDGains(kp=-2.0, kd=0.05)  # 1 + K_P < 0
    r = sd.alpha_max(TABLE_I, g, 10.0)
    assert r.status == "unstable" and r.certified and r.alpha is None
    assert r.alpha_upper is None


def test_passive_states_keep_their_fields():
    d = sd.tune_pd(TABLE_I, 30.0, 1.0)
    r = sd.alpha_max(TABLE_I, d, 10.0)
    assert r.status == "bracketed" and 0 < r.alpha < r.alpha_upper
    act = sd.Actuator(jm=0.01, bm=1.0, k=100.0)
    c = sd.alpha_max(act, sd.tune_pd(act, 50.0, 1.0), 5.0)
    assert c.status == "capped" and c.alpha == 1.0 and c.alpha_upper is None


def test_delayed_model_reports_the_same_states():
    act = sd.Actuator(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, ti=0.0, to=0.003)
    d = sd.tune_pd(TABLE_I, 30.0, 1.0)
    r = sd.alpha_max(act, d, 10.0, sample_rate_hz=1000.0)
    assert r.status == "none-passive" and r.certified and r.alpha is None
    assert r.alpha_upper is None and r.to_dict()["alpha_max"] is None
    # and it is genuinely not passive at alpha = 0 (independent dense grid of eq. 7)
    w = np.linspace(1.0, math.pi * 1000.0, 200_001)
    from sea_design.model.transfer import controlled_impedance

    assert controlled_impedance(act, d, w).real.min() < 0


def test_kernel_reports_states_and_nan():
    # c1 < b: K_D < 0 (none passive); a normal point; NaN omega_c (not computed)
    r = av.alpha_max_arrays([10.0, 1.0, 1.0], [0.01, 80.0, np.nan], [1.0, 1.0, 1.0], 62.8, 0.7)
    names = [ALPHA_STATUSES[c] if c >= 0 else "not computed" for c in r["status"]]
    assert names == ["none-passive", "bracketed", "not computed"]
    assert math.isnan(r["alpha"][0]) and r["certified"][0]
    assert math.isnan(r["alpha"][2]) and not r["certified"][2]


def test_cli_alpha_max_none_passive(capsys):
    import json

    from sea_design.cli import main

    rc = main(
        ["alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--to", "0.003"]
        + ["--rate", "1000", "--json"]
    )
    out = json.loads(capsys.readouterr().out)
    assert rc == 1
    assert out["alpha_max"] is None and out["alpha_status"] == "none-passive"
    assert out["certified"] is True


# -- item 18: latent proof gaps ----------------------------------------------------------------


def _eb(v, e=0.0):
    return ErrorBounded(np.atleast_1d(np.asarray(v, dtype=float)), e)


def test_right_halfline_lemma_needs_the_quadratic_term():
    # 1 + 0 t - 3 t^2 + t^3 < 0 at t = 2: t0 > 0 and t1 >= 0 prove nothing
    assert (1 - 3 * 4 + 8) < 0
    ok = av._positive_halfline(_eb(1.0), _eb(0.0), _eb(-3.0), _eb(1.0))
    assert not ok[0]
    # 1 + 2 t - 1 t^2 + 1 t^3 > 0 for t >= 0 (t2^2 <= 4 t1 t3): accepted
    assert av._positive_halfline(_eb(1.0), _eb(2.0), _eb(-1.0), _eb(1.0))[0]


@settings(max_examples=300)
@given(
    st.lists(st.floats(-10, 10, allow_nan=False), min_size=4, max_size=4),
    st.floats(0, 1e-3),
)
def test_right_halfline_lemma_is_sound(c, rel):
    t0, t1, t2, t3 = c
    t3 = abs(t3)
    es = [rel * abs(v) for v in (t0, t1, t2, t3)]
    ok = av._positive_halfline(*(_eb(v, e) for v, e in zip((t0, t1, t2, t3), es)))[0]
    if not ok:
        return
    # every cubic with coefficients in the boxes is positive on t >= 0
    ts = np.concatenate([[0.0], np.geomspace(1e-6, 1e6, 4000)])
    for s in range(16):
        cc = [v + (e if (s >> k) & 1 else -e) for k, (v, e) in enumerate(zip((t0, t1, t2, t3), es))]
        vals = cc[0] + ts * (cc[1] + ts * (cc[2] + ts * cc[3]))
        assert vals.min() > 0, (cc, float(ts[np.argmin(vals)]))


def test_bisection_proves_its_upper_end(monkeypatch):
    """A wrong estimate on a capped design must not produce alpha_upper = 1 unproven."""
    act = sd.Actuator(jm=0.01, bm=1.0, k=100.0)
    d = sd.tune_pd(act, 50.0, 1.0)
    good = sd.alpha_max(act, d, 5.0)
    assert good.status == "capped"
    monkeypatch.setattr(pr, "_float_estimate", lambda model: (0.5, 1.0))
    r = sd.alpha_max(act, d, 5.0)
    assert r.status == "capped" and r.alpha == 1.0 and r.alpha_upper is None


def test_bisection_bracket_is_proven_and_relative(monkeypatch):
    d = sd.tune_pd(TABLE_I, 30.0, 1.0)
    monkeypatch.setattr(pr, "_float_estimate", lambda model: (0.9, 1.0))
    for zq in (SQRT_HALF, 1e-6):
        r = sd.alpha_max(TABLE_I, d, 10.0, zq)
        m = pr.rational_model(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, d.kp, d.kd, 2 * math.pi * 10, zq)
        assert check_rational(m, r.alpha).passive
        assert not check_rational(m, r.alpha_upper).passive
        assert r.alpha_upper - r.alpha <= pr.REL_BRACKET_WIDTH * r.alpha_upper


def test_error_bounds_cover_underflow():
    x = 1.1e-162  # x*x is below the smallest normal: its rounding error is absolute
    p = _eb(x) * _eb(x) * _eb(1e300)
    exact = Fraction(x) * Fraction(x) * Fraction(1e300)
    assert Fraction(float(p.lo[0])) <= exact <= Fraction(float(p.hi[0]))
    r = ErrorBounded.rounded(np.array([5e-324]))  # a rounded subnormal result
    assert r.lo[0] <= 0.0 and r.hi[0] >= 5e-324 * 1.5


_wide_float = st.builds(
    lambda m, e: m * 2.0**e, st.floats(-2, 2, allow_nan=False), st.integers(-540, 540)
)


@settings(max_examples=300)
@given(st.lists(_wide_float, min_size=4, max_size=4))
def test_double_double_bounds_are_rigorous_and_tight(xs):
    """DDErrorBounded against exact Fractions on a polynomial expression like the
    generated ones (cancellation, powers, int constants, a reciprocal)."""
    from sea_design.numerics.errbound import DDErrorBounded as DD

    a, b, c, d = (DD(np.float64(x)) for x in xs)
    fa, fb, fc, fd = (Fraction(x) for x in xs)
    fr = 1 / fa if xs[0] != 0 else Fraction(1)
    with np.errstate(all="ignore"):  # overflow is allowed: it must only void the bounds
        r = DD.reciprocal(np.float64(xs[0])) if xs[0] != 0 else DD(1.0)
        expr = (a * b - 2 * c * c + d) * (a - b) ** 2 - 3 * r * c + b * d
        lo, hi = float(expr.lo), float(expr.hi)
    exact = (fa * fb - 2 * fc * fc + fd) * (fa - fb) ** 2 - 3 * fr * fc + fb * fd
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return  # overflow: no claim (the bounds are inf/nan, every proof fails)
    assert Fraction(lo) <= exact <= Fraction(hi)
    terms = [abs(v) for v in (fa * fb * (fa - fb) ** 2, fc * fc * (fa - fb) ** 2, fr * fc)]
    scale = sum(terms) + abs(fd) * (fa - fb) ** 2 + abs(fb * fd)
    moderate = all(x == 0 or 2.0**-300 < abs(x) < 2.0**300 for x in xs)
    if moderate and scale > 0:  # far from underflow (η terms): double-double tight
        assert Fraction(float(expr.e)) <= scale * Fraction(2.0**-96)


@pytest.mark.parametrize(
    "point",
    [
        (1e-300, 1e300, 1.0, 1e-300, 0.7),  # LinAlgError in the float estimate (before)
        (1e-300, 1e300, 1.0, 1e100, 0.7),  # OverflowError (before)
        (1e200, 1e-200, 1.0, 1e-200, 0.7),
        (1e-200, 1e-200, 1.0, 1e-200, 0.7),  # K_D < 0
        (1e150, 1e150, 1.0, 1e150, 1e-6),
        (1e-3, 1e5, 2.0, 1e-150, 1e-3),
    ],
)
def test_absurd_scales_fall_back_instead_of_raising(point):
    with np.errstate(all="raise"):  # no floating-point warning escapes either
        r = alpha_max_rational(normalized_model(*point))
        v = av.alpha_max_arrays(*point)
    assert r.certified and bool(v["certified"])
    tau, wc, zd = point[:3]
    if 2 * Fraction(zd) * Fraction(wc) < 1 / Fraction(tau):
        assert r.status == ALPHA_STATUSES[int(v["status"])] == "none-passive"
        return
    ref = exact_alpha_max(*point)
    assert_sound(r.alpha, r.alpha_upper, r.status, ref)
    st_v = ALPHA_STATUSES[int(v["status"])]
    assert_sound(float(v["alpha"]), float(v["alpha_upper"]), st_v, ref)


# -- item 19: bracket widths as documented -------------------------------------------------------


@pytest.mark.parametrize("zq", [1e-2, 1e-4, 1e-6, 1e-8])
def test_exact_bracket_width_is_relative(zq):
    d = sd.tune_pd(TABLE_I, 30.0, 1.0)
    r = sd.alpha_max(TABLE_I, d, 10.0, zq)
    assert r.status == "bracketed"
    assert r.alpha_upper - r.alpha <= pr.REL_BRACKET_WIDTH * r.alpha_upper
    m = pr.rational_model(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, d.kp, d.kd, 2 * math.pi * 10, zq)
    ref, _ = mp_alpha_max(1 / m.b, math.sqrt(m.c0), m.c1 / (2 * math.sqrt(m.c0)), 20 * math.pi, zq)
    assert r.alpha <= ref * (1 + 1e-12)  # reference in slightly different float roundings


@pytest.mark.parametrize("zq", [SQRT_HALF, 0.01, 1e-3])
def test_kernel_bracket_widths(zq):
    tau, wd, zd = _points(400, 4)
    wc, ok = corrected_omega_c(wd, zd, 0.5 / tau)
    r = av.alpha_max_arrays(tau[ok], wc[ok], zd[ok], 2 * np.pi * 10, zq)
    br = r["status"] == ALPHA_STATUSES.index("bracketed")
    assert r["certified"].all()
    up = r["alpha_upper"][br]
    width = up - r["alpha"][br]
    limit = np.where(r["exact"][br], pr.REL_BRACKET_WIDTH, av.REL_BRACKET_WIDTH) * up
    assert np.all(width <= limit), np.flatnonzero(width > limit)


# -- item 20 and soundness of the new paths: adversarial inputs vs mpmath ------------------------


@pytest.mark.parametrize("zq", [0.3, 0.01, 1e-3, 1e-5, 1e-7])
def test_hard_grids_never_above_true_alpha(zq):
    """Float stage (0.3, 0.01), double-double stage (1e-3 ... 1e-7)."""
    tau, wd, zd = _points(60, 5)
    wc, ok = corrected_omega_c(wd, zd, 0.5 / tau)
    tau, wc, zd = tau[ok], wc[ok], zd[ok]
    wq = 2 * np.pi * 10.0
    r = av.alpha_max_arrays(tau, wc, zd, wq, zq)
    assert r["certified"].all()
    assert not r["exact"].any()  # closed in floating point (issue 16, item 20)
    for i in range(tau.size):
        ref, _ = mp_alpha_max(tau[i], wc[i], zd[i], wq, zq)
        stt = ALPHA_STATUSES[r["status"][i]]
        assert_sound(r["alpha"][i], r["alpha_upper"][i], stt, ref, what=i)
        if stt == "bracketed":
            assert float(ref) - r["alpha"][i] <= TOL.alpha_abs


@settings(max_examples=80)
@given(
    st.floats(-4, 4),
    st.floats(-2, 4),
    st.floats(-1.3, 0.7),
    st.floats(-2, 4),
    st.floats(-9, 0.3),
    st.floats(-150, 150),
)
def test_kernel_sound_on_adversarial_designs(lt, lwc, lzd, lwq, lzq, scale):
    """Random designs (K_D of either sign, ζ_q down to 1e-9: all three stages, absolute
    scale 1e±150)."""
    s = 10.0**scale
    tau, wc, zd, wq, zq = 10**lt / s, 10**lwc * s, 10**lzd, 10**lwq * s, 10**lzq
    with np.errstate(all="ignore"):
        r = av.alpha_max_arrays(tau, wc, zd, wq, zq)
    stt = ALPHA_STATUSES[int(r["status"])]
    assert bool(r["certified"]), stt
    if 2 * Fraction(zd) * Fraction(wc) < 1 / Fraction(tau):
        assert stt == "none-passive" and math.isnan(float(r["alpha"]))
        return
    ref = exact_alpha_max(tau, wc, zd, wq, zq)
    assert_sound(float(r["alpha"]), float(r["alpha_upper"]), stt, ref)


# -- the estimate the implemented tuning's fixed point steps by ---------------------------------


def test_alpha_max_estimate_is_the_certified_alpha_or_none():
    """alpha_max_estimate (no proofs) against the certified alpha_max_rational and the
    exact reference: None exactly where no estimate bracket is proven (none passive,
    capped), else the certified α itself; seeded normalized designs over six decades."""
    tau, wd, zd = _points(120, 7)
    wc = np.asarray(corrected_omega_c(wd, zd, 0.5 / tau)[0])
    wq = 2 * np.pi * 10 ** np.random.default_rng(8).uniform(0, 2, tau.size)
    kinds = set()
    points = list(zip(tau, wc, zd, wq, np.full(tau.size, SQRT_HALF)))
    points += [(1e-3, 10.0, 0.1, 60.0, SQRT_HALF), (0.5, 3.0, 0.2, 20.0, 0.3)]  # K_D < 0
    for point in points:
        if not np.all(np.isfinite(point)):
            continue
        model = normalized_model(*map(float, point))
        est, cert = pr.alpha_max_estimate(model), alpha_max_rational(model)
        kinds.add(cert.status)
        if cert.status != "bracketed":
            assert est is None, (point, cert.status)
            continue
        assert est == cert.alpha, point
        assert_sound(est, cert.alpha_upper, "bracketed", exact_alpha_max(*point), what=point)
    assert kinds == {"bracketed", "capped", "none-passive"}  # every side exercised
