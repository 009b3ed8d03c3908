"""Hand-offs to python-control (issue 21), each checked against a different computation.

* ``DiscreteControllerDesign.to_control``: the transfer functions, simulated by
  ``control.forced_response``, against the runtime step (increment form) and,
  block by block, against the continuous blocks through the Tustin map;
* ``sampled_loop_control``: its frequency response against the pointwise
  ``SampledLoop.torque_response`` (ZTransfer evaluation, stepped controller);
* ``as_control(..., pade_order=n)``: against the exact delayed frequency responses;
* the bandwidth numbers of docs/python_control.md, recomputed.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from pathlib import Path

import control
import numpy as np
import pytest

import sea_design as sd
from sea_design.errors import InvalidParameter
from sea_design.model.control_interop import sampled_loop_control
from sea_design.model.sampled import sampled_loop
from sea_design.model.transfer import dob_filter_response, pd_response

ACT = sd.Actuator.symbitron()
DOCS = Path(__file__).resolve().parents[1] / "docs" / "python_control.md"


@pytest.fixture(scope="module")
def gains():
    return sd.tune_pd(ACT, 30.0, 1.0)


def _butterworth4(fc_hz: float) -> np.ndarray:
    w = 2 * math.pi * fc_hz
    return np.array(
        [
            [0.0, 0.0, w * w, 1.0, 2 * z * w, w * w]
            for z in (math.cos(math.pi / 8), math.sin(math.pi / 8))
        ]
    )


def _designs(gains):
    """(design, tolerance of its expanded transfer functions against the step)."""
    yield sd.discretize(ACT, gains, 0.6, sd.DobFilter(10.0), 1000.0), 1e-9
    yield sd.discretize(ACT, gains, 0.3, sd.DobFilter(8.0, 0.5), 2000.0, d_filter_hz=150.0), 1e-9
    # two sections: degree-6 polynomials with roots clustered near z = 1 (documented)
    yield sd.discretize(ACT, gains, 0.5, _butterworth4(12.0), 1000.0), 1e-7


def _stepped(des, td, y):
    """The runtime controller (no torque limit: the transfer functions are the linear part)."""
    ctl = sd.DiscreteController(dataclasses.replace(des, tau_max=None))
    u, dhat = [], []
    for a, b in zip(td, y, strict=True):
        u.append(ctl.step(a, b))
        dhat.append(ctl.dhat)
    return np.array(u), np.array(dhat)


def _simulated(sys_d, sys_y, td, y):
    return (
        control.forced_response(sys_d, U=td).outputs + control.forced_response(sys_y, U=y).outputs
    )


def test_to_control_matches_the_runtime_step(gains):
    rng = np.random.default_rng(21)
    n = 1500
    impulse = np.zeros(n)
    impulse[0] = 1.0
    for des, tol in _designs(gains):
        tf = des.to_control()
        assert tf.dt == des.period_s == tf.controller.dt
        assert (tf.controller.ninputs, tf.controller.noutputs) == (2, 1)
        assert tf.controller.input_labels == ["tau_d", "tau_meas"]
        for td, y in [
            (impulse, np.zeros(n)),
            (np.zeros(n), impulse),
            (np.ones(n), np.zeros(n)),
            (np.zeros(n), np.ones(n)),  # the slow DOB path: where expanded polynomials lose most
            (rng.normal(size=n), rng.normal(size=n)),
        ]:
            u_ref, dhat_ref = _stepped(des, td, y)
            u = _simulated(tf.reference, tf.measured, td, y)
            assert np.max(np.abs(u - u_ref)) <= tol * np.max(np.abs(u_ref))
            dh = _simulated(tf.dhat[0, 0], tf.dhat[0, 1], td, y)
            assert np.max(np.abs(dh - dhat_ref)) <= tol * max(np.max(np.abs(dhat_ref)), 1e-300)
        # the MIMO entries are the SISO ones
        w = np.geomspace(0.5, 0.49 * des.rate_hz, 7) * 2 * math.pi
        for j, part in enumerate((tf.reference, tf.measured)):
            np.testing.assert_allclose(
                tf.controller[0, j].frequency_response(w).complex,
                part.frequency_response(w).complex,
                rtol=1e-12,
            )


def test_to_control_blocks_are_the_tustin_images(gains):
    """C(e^{jωT}) = C(s) at s = j c tan(ωT/2), the same for Q: the continuous blocks."""
    des = next(_designs(gains))[0]
    tf = des.to_control()
    w = 2 * math.pi * np.array([0.3, 3.0, 30.0, 200.0, 450.0])
    w_s = des.tustin_c * np.tan(w * des.period_s / 2)  # the s-plane frequency Tustin maps to
    g = sd.PDGains(des.kp, des.kd, d_filter_tau=des.d_filter_tau)
    np.testing.assert_allclose(tf.pd.frequency_response(w).complex, pd_response(g, w_s), rtol=1e-11)
    q = sd.DobFilter(des.q_cutoff_hz, des.q_damping)
    q_s = dob_filter_response(q, w_s)
    np.testing.assert_allclose(tf.q.frequency_response(w).complex, q_s, rtol=1e-10)
    # u/τ_d = (1 + C)/(1 − αQ), from the continuous blocks at the mapped frequency
    kr = (1 + pd_response(g, w_s)) / (1 - des.alpha * q_s)
    np.testing.assert_allclose(tf.reference.frequency_response(w).complex, kr, rtol=1e-10)
    # no steady-state error: K_r(1) + K_m(1) = 1 (u = τ at DC)
    assert tf.reference.dcgain() + tf.measured.dcgain() == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize(
    "actuator",
    [
        ACT,  # T_i = 1 ms, T_o = 2 ms: whole samples at 1 kHz
        ACT.without_delays(),
        dataclasses.replace(ACT, ti=0.0013, to=0.00045),  # fractional: modified z-transform
    ],
    ids=["table-i", "no-delays", "fractional"],
)
def test_sampled_loop_control_matches_the_sampled_model(gains, actuator):
    des = sd.discretize(ACT, gains, 0.6, sd.DobFilter(10.0), 1000.0)
    loop = sampled_loop_control(des, actuator)
    ref = sampled_loop(des, actuator)
    assert loop.dt == 1e-3 and loop.closed_loop.dt == 1e-3
    w = 2 * math.pi * np.array([0.2, 2.0, 10.0, 30.0, 58.0, 120.0, 333.0, 490.0])
    t_ref = ref.torque_response(w)
    np.testing.assert_allclose(loop.torque.frequency_response(w).complex, t_ref, rtol=1e-9)
    # y/τ_d and u/τ_d, from the pieces of the reference
    kr, ky = ref.controller_response(w)
    p_i = ref.plant_input.response(w, ref.rate_hz)
    p_y = ref.plant_measured.response(w, ref.rate_hz)
    u_ref = kr / (1 + p_y * ky)
    np.testing.assert_allclose(loop.command.frequency_response(w).complex, u_ref, rtol=1e-9)
    np.testing.assert_allclose(loop.measured.frequency_response(w).complex, p_y * u_ref, rtol=1e-9)
    np.testing.assert_allclose(loop.plant_input.frequency_response(w).complex, p_i, rtol=1e-12)
    # and through to_control's transfer functions (a third computation of the controller)
    tf = des.to_control()
    k_r = tf.reference.frequency_response(w).complex
    k_m = tf.measured.frequency_response(w).complex
    np.testing.assert_allclose(p_i * k_r / (1 - p_y * k_m), t_ref, rtol=1e-9)
    # stability agrees with the existing closed-loop matrix (ours adds the plant's
    # uncontrollable modes, inside the unit circle)
    assert ref.spectral_radius() < 1.0
    assert np.max(np.abs(loop.closed_loop.poles())) < 1.0
    assert loop.torque.dcgain() == pytest.approx(1.0, abs=1e-9)


def test_sampled_loop_control_time_domain_matches_the_step(gains):
    """The closed loop against an independent loop: stepping the controller on the ZOH plant."""
    des = sd.discretize(ACT, gains, 0.6, sd.DobFilter(10.0), 1000.0)
    loop = sampled_loop_control(des, ACT)
    ref = sampled_loop(des, ACT)
    n = 600
    td = np.sin(2 * math.pi * 7.0 * np.arange(n) / 1000.0)
    ctl = sd.DiscreteController(dataclasses.replace(des, tau_max=None))
    # the plant difference equations of the two ZTransfers (powers of z^-1)
    pi_n, pi_d = np.array(ref.plant_input.num), np.array(ref.plant_input.den)
    py_n, py_d = np.array(ref.plant_measured.num), np.array(ref.plant_measured.den)
    u, tk, y = np.zeros(n), np.zeros(n), np.zeros(n)

    def filt(num, den, x, out, k):
        acc = sum(num[i] * x[k - i] for i in range(len(num)) if k - i >= 0)
        acc -= sum(den[i] * out[k - i] for i in range(1, len(den)) if k - i >= 0)
        return acc / den[0]

    for k in range(n):
        y[k] = filt(py_n, py_d, u, y, k)  # strictly proper: needs u up to k - 1
        tk[k] = filt(pi_n, pi_d, u, tk, k)
        u[k] = ctl.step(td[k], y[k])
    out = control.forced_response(loop.closed_loop, U=td).outputs
    for row, ref_row in zip(out, (tk, y, u)):
        assert np.max(np.abs(row - ref_row)) <= 1e-9 * np.max(np.abs(ref_row))


# -- as_control with delays -------------------------------------------------------------
def test_as_control_with_delays_needs_a_pade_order(gains):
    with pytest.raises(InvalidParameter, match="delays") as e:
        sd.as_control(ACT, gains, "H_c")
    assert e.value.field == "pade_order"
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InvalidParameter) as e:
            sd.as_control(ACT, gains, "H_c", pade_order=bad)
        assert e.value.field == "pade_order"
    # without delays the order changes nothing; H and Z have no delay
    a0 = ACT.without_delays()
    w = np.geomspace(1.0, 3000.0, 9)
    for which in ("H_c", "Z_c", "Z_dob"):
        a = sd.as_control(a0, gains, which, alpha=0.6, q=sd.DobFilter(10.0))
        b = sd.as_control(a0, gains, which, alpha=0.6, q=sd.DobFilter(10.0), pade_order=4)
        np.testing.assert_allclose(a(1j * w), b(1j * w), rtol=1e-14)
    np.testing.assert_allclose(sd.as_control(ACT, None, "H", pade_order=2)(1j * w), ACT.H(w))


@pytest.mark.parametrize("which", ["H_c", "Z_c", "Z_dob"])
def test_pade_error_against_the_exact_delayed_response(gains, which):
    q, alpha = sd.DobFilter(10.0), 0.6
    exact = {
        "H_c": lambda w: sd.controlled_plant(ACT, gains, w),
        "Z_c": lambda w: sd.controlled_impedance(ACT, gains, w),
        "Z_dob": lambda w: sd.dob_impedance(ACT, gains, w, alpha, q),
    }[which]
    w = 2 * math.pi * np.array([1.0, 3.0, 10.0, 30.0])
    errs = []
    for n in (1, 2, 3):
        sys = sd.as_control(ACT, gains, which, alpha=alpha, q=q, pade_order=n)
        err = np.abs(sys(1j * w) / exact(w) - 1)
        errs.append(err)
        assert np.all(np.diff(err) > 0)  # grows with frequency
        # at low frequency the delay error (ωT)^(2n+1) dominates: the slope of an [n/n] Padé
        slope = math.log(err[1] / err[0]) / math.log(3.0)
        if err[0] > 1e-13:
            assert slope == pytest.approx(2 * n + 1, abs=0.3)
    errs_a = np.array(errs)
    assert np.all(np.diff(errs_a, axis=0) < 0)  # falls with the order at every frequency
    assert errs_a[0, 0] < 1e-6 and errs_a[2, 2] < 1e-6  # small where ω T_total << 2n
    # the approximation is a stable rational model (poles of the Padé denominators)
    sys = sd.as_control(ACT, gains, which, alpha=alpha, q=q, pade_order=3)
    assert np.all(sys.poles().real < 0)


# -- the numbers of docs/python_control.md ----------------------------------------------
def bandwidth_numbers() -> dict[str, str]:
    """The comparison table of docs/python_control.md, recomputed (strings as printed there)."""
    a0 = ACT.without_delays()
    d = sd.tune_pd(ACT, 30.0, 1.0)
    h = sd.as_control(a0, d, "H_c")
    ours = sd.measured_bandwidth(ACT, d.kp, d.kd) / (2 * math.pi)
    ctl_3 = control.bandwidth(h) / (2 * math.pi)
    ctl_half = control.bandwidth(h, dbdrop=-10 * math.log10(2.0)) / (2 * math.pi)
    r = sd.alpha_max(a0, d, q_cutoff_hz=10.0)
    des = sd.discretize(ACT, d, r.alpha, sd.DobFilter(10.0), 1000.0)
    loop = sampled_loop_control(des, ACT)
    impl = sampled_loop(des, ACT).bandwidth_hz()
    # the −3 dB crossing of the discrete system from its own frequency response
    from scipy.optimize import brentq

    level = abs(loop.torque.dcgain()) * 10 ** (-3 / 20)

    def mag(f: float) -> float:
        h = np.atleast_1d(loop.torque.frequency_response([2 * math.pi * f]).complex)
        return float(np.abs(h[0])) - level

    f = np.geomspace(0.01, 499.0, 2000)
    m = np.abs(loop.torque.frequency_response(2 * math.pi * f).complex) - level
    i = int(np.flatnonzero(m < 0)[0])
    impl_3 = brentq(mag, f[i - 1], f[i], xtol=1e-12)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "evaluation above Nyquist frequency"
            control.bandwidth(loop.torque)
        ctl_impl = "returned"
    except ValueError:
        ctl_impl = "ValueError"
    return {
        "ours": f"{ours:.6f}",
        "ctl_3": f"{ctl_3:.6f}",
        "ctl_half": f"{ctl_half:.6f}",
        "alpha": f"{r.alpha:.4f}",
        "impl": f"{impl:.4f}",
        "impl_3": f"{impl_3:.4f}",
        "ctl_impl": ctl_impl,
    }


def test_docs_bandwidth_numbers_are_computed():
    text = DOCS.read_text()
    nums = bandwidth_numbers()
    for key, value in nums.items():
        assert re.search(rf"\b{re.escape(value)}\b", text), (key, value)
