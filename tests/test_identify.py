"""Stepped-sine identification: exact on known LTI systems, and Fig. 8's claim."""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest
from scipy import signal

sys.path.insert(0, os.path.dirname(__file__))
from tolerances import TOL

import sea_design as sd
from sea_design.bench import identify as idf
from sea_design.discrete import default_d_filter_hz
from sea_design.model.gains import DobFilter
from sea_design.model.transfer import dob_impedance

RATE = 1000.0
TABLE_I = sd.Actuator.symbitron()
FREE = TABLE_I.without_delays()
Q10 = DobFilter(10.0)
# identified (sim, 1 kHz) vs the sampled-data model (+T/2, D filter): magnitude and phase


def _sine(f, a, n):
    return a * np.sin(2 * math.pi * f * np.arange(n) / RATE)


def test_phasor_fit_is_exact_at_a_non_integer_period():
    n = np.arange(137)
    f = 13.37  # 74.79... samples per period
    x = 2.5 * np.cos(2 * math.pi * f * n / RATE + 0.7) + 3.0
    assert abs(idf.sine_phasor(x, RATE, f) - 2.5 * np.exp(0.7j)) <= TOL.double_rel * 2.5


def test_periods_kept_after_the_drops():
    f, periods = 5.0, 10.0
    x = _sine(f, 1.0, int(periods * RATE / f))
    ph = idf.period_phasors(x, RATE, f, periods)  # drop 1 + 0.25 -> 8 whole periods
    assert ph.size == 8
    np.testing.assert_allclose(ph, -1j, atol=TOL.double_rel)  # sin = Re(-j e^{jwt})
    with pytest.raises(ValueError):
        idf.period_phasors(x, RATE, f, 1.2)


def test_pipeline_recovers_a_fir_exactly():
    h = np.array([0.5, 0.3, -0.2, 0.1, 0.05])
    f = np.array([0.7, 3.3, 17.1, 60.0, 123.4])

    def run(fi, a, n):
        u = _sine(fi, a, n)
        return u, np.convolve(u, h)[:n]

    fr = idf.sine_sweep(run, f, 2.0, RATE)
    _, want = signal.freqz(h, 1, worN=2 * math.pi * f / RATE)
    np.testing.assert_allclose(fr.response, want, rtol=TOL.double_rel)
    assert np.all(fr.spread <= TOL.double_rel)


def test_pipeline_recovers_an_iir_started_in_steady_state():
    b, a = signal.butter(3, 0.08)
    f = np.array([1.0, 9.5, 31.0, 47.7])

    def run(fi, amp, n):
        # start the filter from the sinusoidal steady state: no transient at all
        m = np.arange(-4000, n)
        u = amp * np.sin(2 * math.pi * fi * m / RATE)
        return u[4000:], signal.lfilter(b, a, u)[4000:]

    fr = idf.sine_sweep(run, f, 1.0, RATE, periods=4)
    _, want = signal.freqz(b, a, worN=2 * math.pi * f / RATE)
    np.testing.assert_allclose(fr.response, want, rtol=TOL.double_rel * 100)


def test_bandwidth_interpolation_is_exact_when_linear_in_db():
    f = np.linspace(0.0, 100.0, 11)
    mag_db = -0.1 * f  # crosses -3.0103 dB at 30.103 Hz
    h = 10 ** (mag_db / 20)
    want = 20 * math.log10(math.sqrt(2.0)) / 0.1
    assert idf.response_bandwidth_hz(f, h, 1.0) == pytest.approx(want, rel=TOL.double_rel)
    assert math.isnan(idf.response_bandwidth_hz(f[:3], h[:3], 1.0))


def test_paper_excitation_schedule():
    f = idf.paper_torque_frequencies()
    assert f.size == 31 and f[0] == 0.1 and f[-1] == 60.0
    np.testing.assert_allclose(np.diff(f), 59.9 / 30, rtol=TOL.double_rel)
    amps = idf.paper_torque_amplitudes(np.array([0.1, 10.0, 10.1, 15.0, 15.1, 20.0, 20.1, 60]))
    np.testing.assert_array_equal(amps, [10, 10, 7.5, 7.5, 5, 5, 2, 2])
    za = idf.impedance_amplitudes(np.array([0.1, 5.05, 10.0]))
    np.testing.assert_allclose(za, [0.5, 1.5, 2.0], rtol=TOL.double_rel)


def test_model_impedance_phase_crosses_90_for_alpha_09_not_for_alpha_0():
    d = sd.tune_pd(FREE, 30.0, 0.7)
    w = 2 * math.pi * np.geomspace(0.05, 100.0, 4000)
    for delays in (False, True):
        ph0 = np.degrees(np.angle(dob_impedance(TABLE_I, d, w, 0.0, Q10, delays=delays)))
        ph9 = np.degrees(np.angle(dob_impedance(TABLE_I, d, w, 0.9, Q10, delays=delays)))
        assert ph0.max() < 90.0 < ph9.max()


@pytest.fixture(scope="module")
def fig8():
    d = sd.tune_pd(FREE, 30.0, 0.7)
    f = idf.impedance_frequencies(6)
    out = {}
    for al in (0.0, 0.7, 0.9):
        out[al] = (
            idf.identify_impedance(TABLE_I, d, al, Q10, frequencies_hz=f, periods=4),
            idf.model_response(
                TABLE_I,
                d,
                al,
                Q10,
                f,
                "impedance",
                sample_rate_hz=RATE,
                d_filter_hz=default_d_filter_hz(30.0, RATE),
            ),
        )
    return out


@pytest.mark.slow
def test_identified_impedance_matches_the_model(fig8):
    for al, (sim_r, model) in fig8.items():
        assert sim_r.meta["max_saturation_fraction"] == 0.0
        np.testing.assert_allclose(
            sim_r.magnitude_db, model.magnitude_db, atol=TOL.impedance_db_abs, err_msg=f"alpha={al}"
        )
        np.testing.assert_allclose(
            sim_r.phase_deg, model.phase_deg, atol=TOL.impedance_deg_abs, err_msg=f"alpha={al}"
        )


@pytest.mark.slow
def test_identified_impedance_phase_and_level_follow_alpha(fig8):
    # Fig. 8: alpha = 0.9 crosses +90 deg, alpha = 0 does not; a larger alpha lowers |Z| at 0.1 Hz
    assert fig8[0.0][0].max_phase_deg < 90.0 < fig8[0.9][0].max_phase_deg
    assert fig8[0.7][0].max_phase_deg > 90.0  # certified alpha_max(30, 0.7) = 0.516 < 0.7
    low = [fig8[a][0].magnitude_db[0] for a in (0.0, 0.7, 0.9)]
    assert low[0] > low[1] > low[2]


def test_torque_identification_matches_the_sampled_model():
    d = sd.tune_pd(FREE, 20.0, 0.9)
    al = min(0.7, sd.alpha_max(FREE, d, 10.0).alpha)
    f = idf.paper_torque_frequencies(11)
    f = f[f <= 40.0]  # up to 2 x the bandwidth: the T/2 model of the ZOH degrades above
    fr = idf.identify_torque_transfer(TABLE_I, d, al, Q10, frequencies_hz=f, periods=3)
    m = idf.model_response(
        TABLE_I, d, al, Q10, f, sample_rate_hz=RATE, d_filter_hz=default_d_filter_hz(20.0, RATE)
    )
    assert fr.meta["max_saturation_fraction"] == 0.0
    np.testing.assert_allclose(np.abs(fr.response / m.response - 1), 0.0, atol=0.05)
