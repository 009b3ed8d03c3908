"""Model figures: analogues of Figs. 3, 4, 5 and 6 (see :mod:`sea_design.plotting`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .._types import RealSequence
from ..errors import InfeasibleDesign
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..model.transfer import controlled_plant, dob_impedance
from ..passivity.certify import alpha_max
from ..sweeps.engine import sweep
from ..tuning.pd import tune_pd
from .figure import finish, pyplot

__all__ = ["plot_gains", "plot_bode", "plot_impedance", "plot_alpha_map", "alpha_map_data"]

_MINUS_3DB = -20.0 * math.log10(math.sqrt(2.0))


def _tune(act: Actuator, wd: float, zd: float, method: str = "corrected"):
    try:
        return tune_pd(act, wd, zd, method=method)  # type: ignore[arg-type]
    except InfeasibleDesign:
        return None


def _colors(n: int) -> list[Any]:
    cmap = pyplot().get_cmap("viridis")
    return [cmap(x) for x in np.linspace(0.0, 0.85, max(n, 1))]


def plot_gains(
    actuator: Actuator | None = None,
    bandwidths_hz: RealSequence = (20.0, 30.0, 40.0, 50.0),
    dampings: RealSequence | None = None,
    *,
    path: str | Path | None = None,
) -> Any:
    """Fig. 3: K_P and K_D over ζ_d, naive eq. (9) (dashed) against corrected eq. (13) (solid).

    Infeasible demands (K_P ≤ 0 or K_D < 0) are left blank.
    """
    act = actuator or Actuator.symbitron(delays=False)
    zs = np.linspace(0.4, 1.6, 61) if dampings is None else np.asarray(dampings, float)
    plt = pyplot()
    fig, (ax_p, ax_d) = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    for wd, col in zip(bandwidths_hz, _colors(len(bandwidths_hz))):
        for method, ls in (("corrected", "-"), ("naive", "--")):
            g = [_tune(act, wd, z, method) for z in zs]
            kp = [d.kp if d else np.nan for d in g]
            kd = [d.kd if d else np.nan for d in g]
            lab = f"{wd:g} Hz {method}"
            ax_p.plot(zs, kp, ls, color=col, label=lab)
            ax_d.plot(zs, kd, ls, color=col, label=lab)
    ax_p.set_ylabel("proportional gain K_P  [-]")
    ax_d.set_ylabel("derivative gain K_D  [s]")
    for ax in (ax_p, ax_d):
        ax.set_xlabel("desired damping ratio ζ_d  [-]")
        ax.grid(True, alpha=0.4)
    ax_d.legend(fontsize=8, ncol=2)
    fig.suptitle(
        f"PD gains: corrected (13) vs naive (9) bandwidth equation — "
        f"j_m={act.jm:g} kg·m², b_m={act.bm:g} N·m·s/rad, k={act.k:g} N·m/rad"
    )
    return finish(fig, path)


def _bode_axes(ax_m: Any, ax_p: Any, f_unit: str = "Hz") -> None:
    for ax in (ax_m, ax_p):
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.35)
    ax_p.set_xlabel(f"frequency  [{f_unit}]")


def plot_bode(
    actuator: Actuator | None = None,
    bandwidth_hz: float = 30.0,
    dampings: RealSequence = (0.7, 0.9, 1.1, 1.3, 1.5),
    *,
    frequencies_hz: np.ndarray | None = None,
    delays: bool = False,
    path: str | Path | None = None,
) -> Any:
    """Fig. 4: Bode of H_c (eq. 4) for the naive and the corrected tuning at one ω_d.

    With ``delays=True`` the corrected curves are repeated (dotted) with the
    actuator's T_i, T_o.
    """
    act = actuator or Actuator.symbitron(delays=False)
    f = np.geomspace(1.0, 300.0, 600) if frequencies_hz is None else np.asarray(frequencies_hz)
    w = 2 * math.pi * f
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True, constrained_layout=True)
    for j, method in enumerate(("naive", "corrected")):
        ax_m, ax_p = axes[0, j], axes[1, j]
        drawn = 0
        for z, col in zip(dampings, _colors(len(dampings))):
            d = _tune(act.without_delays(), bandwidth_hz, z, method)
            if d is None:
                continue
            drawn += 1
            h = controlled_plant(act, d, w, delays=False)
            ax_m.plot(
                f,
                20 * np.log10(np.abs(h)),
                color=col,
                label=f"ζ_d={z:g} (−3 dB at {d.bandwidth_hz_achieved:.3g} Hz)",
            )
            ax_p.plot(f, np.degrees(np.unwrap(np.angle(h))), color=col)
            if delays and act.has_delays and method == "corrected":
                hd = controlled_plant(act, d, w, delays=True)
                ax_m.plot(f, 20 * np.log10(np.abs(hd)), ":", color=col)
                ax_p.plot(f, np.degrees(np.unwrap(np.angle(hd))), ":", color=col)
        ax_m.axhline(_MINUS_3DB, color="k", lw=0.8, ls="--")
        ax_m.axvline(bandwidth_hz, color="0.5", lw=0.8)
        ax_m.set_title(f"{method} tuning, desired ω_d = {bandwidth_hz:g} Hz")
        ax_m.set_ylabel("|H_c|  [dB]")
        ax_p.set_ylabel("phase of H_c  [deg]")
        if drawn:
            ax_m.legend(fontsize=8)
        else:
            ax_m.text(0.5, 0.5, "no feasible damping ratio", transform=ax_m.transAxes, ha="center")
        _bode_axes(ax_m, ax_p)
    if delays and act.has_delays:
        fig.suptitle(f"dotted: with T_i={act.ti * 1e3:g} ms, T_o={act.to * 1e3:g} ms")
    return finish(fig, path)


def plot_impedance(
    actuator: Actuator | None = None,
    bandwidth_hz: float = 30.0,
    damping: float = 1.0,
    q: DobFilter | None = None,
    alphas: RealSequence | None = None,
    *,
    frequencies_hz: np.ndarray | None = None,
    delays: bool = False,
    gains: Gains | None = None,
    path: str | Path | None = None,
) -> Any:
    """Fig. 5: |Z_DOB| and phase (eq. 28) for α in {0, certified α_max, 1}, ±90° marked.

    With ``delays=True`` and an actuator with delays, eq. (7) with T_i, T_o is
    overlaid (dashed). ``gains``: draw these K_P, K_D (e.g. the deployed ones)
    instead of the paper's corrected tuning for (``bandwidth_hz``, ``damping``);
    the title says which. α_max (the tag on its curve) is that of the drawn gains.
    """
    act = actuator or Actuator.symbitron(delays=False)
    q = q or DobFilter(10.0)
    d = _tune(act.without_delays(), bandwidth_hz, damping) if gains is None else gains
    if d is None:
        raise InfeasibleDesign(f"{bandwidth_hz:g} Hz at damping {damping:g} is infeasible")
    am = alpha_max(act.without_delays(), d, q.cutoff_hz, q.damping).alpha  # None: none passive
    default = (0.0, 1.0) if am is None else (0.0, am, 1.0)
    al = default if alphas is None else tuple(alphas)
    f = np.geomspace(0.05, 500.0, 800) if frequencies_hz is None else np.asarray(frequencies_hz)
    w = 2 * math.pi * f
    plt = pyplot()
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True)
    for a, col in zip(al, _colors(len(al))):
        tag = " (certified α_max)" if am is not None and abs(a - am) < 1e-12 else ""
        z = dob_impedance(act, d, w, a, q, delays=False)
        ax_m.plot(f, 20 * np.log10(np.abs(z)), color=col, label=f"α = {a:.4g}{tag}")
        ax_p.plot(f, np.degrees(np.angle(z)), color=col)
        if delays and act.has_delays:
            zd = dob_impedance(act, d, w, a, q, delays=True)
            ax_m.plot(f, 20 * np.log10(np.abs(zd)), "--", color=col, lw=1.0)
            ax_p.plot(f, np.degrees(np.angle(zd)), "--", color=col, lw=1.0)
    for y in (90.0, -90.0):
        ax_p.axhline(y, color="r", lw=0.9, ls="--")
    ax_p.text(f[0], 92, "passivity limit ±90°", color="r", fontsize=8, va="bottom")
    ax_m.set_ylabel("|Z_DOB|  [dB re 1 N·m·s/rad]")
    ax_p.set_ylabel("phase of Z_DOB  [deg]")
    ax_m.legend(fontsize=9)
    _bode_axes(ax_m, ax_p)
    extra = (
        f"; dashed: with T_i={act.ti * 1e3:g} ms, T_o={act.to * 1e3:g} ms"
        if delays and act.has_delays
        else ""
    )
    which = (
        "the paper's corrected gains"
        if gains is None
        else f"K_P = {float(gains.kp):.4g}, K_D = {float(gains.kd):.4g} s"
    )
    ax_m.set_title(
        f"continuous model of the apparent impedance, delay-free (solid){extra}\n"
        f"{which}; (ω_d, ζ_d, ω_q) = ({bandwidth_hz:g} Hz, {damping:g}, {q.cutoff_hz:g} Hz)",
        fontsize=10,
    )
    return finish(fig, path)


def alpha_map_data(
    jm_bm: RealSequence,
    bandwidths_hz: RealSequence,
    dampings: RealSequence,
    q: DobFilter | None = None,
    actuator: Actuator | None = None,
) -> tuple[np.ndarray, str]:
    """Certified α_max on the grid, shape (len(jm_bm), len(bandwidths), len(dampings)).

    Computed by the sweep engine (:func:`sea_design.sweep`); NaN where the
    demand is infeasible for ``actuator``'s natural frequency (default
    Table I). Returns the array and the name of the engine used.
    """
    q = q or DobFilter(10.0)
    act = (actuator or Actuator.symbitron()).without_delays()
    ds = sweep(jm_bm, bandwidths_hz, dampings, q.cutoff_hz, q.damping, actuator=act)
    a = ds["alpha_max"].values.astype(float)
    return np.where(ds["feasible"].values.astype(bool), a, np.nan), "sea_design.sweep"


def plot_alpha_map(
    jm_bm: RealSequence | None = None,
    bandwidths_hz: RealSequence = (20.0, 30.0, 40.0, 50.0),
    dampings: RealSequence = (0.7, 1.0, 1.3),
    q: DobFilter | None = None,
    *,
    actuator: Actuator | None = None,
    path: str | Path | None = None,
) -> Any:
    """Fig. 6: certified α_max over j_m/b_m, one panel per ζ_d, one line per ω_d.

    The vertical line marks ``actuator`` (default Table I, j_m/b_m = 0.5 s).
    """
    act = actuator or Actuator.symbitron()
    r = np.geomspace(0.02, 2.0, 25) if jm_bm is None else np.asarray(jm_bm, float)
    data, engine = alpha_map_data(r, bandwidths_hz, dampings, q, act)
    q = q or DobFilter(10.0)
    plt = pyplot()
    fig, axes = plt.subplots(
        1,
        len(dampings),
        figsize=(4.0 * len(dampings) + 1, 4.0),
        sharey=True,
        squeeze=False,
        constrained_layout=True,
    )
    for k, (ax, zd) in enumerate(zip(axes[0], dampings)):
        for j, (wd, col) in enumerate(zip(bandwidths_hz, _colors(len(bandwidths_hz)))):
            ax.plot(r, data[:, j, k], "o-", ms=3, color=col, label=f"ω_d = {wd:g} Hz")
        ax.axvline(act.jm_bm, color="r", lw=0.9, ls="--")
        ax.text(act.jm_bm, 0.02, " Table I", color="r", fontsize=8)
        ax.set_xscale("log")
        ax.set_ylim(0.0, 1.05)
        ax.set_title(f"ζ_d = {zd:g}")
        ax.set_xlabel("j_m / b_m  [s]")
        ax.grid(True, which="both", alpha=0.35)
    axes[0, 0].set_ylabel("certified α_max  [-]")
    axes[0, -1].legend(fontsize=8)
    fig.suptitle(
        f"maximal passive DOB gain (eq. 28, ω_q = {q.cutoff_hz:g} Hz; {engine})", fontsize=10
    )
    return finish(fig, path)
