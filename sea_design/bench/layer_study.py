"""The runtime passivity layer on the virtual bench: coupled decay with and without it.

For a design with delays, the delayed certificate (eq. 7 with T_i, T_o, the
D filter, on the controller's Nyquist band) names the *witness* frequency
ω_w where Re Z_DOB is most negative. The environments that oscillate there
are light masses on stiff springs: m = (k + k_e)/ω_w² (the motor is too
heavy to move at ω_w, so the load sees the SEA spring k plus k_e), with a
little damping (ratio ζ_e) or none, hit at an impact velocity. Each is run
without the layer (``step``) and with it (``step_pc``, the motor velocity
seen with the sensor delay) and the envelope growth rate of τ_k is fitted
(:func:`~sea_design.bench.coupling.envelope_growth_rate`; without the layer
on the linear part before the first saturation, with it on the last 90 %).

:func:`free_space_change` measures what the layer costs where it should do
nothing: the RMS change of τ_k for a prescribed slow output motion with
τ_d = 0, and for torque tracking with the output locked.

``python -m sea_design.bench.layer_study`` prints the tables of
docs/passivity_layer.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..discrete.controller import DiscreteController
from ..discrete.design import discretize
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains, PDGains
from ..passivity.certify import check_passivity
from ..tuning.pd import tune_pd
from .coupling import envelope_growth_rate
from .identify import identify_impedance
from .simulation import LOCKED, Environment, LoadModel, PrescribedMotion, simulate

__all__ = [
    "LayerTrial",
    "DAMPER_PATHS",
    "damper_paths",
    "witness_frequency",
    "witness_environments",
    "layer_trial",
    "free_space_change",
    "human_motion",
    "layer_study_tables",
]


@dataclass(frozen=True)
class LayerTrial:
    """One coupled environment, without and with the layer (τ_d = 0).

    Attributes
    ----------
    environment : Environment
    sigma_off, sigma_on : float
        Envelope growth rate of τ_k without / with the layer, 1/s.
    frequency_hz : float
        Oscillation frequency without the layer, Hz.
    sigma_passive : float
        Growth rate with the motor torque held at zero (the uncontrolled,
        passive SEA of eq. 3 coupled to the environment): what physics alone
        gives, 1/s.
    peak_off, peak_on : float
        max |τ_k|, N·m.
    final_off, final_on : float
        max |τ_k| over the last tenth of the record, N·m.
    active_fraction : float
        Fraction of samples with the layer acting (attenuation > 0).
    saturated_off : bool
        The command saturated without the layer.
    """

    environment: Environment
    sigma_off: float
    sigma_on: float
    frequency_hz: float
    sigma_passive: float
    peak_off: float
    peak_on: float
    final_off: float
    final_on: float
    active_fraction: float
    saturated_off: bool

    def to_dict(self) -> dict:
        e = self.environment
        return {
            "environment": e.label,
            "mass": e.mass,
            "damping": e.damping,
            "stiffness": e.stiffness,
            "velocity0": e.velocity0,
            **{k: getattr(self, k) for k in self.__dataclass_fields__ if k != "environment"},
        }


class _Zero:
    """Motor torque zero: the uncontrolled SEA."""

    def reset(self) -> None:
        pass

    def step(self, tau_desired: float, tau_measured: float) -> float:
        return 0.0


class _Recorder:
    """A controller with a layer that records whether the layer acted in each sample."""

    uses_motor_velocity = True

    def __init__(self, design) -> None:
        self.ctl = DiscreteController(design)
        self.active: list[bool] = []

    def reset(self) -> None:
        self.ctl.reset()
        self.active = []

    def step(self, tau_desired: float, tau_measured: float) -> float:
        return self.ctl.step(tau_desired, tau_measured)

    def step_pc(self, tau_desired: float, tau_measured: float, omega_motor: float) -> float:
        u = self.ctl.step_pc(tau_desired, tau_measured, omega_motor)
        lay = self.ctl.passivity_layer
        self.active.append(lay is not None and float(lay.attenuation) > 0.0)
        return u


def witness_frequency(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    rate_hz: float,
    d_filter_tau: float,
) -> tuple[float, float]:
    """ω_w (rad/s) and min Re Z_DOB (N·m·s/rad) of the delayed certificate (eq. 7, D filter)."""
    g = PDGains(gains.kp, gains.kd, d_filter_tau)
    v = check_passivity(actuator, g, alpha, q.cutoff_hz, q.damping, sample_rate_hz=rate_hz)
    return float(v.omega_worst), float(v.min_re)


def witness_environments(
    k: float,
    omega_w: float,
    *,
    stiffnesses: Sequence[float] = (0.0, 1e3, 1e4),
    damping_ratios: Sequence[float] = (0.0, 0.01),
    velocity0: float = 0.1,
) -> tuple[Environment, ...]:
    """Masses on springs that resonate at ``omega_w`` (rad/s) against the SEA spring ``k``."""
    out = []
    for ke in stiffnesses:
        m = (k + ke) / omega_w**2
        for z in damping_ratios:
            b = 2.0 * z * math.sqrt((k + ke) * m)
            name = f"m={m:.3g}, k_e={ke:g}, zeta_e={z:g}, v0={velocity0:g}"
            out.append(Environment(m, b, ke, velocity0, name=name))
    return tuple(out)


def layer_trial(
    actuator: Actuator,
    design_off,
    design_on,
    env: Environment,
    *,
    duration: float = 4.0,
) -> LayerTrial:
    """Run ``env`` with ``design_off`` (``step``), ``design_on`` (``step_pc``) and no torque."""
    rate = design_off.rate_hz
    n = round(duration * rate)
    r0 = simulate(actuator, DiscreteController(design_off), np.zeros(n), rate, env)
    on = _Recorder(design_on)
    r1 = simulate(actuator, on, np.zeros(n), rate, env)
    sat = np.flatnonzero(r0.saturated)
    t_sat = float(r0.t[sat[0]]) if sat.size else float(r0.t[-1])
    f0 = envelope_growth_rate(r0.t, r0.tau_spring, min(0.1 * duration, 0.5 * t_sat), t_sat)
    f1 = envelope_growth_rate(r1.t, r1.tau_spring, 0.1 * duration, float(r1.t[-1]))
    r2 = simulate(actuator, _Zero(), np.zeros(n), rate, env)
    f2 = envelope_growth_rate(r2.t, r2.tau_spring, 0.1 * duration, float(r2.t[-1]))
    late = slice(int(0.9 * n), None)
    return LayerTrial(
        env,
        f0.rate,
        f1.rate,
        f0.frequency_hz,
        f2.rate,
        float(np.max(np.abs(r0.tau_spring))),
        float(np.max(np.abs(r1.tau_spring))),
        float(np.max(np.abs(r0.tau_spring[late]))),
        float(np.max(np.abs(r1.tau_spring[late]))),
        float(np.mean(on.active)),
        bool(sat.size),
    )


def human_motion() -> PrescribedMotion:
    """A slow output motion: velocity sines 0.5, 0.4, 0.3 rad/s at 0.3, 1.1, 2.7 Hz."""
    return PrescribedMotion((0.5, 0.4, 0.3), (0.3, 1.1, 2.7), (0.0, 1.0, 2.0))


def free_space_change(
    actuator: Actuator,
    design_off,
    design_on,
    load: LoadModel,
    tau_desired: np.ndarray,
) -> tuple[float, float]:
    """RMS change of τ_k with the layer, relative to the RMS of τ_k without it; and the
    fraction of samples in which the layer acted."""
    rate = design_off.rate_hz
    r0 = simulate(actuator, DiscreteController(design_off), tau_desired, rate, load)
    on = _Recorder(design_on)
    r1 = simulate(actuator, on, tau_desired, rate, load)
    rms = float(np.sqrt(np.mean(r0.tau_spring**2)))
    change = float(np.sqrt(np.mean((r1.tau_spring - r0.tau_spring) ** 2))) / rms
    return change, float(np.mean(on.active))


class _Damper:
    """The exported controller plus a constant damper β on one actuation path (linear study)."""

    uses_motor_velocity = True

    def __init__(self, design, path: str, beta: float) -> None:
        self.ctl, self.path, self.beta = DiscreteController(design), path, beta
        self.inv_kt = design.rate_hz / design.k
        self.reset()

    def reset(self) -> None:
        self.ctl.reset()
        self.y_prev = 0.0

    def step(self, tau_desired: float, tau_measured: float) -> float:  # pragma: no cover
        return self.ctl.step(tau_desired, tau_measured)

    def step_pc(self, tau_desired: float, tau_measured: float, omega_motor: float) -> float:
        wl = omega_motor - (tau_measured - self.y_prev) * self.inv_kt  # the layer's estimate
        self.y_prev = tau_measured
        if self.path == "reference":
            return self.ctl.step(tau_desired - self.beta * wl, tau_measured)
        v = wl if self.path == "motor_wl" else omega_motor
        return self.ctl.step(tau_desired, tau_measured) - self.beta * v


#: The actuation paths of :func:`damper_paths`.
DAMPER_PATHS = {
    "reference": "torque reference += -β ω̂_l",
    "motor_wl": "motor torque += -β ω̂_l",
    "motor_wm": "motor torque += -β ω_m (measured)",
}


def damper_paths(
    actuator: Actuator,
    design,
    frequencies_hz: Sequence[float],
    *,
    beta: float = 0.1,
    amplitude: float = 0.05,
    periods: float = 6.0,
) -> dict:
    """Re Z_DOB and what a constant damper adds to it, per unit β, on three actuation paths.

    Measured on the bench by stepped sines of the output (τ_d = 0, amplitude
    ``amplitude`` rad/s, :func:`~sea_design.bench.identify.identify_impedance`),
    with the exported controller alone and with a damper ``beta`` (N·m·s/rad)
    acting on the load-velocity estimate ω̂_l = ω_m − Δτ/(kT) (delayed like
    the sensors) or on the measured motor velocity, added to the torque
    reference τ_d or to the motor torque command (:data:`DAMPER_PATHS`). The
    loop is linear at these amplitudes, so the difference divided by ``beta``
    is the per-unit effect.

    Returns
    -------
    dict
        ``frequencies_hz``, ``re_z`` (N·m·s/rad) and ``d_re`` {path label: ΔRe Z per unit β}.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    gains = PDGains(design.kp, design.kd)
    q = DobFilter(design.q_cutoff_hz or 10.0, design.q_damping or 0.7071)

    def re_z(ctl) -> np.ndarray:
        r = identify_impedance(
            actuator,
            gains,
            design.alpha,
            q,
            rate_hz=design.rate_hz,
            frequencies_hz=[float(x) for x in f],
            amplitudes=[amplitude] * f.size,
            periods=periods,
            controller=ctl,
        )
        return np.asarray(r.response.real)

    z0 = re_z(DiscreteController(design))
    d_re = {
        label: (re_z(_Damper(design, path, beta)) - z0) / beta
        for path, label in DAMPER_PATHS.items()
    }
    return {"frequencies_hz": f, "re_z": z0, "d_re": d_re}


def layer_study_tables(duration: float = 4.0) -> str:
    """The tables of docs/passivity_layer.md (Symbitron, 30 Hz, ζ_d = 1, Q 10 Hz, 1 kHz)."""
    act = Actuator.symbitron()
    pd = tune_pd(act, 30.0, 1.0)
    q = DobFilter(10.0)
    alpha = 0.6485
    d0 = discretize(act, pd, alpha, q, 1000.0)
    d1 = discretize(act, pd, alpha, q, 1000.0, passivity_layer=True)
    w, re = witness_frequency(act, pd, alpha, q, 1000.0, d0.d_filter_tau)
    fr = (3.0, 10.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 150.0)
    dp = damper_paths(act, d0, fr)
    lines = [
        "| f [Hz] | " + " | ".join(f"{x:g}" for x in fr) + " |",
        "|---" * (len(fr) + 1) + "|",
        "| Re Z_DOB [N·m·s/rad] | " + " | ".join(f"{x:+.3g}" for x in dp["re_z"]) + " |",
    ]
    for name, vals in dp["d_re"].items():
        lines.append(f"| ΔRe per unit β, {name} | " + " | ".join(f"{x:+.2g}" for x in vals) + " |")
    lines += [
        "",
        f"witness: omega_w = {w:.1f} rad/s ({w / (2 * math.pi):.1f} Hz), "
        f"min Re Z_DOB = {re:.3f} N·m·s/rad",
        "",
        "| environment | σ without [1/s] (f [Hz]) | peak / last 10 % without [N·m] | "
        "σ with [1/s] | peak / last 10 % with [N·m] | σ with zero motor torque [1/s] | "
        "layer active |",
        "|---|---|---|---|---|---|---|",
    ]
    envs = witness_environments(act.k, w) + witness_environments(
        act.k, w, stiffnesses=(1e3,), damping_ratios=(0.01,), velocity0=1.0
    )
    for e in envs:
        tr = layer_trial(act, d0, d1, e, duration=duration)
        sat = " sat." if tr.saturated_off else ""
        lines.append(
            f"| {e.label} | {tr.sigma_off:+.3g} ({tr.frequency_hz:.0f}){sat} | "
            f"{tr.peak_off:.3g} / {tr.final_off:.3g} | {tr.sigma_on:+.3g} | "
            f"{tr.peak_on:.3g} / {tr.final_on:.3g} | {tr.sigma_passive:+.3g} | "
            f"{100 * tr.active_fraction:.0f} % |"
        )
    n = round(10.0 * 1000.0)
    t = np.arange(n) / 1000.0
    free, fa = free_space_change(act, d0, d1, human_motion(), np.zeros(n))
    track = 20.0 * np.sin(2 * np.pi * 0.8 * t) + 10.0 * np.sin(2 * np.pi * 2.3 * t + 1.0)
    lock, la = free_space_change(act, d0, d1, LOCKED, track)
    lines += [
        "",
        "| free-space case (10 s) | RMS change of τ_k | layer active |",
        "|---|---|---|",
        f"| output motion 0.3/1.1/2.7 Hz, τ_d = 0 | {100 * free:.3g} % | {100 * fa:.3g} % |",
        f"| locked output, τ_d = 20 sin(0.8 Hz) + 10 sin(2.3 Hz) N·m | {100 * lock:.3g} % | "
        f"{100 * la:.3g} % |",
    ]
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover - documentation generator
    print(layer_study_tables())
