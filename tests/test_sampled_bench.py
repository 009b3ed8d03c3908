"""The implemented-loop certificate against physics: energy and coupled stability in time.

Independent references (no frequency-domain model of the certificate is used):

* an exact sub-sample simulation written here (the plant, the prescribed
  load motion as an exosystem and ∫ τ_k (−ω_l) dt integrated by Simpson on
  200 sub-steps per sample; the controller is the C's reference step): the
  mean power a load motion delivers to the actuator;
* the virtual bench (:mod:`sea_design.bench.simulation`) coupled to
  mass–spring–damper environments, with the envelope growth-rate fit of
  :mod:`sea_design.bench.coupling`.

Claims checked (issue 13):

* a sinusoidal load motion at ``omega_worst`` extracts energy (Butterworth DOB
  at α_max, 1 kHz, delay-free plant: the first-harmonic witness);
* with b = 0.95 b* a motion with components at θ* and its aliases extracts
  energy even with the damper (the full operator's witness, truncated to 10
  aliases), with b = 1.05 b* it does not;
* Table I with its delays (the deployed loop): for b = 1.05 b* 20 coupled
  environments (light masses, stiff springs) decay, and at b = 0.95 b* the
  member tuned to the witness frequency oscillates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from test_sampled_passivity import DES, FREE, TABLE_I, _design, _hold, _kappa_ref, _plant

from sea_design.bench.coupling import envelope_growth_rate
from sea_design.bench.simulation import Environment, simulate
from sea_design.discrete import DiscreteController
from sea_design.passivity.sampled import check_sampled, env_damping_bracket
from sea_design.passivity.sampled_port import actuator_port

RATE = 1000.0
T = 1.0 / RATE
WS = 2 * math.pi * RATE


def _port_power(design, act, tones, n_transient, n_avg, sub=200):
    """Mean of τ_k (−ω_l) and of ω_l² over ``n_avg`` samples after ``n_transient``.

    ``tones``: (amplitude rad/s, angular frequency rad/s, phase) of ω_l(t) =
    Σ A sin(Ω t + p). Exact sub-steps of the plant + exosystem (expm), the
    controller stepped once per sample on τ_k(t_n); delay-free actuator.
    """
    jm, bm, k = act.jm, act.bm, act.k
    nt = len(tones)
    n = 2 + 2 * nt  # φ (deflection), ω_m, then (cos, sin) per tone
    a = np.zeros((n, n))
    a[0, 1] = 1.0
    a[1, 0], a[1, 1] = -k / jm, -bm / jm
    c_w = np.zeros(n)  # ω_l = c_w · x
    x0 = np.zeros(n)
    for i, (amp, om, ph) in enumerate(tones):
        ic, js = 2 + 2 * i, 3 + 2 * i
        a[ic, js], a[js, ic] = -om, om
        a[0, js] = -amp
        c_w[js] = amp
        x0[ic], x0[js] = math.cos(ph), math.sin(ph)
    bu = np.zeros(n)
    bu[1] = 1.0 / jm
    h = T / sub
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = a * h
    m[:n, n] = bu * h
    e = expm(m)
    ad, bd = e[:n, :n], e[:n, n]
    ctl = DiscreteController(design)
    ctl.reset()
    x = x0.copy()
    e_port = e_damp = 0.0
    w = np.ones(sub + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0  # Simpson weights
    for step in range(n_transient + n_avg):
        u = ctl.step(0.0, k * x[0])
        xs = np.empty((sub + 1, n))
        xs[0] = x
        for j in range(sub):
            x = ad @ x + bd * u
            xs[j + 1] = x
        if step >= n_transient:
            tau = k * xs[:, 0]
            wl = xs @ c_w
            e_port += h / 3 * np.dot(w, tau * (-wl))
            e_damp += h / 3 * np.dot(w, wl * wl)
    dur = n_avg * T
    return e_port / dur, e_damp / dur


def test_a_sine_at_omega_worst_extracts_energy():
    c = check_sampled(actuator_port(DES, FREE))
    assert not c.passive and c.witness.kind == "sinusoid"
    # an integer number of samples per period: ω = ω_s/M (within 0.1 % of omega_worst)
    m = round(WS / c.omega_worst)
    om = WS / m
    p_port, p_v2 = _port_power(DES, FREE, [(1.0, om, 0.0)], 3 * m, m, sub=20)
    assert p_port < 0  # energy flows out of the actuator
    # and it is the first-harmonic Re G00 (mean power Re Z |V|^2/2, mean v^2 = |V|^2/2)
    zp, p = _plant(FREE, np.array([om]))
    kap = _kappa_ref(DES, FREE, np.array([om]))[0]
    g00 = zp[0] - kap * p[0] * _hold(np.array([om]), T)[0] * zp[0] / T
    assert p_port / p_v2 == pytest.approx(g00.real, rel=2e-2)


def _witness_tones(design, act, theta, b, k_max):
    """The most negative direction of M_K(θ) + 2B (|k| ≤ k_max) as load-motion tones."""
    k = np.arange(-k_max, k_max + 1)
    w = theta + k * WS
    zp, p = _plant(act, w)
    a = p * _hold(w, T)
    bb = zp / T
    kap = _kappa_ref(design, act, np.array([theta]))[0]
    g = np.diag(zp) - kap * np.outer(a, bb)
    mm = g + g.conj().T + 2 * b * np.eye(k.size)
    lam, vec = np.linalg.eigh(mm)
    v = vec[:, 0]  # input phasors of −ω_l at the harmonics ω_k
    tones = []
    for vk, wk in zip(v, w):
        # −ω_l = Re(v e^{jωt}) = |v| sin(|ω| t + φ), φ = ±arg v + π/2
        ph = (np.angle(vk) if wk > 0 else -np.angle(vk)) + math.pi / 2
        tones.append((-abs(vk), abs(wk), ph))  # ω_l = −(−ω_l)
    return lam[0], tones


def test_b_star_is_tight_in_time():
    """At 0.95 b* an aliased multi-tone motion extracts energy through the damper too."""
    br = env_damping_bracket(actuator_port(DES, FREE))
    assert br.certified and br.tight
    m = round(WS / br.omega)  # θ = ω_s/M: every tone is a harmonic of θ, cross terms average out
    theta = WS / m
    lo = 0.95 * br.lower
    lam, tones = _witness_tones(DES, FREE, theta, lo, 10)
    assert lam < 0
    p_port, p_v2 = _port_power(DES, FREE, tones, 3 * m, m)
    assert p_port + lo * p_v2 < 0  # the actuator with a damper b = 0.95 b* is not passive
    assert p_port + 1.05 * br.upper * p_v2 > 0  # with 1.05 b* this motion gives energy in


@pytest.fixture(scope="module")
def deployed():
    """Table I with its delays, the controller deployed by ``sea-design design`` at 1 kHz."""
    design = _design(act=TABLE_I)
    br = env_damping_bracket(actuator_port(design, TABLE_I))
    chk = check_sampled(actuator_port(design, TABLE_I))
    return design, br, chk


def _growth(design, env, seconds):
    n = int(seconds * RATE)
    res = simulate(TABLE_I, DiscreteController(design), np.zeros(n), RATE, env)
    return envelope_growth_rate(res.t, res.tau_spring, 0.2, None).rate, res


def test_twenty_environments_decay_above_b_star(deployed):
    design, br, _ = deployed
    b = 1.05 * br.upper
    rates = []
    for m in (0.002, 0.005, 0.01, 0.02, 0.05):
        for k in (0.0, 1e3, 1e4, 1e5):
            env = Environment(m, b, k, velocity0=0.05)
            sigma, res = _growth(design, env, 2.0)
            assert not res.diverged
            rates.append(sigma)
    assert len(rates) == 20
    assert max(rates) < 0, rates


def test_the_tuned_member_oscillates_below_b_star(deployed):
    design, br, chk = deployed
    assert chk.witness.kind == "sinusoid"
    theta = chk.omega_worst
    # Z_e(jθ) = b + j(m θ − k/θ) against −G00(θ) (independent G00: the state-space model)
    zp, p = _plant(TABLE_I, np.array([theta]))
    kap = _kappa_ref(design, TABLE_I, np.array([theta]))[0]
    ab = (
        p[0]
        * _hold(np.array([theta]), T)[0]
        * zp[0]
        * np.exp(-1j * theta * TABLE_I.total_delay)
        / T
    )
    g00 = zp[0] - kap * ab
    mass = 0.02
    stiff = (mass * theta + g00.imag) * theta
    assert stiff > 0
    grow, _ = _growth(design, Environment(mass, 0.95 * br.lower, stiff, velocity0=0.01), 4.0)
    keep, _ = _growth(design, Environment(mass, 1.05 * br.upper, stiff, velocity0=0.01), 4.0)
    assert grow > 0.05  # oscillates (the bench's instability threshold, 1/s)
    assert keep < 0
