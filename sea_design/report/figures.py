"""The report's figures: the plotting functions of :mod:`sea_design.plotting`, as SVG in memory.

Every figure is drawn by the same function that writes the PNG files of
``sea-design design``, then annotated for the reviewer (the demanded bandwidth
on the torque Bode, the delay-free model for comparison) and serialized to SVG
without touching the disk; the page embeds it as a ``data:`` URI, so it needs
no network and no other file.
"""

from __future__ import annotations

import base64
import io
from dataclasses import dataclass
from typing import Any

from ..plotting import plot_identification, plot_impedance, plot_step, pyplot

__all__ = ["Figure", "svg_text", "data_uri", "design_figures", "torque_bode"]


@dataclass(frozen=True)
class Figure:
    """An embedded figure: ``uri`` is ``data:image/svg+xml;base64,...``."""

    key: str
    title: str
    caption: str
    uri: str


def svg_text(fig: Any) -> str:
    """The SVG text of a matplotlib figure (closed afterwards); reproducible (no date)."""
    import matplotlib

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.hashsalt": "sea-design", "svg.fonttype": "path"}):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    pyplot().close(fig)
    return buf.getvalue()


def data_uri(svg: str) -> str:
    """``data:image/svg+xml;base64,...`` of an SVG text."""
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode("utf-8")).decode("ascii")


def _mark_bandwidth(fig: Any, demanded_hz: float, free: Any | None) -> None:
    ax_m, ax_p = fig.axes[:2]
    if free is not None:
        ax_m.plot(
            free.frequencies_hz,
            free.magnitude_db,
            ":",
            color="0.35",
            lw=1.4,
            label=f"same gains, delay-free continuous model (−3 dB at {free.bandwidth_hz:.4g} Hz)",
        )
        ax_p.plot(free.frequencies_hz, free.phase_deg, ":", color="0.35", lw=1.4)
    for ax in (ax_m, ax_p):
        ax.axvline(demanded_hz, color="tab:green", lw=1.2, ls="-.")
    ax_m.text(
        demanded_hz,
        ax_m.get_ylim()[1],
        f" demanded ω_d = {demanded_hz:g} Hz",
        color="tab:green",
        fontsize=8,
        va="top",
        ha="left",
        bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0},
    )
    from matplotlib.lines import Line2D

    handles, labels = ax_m.get_legend_handles_labels()
    colour = handles[0].get_color() if handles else "k"
    handles.insert(1, Line2D([], [], color=colour, lw=1.2))
    labels.insert(1, "sampled model (ZOH, delays, D filter)")
    ax_m.legend(handles, labels, fontsize=8, loc="lower left")


def torque_bode(run: Any) -> Any:
    """The torque Bode of a :class:`~sea_design.pipeline.DesignRun`: log frequency axis,
    the demanded bandwidth marked, the delay-free model dotted."""
    fig = plot_identification([run.torque], [run.models["torque"]], logx=True)
    _mark_bandwidth(fig, run.result.demands.wd_hz, run.models.get("torque_free"))
    return fig


def design_figures(run: Any) -> list[Figure]:
    """The four figures of the report of a :class:`~sea_design.pipeline.DesignRun`.

    Every curve is of the deployed gains (``run.gains``) at the deployed α.
    """
    r = run.result
    d, dep = r.demands, r.deployed
    free_bw = r.bench.delay_free_bandwidth_hz
    free_txt = "—" if free_bw is None else f"{free_bw:.4g} Hz"
    figs = [
        Figure(
            "torque_bode",
            "Torque transfer τ_k/τ_d of the deployed controller",
            "Markers: stepped sines on the virtual bench (exact ZOH plant, the exported "
            "controller, the actuator's delays). Solid: the sampled model of the loop that runs. "
            f"Dotted: the same gains on the delay-free continuous model with an ideal PD (the "
            f"paper's model), for context: it is 3 dB down at {free_txt}, because these gains "
            "were tuned for the loop that runs, whose delays and D filter raise the bandwidth. "
            "Dashed black: −3 dB. Green: the demanded bandwidth."
            if dep.method == "implemented"
            else "Markers: stepped sines on the virtual bench (exact ZOH plant, the exported "
            "controller, the actuator's delays). Solid: the sampled model of the loop that runs. "
            f"Dotted: the delay-free continuous model the gains were tuned on (−3 dB at "
            f"{free_txt}). Dashed black: −3 dB. Green: the demanded bandwidth.",
            data_uri(svg_text(torque_bode(run))),
        ),
        Figure(
            "step",
            "Locked-output step",
            f"The {d.wd_hz:g} Hz design at α = {dep.alpha:.4g}: spring torque (top) and motor "
            "torque with saturation (bottom); grey band: ±2 % settling band.",
            data_uri(svg_text(plot_step([run.step]))),
        ),
        Figure(
            "impedance",
            "Apparent impedance on the virtual bench",
            "Identified impedance Z = τ_k/(−ω_l) of the deployed controller with the DOB off "
            "(α = 0) and at the deployed α; lines: the sampled model. Red dashed: ±90°, the "
            "passivity limit of the phase.",
            data_uri(
                svg_text(
                    plot_identification(
                        [run.impedance_ref, run.impedance],
                        [run.models["impedance_ref"], run.models["impedance"]],
                    )
                )
            ),
        ),
    ]
    alphas = sorted({0.0, dep.alpha, 1.0})
    figs.append(
        Figure(
            "impedance_model",
            "Apparent impedance of the continuous model, deployed gains (eq. 28; eq. 7 dashed)",
            f"The deployed gains (K_P = {dep.kp:.4g}, K_D = {dep.kd:.4g} s) on the delay-free "
            "continuous model for α ∈ {0, deployed α, 1}; dashed: the continuous model with the "
            "actuator's delays. Context: the loop that runs is certified above. Red dashed: ±90°.",
            data_uri(
                svg_text(
                    plot_impedance(
                        run.actuator,
                        d.wd_hz,
                        d.zd,
                        run.q,
                        alphas,
                        delays=run.actuator.has_delays,
                        gains=run.gains,
                    )
                )
            ),
        )
    )
    return figs
