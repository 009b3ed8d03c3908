"""The paper's bench figures assembled from demands: Figs. 8, 9 and 10 and the coupling study.

Each function tunes the designs, resolves the DOB gain, runs the virtual
bench and draws the figure (the figure functions themselves are in
:mod:`sea_design.plotting.bench`); ``sea-design plot`` only parses and
calls them. ``report(line)`` receives one line per condition (what was
simulated or skipped and why).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..bench import coupling, identify, simulation
from ..discrete.bilinear import default_d_filter_hz
from ..errors import InfeasibleDesign, InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter
from ..passivity.certify import alpha_max
from ..tuning.pd import PDDesign, tune_pd
from .bench import plot_coupling, plot_identification, plot_step, plot_torque_grid

__all__ = [
    "AlphaChoice",
    "resolve_alpha",
    "step_figure",
    "torque_identification_figure",
    "impedance_identification_figure",
    "coupling_figure",
]

#: A DOB gain in [0, 1], ``"max"`` (the certified delay-free α_max) or
#: ``"auto"`` (min(0.7, α_max): the paper's 0.7 where it is passive).
AlphaChoice = float | Literal["max", "auto"]
Report = Callable[[str], None]


def _quiet(line: str) -> None:
    """Default ``report``: discard."""


def resolve_alpha(value: AlphaChoice, actuator: Actuator, design: PDDesign, q: DobFilter) -> float:
    """The DOB gain for ``value``: a number as given, ``"max"`` α_max, ``"auto"`` min(0.7, α_max).

    α_max is the exact delay-free certificate (``actuator.without_delays()``).
    """
    if not isinstance(value, str):
        return float(value)
    if value not in ("max", "auto"):
        raise InvalidParameter("alpha", value, "must be a number in [0, 1], 'max' or 'auto'")

    r = alpha_max(actuator.without_delays(), design, q.cutoff_hz, q.damping)
    if r.alpha is None:
        raise InfeasibleDesign(
            f"alpha={value!r}: no passive DOB gain ({r.status})", constraint="passivity"
        )
    return r.alpha if value == "max" else min(0.7, r.alpha)


def _tune(actuator: Actuator, wd: float, zd: float) -> PDDesign:
    return tune_pd(actuator.without_delays(), wd, zd)


def _designs(
    actuator: Actuator, bandwidths_hz: Sequence[float], dampings: Sequence[float], report: Report
) -> list[PDDesign]:
    """The feasible (wd, zd) designs; infeasible ones are reported and skipped."""
    out = []
    for wd in bandwidths_hz:
        for zd in dampings:
            try:
                out.append(_tune(actuator, wd, zd))
            except InfeasibleDesign as exc:
                report(f"skipped wd={wd:g} Hz zd={zd:g}: {exc}")
    if not out:
        raise InfeasibleDesign("no feasible (wd, zd) condition", constraint="feasibility")
    return out


def step_figure(
    actuator: Actuator,
    bandwidths_hz: Sequence[float],
    dampings: Sequence[float],
    q: DobFilter,
    alpha: AlphaChoice = 0.7,
    *,
    rate_hz: float = 1000.0,
    amplitude: float = 70.0,
    filter_hz: float = 20.0,
    duration: float = 0.6,
    path: str | Path | None = None,
    report: Report = _quiet,
) -> Any:
    """Fig. 10: simulated locked-output steps for every feasible (wd, zd)."""
    steps = []
    for d in _designs(actuator, bandwidths_hz, dampings, report):
        al = resolve_alpha(alpha, actuator, d, q)
        s = simulation.step_response(
            actuator,
            d,
            al,
            q,
            rate_hz=rate_hz,
            amplitude=amplitude,
            filter_hz=filter_hz,
            duration=duration,
        )
        steps.append(s)
        m = s.metrics
        report(
            f"wd={d.bandwidth_hz:g} Hz zd={d.damping:g} alpha={al:.4g}: overshoot "
            f"{m.overshoot_pct:.2f} %, 2 % settling {m.settling_time_s * 1e3:.1f} ms"
        )
    return plot_step(steps, path=path)


def torque_identification_figure(
    actuator: Actuator,
    bandwidths_hz: Sequence[float],
    dampings: Sequence[float],
    q: DobFilter,
    alpha: AlphaChoice = "auto",
    *,
    rate_hz: float = 1000.0,
    periods: float = 10.0,
    n_frequencies: int = 31,
    path: str | Path | None = None,
    report: Report = _quiet,
) -> Any:
    """Fig. 9: stepped-sine τ_k/τ_d on the bench with the sampled model, per (wd, zd)."""
    f = identify.paper_torque_frequencies(n_frequencies)
    fine = np.linspace(f[0], f[-1], 400)
    sims, models = [], []
    for d in _designs(actuator, bandwidths_hz, dampings, report):
        al = resolve_alpha(alpha, actuator, d, q)
        r = identify.identify_torque_transfer(
            actuator, d, al, q, rate_hz=rate_hz, frequencies_hz=f, periods=periods
        )
        sims.append(r)
        d_filter = default_d_filter_hz(d.bandwidth_hz_achieved, rate_hz)
        models.append(
            identify.model_response(
                actuator, d, al, q, fine, sample_rate_hz=rate_hz, d_filter_hz=d_filter
            )
        )
        report(
            f"wd={d.bandwidth_hz:g} Hz zd={d.damping:g} alpha={al:.4g}: identified -3 dB "
            f"at {r.bandwidth_hz:.4g} Hz"
        )
    return plot_torque_grid(sims, models, path=path)


def impedance_identification_figure(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    q: DobFilter,
    alphas: Sequence[AlphaChoice] = (0.0, 0.7, 0.9),
    *,
    rate_hz: float = 1000.0,
    periods: float = 10.0,
    n_frequencies: int = 12,
    path: str | Path | None = None,
    report: Report = _quiet,
) -> Any:
    """Fig. 8: the apparent impedance identified for several DOB gains, with the model."""
    f = identify.impedance_frequencies(n_frequencies)
    fine = np.geomspace(f[0], f[-1], 300)
    d = _tune(actuator, bandwidth_hz, damping)
    sims, models = [], []
    for x in alphas:
        al = resolve_alpha(x, actuator, d, q)
        sims.append(
            identify.identify_impedance(
                actuator, d, al, q, rate_hz=rate_hz, frequencies_hz=f, periods=periods
            )
        )
        models.append(identify.model_response(actuator, d, al, q, fine, "impedance"))
        report(f"alpha={al:.4g}: max phase {sims[-1].max_phase_deg:.1f} deg")
    return plot_identification(sims, models, path=path)


def coupling_figure(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    q: DobFilter,
    alphas: Sequence[AlphaChoice] = (0.6, 0.9),
    *,
    rate_hz: float = 5000.0,
    duration: float = 4.0,
    path: str | Path | None = None,
    report: Report = _quiet,
) -> Any:
    """The impact demonstration: envelope growth rates over an environment family."""
    d = _tune(actuator, bandwidth_hz, damping)
    als = [resolve_alpha(x, actuator, d, q) for x in alphas]
    st = coupling.coupling_study(
        actuator, d, als, q, rate_hz=rate_hz, duration=duration, delays=actuator.has_delays
    )
    traces = {
        al: coupling.coupled_trial(
            actuator,
            d,
            al,
            q,
            st.worst(al).environment,
            rate_hz=rate_hz,
            duration=duration,
            delays=actuator.has_delays,
            keep=True,
        )
        for al in als
    }
    for al in als:
        w = st.worst(al)
        report(
            f"alpha={al:.4g}: worst member: {w.environment.label}: growth "
            f"{w.growth_rate:.3g} 1/s ({w.verdict})"
        )
    return plot_coupling(st, traces, path=path)
