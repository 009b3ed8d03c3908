"""Certified α_max and passivity checks of the delay-free model, eq. (28) (issue 4).

References are computed differently from the implementation: a brute-force
dense frequency grid of Re Z_DOB(jω) from complex arithmetic on
(1 − αQ)·Z_c (``sea_design.model.transfer``), and mpmath minimization of the
ratio Re Z_c / Re(Q Z_c) at 40 digits.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from tolerances import TOL

import sea_design as sd
from sea_design.model.gains import DobFilter, PDGains
from sea_design.model.transfer import controlled_impedance, dob_filter_response

TABLE_I = sd.Actuator.symbitron(delays=False)
PAPER_CONDITIONS = [
    (w, z)
    for w in (20.0, 30.0, 40.0, 50.0)
    for z in (0.7, 0.9, 1.1, 1.3, 1.5)
    if (w, z) != (20.0, 1.5)
]


def dense_alpha_max(act, gains, q: DobFilter, n: int = 1_000_000) -> tuple[float, float, float]:
    """α_max on a log grid from complex arithmetic: min over ω of Re Z_c / Re(Q Z_c).

    Returns (α_grid, ω_at_min, grid relative spacing).
    """
    w = np.geomspace(1e-3, 1e5, n)
    zc = controlled_impedance(act, gains, w, delays=False)
    qz = dob_filter_response(q, w) * zc
    m = qz.real > 0
    ratio = zc.real[m] / qz.real[m]
    i = int(np.argmin(ratio))
    return min(float(ratio[i]), 1.0), float(w[m][i]), float(w[1] / w[0] - 1)


def mpmath_alpha_max(act, gains, q: DobFilter, w_guess: float) -> float:
    """Local minimum of the ratio at 40 digits, started at the dense-grid argmin."""
    mp.mp.dps = 40
    jm, bm, k = (mp.mpf(v) for v in (act.jm, act.bm, act.k))
    kp, kd = mp.mpf(gains.kp), mp.mpf(gains.kd)
    wq, zq = mp.mpf(q.omega_q), mp.mpf(q.damping)

    def ratio(w):
        s = mp.mpc(0, w)
        zc = k * (jm * s + bm) / (jm * s**2 + (bm + k * kd) * s + k * (1 + kp))
        qq = wq**2 / (s**2 + 2 * zq * wq * s + wq**2)
        return mp.re(zc) / mp.re(qq * zc)

    w_star = mp.findroot(lambda w: mp.diff(ratio, w), mp.mpf(w_guess))
    return float(ratio(w_star))


def random_actuators(n: int, seed: int = 20261215):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        tau = 10 ** rng.uniform(-1.5, 1.5)  # j_m/b_m, s
        fn = 10 ** rng.uniform(0.0, 1.3)  # natural frequency, Hz
        jm = 10 ** rng.uniform(-2, 1)
        k = jm * (2 * math.pi * fn) ** 2
        act = sd.Actuator(jm, jm / tau, k)
        bw = fn * rng.uniform(2.0, 8.0)
        zeta = rng.uniform(0.5, 1.5)
        try:
            d = sd.tune_pd(act, bw, zeta)
        except sd.InfeasibleDesign:
            continue
        out.append((act, d, DobFilter(fn * rng.uniform(0.5, 3.0), rng.uniform(0.5, 1.0))))
    return out


CASES = [(TABLE_I, sd.tune_pd(TABLE_I, w, z), DobFilter(10.0)) for w, z in PAPER_CONDITIONS]
CASES += random_actuators(45)


def test_enough_reference_cases():
    assert len(CASES) >= 19 + 30


@pytest.mark.parametrize("case", range(len(CASES)))
def test_alpha_max_against_dense_grid_and_mpmath(case):
    act, d, q = CASES[case]
    r = sd.alpha_max(act, d, q.cutoff_hz, q.damping)
    assert r.certified
    a_grid, w_grid, h = dense_alpha_max(act, d, q, n=200_000)
    if a_grid >= 1.0:
        # α = 1 at ω → 0 always; a grid minimum of 1 means capped
        assert r.alpha == 1.0 and r.omega_critical is None
        return
    a_ref = mpmath_alpha_max(act, d, q, w_grid)
    assert a_ref <= a_grid * (1 + 1e-12)
    # never above the true value, and within 1e-9 of it
    assert r.alpha <= a_ref
    assert a_ref - r.alpha <= TOL.alpha_abs
    assert r.alpha_upper is not None and r.alpha_upper > a_ref
    assert r.omega_critical == pytest.approx(w_grid, rel=10 * h)


def test_table_i_one_million_point_grid_never_below_certified():
    d = sd.tune_pd(TABLE_I, 30.0, 1.0)
    r = sd.alpha_max(TABLE_I, d, 10.0)
    a_grid, _, _ = dense_alpha_max(TABLE_I, d, DobFilter(10.0), n=1_000_000)
    # a sampled minimum can only be above the true minimum; certified is below the true one
    assert r.alpha <= a_grid
    assert a_grid - r.alpha < 1e-9


@pytest.mark.parametrize("case", [0, 5, 10, 20, 30])
def test_hair_above_and_below_alpha_max(case):
    act, d, q = CASES[case]
    r = sd.alpha_max(act, d, q.cutoff_hz, q.damping)
    if r.alpha >= 1.0:
        pytest.skip("capped at 1: no alpha above alpha_max in [0, 1]")
    below = sd.check_passivity(act, d, r.alpha * (1 - 1e-6), q.cutoff_hz, q.damping)
    above = sd.check_passivity(act, d, r.alpha * (1 + 1e-6), q.cutoff_hz, q.damping)
    assert below.passive and below.certified
    assert not above.passive and above.certified
    assert above.min_re < 0 and above.deficit > 0


@pytest.mark.parametrize("zeta_q", [0.02, 0.05, 0.1])
def test_lightly_damped_q_narrow_negative_band(zeta_q):
    """The negative band of Re Z is far narrower than a practical grid spacing."""
    d = sd.tune_pd(TABLE_I, 30.0, 1.0)
    q = DobFilter(10.0, zeta_q)
    r = sd.alpha_max(TABLE_I, d, 10.0, zeta_q)
    assert r.certified and 0.0 < r.alpha < 1.0
    # just above alpha_max the dip is narrow: a 2000-point log grid misses it
    alpha = min(r.alpha * (1 + 1e-5), 1.0)
    w = np.geomspace(0.1, 1e4, 2000)
    zc = controlled_impedance(TABLE_I, d, w, delays=False)
    coarse = ((1 - alpha * dob_filter_response(q, w)) * zc).real
    res = sd.check_passivity(TABLE_I, d, alpha, 10.0, zeta_q)
    assert not res.passive and res.certified
    # a dense grid around the reported frequency finds the dip the verdict claims
    wf = np.linspace(res.omega_worst * 0.99, res.omega_worst * 1.01, 200_001)
    zf = controlled_impedance(TABLE_I, d, wf, delays=False)
    fine = ((1 - alpha * dob_filter_response(q, wf)) * zf).real
    assert fine.min() < 0
    assert res.min_re == pytest.approx(fine.min(), rel=1e-3)
    assert coarse.min() > 0, "the coarse grid would have called it passive"


def test_full_dob_passive_when_alpha_max_is_one():
    """A heavily damped motor (j_m/b_m small): the full DOB stays passive."""
    act = sd.Actuator(jm=0.01, bm=1.0, k=100.0)
    d = sd.tune_pd(act, 50.0, 1.0)
    r = sd.alpha_max(act, d, 5.0)
    a_grid, _, _ = dense_alpha_max(act, d, DobFilter(5.0))
    assert a_grid >= 1.0 - 1e-9
    assert r.alpha == 1.0 and r.certified and r.omega_critical is None
    assert sd.check_passivity(act, d, 1.0, 5.0).passive


def test_not_passive_even_at_alpha_zero():
    """K_D < 0 makes Re Z_c negative at high frequency whatever α is."""
    g = PDGains(kp=3.0, kd=-0.0005)
    r = sd.alpha_max(TABLE_I, g, 10.0)
    assert r.alpha is None and r.status == "none-passive" and r.certified
    assert "no alpha" in r.certificate.statement
    c = sd.check_passivity(TABLE_I, g, 0.0, 10.0)
    assert not c.passive
    w = np.geomspace(1, 1e6, 100_000)
    assert controlled_impedance(TABLE_I, g, w, delays=False).real.min() < 0


def test_unstable_gains_are_not_passive():
    g = PDGains(kp=-2.0, kd=0.05)  # 1 + K_P < 0: unstable closed loop
    c = sd.check_passivity(TABLE_I, g, 0.0, 10.0)
    assert not c.passive and c.certified and math.isinf(c.deficit)
    r = sd.alpha_max(TABLE_I, g, 10.0)
    assert r.alpha is None and r.status == "unstable" and r.certified


def test_deficit_makes_coupling_passive():
    """Z + deficit ≥ 0 on a dense grid and the deficit is tight."""
    d = sd.tune_pd(TABLE_I, 50.0, 0.7)
    c = sd.check_passivity(TABLE_I, d, 0.9, 10.0)
    assert not c.passive and c.deficit_certified
    w = np.geomspace(1e-2, 1e5, 400_000)
    re = sd.dob_impedance(TABLE_I, d, w, 0.9, DobFilter(10.0), delays=False).real
    assert re.min() + c.deficit >= 0
    assert c.deficit == pytest.approx(-re.min(), rel=1e-6)


@given(st.integers(0, 10**6))
def test_property_hair_above_below(seed):
    rng = np.random.default_rng(seed)
    tau = 10 ** rng.uniform(-1, 1.5)
    fn = 10 ** rng.uniform(0.0, 1.0)
    k = (2 * math.pi * fn) ** 2
    act = sd.Actuator(1.0, 1.0 / tau, k)
    try:
        d = sd.tune_pd(act, fn * rng.uniform(2, 8), rng.uniform(0.5, 1.5))
    except sd.InfeasibleDesign:
        assume(False)
    fq = fn * rng.uniform(0.5, 3)
    r = sd.alpha_max(act, d, fq)
    assume(r.alpha < 1.0)
    assert sd.check_passivity(act, d, r.alpha * (1 - 1e-6), fq).passive
    assert not sd.check_passivity(act, d, r.alpha * (1 + 1e-6), fq).passive


def test_wrong_float_estimate_falls_back_to_exact_bisection(monkeypatch):
    """The certificate does not trust the float estimate: a wrong one is caught."""
    import sea_design.passivity.rational as pr

    d = sd.tune_pd(TABLE_I, 30.0, 1.0)
    good = sd.alpha_max(TABLE_I, d, 10.0)
    monkeypatch.setattr(pr, "_float_estimate", lambda model: (0.9, 1.0))
    r = sd.alpha_max(TABLE_I, d, 10.0)
    assert r.certified and r.alpha <= good.alpha_upper
    assert good.alpha - r.alpha < 1e-9
    assert r.omega_critical == pytest.approx(good.omega_critical, rel=1e-6)


def test_one_design_estimate_is_the_array_estimate_bit_for_bit(monkeypatch):
    """estimate_one (the exact path's estimate, Python floats) gives, bit for bit, what the
    array estimator gives for the same design inside an array of many: on the inputs of
    real designs and on perturbed ones (cubics without a minimum, G <= 0 on the grid)."""
    import sea_design.passivity.rational as pr
    from sea_design.passivity.estimate import estimate, estimate_one

    seen = []
    monkeypatch.setattr(pr, "estimate_one", lambda a, g, s: seen.append((a, g, s)) or
                        estimate_one(a, g, s))  # fmt: skip
    rng = np.random.default_rng(5)
    for _ in range(40):
        act = sd.Actuator(TABLE_I.jm * 10 ** rng.uniform(-0.3, 0.3), TABLE_I.bm, TABLE_I.k)
        d = sd.tune_pd(act, rng.uniform(35, 60), rng.uniform(0.7, 1.3))
        sd.alpha_max(act, d, rng.uniform(2, 30), rng.uniform(0.05, 1.0))
    assert len(seen) == 40
    for a, g, s in list(seen):
        for scale in (np.exp(rng.normal(0, 0.3, 8)), rng.choice([-1.0, 1.0], 8)):
            seen.append((tuple(np.multiply(a, scale[:4])), tuple(np.multiply(g, scale[4:])),
                         s * abs(scale[0])))  # fmt: skip
    seen.append(((0.0, 1.0, -1.0, 1.0), (0.0, 1.0, 1.0, 1.0), 1.0))  # r3 = 0
    cols = np.array([[*a, *g, s] for a, g, s in seen]).T
    with np.errstate(all="ignore"):
        x_arr, a_arr = estimate(tuple(cols[:4]), tuple(cols[4:8]), cols[8])
    one = np.array([estimate_one(a, g, s) for a, g, s in seen])
    assert one[:, 0].tobytes() == x_arr.tobytes()
    assert one[:, 1].tobytes() == a_arr.tobytes()
    assert np.isfinite(one[:, 1]).all() and (one[:, 1] < 1.0).sum() > 40


def test_vectorized_kernel_matches_exact_and_falls_back(monkeypatch):
    """alpha_vec: float-certified points agree with the exact path; a wrong
    estimate cannot pass the rigorous test and goes to the exact fallback."""
    import sea_design.passivity.vectorized as av
    from sea_design.passivity.rational import alpha_max_rational, normalized_model
    from sea_design.tuning.vectorized import corrected_omega_c

    rng = np.random.default_rng(11)
    tau = 10 ** rng.uniform(-2, 2, 300)
    zd = rng.uniform(0.3, 3.0, 300)
    wd = 2 * np.pi * rng.uniform(5, 80, 300)
    wq = 2 * np.pi * rng.uniform(1, 40, 300)
    zq = rng.uniform(0.05, 1.2, 300)
    wc, ok = corrected_omega_c(wd, zd, 0.5 / tau)
    r = av.alpha_max_arrays(tau, wc, zd, wq, zq)
    for i in np.flatnonzero(ok)[:120]:
        e = alpha_max_rational(normalized_model(tau[i], wc[i], zd[i], wq[i], zq[i]))
        assert r["certified"][i]
        assert r["alpha"][i] <= (e.alpha_upper if e.alpha_upper is not None else 1.0)
        assert abs(r["alpha"][i] - e.alpha) <= TOL.alpha_abs
    # sabotage the estimate (and its double-double refinement): nothing may be
    # certified by the float paths
    monkeypatch.setattr(av, "_estimate", lambda a, g, s: (s * 1e-4, np.full(s.shape, 0.3)))
    monkeypatch.setattr(av, "_refine_dd", lambda a, g, al, x: (al, x))
    bad = av.alpha_max_arrays(tau[ok][:20], wc[ok][:20], zd[ok][:20], wq[ok][:20], zq[ok][:20])
    assert bad["exact"].all() and bad["certified"].all()
    np.testing.assert_allclose(bad["alpha"], r["alpha"][ok][:20], atol=TOL.alpha_abs)
