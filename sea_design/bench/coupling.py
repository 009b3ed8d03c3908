"""Coupled stability on the virtual bench: the impact demonstration, made quantitative.

A controlled SEA with a passive apparent impedance is stable when coupled to
*any* passive environment; a non-passive one is not. Here the SEA (τ_d = 0)
is coupled to a family of lossless or lightly damped environments
(:class:`~sea_design.bench.simulation.Environment`: springs behind a small mass,
free masses, mass–spring systems), each hit at ``impact_velocity``. For each
trial the envelope of the spring torque is fitted by
``log|τ_k| ≈ log A + σ t`` on its peaks (before the motor saturates), giving
the growth rate σ (1/s); a trial is *unstable* when σ exceeds
:data:`GROWTH_TOL`, the loop diverges, or the motor is still saturating in
the last tenth of the record (a limit cycle).

For the delay-free model the growth rate is also *predicted* exactly: the
coupled characteristic polynomial N(s)·s + D(s)(m s² + b s + k_e) of
Z_DOB = N/D (eq. 28) and Z_e = (m s² + b s + k_e)/s, whose rightmost root
gives σ and the oscillation frequency.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .._limits import check_simulation
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..model.transfer import as_scipy
from ..passivity.certify import check_passivity
from .simulation import ControllerLike, Environment, SimulationResult, make_controller, simulate

__all__ = [
    "GROWTH_TOL",
    "GrowthFit",
    "CouplingTrial",
    "CouplingStudy",
    "envelope_growth_rate",
    "predicted_coupling",
    "worst_environment",
    "environment_family",
    "coupled_trial",
    "coupling_study",
]

#: Growth rate above which a trial counts as unstable, 1/s (5 % amplitude growth per second).
GROWTH_TOL = 0.05
#: relative level below which a decayed record is rounding noise
_NOISE_FLOOR_REL = 1e-9


@dataclass(frozen=True)
class GrowthFit:
    """Exponential fit of a signal's envelope.

    Attributes
    ----------
    rate : float
        σ in |y| ~ e^{σ t}, 1/s (negative: decaying).
    frequency_hz : float
        Oscillation frequency from the peak spacing, Hz (nan if unknown).
    t_start, t_end : float
        Fitted window, s.
    n_points : int
        Envelope points used.
    """

    rate: float
    frequency_hz: float
    t_start: float
    t_end: float
    n_points: int


def envelope_growth_rate(
    t: np.ndarray, y: np.ndarray, t_start: float | None = None, t_end: float | None = None
) -> GrowthFit:
    """Fit the growth rate of the envelope of ``y`` on [t_start, t_end].

    The envelope is the sequence of local maxima of |y| (one per half
    period); the fit is a least-squares line through log(peaks) over the
    *second half* of the window, where the slowest-decaying (or fastest
    growing) mode dominates. With fewer than 4 peaks it falls back to the
    maxima of |y| on 8 equal sub-windows.

    Parameters
    ----------
    t : ndarray
        Time, s.
    y : ndarray
        Signal (any unit), oscillating about 0.
    t_start, t_end : float, optional
        Window, s (default: the whole record).
    """
    from scipy.signal import find_peaks

    t = np.asarray(t, dtype=float)
    y = np.abs(np.asarray(y, dtype=float))
    t0 = t[0] if t_start is None else t_start
    t1 = t[-1] if t_end is None else t_end
    sel = (t >= t0) & (t <= t1)
    ts, ys = t[sel], y[sel]
    if ts.size < 8:
        return GrowthFit(math.nan, math.nan, t0, t1, 0)
    # a record that decayed into rounding noise would fit the noise floor's
    # (zero or random) slope: end the window where |y| last exceeds the floor
    above = np.flatnonzero(ys > _NOISE_FLOOR_REL * ys.max())
    if above.size and above[-1] + 1 < ys.size:
        ts, ys = ts[: above[-1] + 1], ys[: above[-1] + 1]
        if ts.size < 8:
            return GrowthFit(-math.inf, math.nan, t0, float(ts[-1]), 0)
    pk, _ = find_peaks(ys)
    pk = pk[ys[pk] > 0]
    freq = (0.5 / float(np.median(np.diff(ts[pk])))) if pk.size >= 3 else math.nan
    half = pk[ts[pk] >= 0.5 * (ts[0] + ts[-1])] if pk.size else pk
    if half.size >= 4:
        tp, yp = ts[half], ys[half]
    else:
        chunks = np.array_split(np.arange(ts.size), 8)
        idx = [c[np.argmax(ys[c])] for c in chunks if c.size]
        idx = [i for i in idx if ys[i] > 0]
        if len(idx) < 3:
            return GrowthFit(-math.inf, freq, t0, t1, 0)
        tp, yp = ts[idx], ys[idx]
    slope = float(np.polyfit(tp, np.log(yp), 1)[0])
    return GrowthFit(slope, freq, float(tp[0]), float(tp[-1]), int(tp.size))


def predicted_coupling(
    actuator: Actuator, gains: Gains, alpha: float, q: DobFilter, env: Environment
) -> tuple[float, float]:
    """Rightmost root of the delay-free coupled system: (σ 1/s, frequency Hz).

    Uses Z_DOB of eq. (28) (``actuator.without_delays()``, ideal PD) and the
    environment impedance Z_e = m s + b + k_e/s.
    """
    tf = as_scipy(actuator.without_delays(), gains, "Z_dob", alpha=alpha, q=q)
    num, den = np.asarray(tf.num, float), np.asarray(tf.den, float)
    poly = np.polyadd(
        np.polymul(num, [1.0, 0.0]), np.polymul(den, [env.mass, env.damping, env.stiffness])
    )
    roots = np.roots(poly)
    r = roots[np.argmax(roots.real)]
    return float(r.real), float(abs(r.imag) / (2 * math.pi))


def worst_environment(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    *,
    masses: Sequence[float] = tuple(np.geomspace(1e-3, 10.0, 17)),
    stiffnesses: Sequence[float] = tuple(np.geomspace(1.0, 1e5, 41)),
    velocity0: float = 0.1,
) -> tuple[Environment, float]:
    """The lossless mass–spring environment of a grid with the largest predicted σ.

    Returns the environment (with ``velocity0`` as impact) and its σ, 1/s.
    """
    best: tuple[float, float, float] = (-math.inf, masses[0], stiffnesses[0])
    for m in masses:
        for ke in stiffnesses:
            s, _ = predicted_coupling(actuator, gains, alpha, q, Environment(m, 0.0, ke))
            if s > best[0]:
                best = (s, m, ke)
    s, m, ke = best
    return Environment(m, 0.0, ke, velocity0, name=f"worst spring m={m:.3g}, k={ke:.3g}"), s


def environment_family(velocity0: float = 0.1) -> tuple[Environment, ...]:
    """The default environment family, each member hit at ``velocity0`` rad/s.

    Soft to stiff springs behind a 0.01 kg·m² contact mass (10 to 10⁵ N·m/rad),
    free masses (0.01 to 10 kg·m²), two mass–spring systems and a damped wall.
    All lossless except the last.
    """
    fam = [
        Environment(0.01, 0.0, k, velocity0, name=f"spring {k:g} N*m/rad")
        for k in (10.0, 30.0, 100.0, 300.0, 1e3, 1e4, 1e5)
    ]
    fam += [
        Environment(m, 0.0, 0.0, velocity0, name=f"mass {m:g} kg*m^2")
        for m in (0.01, 0.1, 1.0, 10.0)
    ]
    fam += [
        Environment(1.0, 0.0, 300.0, velocity0, name="mass-spring 1 kg*m^2, 300 N*m/rad"),
        Environment(0.1, 0.0, 1e3, velocity0, name="mass-spring 0.1 kg*m^2, 1e3 N*m/rad"),
        Environment(0.01, 5.0, 1e4, velocity0, name="damped wall 1e4 N*m/rad, 5 N*m*s/rad"),
    ]
    return tuple(fam)


@dataclass(frozen=True)
class CouplingTrial:
    """One SEA + environment run (τ_d = 0, impact at the environment's velocity0).

    Attributes
    ----------
    environment : Environment
    alpha : float
    growth_rate : float
        Fitted envelope σ of τ_k, 1/s.
    oscillation_hz : float
        Hz.
    predicted_rate, predicted_hz : float
        Delay-free model prediction (nan when not computed).
    stable : bool
        σ ≤ GROWTH_TOL, not diverged, no late saturation.
    saturated_late : bool
        The command still saturates in the last tenth (limit cycle).
    diverged : bool
    peak_torque, final_amplitude : float
        max |τ_k| overall and over the last tenth, N·m.
    duration_s, rate_hz : float
    delays : bool
    result : SimulationResult or None
        Kept when requested.
    """

    environment: Environment
    alpha: float
    growth_rate: float
    oscillation_hz: float
    predicted_rate: float
    predicted_hz: float
    stable: bool
    saturated_late: bool
    diverged: bool
    peak_torque: float
    final_amplitude: float
    duration_s: float
    rate_hz: float
    delays: bool
    result: SimulationResult | None = field(default=None, repr=False, compare=False)

    @property
    def verdict(self) -> str:
        """ "stable", "oscillates" (limit cycle at saturation) or "diverges"."""
        if self.stable:
            return "stable"
        return "diverges" if self.diverged else "oscillates"

    def to_dict(self) -> dict:
        return {
            "environment": self.environment.label,
            "mass": self.environment.mass,
            "damping": self.environment.damping,
            "stiffness": self.environment.stiffness,
            "velocity0": self.environment.velocity0,
            "alpha": self.alpha,
            "growth_rate_per_s": self.growth_rate,
            "oscillation_hz": self.oscillation_hz,
            "predicted_rate_per_s": self.predicted_rate,
            "predicted_hz": self.predicted_hz,
            "verdict": self.verdict,
            "saturated_late": self.saturated_late,
            "peak_torque_Nm": self.peak_torque,
            "final_amplitude_Nm": self.final_amplitude,
            "duration_s": self.duration_s,
            "rate_hz": self.rate_hz,
            "delays": self.delays,
        }


def coupled_trial(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    env: Environment,
    *,
    rate_hz: float = 1000.0,
    duration: float = 4.0,
    delays: bool = True,
    d_filter_hz: float | None = None,
    predict: bool = True,
    keep: bool = False,
    controller: ControllerLike | None = None,
) -> CouplingTrial:
    """Simulate the SEA coupled to ``env`` and classify the outcome.

    Parameters
    ----------
    actuator, gains, alpha, q
        The design (the controller is the exported one, see
        :func:`sea_design.bench.simulation.make_controller`).
    env : Environment
        Load model; its ``velocity0`` is the impact.
    rate_hz : float
        Control rate, Hz.
    duration : float
        Record length, s.
    delays : bool
        Include the actuator's T_i, T_o.
    d_filter_hz : float, optional
        D filter of the discrete controller, Hz.
    predict : bool
        Also compute the delay-free model prediction.
    keep : bool
        Keep the :class:`SimulationResult`.
    controller : ControllerLike, optional
        Override (tests).
    """
    check_simulation("rate_hz", rate_hz, record_samples=duration * rate_hz)
    ctrl = controller or make_controller(actuator, gains, alpha, q, rate_hz, d_filter_hz)
    n = round(duration * rate_hz)
    res = simulate(actuator, ctrl, np.zeros(n), rate_hz, env, delays=delays)
    t, y = res.t, res.tau_spring
    late = t >= 0.9 * t[-1]
    sat_late = bool(np.any(res.saturated[late]))
    # fit on the linear regime: from a short settling time to the first saturation
    sat_idx = np.flatnonzero(res.saturated)
    t_sat = float(t[sat_idx[0]]) if sat_idx.size else float(t[-1])
    fit = envelope_growth_rate(t, y, min(0.1 * duration, 0.5 * t_sat), t_sat)
    ps, pf = predicted_coupling(actuator, gains, alpha, q, env) if predict else (math.nan, math.nan)
    stable = (not res.diverged) and (not sat_late) and fit.rate <= GROWTH_TOL
    yy = np.abs(y[np.isfinite(y)])
    return CouplingTrial(
        env,
        float(alpha),
        fit.rate,
        fit.frequency_hz,
        ps,
        pf,
        stable,
        sat_late,
        res.diverged,
        float(yy.max()),
        float(np.abs(y[late]).max()),
        float(duration),
        float(rate_hz),
        delays,
        res if keep else None,
    )


@dataclass(frozen=True)
class CouplingStudy:
    """Trials of several DOB gains over an environment family.

    Attributes
    ----------
    trials : tuple of CouplingTrial
    alphas : tuple of float
    passive : dict
        α -> certified passivity verdict (True/False), None if not certified.
    """

    trials: tuple[CouplingTrial, ...]
    alphas: tuple[float, ...]
    passive: dict

    def for_alpha(self, alpha: float) -> tuple[CouplingTrial, ...]:
        return tuple(tr for tr in self.trials if tr.alpha == alpha)

    def worst(self, alpha: float) -> CouplingTrial:
        """The trial of ``alpha`` with the largest growth rate."""
        return max(self.for_alpha(alpha), key=lambda tr: (not tr.stable, tr.growth_rate))

    def all_stable(self, alpha: float) -> bool:
        return all(tr.stable for tr in self.for_alpha(alpha))

    @property
    def agrees(self) -> bool:
        """Every certified-passive α is stable on every member, every non-passive α
        is unstable on at least one (α with an unknown verdict are ignored)."""
        return all(self.all_stable(a) == v for a, v in self.passive.items() if v is not None)

    def to_dict(self) -> dict:
        return {
            "alphas": list(self.alphas),
            "passive": {str(a): v for a, v in self.passive.items()},
            "agrees_with_certificate": self.agrees,
            "trials": [tr.to_dict() for tr in self.trials],
        }


def coupling_study(
    actuator: Actuator,
    gains: Gains,
    alphas: Sequence[float],
    q: DobFilter,
    *,
    family: Sequence[Environment] | None = None,
    rate_hz: float = 1000.0,
    duration: float = 4.0,
    delays: bool = True,
    d_filter_hz: float | None = None,
    include_worst: bool = True,
    certify: bool = True,
    progress: Callable[[int, int, str], None] | None = None,
) -> CouplingStudy:
    """Run :func:`coupled_trial` for every α and environment.

    Parameters
    ----------
    actuator, gains, q
        The design.
    alphas : sequence of float
        DOB gains to compare (e.g. a certified-passive and a non-passive one).
    family : sequence of Environment, optional
        Default :func:`environment_family`.
    rate_hz, duration, delays, d_filter_hz
        As :func:`coupled_trial`.
    include_worst : bool
        Add, per α, the model's worst lossless spring (:func:`worst_environment`).
    certify : bool
        Record :func:`sea_design.check_passivity` for each α (on the model the
        bench runs: delay-free when ``delays`` is False or the actuator has
        none; else the delayed certificate if available, otherwise None).
    progress : callable, optional
        ``progress(i, n, label)``.
    """
    fam = list(family if family is not None else environment_family())
    n_trials = len(alphas) * (len(fam) + int(include_worst))
    check_simulation(
        "rate_hz",
        rate_hz,
        record_samples=duration * rate_hz,
        total_samples=n_trials * duration * rate_hz,
    )
    jobs: list[tuple[float, Environment]] = []
    for a in alphas:
        envs = list(fam)
        if include_worst:
            envs.append(worst_environment(actuator, gains, a, q)[0])
        jobs += [(a, e) for e in envs]
    trials = []
    for i, (a, e) in enumerate(jobs):
        trials.append(
            coupled_trial(
                actuator,
                gains,
                a,
                q,
                e,
                rate_hz=rate_hz,
                duration=duration,
                delays=delays,
                d_filter_hz=d_filter_hz,
            )
        )
        if progress is not None:
            progress(i + 1, len(jobs), e.label)
    passive: dict = {}
    if certify:
        model = actuator if (delays and actuator.has_delays) else actuator.without_delays()
        for a in alphas:
            try:
                passive[a] = bool(
                    check_passivity(
                        model, gains, a, q.cutoff_hz, q.damping, sample_rate_hz=rate_hz
                    ).passive
                )
            except ImportError:
                passive[a] = None
    return CouplingStudy(tuple(trials), tuple(float(a) for a in alphas), passive)
