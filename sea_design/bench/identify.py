"""Stepped-sine identification on the virtual bench (Figs. 8 and 9 of the paper).

Each frequency is presented separately for a whole number of periods (paper:
ten), starting from rest. The first period is dropped (transients) and so is
the last quarter period (stopping the profile); of what remains, every *whole*
period is fitted by linear least squares with ``Re(X e^{jΩt}) + c``, and the
complex amplitudes X of input and output are averaged over the periods
(frequency-domain averaging) before their ratio is taken. For a signal that
is a steady-state sampled sinusoid plus a constant the fit is exact at any
frequency — the period need not be a whole number of samples — so on a
discrete LTI system the pipeline returns H(e^{jΩT}) to rounding error (see
``tests/test_identify.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._limits import check_simulation
from .._types import RealSequence
from .._validate import nonnegative, positive
from ..errors import InvalidParameter, SimulationError
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains, PDGains
from ..model.transfer import dob_impedance, dob_torque_transfer
from .simulation import LOCKED, ControllerLike, PrescribedMotion, make_controller, simulate

__all__ = [
    "FrequencyResponse",
    "sine_phasor",
    "period_phasors",
    "sine_sweep",
    "response_bandwidth_hz",
    "paper_torque_frequencies",
    "paper_torque_amplitudes",
    "impedance_frequencies",
    "impedance_amplitudes",
    "identify_torque_transfer",
    "identify_impedance",
    "model_response",
]

RunFn = Callable[[float, float, int], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class FrequencyResponse:
    """An identified (or modelled) frequency response.

    Attributes
    ----------
    frequencies_hz : ndarray
        Hz.
    response : ndarray of complex
        Output/input phasor ratio: τ_k/τ_d (–) for ``kind="torque"``,
        τ_k/(−ω_l) (N·m·s/rad) for ``kind="impedance"``.
    spread : ndarray
        Per-period relative scatter std_j|H_j − H|/|H| (0 for a clean
        steady state; nan for model curves).
    amplitudes : ndarray
        Excitation amplitude per frequency (N·m or rad/s).
    kind : str
    label : str
    meta : dict
        Run parameters and diagnostics (e.g. ``max_saturation_fraction``).
    """

    frequencies_hz: np.ndarray
    response: np.ndarray
    spread: np.ndarray
    amplitudes: np.ndarray
    kind: str
    label: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def magnitude_db(self) -> np.ndarray:
        """20 log10 |response|, dB (re 1 or re 1 N·m·s/rad)."""
        return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase, degrees."""
        return np.degrees(np.unwrap(np.angle(self.response)))

    @property
    def bandwidth_hz(self) -> float:
        """−3 dB crossing, Hz, see :func:`response_bandwidth_hz`.

        Re the ideal DC gain 1 for ``kind="torque"``, else re the lowest frequency.
        """
        ref = 1.0 if self.kind == "torque" else None
        return response_bandwidth_hz(self.frequencies_hz, self.response, ref)

    @property
    def max_phase_deg(self) -> float:
        """Largest phase, degrees (> 90: Re < 0 there, not passive)."""
        return float(np.max(np.degrees(np.angle(self.response))))

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "label": self.label,
            "frequencies_hz": self.frequencies_hz.tolist(),
            "magnitude_db": self.magnitude_db.tolist(),
            "phase_deg": self.phase_deg.tolist(),
            "spread": self.spread.tolist(),
            "amplitudes": self.amplitudes.tolist(),
            "meta": dict(self.meta),
        }


# ---------------------------------------------------------------------------
# signal processing
# ---------------------------------------------------------------------------
def sine_phasor(
    x: np.ndarray, rate_hz: float, freq_hz: float, i0: int = 0, i1: int | None = None
) -> complex:
    """Least-squares phasor X of ``x[i0:i1] ≈ Re(X e^{j 2π f t_n}) + c``, t_n = n/rate.

    Parameters
    ----------
    x : ndarray
        Samples (any unit).
    rate_hz, freq_hz : float
        Sample rate and the known frequency, Hz.
    i0, i1 : int
        Sample window (absolute indices, so the phase refers to t = 0).

    Returns
    -------
    complex
        X = amplitude · e^{j phase}, in the unit of ``x``.
    """
    i1 = len(x) if i1 is None else i1
    n = np.arange(i0, i1)
    if n.size < 3:
        raise InvalidParameter("i0/i1", (i0, i1), "a phasor fit needs at least 3 samples")
    wt = 2.0 * math.pi * freq_hz * n / rate_hz
    m = np.column_stack([np.cos(wt), -np.sin(wt), np.ones_like(wt)])
    coef, *_ = np.linalg.lstsq(m, np.asarray(x, dtype=float)[i0:i1], rcond=None)
    return complex(coef[0], coef[1])


def period_phasors(
    x: np.ndarray,
    rate_hz: float,
    freq_hz: float,
    periods: float,
    drop_first: float = 1.0,
    drop_last: float = 0.25,
) -> np.ndarray:
    """Phasors of ``x`` on each whole period kept after the drops (see module docstring).

    Returns
    -------
    ndarray of complex
        One phasor per kept period.
    """
    start = nonnegative("drop_first", drop_first)
    stop = periods - nonnegative("drop_last", drop_last)
    count = math.floor(stop - start + 1e-9)
    if count < 1:
        raise InvalidParameter(
            "periods", periods, f"nothing left after dropping {drop_first} + {drop_last} periods"
        )
    spp = rate_hz / freq_hz  # samples per period
    edges = [math.ceil((start + j) * spp - 1e-9) for j in range(count + 1)]
    if edges[-1] > len(x):
        raise InvalidParameter("x", len(x), "record shorter than the analysis window")
    return np.array(
        [sine_phasor(x, rate_hz, freq_hz, edges[j], edges[j + 1]) for j in range(count)]
    )


def sine_sweep(
    run: RunFn,
    frequencies_hz: RealSequence,
    amplitudes: RealSequence | float,
    rate_hz: float,
    *,
    periods: float = 10.0,
    drop_first: float = 1.0,
    drop_last: float = 0.25,
    kind: str = "torque",
    label: str = "",
    progress: Callable[[int, int, float], None] | None = None,
    meta: dict | None = None,
) -> FrequencyResponse:
    """Run one separate sine experiment per frequency and estimate the response.

    Parameters
    ----------
    run : callable
        ``run(freq_hz, amplitude, n_samples) -> (u, y)`` returns input and
        output records (length ``n_samples``, sampled at ``rate_hz`` from t = 0).
    frequencies_hz, amplitudes : sequence of float or float
    rate_hz : float
    periods : float
        Periods presented per frequency (paper: 10).
    drop_first, drop_last : float
        Periods dropped at the start (paper: 1) and at the end (paper: 0.25).
    kind, label : str
    progress : callable, optional
        ``progress(i, n, freq_hz)`` after each frequency.
    meta : dict, optional
        Stored in the result.

    Returns
    -------
    FrequencyResponse
    """
    rate_hz = positive("rate_hz", rate_hz)
    f = np.asarray(frequencies_hz, dtype=float).ravel()
    if f.size and np.all(f > 0):
        lengths = periods * rate_hz / f
        check_simulation(
            "rate_hz", rate_hz, record_samples=lengths.max(), total_samples=lengths.sum()
        )
    amps = np.broadcast_to(np.asarray(amplitudes, dtype=float), f.shape).astype(float)
    h = np.empty(f.size, complex)
    spread = np.empty(f.size)
    for i, (fi, ai) in enumerate(zip(f, amps)):
        n = math.ceil(periods * rate_hz / fi - 1e-9)
        u, y = run(float(fi), float(ai), n)
        pu = period_phasors(u, rate_hz, fi, periods, drop_first, drop_last)
        py = period_phasors(y, rate_hz, fi, periods, drop_first, drop_last)
        h[i] = py.mean() / pu.mean()
        hj = py / pu
        spread[i] = float(np.std(np.abs(hj - h[i])) / abs(h[i])) if hj.size > 1 else 0.0
        if progress is not None:
            progress(i + 1, f.size, float(fi))
    m = {
        "rate_hz": rate_hz,
        "periods": periods,
        "drop_first": drop_first,
        "drop_last": drop_last,
        **(meta or {}),
    }
    return FrequencyResponse(f, h, spread, amps, kind, label, m)


def response_bandwidth_hz(
    frequencies_hz: np.ndarray, response: np.ndarray, reference: complex | float | None = None
) -> float:
    """First −3 dB crossing of |response| going up in frequency, Hz.

    The level is |reference|/√2 (default: |response| at the lowest frequency);
    the crossing is interpolated linearly in (f, dB) between the bracketing
    points. nan when the response never drops below the level.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    mag = 20 * np.log10(np.abs(np.asarray(response)))
    ref = mag[0] if reference is None else 20 * math.log10(abs(reference))
    below = np.flatnonzero(mag < ref - 20 * math.log10(math.sqrt(2.0)))
    if below.size == 0 or below[0] == 0:
        return math.nan
    i = below[0]
    lvl = ref - 20 * math.log10(math.sqrt(2.0))
    m0, m1 = mag[i - 1], mag[i]
    return float(f[i - 1] + (lvl - m0) / (m1 - m0) * (f[i] - f[i - 1]))


# ---------------------------------------------------------------------------
# the paper's excitation
# ---------------------------------------------------------------------------
def paper_torque_frequencies(n: int = 31) -> np.ndarray:
    """The 31 frequencies of Section III-B, linear from 0.1 to 60 Hz."""
    return np.linspace(0.1, 60.0, n)


def paper_torque_amplitudes(frequencies_hz: np.ndarray) -> np.ndarray:
    """τ_d amplitude per frequency, N·m: 10 (≤ 10 Hz), 7.5 (≤ 15), 5 (≤ 20), 2 (> 20 Hz)."""
    f = np.asarray(frequencies_hz, dtype=float)
    return np.select([f <= 10.0, f <= 15.0, f <= 20.0], [10.0, 7.5, 5.0], 2.0)


def impedance_frequencies(n: int = 12, f_lo: float = 0.1, f_hi: float = 10.0) -> np.ndarray:
    """Log-spaced output-motion frequencies, Hz (paper: manual, 0.1 to about 10 Hz)."""
    return np.geomspace(f_lo, f_hi, n)


def impedance_amplitudes(frequencies_hz: np.ndarray) -> np.ndarray:
    """ω_l amplitude, rad/s: 0.5 at 0.1 Hz, else rising linearly from 1 to 2 rad/s at 10 Hz.

    The paper's manual excitation: "around 0.5 rad/s" at 0.1 Hz, "between 1
    and 2 rad/s" otherwise.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    return np.where(f <= 0.1 + 1e-9, 0.5, 1.0 + np.clip((f - 0.1) / 9.9, 0.0, 1.0))


# ---------------------------------------------------------------------------
# bench experiments
# ---------------------------------------------------------------------------
def _meta(gains: Gains, alpha: float, q: DobFilter, delays: bool) -> dict:
    return {
        "alpha": float(alpha),
        "q_cutoff_hz": q.cutoff_hz,
        "delays": delays,
        "bandwidth_hz": float(getattr(gains, "bandwidth_hz", math.nan)),
        "damping": float(getattr(gains, "damping", math.nan)),
        "kp": float(gains.kp),
        "kd": float(gains.kd),
    }


def _label(gains: Gains, alpha: float) -> str:
    wd = getattr(gains, "bandwidth_hz", None)
    zd = getattr(gains, "damping", None)
    head = f"wd={wd:g} Hz, zd={zd:g}, " if wd is not None and zd is not None else ""
    return f"{head}alpha={alpha:.3g}"


def identify_torque_transfer(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    *,
    rate_hz: float = 1000.0,
    frequencies_hz: RealSequence | None = None,
    amplitudes: RealSequence | None = None,
    periods: float = 10.0,
    d_filter_hz: float | None = None,
    delays: bool = True,
    noise_std: float = 0.0,
    controller: ControllerLike | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> FrequencyResponse:
    """Locked-output torque transfer τ_k/τ_d by stepped sines (Fig. 9).

    Defaults are the paper's: 31 frequencies 0.1–60 Hz, amplitudes of
    :func:`paper_torque_amplitudes`, 10 periods. ``meta`` records the largest
    fraction of saturated samples over the frequencies (the paper's
    amplitudes were chosen to avoid saturation).
    """
    f = paper_torque_frequencies() if frequencies_hz is None else np.asarray(frequencies_hz, float)
    amps = paper_torque_amplitudes(f) if amplitudes is None else amplitudes
    ctrl = controller or make_controller(actuator, gains, alpha, q, rate_hz, d_filter_hz)
    sat: list[float] = []

    def run(fi: float, ai: float, n: int):
        tau_d = ai * np.sin(2 * math.pi * fi * np.arange(n) / rate_hz)
        r = simulate(
            actuator, ctrl, tau_d, rate_hz, LOCKED, delays=delays, noise_std=noise_std, seed=0
        )
        sat.append(r.saturation_fraction)
        if r.diverged:
            raise SimulationError(f"closed loop diverged at {fi:g} Hz")
        return tau_d, r.tau_spring

    out = sine_sweep(
        run,
        f,
        amps,
        rate_hz,
        periods=periods,
        kind="torque",
        label=_label(gains, alpha),
        progress=progress,
        meta=_meta(gains, alpha, q, delays),
    )
    out.meta["max_saturation_fraction"] = max(sat) if sat else 0.0
    out.meta["saturation_fraction"] = list(sat)
    return out


def identify_impedance(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    *,
    rate_hz: float = 1000.0,
    frequencies_hz: RealSequence | None = None,
    amplitudes: RealSequence | None = None,
    periods: float = 10.0,
    d_filter_hz: float | None = None,
    delays: bool = True,
    noise_std: float = 0.0,
    controller: ControllerLike | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> FrequencyResponse:
    """Apparent impedance τ_k/(−ω_l) by prescribed output motion at τ_d = 0 (Fig. 8).

    The load velocity is ω_l = A sin(2π f t) (an ideal, perfectly periodic
    version of the paper's manual excitation), with the amplitudes of
    :func:`impedance_amplitudes` on :func:`impedance_frequencies` by default.
    """
    f = impedance_frequencies() if frequencies_hz is None else np.asarray(frequencies_hz, float)
    amps = impedance_amplitudes(f) if amplitudes is None else amplitudes
    ctrl = controller or make_controller(actuator, gains, alpha, q, rate_hz, d_filter_hz)
    sat: list[float] = []

    def run(fi: float, ai: float, n: int):
        r = simulate(
            actuator,
            ctrl,
            np.zeros(n),
            rate_hz,
            PrescribedMotion.sine(ai, fi),
            delays=delays,
            noise_std=noise_std,
            seed=0,
        )
        sat.append(r.saturation_fraction)
        if r.diverged:
            raise SimulationError(f"closed loop diverged at {fi:g} Hz")
        return -r.omega_load, r.tau_spring

    out = sine_sweep(
        run,
        f,
        amps,
        rate_hz,
        periods=periods,
        kind="impedance",
        label=_label(gains, alpha),
        progress=progress,
        meta=_meta(gains, alpha, q, delays),
    )
    out.meta["max_saturation_fraction"] = max(sat) if sat else 0.0
    out.meta["saturation_fraction"] = list(sat)
    return out


def model_response(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    frequencies_hz: np.ndarray,
    kind: str = "torque",
    *,
    delays: bool = True,
    sample_rate_hz: float | None = None,
    d_filter_hz: float | None = None,
) -> FrequencyResponse:
    """The continuous model curve to compare with: eq. (6) (torque) or eq. (7) (impedance).

    Uses :func:`sea_design.model.transfer.dob_torque_transfer` /
    :func:`sea_design.model.transfer.dob_impedance` (with the actuator's delays
    unless ``delays=False``).

    Parameters
    ----------
    sample_rate_hz : float, optional
        Approximate the sampled loop: add the zero-order hold's half-sample
        delay 1/(2 rate) to T_i (s).
    d_filter_hz : float, optional
        Add the controller's first-order D filter (Hz) to the PD of the
        plant loop (the DOB's nominal model keeps the ideal PD, as in the
        controller).
    """
    from dataclasses import replace

    f = np.asarray(frequencies_hz, dtype=float)
    w = 2 * math.pi * f
    act = actuator if delays else actuator.without_delays()
    g = gains
    if sample_rate_hz is not None:
        act = replace(act, ti=act.ti + 0.5 / positive("sample_rate_hz", sample_rate_hz))
    if d_filter_hz is not None:
        g = PDGains(gains.kp, gains.kd, 1.0 / (2 * math.pi * positive("d_filter_hz", d_filter_hz)))
    fn = dob_torque_transfer if kind == "torque" else dob_impedance
    h = fn(act, g, w, alpha, q, delays=act.has_delays)
    meta = _meta(gains, alpha, q, delays)
    meta.update(sample_rate_hz=sample_rate_hz, d_filter_hz=d_filter_hz)
    return FrequencyResponse(
        f,
        np.asarray(h),
        np.full(f.size, np.nan),
        np.full(f.size, np.nan),
        kind,
        "model " + _label(gains, alpha),
        meta,
    )
