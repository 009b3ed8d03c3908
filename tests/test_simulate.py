"""Virtual test bench: exact plant, timing of the delays, saturation, and the paper's claims.

Claims checked on the simulation (each can fail):

* Fig. 10: a higher ζ_d gives less overshoot at both bandwidths, and the
  motor saturates during the rise;
* Section II-C: on a delay-free bench the identified bandwidth is the
  demanded one (tolerance 5 %: the controller's D filter, the zero-order
  hold and Tustin add a few percent);
* with the paper's delays the identified bandwidth is the one the
  sampled-data model predicts (3 %), and far above the demand;
* coupled stability agrees with the certified passivity verdict.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
from tolerances import TOL

import sea_design as sd
from sea_design.bench import coupling as sc
from sea_design.bench import simulation as sim
from sea_design.model.gains import DobFilter

TABLE_I = sd.Actuator.symbitron()
FREE = TABLE_I.without_delays()
Q10 = DobFilter(10.0)

# tolerances of bench-level comparisons (relative), with their reasons


class Recorder:
    """A probe controller: fixed command sequence, records what it reads."""

    def __init__(self, commands):
        self.commands = list(commands)

    def reset(self):
        self.n = 0
        self.seen = []

    def step(self, tau_desired, tau_measured):
        self.seen.append(tau_measured)
        u = self.commands[self.n] if self.n < len(self.commands) else 0.0
        self.n += 1
        return u


def test_plant_is_exact_against_the_analytic_step():
    # constant motor torque on the locked plant: the damped oscillator's closed form
    n, tau = 3000, 10.0
    r = sim.simulate(FREE, Recorder([tau] * n), np.zeros(n), 1000.0)
    s = FREE.bm / (2 * FREE.jm)
    wd = math.sqrt(FREE.k / FREE.jm - s * s)
    t = r.t
    exact = tau * (1 - np.exp(-s * t) * (np.cos(wd * t) + s / wd * np.sin(wd * t)))
    assert np.max(np.abs(r.tau_spring - exact)) <= TOL.double_rel * tau


def test_lossless_coupling_conserves_energy():
    act = sd.Actuator(jm=0.9851, bm=0.0, k=1534.0)
    env = sim.Environment(mass=0.3, stiffness=500.0, velocity0=1.0, position0=0.01)
    plant = sim.discretize_plant(act, 1000.0, env)
    x = plant.x0.copy()

    def energy(x):
        phi, wm, th, wl = x
        return 0.5 * (act.jm * wm**2 + act.k * phi**2 + env.mass * wl**2 + env.stiffness * th**2)

    e0 = energy(x)
    for _ in range(5000):
        x = plant.ad @ x
    assert abs(energy(x) - e0) <= TOL.double_rel * 100 * e0  # 5000 steps of rounding


def test_prescribed_motion_is_generated_exactly():
    mot = sim.PrescribedMotion((1.5, 0.4), (2.0, 7.3), (0.3, -1.0))
    r = sim.simulate(FREE, Recorder([]), np.zeros(2000), 1000.0, mot)
    assert np.max(np.abs(r.omega_load - mot.velocity(r.t))) <= TOL.double_rel * 10
    theta = sum(
        a / (2 * math.pi * f) * (math.cos(p) - np.cos(2 * math.pi * f * r.t + p))
        for a, f, p in zip(mot.amplitudes, mot.frequencies_hz, mot.phases)
    )
    assert np.max(np.abs(r.theta_load - theta)) <= TOL.double_rel * 10


def test_delays_round_to_samples():
    assert sim.delay_samples(1e-3, 1000.0) == (1, 0.0)
    assert sim.delay_samples(2e-3, 1000.0) == (2, 0.0)
    n, err = sim.delay_samples(1.4e-3, 1000.0)
    assert n == 1 and err == pytest.approx(-0.4e-3, abs=TOL.double_rel)
    assert sim.delay_samples(1.5e-3, 1000.0)[0] == 2  # halves round up
    assert sim.delay_samples(0.0, 1000.0) == (0, 0.0)


def test_delay_timing_command_and_measurement():
    # a single command pulse at n = 0 acts over [t_Ni, t_Ni+1); the controller
    # sees the spring respond N_o samples after the spring does
    ctl = Recorder([100.0])
    r = sim.simulate(TABLE_I, ctl, np.zeros(12), 1000.0)
    ni, no = r.delay_samples
    assert (ni, no) == (1, 2)
    assert r.tau_motor[ni] == 100.0 and np.count_nonzero(r.tau_motor) == 1
    first = np.flatnonzero(r.tau_spring)[0]
    assert first == ni + 1  # ZOH: the state moves one sample later
    np.testing.assert_array_equal(np.asarray(ctl.seen)[no:], r.tau_spring[:-no])
    r0 = sim.simulate(TABLE_I, Recorder([100.0]), np.zeros(12), 1000.0, delays=False)
    assert r0.delay_samples == (0, 0) and r0.tau_motor[0] == 100.0


def test_motor_torque_is_clipped_at_the_limit():
    r = sim.simulate(TABLE_I, Recorder([1e4, -1e4, 50.0]), np.zeros(5), 1000.0, delays=False)
    assert list(r.tau_motor[:3]) == [225.0, -225.0, 50.0]
    assert list(r.saturated[:3]) == [True, True, False]


def test_divergence_is_detected():
    r = sim.simulate(FREE, Recorder([225.0] * 1000), np.zeros(1000), 1000.0, blowup=20.0)
    assert r.diverged and r.t.size < 1000 and abs(r.tau_spring[-1]) > 20.0


def test_step_metrics_on_a_known_curve():
    t = np.linspace(0, 1, 1001)
    y = 1 - np.exp(-10 * t) * np.cos(30 * t)  # peak above 1, decays
    m = sim.step_metrics(t, y, 1.0, band=0.02)
    assert m.peak == pytest.approx(np.max(y), rel=TOL.double_rel)
    assert m.overshoot_pct == pytest.approx((np.max(y) - 1) * 100, rel=TOL.double_rel)
    late = np.flatnonzero(np.abs(y - 1) > 0.02)[-1]
    assert m.settling_time_s == pytest.approx(t[late + 1], abs=TOL.exact)
    never = sim.step_metrics(t, np.sin(20 * t), 1.0)
    assert math.isnan(never.settling_time_s)


@pytest.fixture(scope="module")
def fig10():
    out = {}
    for wd in (30.0, 40.0):
        for zd in (0.7, 1.1):
            d = sd.tune_pd(FREE, wd, zd)
            out[wd, zd] = sim.step_response(TABLE_I, d, 0.7, Q10)
    return out


def test_fig10_higher_damping_less_overshoot_at_both_bandwidths(fig10):
    for wd in (30.0, 40.0):
        low, high = fig10[wd, 0.7].metrics, fig10[wd, 1.1].metrics
        assert high.overshoot_pct < low.overshoot_pct, wd
        assert high.overshoot_pct > 0.0


def test_fig10_saturates_during_rise_and_settles(fig10):
    for s in fig10.values():
        rise = (s.result.t >= s.t0) & (s.result.t <= s.t0 + 0.05)
        assert np.any(s.result.saturated[rise])
        assert math.isfinite(s.metrics.settling_time_s)
        assert abs(s.metrics.steady_state_error) < 0.01 * s.amplitude


def test_bandwidth_is_the_demanded_one_on_a_delay_free_bench():
    from sea_design.bench.identify import identify_torque_transfer

    for wd, zd in ((30.0, 0.7), (40.0, 1.1)):
        d = sd.tune_pd(FREE, wd, zd)
        fr = identify_torque_transfer(
            FREE,
            d,
            0.5,
            Q10,
            rate_hz=10000.0,
            delays=False,
            frequencies_hz=np.linspace(wd - 8, wd + 8, 9),
            periods=4,
        )
        assert fr.bandwidth_hz == pytest.approx(wd, rel=TOL.bench_bandwidth_demand_rel)


def test_bandwidth_with_delays_follows_the_sampled_model():
    from sea_design.bench.identify import identify_torque_transfer, model_response
    from sea_design.discrete import default_d_filter_hz

    d = sd.tune_pd(FREE, 30.0, 0.7)
    al = min(0.7, sd.alpha_max(FREE, d, 10.0).alpha)
    f = np.linspace(40.0, 60.0, 11)
    fr = identify_torque_transfer(TABLE_I, d, al, Q10, frequencies_hz=f, periods=4)
    m = model_response(
        TABLE_I,
        d,
        al,
        Q10,
        np.linspace(40, 60, 2001),
        sample_rate_hz=1000.0,
        d_filter_hz=default_d_filter_hz(30.0, 1000.0),
    )
    assert fr.bandwidth_hz == pytest.approx(m.bandwidth_hz, rel=TOL.bench_bandwidth_model_rel)
    assert fr.bandwidth_hz > 1.5 * 30.0  # the 3 ms delay raises it (differs from Fig. 9)


@pytest.mark.slow
def test_coupled_stability_agrees_with_the_delay_free_certificate():
    d = sd.tune_pd(FREE, 30.0, 1.0)
    am = sd.alpha_max(FREE, d, 10.0).alpha
    assert am == pytest.approx(0.6485, abs=5e-5)
    fam = [
        e
        for e in sc.environment_family()
        if e.name
        in (
            "spring 30 N*m/rad",
            "spring 100000 N*m/rad",
            "mass 1 kg*m^2",
            "mass-spring 1 kg*m^2, 300 N*m/rad",
        )
    ]
    st = sc.coupling_study(
        FREE, d, [0.6, 0.9], Q10, family=fam, rate_hz=5000.0, duration=3.0, delays=False
    )
    assert st.passive == {0.6: True, 0.9: False}
    assert st.all_stable(0.6) and not st.all_stable(0.9) and st.agrees
    worst = st.worst(0.9)
    assert worst.growth_rate > 1.0
    assert worst.growth_rate == pytest.approx(worst.predicted_rate, rel=TOL.bench_growth_rel)
    for tr in st.for_alpha(0.6):
        assert tr.growth_rate <= sc.GROWTH_TOL and tr.predicted_rate <= 0.0


def test_delayed_bench_is_unstable_with_a_light_contact_even_at_alpha_0():
    d = sd.tune_pd(FREE, 30.0, 1.0)
    tr = sc.coupled_trial(TABLE_I, d, 0.0, Q10, sim.Environment(0.01, velocity0=0.1), duration=2.0)
    assert not tr.stable and tr.growth_rate > 5.0
    assert 40.0 < tr.oscillation_hz < 120.0
    try:
        verdict = sd.check_passivity(TABLE_I, d, 0.0, 10.0, sample_rate_hz=1000.0)
    except ImportError:
        pytest.skip("delayed certificate (sea_design.passivity.delayed) not available")
    assert not verdict.passive


def test_envelope_fit_recovers_a_known_rate():
    t = np.arange(0, 4, 1e-3)
    for rate in (-2.0, 0.0, 1.5):
        fit = sc.envelope_growth_rate(t, np.exp(rate * t) * np.sin(2 * math.pi * 5 * t))
        assert fit.rate == pytest.approx(rate, abs=1e-3)  # peaks sampled at 1 ms
        assert fit.frequency_hz == pytest.approx(5.0, rel=1e-2)


@pytest.mark.parametrize("sigma", [3.0, 15.0, 30.0, -2.0])
def test_envelope_fit_ignores_the_rounding_noise_floor(sigma):
    """A record that decayed into rounding noise is not called growing."""
    from sea_design.bench.coupling import envelope_growth_rate

    t = np.arange(0.0, 4.0, 1e-3)
    noise = 1e-15 * np.random.default_rng(0).standard_normal(t.size)
    y = np.exp(-sigma * t) * np.sin(2 * np.pi * 10 * t) + noise
    fit = envelope_growth_rate(t, y)
    assert fit.rate == pytest.approx(-sigma, rel=1e-6)
