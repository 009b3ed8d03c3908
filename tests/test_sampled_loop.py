"""The implemented loop model (sea_design.model.sampled) against independent references.

* the modified z-transform of the ZOH plant against the sampled continuous
  step response (scipy.signal.step, a different computation of g(t));
* the closed-loop torque transfer against stepped sines on the virtual bench
  (exact ZOH plant by expm, the reference controller in the time domain);
* the spectral radius against the bench's growth or decay;
* the frequency response through the Hessenberg form (many frequencies) against the
  resolvent solved in 40-digit arithmetic (mpmath) and against one LAPACK solve per
  frequency.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from tolerances import TOL

from sea_design import Actuator, DobFilter, tune_pd
from sea_design._units import TWO_PI
from sea_design.bench.identify import sine_phasor
from sea_design.bench.simulation import simulate
from sea_design.discrete import DiscreteController, discretize
from sea_design.model.gains import PDGains
from sea_design.model.hessenberg import MIN_FREQUENCIES, HessenbergForm
from sea_design.model.sampled import sampled_loop, split_delay, zoh_plant

TABLE_I = Actuator.symbitron()
UNLIMITED = Actuator(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, TABLE_I.ti, TABLE_I.to)


def _step_response(t):
    """Closed-form unit step response of eq. (2) (underdamped), 0 for t <= 0."""
    sig = TABLE_I.bm / (2 * TABLE_I.jm)
    wdm = math.sqrt(TABLE_I.k / TABLE_I.jm - sig**2)
    tp = np.clip(t, 0.0, None)
    g = 1.0 - np.exp(-sig * tp) * (np.cos(wdm * tp) + sig / wdm * np.sin(wdm * tp))
    return np.where(t > 0, g, 0.0)


@pytest.mark.parametrize("delay_ms", [0.0, 1.0, 3.0, 2.5, 0.3, 1.75])
@pytest.mark.parametrize("rate", [1000.0, 4000.0])
def test_zoh_plant_is_the_sampled_step_response(delay_ms, rate):
    delay = delay_ms * 1e-3
    p = zoh_plant(TABLE_I, rate, delay)
    n = 60
    t = np.arange(n + 1) / rate - delay
    h_ref = np.diff(np.concatenate([[0.0], _step_response(t)]))[:n]  # hold + delay + plant
    imp = np.zeros(n)
    imp[0] = 1.0
    h = signal.lfilter(p.num, p.den, imp)
    np.testing.assert_allclose(h, h_ref, rtol=0, atol=TOL.zoh_rel * np.max(np.abs(h_ref)))
    assert p.response(0.0, rate)[()] == pytest.approx(1.0, rel=TOL.zoh_rel)  # DC gain of eq. (2)


def test_split_delay():
    assert split_delay(3e-3, 1000.0) == (3, 0.0)
    n, f = split_delay(2.5e-3, 1000.0)
    assert n == 2 and f == pytest.approx(0.5)


def _bench_phasor(design, act, f_hz, n_periods=40):
    rate = design.rate_hz
    n = math.ceil(n_periods * rate / f_hz)
    t = np.arange(n) / rate
    r = simulate(act, DiscreteController(design), 0.5 * np.sin(2 * np.pi * f_hz * t), rate)
    i0 = n // 2
    return sine_phasor(r.tau_spring, rate, f_hz, i0, n) / sine_phasor(
        r.tau_desired, rate, f_hz, i0, n
    )


@pytest.mark.parametrize(
    "wd, zd, alpha, rate",
    [(30.0, 1.0, 0.6485, 1000.0), (20.0, 0.7, 0.0, 1000.0), (50.0, 0.7, 0.39, 2000.0)],
)
def test_torque_response_matches_the_bench(wd, zd, alpha, rate):
    g = tune_pd(TABLE_I, wd, zd)
    design = discretize(UNLIMITED, g, alpha, DobFilter(10.0), rate)
    loop = sampled_loop(design, UNLIMITED)
    assert loop.spectral_radius() < 1.0
    for f in (0.7, 7.0, 25.0, 60.0):
        ref = _bench_phasor(design, UNLIMITED, f)
        got = complex(loop.torque_response(2 * np.pi * f)[0])
        assert abs(got - ref) <= TOL.loop_phasor_rel * abs(ref), f


def test_the_paper_design_reaches_59_hz_with_a_4_db_peak_at_1_khz():
    """The gap this round closes: 30 Hz demanded, ~58.6 Hz and +3.9 dB delivered."""
    g = tune_pd(TABLE_I, 30.0, 1.0)
    loop = sampled_loop(discretize(UNLIMITED, g, 0.6485, DobFilter(10.0), 1000.0), UNLIMITED)
    assert 57.0 < loop.bandwidth_hz() < 60.0
    assert 3.5 < loop.peak_db() < 4.3


def test_spectral_radius_predicts_the_bench():
    """A gain that is stable without delays but unstable with 3 ms: the bench grows."""
    g = PDGains(30.0, 0.2)
    rate = 1000.0
    for act, grows in ((UNLIMITED.without_delays(), False), (UNLIMITED, True)):
        design = discretize(act, g, 0.0, DobFilter(10.0), rate)
        rho = sampled_loop(design, act).spectral_radius()
        r = simulate(act, DiscreteController(design), np.ones(3000), rate)
        tail = np.max(np.abs(r.tau_spring[-500:] - 1.0))
        assert (rho > 1.0) == grows
        assert (tail > 10.0) == grows or r.diverged == grows


def _resolvent_mp(a, b, c, d, z: complex) -> np.ndarray:
    """C (zI − A)⁻¹ B + D in 40-digit arithmetic (mpmath's LU)."""
    import mpmath

    with mpmath.workdps(40):
        n = a.shape[0]
        m = mpmath.matrix([[(z if i == j else 0) - a[i, j] for j in range(n)] for i in range(n)])
        cols = [mpmath.lu_solve(m, mpmath.matrix(b[:, j].tolist())) for j in range(b.shape[1])]
        cm = mpmath.matrix(c.tolist())
        out = [
            [complex((cm * x)[i] + d[i, j]) for j, x in enumerate(cols)] for i in range(c.shape[0])
        ]
        return np.array(out)


@pytest.mark.parametrize("structure", ["full", "hessenberg", "transposed"])
@pytest.mark.parametrize("n", [1, 2, 3, 6, 9])
def test_the_hessenberg_response_is_the_resolvent(n, structure):
    """Random systems (seeded; eigenvalues spread over the unit disc and just outside it,
    a large subdiagonal so that the pivoting swaps rows; A full, upper Hessenberg or its
    transpose: the three ways to the form): the Hessenberg path against the resolvent in
    40 digits at frequencies on the unit circle and close to eigenvalues."""
    rng = np.random.default_rng(20261224 + n)
    a = rng.normal(size=(n, n)) * (1.1 / math.sqrt(n))
    a[np.arange(1, n), np.arange(n - 1)] *= 30.0  # subdiagonal: pivots swap
    if structure != "full":
        a = np.triu(a, -1)
    if structure == "transposed":
        a = a.T.copy()
    b, c, d = rng.normal(size=(n, 2)), rng.normal(size=(1, n)), rng.normal(size=(1, 2))
    form = HessenbergForm.of(a, b, c, d)
    z = np.exp(1j * np.linspace(0.0, math.pi, 401))
    lam = np.linalg.eigvals(a)
    # z = H[0, 0]: the first diagonal pivot is 0 (exactly, then nearly): only a row swap
    # solves there
    h00 = form.h[0, 0] if n > 1 else 0.5
    z = np.concatenate([z, lam * (1.0 + 1e-6), lam + 1e-9j, [h00, h00 * (1 + 1e-12)]])
    got = form.response(z)
    worst = 0.0
    for i in [*range(0, z.size, 7), z.size - 2, z.size - 1]:
        ref = _resolvent_mp(a, b, c, d, complex(z[i]))
        # backward stable: the error scales with the condition of zI - A
        kappa = np.linalg.cond(z[i] * np.eye(n) - a)
        worst = max(worst, np.max(np.abs(got[i] - ref)) / (np.max(np.abs(ref)) * kappa))
    assert worst <= TOL.double_rel
    assert got.shape == (z.size, 1, 2)
    assert form.transposed == (structure == "transposed" and n > 2)


@pytest.mark.parametrize(
    ("gains", "alpha", "rate", "q"),
    [
        (PDGains(0.3575568, 0.0563378), 0.7649426, 1000.0, DobFilter(10.0)),  # the default
        (PDGains(2.82718, 0.0978665, 0.002), 0.0, 500.0, DobFilter(10.0)),  # no DOB, D filter
        (PDGains(1.2, 0.05), 0.95, 4000.0, DobFilter(3.0, 0.3)),  # DOB poles near z = 1
    ],
)
def test_the_controller_response_is_the_same_either_way(gains, alpha, rate, q):
    """The exported controller's realization (the DOB loop near z = 1): the Hessenberg path
    (at MIN_FREQUENCIES frequencies or more) against one LAPACK solve per frequency."""
    act = Actuator.symbitron()
    design = discretize(act, gains, alpha, q, rate)
    ss = sampled_loop(design, act).controller
    w = TWO_PI * np.geomspace(1e-3, 0.5 * rate * (1 - 1e-9), max(MIN_FREQUENCIES, 1501))
    fast = ss.response(w, rate)
    z = np.exp(1j * w / rate)
    eye = np.eye(ss.a.shape[0])
    slow = np.array([ss.c @ np.linalg.solve(zi * eye - ss.a, ss.b) + ss.d for zi in z])
    assert np.max(np.abs(fast - slow) / np.abs(slow)) <= TOL.double_rel
    # below the threshold the per-frequency solve itself
    few = ss.response(w[:3], rate)
    np.testing.assert_array_equal(few, slow[:3])


def test_a_non_finite_realization_gives_nan_as_the_solve_does():
    """A NaN in A (wherever it sits) reaches the response as NaN on either path, with no
    exception: what the per-frequency solve always gave."""
    from sea_design.model.sampled import StateSpace

    w = np.linspace(0.1, 3.0, MIN_FREQUENCIES)
    for row, col in ((0, 1), (2, 0)):  # Hessenberg's own entry; below its subdiagonal
        a = np.array([[0.5, 0.3, 0.1], [0.1, 0.2, 0.0], [0.0, 0.1, 0.3]])
        a[row, col] = np.nan
        ss = StateSpace(a, np.ones((3, 1)), np.ones((1, 3)), np.zeros((1, 1)))
        many, few = ss.response(w, 1.0), ss.response(w[:3], 1.0)
        assert np.all(np.isnan(many)) and np.all(np.isnan(few))
