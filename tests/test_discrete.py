"""The discrete controller of Fig. 2 (sea_design.discrete): coefficients, step, closed loop.

References are computed differently from the implementation: scipy's
bilinear transform for the coefficients, scipy.signal.lfilter on the
rational transfer functions for the step's algebra, continuous-time models
(sea_design.model.transfer) and closed-form steady states for the loop.

The helpers ``simulate_locked``, ``zoh_plant`` and ``closed_loop_response``
are reused by test_export_c.py.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from scipy.optimize import brentq
from tolerances import TOL

from sea_design import Actuator, DobFilter, PDGains, alpha_max, tune_pd
from sea_design.discrete import (
    DiscreteController,
    DiscreteControllerDesign,
    default_d_filter_hz,
    discretize,
    tustin,
    tustin_delta,
)
from sea_design.discrete.bilinear import trim_leading_zeros
from sea_design.errors import InvalidParameter
from sea_design.model.transfer import dob_torque_transfer

ACT = Actuator.symbitron(delays=False)
Q10 = DobFilter(10.0)


def _design(
    alpha: float | None = None,
    rate: float = 1000.0,
    act: Actuator = ACT,
    wd: float = 30.0,
    zd: float = 1.0,
    **kw,
) -> DiscreteControllerDesign:
    pd = tune_pd(act, wd, zd)
    if alpha is None:
        alpha = alpha_max(act.without_delays(), pd, Q10.cutoff_hz, Q10.damping).alpha
    return discretize(act, pd, alpha, Q10, rate, **kw)


@pytest.fixture(scope="module")
def pd30() -> object:
    return tune_pd(ACT, 30.0, 1.0)


@pytest.fixture(scope="module")
def amax30(pd30) -> float:
    return alpha_max(ACT, pd30, 10.0).alpha


# -- shared simulation helpers -----------------------------------------------------------


def zoh_plant(act: Actuator, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretization of jm th'' + bm th' = tau_m - k th (x = [th, th'])."""
    T = 1.0 / rate_hz
    m = np.zeros((3, 3))
    m[:2, :2] = [[0.0, 1.0], [-act.k / act.jm, -act.bm / act.jm]]
    m[1, 2] = 1.0 / act.jm
    e = scipy.linalg.expm(m * T)
    return e[:2, :2], e[:2, 2]


def simulate_locked(
    step: Callable[[float, float], float],
    act: Actuator,
    rate_hz: float,
    tau_d: np.ndarray,
    disturbance: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Closed loop on the locked-output SEA, integrated exactly between samples.

    The command is held over each period (ZOH) after T_i = round(ti rate)
    samples; the controller sees the spring torque T_o = round(to rate)
    samples late; ``disturbance`` (N m) is added to the motor torque.
    Returns (true spring torque at the samples, commands).
    """
    ad, bd = zoh_plant(act, rate_hz)
    a00, a01, a10, a11 = (float(v) for v in ad.ravel())
    b0, b1 = float(bd[0]), float(bd[1])
    ni, no = round(act.ti * rate_hz), round(act.to * rate_hz)
    u_line = deque([0.0] * ni)
    y_line = deque([0.0] * no)
    th = om = 0.0
    ys, us = np.empty(len(tau_d)), np.empty(len(tau_d))
    for n, td in enumerate(tau_d):
        y = act.k * th
        y_line.append(y)
        u = step(float(td), y_line.popleft())
        u_line.append(u)
        v = u_line.popleft() + disturbance
        th, om = a00 * th + a01 * om + b0 * v, a10 * th + a11 * om + b1 * v
        ys[n], us[n] = y, u
    return ys, us


def _pz(b, a, zinv):
    return np.polyval(np.asarray(b)[::-1], zinv) / np.polyval(np.asarray(a)[::-1], zinv)


def closed_loop_response(
    d: DiscreteControllerDesign, act: Actuator, f_hz: np.ndarray | float
) -> np.ndarray:
    """tau_k/tau_d of the unsaturated discrete loop on the unit circle (no delays)."""
    ad, bd = zoh_plant(act, d.rate_hz)
    z = np.exp(2j * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float)) / d.rate_hz)
    c, g, f = (
        _pz(d.pd_b, d.pd_a, 1 / z),
        _pz(d.q_b, d.q_a, 1 / z),
        _pz(d.qhinv_b, d.qhinv_a, 1 / z),
    )
    p = np.array([act.k * np.linalg.solve(zz * np.eye(2) - ad, bd)[0] for zz in z])
    return p * (1 + c) / ((1 - d.alpha * g) * (1 + p * c) + d.alpha * p * (1 + c) * f)


def _bandwidth(resp: Callable[[float], complex], f_max: float) -> float:
    """First -3 dB crossing (relative to DC) below f_max, Hz."""
    h0 = abs(resp(1e-4))
    fs = np.geomspace(0.1, f_max, 400)
    m = np.array([abs(resp(f)) for f in fs]) - h0 / math.sqrt(2.0)
    i = int(np.nonzero(m < 0)[0][0])
    return brentq(lambda f: abs(resp(f)) - h0 / math.sqrt(2.0), fs[i - 1], fs[i], xtol=1e-10)


# -- coefficients ------------------------------------------------------------------------


def test_tustin_matches_scipy_bilinear(pd30, amax30):
    d = _design(amax30)
    fs_equiv = d.tustin_c / 2.0  # scipy: s = 2 fs (z-1)/(z+1)
    tau_f = d.d_filter_tau
    q0, q1 = Q10.q0, Q10.q1
    pairs = {
        "pd": ([d.kp * tau_f + d.kd, d.kp], [tau_f, 1.0]),
        "q": ([q0], [1.0, q1, q0]),
        "qhinv": (
            np.polymul([q0], [ACT.jm, ACT.bm + ACT.k * d.kd, ACT.k * (1 + d.kp)]),
            np.polymul([1.0, q1, q0], [ACT.k * d.kd, ACT.k * (1 + d.kp)]),
        ),
    }
    for name, (num, den) in pairs.items():
        b, a = scipy.signal.bilinear(num, den, fs=fs_equiv)
        b, a = b / a[0], a / a[0]
        assert len(b) == len(getattr(d, f"{name}_b"))
        np.testing.assert_allclose(
            getattr(d, f"{name}_b"), b, rtol=TOL.double_rel * 100, atol=1e-14, err_msg=name
        )
        np.testing.assert_allclose(
            getattr(d, f"{name}_a"), a, rtol=TOL.double_rel * 100, atol=1e-14, err_msg=name
        )


@pytest.mark.parametrize("order", range(6))
def test_tustin_forms_of_every_order_match_the_substitution(order):
    """Both transforms (their basis polynomials are cached per order) against the
    substitution itself: H(s) at s = c (z - 1)/(z + 1), evaluated directly at points z."""
    rng = np.random.default_rng(100 + order)
    den = rng.normal(size=order + 1) * 10.0 ** rng.uniform(-2, 2, size=order + 1)
    num = rng.normal(size=int(rng.integers(0, order + 1)) + 1)
    c = 2000.0
    z = np.exp(1j * np.array([0.3, 1.1, 2.5]))
    s = c * (z - 1.0) / (z + 1.0)
    want = np.polyval(num, s) / np.polyval(den, s)
    b, a = tustin(num, den, c)
    zinv = 1.0 / z
    got = np.polyval(b[::-1], zinv) / np.polyval(a[::-1], zinv)
    beta, alpha = tustin_delta(num, den, c)
    dinv = 1.0 / (z - 1.0)
    got_delta = np.polyval(beta[::-1], dinv) / np.polyval(alpha[::-1], dinv)
    assert a[0] == 1.0 and alpha[0] == 1.0 and len(b) == len(a) == order + 1
    np.testing.assert_allclose(got, want, rtol=TOL.tustin_rel)
    np.testing.assert_allclose(got_delta, want, rtol=TOL.tustin_rel)


def test_prewarp_makes_blocks_exact_at_bandwidth(amax30):
    d = _design(amax30)
    f = d.prewarp_hz
    zinv = np.exp(-2j * np.pi * f / d.rate_hz)
    s = 2j * np.pi * f
    q = Q10.q0 / (s * s + Q10.q1 * s + Q10.q0)
    hn = (
        ACT.k
        * (1 + d.kp + d.kd * s)
        / (ACT.jm * s * s + (ACT.bm + ACT.k * d.kd) * s + ACT.k * (1 + d.kp))
    )
    c = d.kp + d.kd * s / (d.d_filter_tau * s + 1)
    assert abs(_pz(d.q_b, d.q_a, zinv) - q) <= 1e-12 * abs(q)
    assert abs(_pz(d.qhinv_b, d.qhinv_a, zinv) - q / hn) <= 1e-12 * abs(q / hn)
    assert abs(_pz(d.pd_b, d.pd_a, zinv) - c) <= 1e-12 * abs(c)
    # and a frequency away from the prewarp point is NOT exact (the check can fail)
    zinv2 = np.exp(-2j * np.pi * 200.0 / d.rate_hz)
    s2 = 2j * np.pi * 200.0
    assert abs(_pz(d.q_b, d.q_a, zinv2) - Q10.q0 / (s2 * s2 + Q10.q1 * s2 + Q10.q0)) > 1e-6


def test_kd_zero_gives_second_order_inverse_filter():
    d = discretize(ACT, PDGains(5.0, 0.0), 0.5, Q10, 1000.0, d_filter_hz=100.0)
    assert len(d.qhinv_a) == 3 and len(d.qhinv_b) == 3
    # DC gain of Q H_n^-1 is 1 (H_n(0) = 1)
    assert sum(d.qhinv_b) / sum(d.qhinv_a) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize(
    "coeffs", [[0.0, 0.0, 1.0, 0.0], [1.0, 2.0], [0.0, -0.0, 3.0, 4.0], [0.0, 0.0], [], [5.0]]
)
def test_trim_leading_zeros_is_numpys_trim_zeros(coeffs):
    ref = np.trim_zeros(np.asarray(coeffs, dtype=float), "f")
    got = trim_leading_zeros(coeffs)
    assert got.dtype == np.float64 and np.array_equal(got, ref)


def test_tustin_rejects_improper():
    with pytest.raises(ValueError):
        tustin([1.0, 0.0, 0.0], [1.0, 1.0], 2000.0)


def test_default_d_filter_rule():
    assert default_d_filter_hz(30.0, 1000.0) == 250.0  # rate/4 above 5 f_bw
    assert default_d_filter_hz(30.0, 400.0) == 150.0  # 5 f_bw above rate/4
    assert default_d_filter_hz(30.0, 300.0) == 120.0  # capped at 0.4 rate (< Nyquist)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"rate": 299.0}, "rate_hz"),
        ({"d_filter_hz": 500.0}, "d_filter_hz"),
        ({"alpha": 1.5}, "alpha"),
    ],
)
def test_discretize_refuses(kwargs, field):
    with pytest.raises(InvalidParameter) as exc:
        _design(**{"alpha": 0.5, **kwargs})
    assert exc.value.field == field


def test_discretize_accepts_rate_at_the_rule():
    assert _design(0.5, rate=300.0).rate_hz == 300.0


# -- the step's algebra ------------------------------------------------------------------


def test_step_equals_rational_transfer_functions(amax30):
    """Unsaturated, the step is u = T_ud(z) tau_d + T_uy(z) y with
    T_ud = (1+C)/(1-aQ), T_uy = -[(1+C) a QH^-1/(1-aQ) + C]; lfilter them."""
    act = Actuator(ACT.jm, ACT.bm, ACT.k, tau_max=None)
    d = _design(amax30, act=act)
    rng = np.random.default_rng(7)
    n = 600
    td, y = rng.normal(size=n) * 10, rng.normal(size=n) * 10
    ctl = DiscreteController(d)
    u = ctl.run(td, y)
    al = d.alpha
    one_c = np.polyadd(d.pd_a, d.pd_b)  # (1 + C) * pd_a
    one_aq = np.polysub(d.q_a, al * np.asarray(d.q_b))  # (1 - aQ) * q_a
    u_ref = scipy.signal.lfilter(np.convolve(one_c, d.q_a), np.convolve(d.pd_a, one_aq), td)
    u_ref -= scipy.signal.lfilter(
        al * np.convolve(np.convolve(one_c, d.qhinv_b), d.q_a),
        np.convolve(np.convolve(d.pd_a, d.qhinv_a), one_aq),
        y,
    )
    u_ref -= scipy.signal.lfilter(d.pd_b, d.pd_a, y)
    np.testing.assert_allclose(u, u_ref, rtol=0, atol=1e-9 * np.abs(u_ref).max())


def test_algebraic_loop_is_solved_exactly(amax30):
    d = _design(amax30)
    ctl = DiscreteController(d)
    rng = np.random.default_rng(3)
    for _ in range(300):
        td, y = rng.normal() * 5, rng.normal() * 5
        ctl.step(td, y)
        if not ctl.saturated:  # tau_r = tau_d - alpha dhat in the SAME sample
            assert ctl.tau_r == pytest.approx(td - d.alpha * ctl.dhat, abs=1e-12)


def test_reset_and_state(amax30):
    ctl = DiscreteController(_design(amax30))
    first = [ctl.step(1.0, 0.5) for _ in range(5)]
    st = ctl.state
    assert set(st) == {
        "qhinv",
        "q",
        "pd",
        "tau_r",
        "dhat",
        "saturated",
        "fault",
        "fault_count",
        "tau_desired_held",
        "tau_measured_held",
    }
    assert any(v != 0 for v in st["qhinv"] + st["q"] + st["pd"])
    st["q"][0] = 1e9  # a copy: the controller is unaffected
    assert ctl.state["q"][0] != 1e9
    ctl.reset()
    assert ctl.state["q"] == [0.0, 0.0] and ctl.dhat == 0.0
    assert [ctl.step(1.0, 0.5) for _ in range(5)] == first


# -- closed loop -------------------------------------------------------------------------


def test_sine_response_matches_unit_circle_transfer(amax30):
    d = _design(amax30)
    n, f = 1500, 30.0
    t = np.arange(n) / d.rate_hz
    ys, _ = simulate_locked(DiscreteController(d).step, ACT, d.rate_hz, np.sin(2 * np.pi * f * t))
    tail = slice(1000, n)  # 500 samples = 15 periods after the transients
    basis = np.column_stack([np.sin(2 * np.pi * f * t[tail]), np.cos(2 * np.pi * f * t[tail])])
    (s_, c_), *_ = np.linalg.lstsq(basis, ys[tail], rcond=None)
    h = closed_loop_response(d, ACT, f)[0]
    # y = |H| sin(wt + phi) = Re H sin + Im H cos
    assert complex(s_, c_) == pytest.approx(h, abs=1e-9)


@pytest.mark.parametrize("rate", [1000.0, 4000.0, 10000.0])
def test_bandwidth_matches_continuous_prediction(rate, pd30, amax30):
    """The discrete loop's -3 dB bandwidth equals that of eq. (6) with the D filter
    and the ZOH's half-sample delay (T_i = T/2) within 0.5 % (measured <= 0.08 %)."""
    d = _design(amax30, rate=rate)
    bw = _bandwidth(lambda f: closed_loop_response(d, ACT, f)[0], 0.45 * rate)
    act_half = Actuator(ACT.jm, ACT.bm, ACT.k, ti=0.5 / rate)
    g = PDGains(d.kp, d.kd, d.d_filter_tau)
    bw_c = _bandwidth(
        lambda f: dob_torque_transfer(act_half, g, 2 * np.pi * f, d.alpha, Q10), 0.45 * rate
    )
    assert bw == pytest.approx(bw_c, rel=0.005)


@pytest.mark.parametrize("rate, tol", [(4000.0, 0.10), (10000.0, 0.05), (1000.0, 0.30)])
def test_bandwidth_reaches_demand(rate, tol, amax30):
    """Demanded 30 Hz (alpha_max): within 10 % at 4 kHz (measured +5.2 %), 5 % at
    10 kHz (+2.0 %). At 1 kHz the ZOH's half-sample delay and the D filter
    (250 Hz) raise it to 37.4 Hz, +24.6 % (see docs/c_export.md; with the D
    filter at 499 Hz it is still +16 %), hence the wide 30 % bound there."""
    d = _design(amax30, rate=rate)
    bw = _bandwidth(lambda f: closed_loop_response(d, ACT, f)[0], 0.45 * rate)
    assert abs(bw / 30.0 - 1.0) <= tol
    assert bw >= 30.0  # the sampled loop is faster, never slower, than the design


@pytest.mark.parametrize("which", ["zero", "alpha_max", "one"])
def test_disturbance_steady_state_error(which, pd30, amax30):
    """Constant motor-side offset d: error (1 - alpha) d/(1 + K_P) at steady state."""
    alpha = {"zero": 0.0, "alpha_max": amax30, "one": 1.0}[which]
    d = _design(alpha)
    dist, td = 4.0, 5.0
    n = 3000
    ys, us = simulate_locked(
        DiscreteController(d).step, ACT, d.rate_hz, np.full(n, td), disturbance=dist
    )
    err = td - ys[-1]
    expected = -(1.0 - alpha) * dist / (1.0 + d.kp)  # y = tau_d + (1 - alpha) d/(1+K_P)
    assert abs(ys[-1] - ys[-200]) < 1e-9  # settled
    assert err == pytest.approx(expected, abs=1e-8)
    assert us[-1] == pytest.approx(ys[-1] - dist, abs=1e-8)  # at rest: u + d = k th


def _saturated_run(d: DiscreteControllerDesign, clip: float | None = None):
    """Demand 300 N m (above the 225 N m limit) for 2 s, then 100 N m.

    ``clip``: clip the command outside the controller (a design without
    limit): the DOB then sees the unsaturated reference, i.e. no anti-windup.
    """
    ctl = DiscreteController(d)
    dh: list[float] = []

    def step(a, b):
        u = ctl.step(a, b)
        dh.append(ctl.dhat)
        return u if clip is None else min(max(u, -clip), clip)

    td = np.concatenate([np.full(2000, 300.0), np.full(300, 100.0)])
    ys, us = simulate_locked(step, ACT, d.rate_hz, td)
    return ys, us, np.array(dh)


def test_anti_windup_keeps_dhat_unwound(amax30):
    """While saturated, the DOB sees the applied reference, so dhat stays near 0
    (there is no disturbance); the same loop with the clip outside the
    controller winds dhat up to about (225 - 300)/(1 - alpha)."""
    d = _design(amax30)
    ys, us, dh = _saturated_run(d)
    assert np.all(np.abs(us) <= ACT.tau_max)
    # open loop at the limit the lightly damped SEA rings around tau_max
    assert np.mean(ys[1000:2000]) == pytest.approx(ACT.tau_max, rel=0.02)
    assert np.max(np.abs(dh[:2000])) < 1.5
    assert np.all(np.abs(ys[2000 + 150 :] - 100.0) < 1.0)  # recovered within 150 ms

    free = discretize(
        Actuator(ACT.jm, ACT.bm, ACT.k),
        tune_pd(ACT, 30.0, 1.0),
        d.alpha,
        Q10,
        d.rate_hz,
        d.d_filter_hz,
    )
    _, us_w, dh_w = _saturated_run(free, clip=ACT.tau_max)
    assert np.all(np.abs(us_w) <= ACT.tau_max)
    # the estimate is corrupted: ~(225 - 300)/(1 - alpha) = -213 N m of phantom disturbance
    assert dh_w[1999] < -0.5 * (300.0 - ACT.tau_max) / (1 - d.alpha)


@pytest.mark.parametrize("layer", [False, True])
@pytest.mark.parametrize("realization", ["direct", "sections"])
def test_design_round_trips_through_design_json(realization, layer):
    """to_dict -> JSON text -> from_dict gives the same design (what identify --controller and
    any reader of design.json rely on); the controllers then step bit for bit alike."""
    import json

    import sea_design as sd
    from sea_design.discrete.design import DiscreteControllerDesign

    act = sd.Actuator.symbitron()
    d = sd.tune_pd(act, 30.0, 1.0)
    w = 2 * np.pi * 10.0  # a DobFilter is realized directly, continuous sections as sections
    q = sd.DobFilter(10.0) if realization == "direct" else [[0, 0, w * w, 1, 1.4 * w, w * w]]
    kw = {"passivity_layer": sd.discrete.PassivityLayer()} if layer else {}
    des = sd.discretize(act, d, 0.6, q, 1000.0, **kw)
    assert des.realization == realization
    back = DiscreteControllerDesign.from_dict(json.loads(json.dumps(des.to_dict())))
    assert back == des
    c1, c2 = sd.DiscreteController(des), sd.DiscreteController(back)
    rng = np.random.default_rng(7)
    for _ in range(200):
        td, tm = rng.normal(0, 20, 2)
        assert c1.step(td, tm) == c2.step(td, tm)
