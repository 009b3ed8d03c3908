"""Virtual-bench figures: analogues of Figs. 8, 9, 10 and the coupling demonstration."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..bench.coupling import GROWTH_TOL
from .figure import finish, pyplot

__all__ = ["plot_identification", "plot_torque_grid", "plot_step", "plot_coupling"]

_MINUS_3DB = -20.0 * math.log10(math.sqrt(2.0))


def _colors(n: int) -> list[Any]:
    cmap = pyplot().get_cmap("plasma")
    return [cmap(x) for x in np.linspace(0.0, 0.8, max(n, 1))]


def _decorate(ax_m: Any, ax_p: Any, kind: str, logx: bool) -> None:
    if kind == "impedance":
        ax_m.set_ylabel("|Z|  [dB re 1 N·m·s/rad]")
        ax_p.set_ylabel("phase of Z  [deg]")
        for y in (90.0, -90.0):
            ax_p.axhline(y, color="r", lw=0.9, ls="--")
    else:
        ax_m.set_ylabel("|τ_k/τ_d|  [dB]")
        ax_p.set_ylabel("phase of τ_k/τ_d  [deg]")
        ax_m.axhline(_MINUS_3DB, color="k", lw=0.8, ls="--")
        ax_m.axhline(0.0, color="0.6", lw=0.6)
    for ax in (ax_m, ax_p):
        if logx:
            ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.35)
    ax_p.set_xlabel("frequency  [Hz]")


def plot_identification(
    responses: Sequence[Any],
    models: Sequence[Any] | None = None,
    *,
    title: str = "",
    logx: bool | None = None,
    path: str | Path | None = None,
) -> Any:
    """Identified responses (markers) against model curves (lines, same colour).

    Parameters
    ----------
    responses : sequence of FrequencyResponse
        From :func:`sea_design.bench.identify.identify_torque_transfer` or
        :func:`~sea_design.bench.identify.identify_impedance` (one kind).
    models : sequence of FrequencyResponse, optional
        Same length, e.g. :func:`sea_design.bench.identify.model_response` on a fine grid.
    title : str
    logx : bool, optional
        Logarithmic frequency axis (default: yes for impedance, no for torque,
        as in Figs. 8 and 9).
    path : str or Path, optional
    """
    kind = responses[0].kind
    logx = (kind == "impedance") if logx is None else logx
    plt = pyplot()
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8.5, 6.5), sharex=True, constrained_layout=True)
    for i, (r, col) in enumerate(zip(responses, _colors(len(responses)))):
        lab = r.label
        if kind == "torque" and math.isfinite(r.bandwidth_hz):
            lab += f"  (−3 dB: {r.bandwidth_hz:.3g} Hz)"
        if kind == "impedance":
            lab += f"  (max phase {r.max_phase_deg:.0f}°)"
        ax_m.plot(r.frequencies_hz, r.magnitude_db, "o", ms=4, color=col, label="sim " + lab)
        ax_p.plot(
            r.frequencies_hz,
            np.degrees(np.angle(r.response)) if kind == "impedance" else r.phase_deg,
            "o",
            ms=4,
            color=col,
        )
        if models is not None and i < len(models):
            m = models[i]
            ax_m.plot(m.frequencies_hz, m.magnitude_db, "-", lw=1.2, color=col)
            ax_p.plot(
                m.frequencies_hz,
                np.degrees(np.angle(m.response)) if kind == "impedance" else m.phase_deg,
                "-",
                lw=1.2,
                color=col,
            )
    _decorate(ax_m, ax_p, kind, logx)
    ax_m.legend(fontsize=8)
    what = "apparent impedance τ_k/(−ω_l)" if kind == "impedance" else "torque transfer τ_k/τ_d"
    ax_m.set_title(
        title or f"virtual bench: {what} (markers: simulated, lines: model)", fontsize=10
    )
    return finish(fig, path)


def plot_torque_grid(
    responses: Sequence[Any], models: Sequence[Any] | None = None, *, path: str | Path | None = None
) -> Any:
    """Fig. 9: one column per desired bandwidth, one colour per damping ratio.

    ``responses`` are torque :class:`~sea_design.bench.identify.FrequencyResponse`
    whose ``meta`` holds ``bandwidth_hz``, ``damping`` and ``alpha``.
    """
    wds = sorted({float(r.meta["bandwidth_hz"]) for r in responses})
    zds = sorted({float(r.meta["damping"]) for r in responses})
    colors = dict(zip(zds, _colors(len(zds))))
    plt = pyplot()
    fig, axes = plt.subplots(
        2,
        len(wds),
        figsize=(4.2 * len(wds) + 0.5, 6.5),
        sharex=True,
        sharey="row",
        squeeze=False,
        constrained_layout=True,
    )
    saturated_labelled = [False] * len(wds)
    for i, r in enumerate(responses):
        j = wds.index(float(r.meta["bandwidth_hz"]))
        col = colors[float(r.meta["damping"])]
        ax_m, ax_p = axes[0, j], axes[1, j]
        ax_m.plot(
            r.frequencies_hz,
            r.magnitude_db,
            "o-",
            ms=3,
            lw=1.0,
            color=col,
            label=f"ζ_d={r.meta['damping']:g}, α={r.meta['alpha']:.2f}",
        )
        ax_p.plot(r.frequencies_hz, r.phase_deg, "o-", ms=3, lw=1.0, color=col)
        sat = np.asarray(r.meta.get("saturation_fraction", []), dtype=float)
        if sat.size == r.frequencies_hz.size and np.any(sat > 0):
            k = sat > 0
            ax_m.plot(
                r.frequencies_hz[k],
                r.magnitude_db[k],
                "kx",
                ms=5,
                label="motor saturated" if not saturated_labelled[j] else None,
            )
            saturated_labelled[j] = True
        if models is not None and i < len(models):
            m = models[i]
            ax_m.plot(m.frequencies_hz, m.magnitude_db, ":", lw=1.0, color=col)
            ax_p.plot(m.frequencies_hz, m.phase_deg, ":", lw=1.0, color=col)
    for j, wd in enumerate(wds):
        _decorate(axes[0, j], axes[1, j], "torque", False)
        axes[0, j].axvline(wd, color="0.5", lw=0.8)
        axes[0, j].set_title(f"ω_d = {wd:g} Hz", fontsize=10)
        axes[0, j].legend(fontsize=7)
        if j:
            axes[0, j].set_ylabel("")
            axes[1, j].set_ylabel("")
    fig.suptitle(
        "virtual bench, locked output: stepped sines, ω_q = 10 Hz "
        "(dotted: model eq. 6; x: the motor saturated at that frequency)",
        fontsize=10,
    )
    return finish(fig, path)


def plot_step(steps: Sequence[Any], *, path: str | Path | None = None) -> Any:
    """Fig. 10: τ_k(t) per damping ratio (columns), bandwidths as colours; motor torque below.

    ``steps`` are :class:`~sea_design.bench.simulation.StepResponse` objects.
    """
    zds = sorted({s.damping for s in steps})
    wds = sorted({s.bandwidth_hz for s in steps})
    colors = dict(zip(wds, _colors(len(wds))))
    plt = pyplot()
    fig, axes = plt.subplots(
        2,
        len(zds),
        figsize=(5.0 * len(zds) + 0.5, 6.5),
        sharex=True,
        squeeze=False,
        constrained_layout=True,
        gridspec_kw={"height_ratios": [2, 1]},
    )
    for s in steps:
        j = zds.index(s.damping)
        r, m = s.result, s.metrics
        t_ms = (r.t - s.t0) * 1e3
        col = colors[s.bandwidth_hz]
        ts = f"{m.settling_time_s * 1e3:.0f} ms" if math.isfinite(m.settling_time_s) else "never"
        axes[0, j].plot(
            t_ms,
            r.tau_spring,
            color=col,
            label=f"ω_d={s.bandwidth_hz:g} Hz: overshoot {m.overshoot_pct:.1f} %, "
            f"2 % settling {ts}",
        )
        axes[1, j].plot(t_ms, r.tau_motor, color=col, lw=1.0)
    for j, zd in enumerate(zds):
        s0 = next(s for s in steps if s.damping == zd)
        t_ms = (s0.result.t - s0.t0) * 1e3
        ax = axes[0, j]
        ax.plot(t_ms, s0.result.tau_desired, "k--", lw=1.0, label="τ_d (filtered step)")
        ax.axhspan(
            s0.amplitude * (1 - s0.metrics.band),
            s0.amplitude * (1 + s0.metrics.band),
            color="0.85",
            zorder=0,
        )
        ax.set_title(f"ζ_d = {zd:g}, α = {s0.alpha:.3g}, ω_q = {s0.q_cutoff_hz:g} Hz", fontsize=10)
        ax.set_ylabel("spring torque τ_k  [N·m]")
        ax.legend(fontsize=8, loc="lower right")
        axes[1, j].set_ylabel("motor torque  [N·m]")
        axes[1, j].set_xlabel("time after step onset  [ms]")
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.35)
    fig.suptitle(
        f"locked-output step of {steps[0].amplitude:g} N·m "
        f"(2nd-order low-pass {steps[0].filter_hz:g} Hz) with motor saturation",
        fontsize=10,
    )
    return finish(fig, path)


def plot_coupling(
    study: Any, traces: Mapping[float, Any] | None = None, *, path: str | Path | None = None
) -> Any:
    """Coupled stability: envelope growth rate per environment and α; optional τ_k traces.

    Parameters
    ----------
    study : CouplingStudy
        From :func:`sea_design.bench.coupling.coupling_study`.
    traces : mapping α -> CouplingTrial with a kept result, optional
        Plotted as τ_k(t) in a second panel.
    path : str or Path, optional
    """
    plt = pyplot()
    ncol = 2 if traces else 1
    fig, axes = plt.subplots(
        1, ncol, figsize=(7.5 * ncol, 6.0), squeeze=False, constrained_layout=True
    )
    ax = axes[0, 0]
    labels: list[str] = []
    for tr in study.trials:
        if tr.environment.label not in labels:
            labels.append(tr.environment.label)
    y = np.arange(len(labels))
    h = 0.8 / max(len(study.alphas), 1)
    for i, (a, col) in enumerate(zip(study.alphas, _colors(len(study.alphas)))):
        rates = np.full(len(labels), np.nan)
        for tr in study.for_alpha(a):
            rates[labels.index(tr.environment.label)] = np.clip(tr.growth_rate, -50, 50)
        verdict = study.passive.get(a)
        vs = {True: "certified passive", False: "certified non-passive"}.get(verdict, "uncertified")
        ax.barh(
            y + (i - (len(study.alphas) - 1) / 2) * h,
            rates,
            height=h,
            color=col,
            label=f"α = {a:.3g} ({vs})",
        )
    ax.axvline(GROWTH_TOL, color="r", ls="--", lw=0.9)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_xlabel("envelope growth rate σ of τ_k  [1/s]  (symlog; > 0.05: unstable; clip ±50)")
    ax.legend(fontsize=8)
    ax.grid(True, axis="x", alpha=0.35)
    ax.set_title("SEA (τ_d = 0) coupled to environments after an impact", fontsize=10)
    if traces:
        ax2 = axes[0, 1]
        for (a, tr), col in zip(traces.items(), _colors(len(traces))):
            r = tr.result
            ax2.semilogy(
                r.t,
                np.abs(r.tau_spring),
                color=col,
                lw=0.7,
                label=f"α = {a:.3g}, {tr.environment.label}: σ = {tr.growth_rate:.2f} 1/s "
                f"({tr.verdict})",
            )
        ax2.set_xlabel("time  [s]")
        ax2.set_ylabel("|spring torque τ_k|  [N·m]  (log scale)")
        ax2.legend(fontsize=8)
        ax2.grid(True, alpha=0.35)
        ax2.set_title("worst environment per α", fontsize=10)
    return finish(fig, path)
