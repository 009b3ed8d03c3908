"""The sampled-data certificate of the implemented loop against independent references.

* the closed-form harmonic sums (partial fractions, Poisson) against truncated
  direct sums over the aliases in plain numpy (with the analytic tail);
* the sampled plant P_d against the modified z-transform of the step response
  (:func:`sea_design.model.sampled.zoh_plant`, a different derivation), and K_y
  against the controller's realization read off its step
  (:func:`~sea_design.model.sampled.controller_state_space`);
* the 2 × 2 criterion against the smallest eigenvalue of the truncated
  lifted operator M_K(θ) = Ĝ + Ĝ* + 2B built entry by entry (numpy eigvalsh);
* the ball enclosures contain 50-digit mpmath values;
* Colgate & Schenkel's virtual wall: passive iff b ≥ KT/2 + |B| (J. Robotic
  Systems 14(1), 1997), over a table of (K, B, T), to 1 %.
"""

from __future__ import annotations

import math

import flint
import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tolerances import TOL

from sea_design import Actuator, DobFilter, tune_pd
from sea_design.discrete import discretize
from sea_design.model.sampled import controller_state_space, zoh_plant
from sea_design.numerics.balls import CBall, CJet, ball, exp_i, from_interval
from sea_design.passivity import alpha_max
from sea_design.passivity.harmonic_kernels import e_kernel
from sea_design.passivity.sampled import check_sampled, env_damping_bracket
from sea_design.passivity.sampled_operator import SampledOperator
from sea_design.passivity.sampled_port import (
    actuator_port,
    controller_polynomials,
    virtual_wall_port,
)

FREE = Actuator.symbitron(delays=False)
TABLE_I = Actuator.symbitron()
RATE = 1000.0
T = 1.0 / RATE
WS = 2 * math.pi * RATE


def _design(act=FREE, rate=RATE, wd=30.0, zd=1.0, alpha=None):
    pd = tune_pd(FREE, wd, zd)
    a = alpha_max(FREE, pd, q_cutoff_hz=10.0).alpha if alpha is None else alpha
    return discretize(act, pd, a, DobFilter(10.0), rate)


DES = _design()


# -- independent float references ------------------------------------------------------


def _plant(act, w):
    s = 1j * w
    d = act.jm * s * s + act.bm * s + act.k
    return act.k * (act.jm * s + act.bm) / d, act.k / d  # Z_p, P


def _hold(w, t):
    w = np.asarray(w, dtype=float)
    x = w * t
    return np.where(x == 0, t, (1 - np.exp(-1j * x)) / (1j * np.where(x == 0, 1.0, w)))


def _kappa_ref(design, act, theta):
    """κ from the realization read off the controller's step and the modified z-transform."""
    ss = controller_state_space(design)
    ky = -ss.response(theta, design.rate_hz)[:, 0, 1]
    pd = zoh_plant(act, design.rate_hz, act.total_delay).response(theta, design.rate_hz)
    return ky / (1 + pd * ky)


def _lifted(design, act, theta, b, k_max):
    """M_K(θ) = Ĝ + Ĝ* + 2B on the harmonics |k| ≤ k_max, entry by entry."""
    k = np.arange(-k_max, k_max + 1)
    w = theta + k * WS
    zp, p = _plant(act, w)
    a = p * _hold(w, T) * np.exp(-1j * w * act.ti)
    bb = zp * np.exp(-1j * w * act.to) / T
    kap = _kappa_ref(design, act, np.array([theta]))[0]
    g = np.diag(zp) - kap * np.outer(a, bb)
    return g + g.conj().T + 2 * b * np.eye(k.size)


# -- the pieces --------------------------------------------------------------------------


@pytest.mark.parametrize("delay_ms", [0.0, 3.0, 2.5, 0.3])
def test_sampled_plant_is_the_modified_z_transform(delay_ms):
    act = Actuator(FREE.jm, FREE.bm, FREE.k, 0.0, delay_ms * 1e-3)
    op = SampledOperator(actuator_port(DES, act))
    th = np.linspace(0.0, math.pi / T, 41)
    ref = zoh_plant(act, RATE, act.total_delay).response(th, RATE)
    pd = op.sampled_plant(ball(th, 0.0))
    err = np.abs(pd.mid - ref)
    assert np.all(err <= pd.rad + TOL.zoh_rel * np.max(np.abs(ref)))
    assert np.max(err) <= TOL.zoh_rel * np.max(np.abs(ref))


def test_controller_is_the_realization_of_the_step():
    th = np.linspace(0.0, math.pi / T, 31)
    op = SampledOperator(actuator_port(DES, TABLE_I))
    kap = op.kappa(ball(th, 0.0))
    ref = _kappa_ref(DES, TABLE_I, th)
    np.testing.assert_allclose(kap.mid, ref, rtol=TOL.sampled_kappa_rel)
    # the expanded exact polynomials (evaluated in 200-bit Arb) agree with the factored
    # stage evaluation
    num, den = controller_polynomials(DES)
    w = np.exp(-1j * th * T)
    flint.ctx.prec = 200
    try:
        na = flint.acb_poly([flint.acb(c) for c in num.coeffs()])
        da = flint.acb_poly([flint.acb(c) for c in den.coeffs()])
        ref_k = [complex(na(flint.acb(x.real, x.imag)) / da(flint.acb(x.real, x.imag))) for x in w]
    finally:
        flint.ctx.prec = 53
    nf, df = op.port.controller.evaluate_float(w)
    np.testing.assert_allclose(nf / df, ref_k, rtol=TOL.sampled_kappa_rel)


def _direct_sums(act, theta, b, k_max=200_000):
    k = np.arange(-k_max, k_max + 1)
    w = theta + k * WS
    zp, p = _plant(act, w)
    a = p * _hold(w, T)
    bb = zp * np.exp(-1j * w * act.total_delay) / T
    d = 2 * (zp.real + b)
    return (
        np.sum(np.abs(a) ** 2 / d),
        np.sum(np.abs(bb) ** 2 / d),
        np.sum(np.conj(a * bb) / d),
    )


@pytest.mark.parametrize("theta", [0.0, 18.0, 39.5, 300.0, 3000.0])
@pytest.mark.parametrize("act", [FREE, TABLE_I], ids=["delay-free", "3 ms"])
def test_gram_sums_against_direct_summation(theta, act):
    op = SampledOperator(actuator_port(DES, act))
    b = 0.2
    gs = op.gram(b)
    ref = _direct_sums(act, theta, b)
    th = ball(np.array([theta]), 0.0)
    # the direct sum of g_bb converges like 1/K: its truncation error is ~2 k^2/(2b T^2 K ws^2)
    tail_bb = 2 * act.k**2 / (2 * b * T**2 * 200_000 * WS**2)
    cases = ((gs.aa, ref[0], 1e-12), (gs.bb, ref[1], 2 * tail_bb), (gs.ab, ref[2], 1e-12))
    for hs, r, tol in cases:
        # every representation's ball contains the reference (up to its truncation error)
        forms = [hs(th), hs.term0(th) + hs.rest(th), hs.rational_at(th)]
        for v in forms:
            err = abs(complex(v.mid[0]) - r)
            assert err <= v.rad[0] + tol * abs(r) + 1e-14 * abs(r)
        # and the forms used by the certificate below/above the switch are accurate
        used = forms[2] if theta >= op.switch_frequency(b) else forms[1]
        assert abs(complex(used.mid[0]) - r) <= 1e-9 * abs(r) + tol * abs(r)


@pytest.mark.parametrize("theta", [5.0, 18.15, 39.5, 150.0, 2500.0])
def test_criterion_against_the_lifted_operator(theta):
    """Sign of φ(θ; B) = sign of λ_min(M(θ) + 2B) and b*(θ) = −λ_min(M(θ))/2."""
    op = SampledOperator(actuator_port(DES, FREE))
    k_max = 200
    lam = np.linalg.eigvalsh(_lifted(DES, FREE, theta, 0.0, k_max))[0]
    b_trunc = -0.5 * lam  # the truncated operator misses aliases: b_trunc <= b*(θ)
    assert b_trunc > 0  # B = 0 is never passive (aliasing)
    th = ball(np.array([theta]), 0.0)
    # φ < 0 below the truncated value; the aliases |k| > K (a tail ~2/K of g_bb) raise b*(θ)
    # by less than 2/K relative (b*(θ) grows at most linearly with g_bb)
    assert op.criterion(th, b_trunc * (1 - 1e-9)).real_hi[0] < 0
    assert op.criterion(th, b_trunc * (1 + 2.0 / k_max)).real_lo[0] > 0
    # the full criterion (without the split) agrees in sign
    assert op.criterion_full(th, b_trunc * (1 + 2.0 / k_max)).real_lo[0] > 0
    assert op.criterion_full(th, b_trunc * (1 - 1e-9)).real_hi[0] < 0


def test_first_harmonic_is_the_diagonal_entry():
    op = SampledOperator(actuator_port(DES, TABLE_I))
    th = np.array([3.0, 18.0, 465.0, 2000.0])
    g00 = op.first_harmonic(ball(th, 0.0)).mid
    ref = []
    for t in th:
        zp, p = _plant(TABLE_I, np.array([t]))
        kap = _kappa_ref(DES, TABLE_I, np.array([t]))[0]
        ab = p * _hold(np.array([t]), T) * zp * np.exp(-1j * t * TABLE_I.total_delay) / T
        ref.append(zp[0] - kap * ab[0])
    np.testing.assert_allclose(g00, ref, rtol=TOL.sampled_kappa_rel)
    np.testing.assert_allclose(op.first_harmonic_float(th), ref, rtol=TOL.sampled_kappa_rel)


# -- enclosures ---------------------------------------------------------------------------


@settings(max_examples=60)
@given(st.floats(-2.0, 2.0), st.floats(-0.9, 0.9), st.floats(0.0, 1.0), st.floats(1e-6, 1e-2))
def test_e_kernel_encloses_the_mpmath_value(yr, yi, phi, r):
    y = complex(yr, yi)
    if abs(y) < 1e-3:
        y = 1e-3 + 0j
    lo, hi = y.real - r, y.real + r
    box = CJet.variable(np.array([y.real]), np.array([r]))
    yy = box + 1j * y.imag
    val = e_kernel(yy, _coef(phi), from_interval(np.array([phi]), np.array([phi])))
    rng = val.range()
    mpmath.mp.dps = 50
    for x in (lo, y.real, hi):
        z = mpmath.mpc(x, y.imag)
        if abs(z) < 1e-6:
            continue
        ref = 1j * mpmath.exp(-1j * z * phi) / (1 - mpmath.exp(-1j * z)) - 1 / z
        assert abs(complex(ref) - rng.mid[0]) <= rng.rad[0] * (1 + 1e-12) + 1e-15


def _coef(phi):
    from sea_design.numerics.exact import q
    from sea_design.passivity.harmonic_kernels import e_coefficients

    return e_coefficients(q(phi))


@settings(max_examples=60)
@given(st.floats(-50, 50), st.floats(-50, 50), st.floats(0, 1e-3), st.floats(0.1, 10))
def test_ball_arithmetic_contains_the_exact_result(a, b, r, c):
    x = CBall(np.array([complex(a, b)]), np.array([r]))
    y = CBall(np.array([complex(c, -a)]), np.array([r]))
    mpmath.mp.dps = 50
    ops = [
        (x * y, lambda u, v: u * v),
        (x + y, lambda u, v: u + v),
        (x / y, lambda u, v: u / v),
        (exp_i(x * 0.01), lambda u, v: mpmath.exp(1j * u * mpmath.mpf("0.01"))),
    ]
    for res, f in ops:
        for du in (0, r, -r):
            u = mpmath.mpc(a + du, b)
            v = mpmath.mpc(c, -a + du)
            ref = complex(f(u, v))
            assert abs(ref - res.mid[0]) <= res.rad[0] * (1 + 1e-9) + 1e-300


# -- verdicts --------------------------------------------------------------------------


def test_butterworth_at_alpha_max_is_proven_non_passive_near_3_hz():
    c = check_sampled(actuator_port(DES, FREE))
    assert c.stable is True and c.certified and not c.passive
    assert c.witness is not None and c.witness.kind == "sinusoid"
    assert 2.0 <= c.omega_worst / (2 * math.pi) <= 4.0
    assert c.min_re < 0
    # the witness is an independent fact: Re G00 < 0 there from the state-space model
    zp, p = _plant(FREE, np.array([c.omega_worst]))
    kap = _kappa_ref(DES, FREE, np.array([c.omega_worst]))[0]
    g00 = zp[0] - kap * p[0] * _hold(np.array([c.omega_worst]), T)[0] * zp[0] / T
    assert g00.real < 0


def test_no_sampled_controller_is_passive_without_damping():
    """B = 0: the aliasing witness (a 2 x 2 minor on {0, K}), checked independently."""
    op = SampledOperator(actuator_port(DES, FREE))
    th = 700.0  # first-harmonic Re G00 > 0 here: only the aliases can extract energy
    assert op.first_harmonic_float(np.array([th])).real[0] > 0
    found = None
    for e in range(12):
        k = 2**e
        _, _, det = op.minor(th, k, 0.0)
        if det < 0:
            found = k
            break
    assert found is not None
    mk = _lifted(DES, FREE, th, 0.0, found)
    idx = [found, 2 * found]  # harmonics 0 and +K in the (-K..K) ordering
    assert np.linalg.det(mk[np.ix_(idx, idx)]).real < 0


def test_env_damping_bracket_is_tight_and_proven():
    port = actuator_port(DES, FREE)
    br = env_damping_bracket(port)
    assert br.certified and br.tight
    assert br.lower < br.upper
    assert br.first_harmonic <= br.lower  # a sinusoid needs less than the full operator
    # both ends against independent checks: passive just above, a negative direction below
    assert check_sampled(port, br.upper * 1.001).passive
    lam = np.linalg.eigvalsh(_lifted(DES, FREE, br.omega, br.lower * 0.98, 150))[0]
    assert lam < 0


COLGATE = [
    # (K N/m, B N s/m, rate Hz): passive iff b >= K T/2 + |B|
    (1000.0, 0.0, 1000.0),
    (2000.0, 1.5, 1000.0),
    (500.0, -1.0, 500.0),
    (5e4, 3.0, 5000.0),
    (2e4, -2.0, 2000.0),
    (100.0, 0.2, 100.0),
]


@pytest.mark.parametrize("k, b, rate", COLGATE)
def test_colgate_schenkel_virtual_wall(k, b, rate):
    br = env_damping_bracket(virtual_wall_port(k, b, rate))
    expect = k / (2 * rate) + abs(b)
    assert br.certified
    assert br.lower <= expect * (1 + 1e-9)
    assert br.upper >= expect * (1 - 1e-9)
    assert br.upper <= TOL.sampled_colgate_rel * expect + expect


def test_sampled_map_point_is_the_bracket_of_its_design(tmp_path):
    """One point of ``sweep --map env-damping``: the actuator with j_m = (j_m/b_m) b_m, the
    corrected PD, alpha = the certified delay-free alpha_max, discretized at the rate: its b*
    bracket computed here directly must be what the map stored (and the CLI writes it)."""
    import xarray as xr

    from sea_design.cli import main
    from sea_design.discrete.design import discretize
    from sea_design.model.actuator import Actuator
    from sea_design.model.gains import DobFilter
    from sea_design.passivity.certify import alpha_max
    from sea_design.passivity.sampled import env_damping_bracket
    from sea_design.passivity.sampled_port import actuator_port
    from sea_design.tuning.pd import tune_pd

    t = Actuator.symbitron()
    tau = t.jm / t.bm
    out = tmp_path / "b.nc"
    argv = ["sweep", "--map", "env-damping", "--jm-bm", f"{tau!r}", "--wd", "30", "--zd", "1"]
    assert main([*argv, "--wq", "10", "--rate", "1000", "-o", str(out), "--quiet"]) == 0
    ds = xr.open_dataset(out)
    act = Actuator(tau * t.bm, t.bm, t.k, 1e-3, 2e-3, t.tau_max)
    q = DobFilter(10.0)
    pd = tune_pd(act.without_delays(), 30.0, 1.0)
    a = alpha_max(act.without_delays(), pd, q).alpha
    br = env_damping_bracket(actuator_port(discretize(act, pd, a, q, 1000.0), act))
    got = ds["env_damping_needed"].values.ravel()[0]
    assert got == pytest.approx(br.upper, rel=TOL.double_rel)
    assert ds["env_damping_needed_lower"].values.ravel()[0] <= got
    assert bool(ds["certified"].values.ravel()[0]) is bool(br.certified)
