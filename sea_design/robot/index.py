"""``index.html`` of a robot: the joints side by side, from their typed design results.

The rows are read off each joint's :class:`~sea_design.design_result.DesignResult`
through the same headline the terminal and the joint's report show
(:func:`sea_design.report.content.headline`): the deployed loop's
certificate first, and a joint unstable against its contact in red. Two
overlay figures (torque Bode, identified impedance) are drawn by
:func:`sea_design.plotting.plot_identification` and embedded as SVG.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .._outputs import write_text
from ..design_result import DesignResult
from ..plotting import plot_identification
from ..report.content import format_value, headline, robust_headline, versions
from ..report.figures import Figure, data_uri, svg_text
from ..report.html import file_entries, html_environment

__all__ = ["INDEX_NAME", "comparison_rows", "index_figures", "render_index", "write_index"]

#: File name of the robot's page.
INDEX_NAME = "index.html"


def _row(label: str, cells: list[str], *, group: str = "", status: list[bool | None] | None = None):
    return {"label": label, "cells": cells, "group": group, "status": status or [None] * len(cells)}


def comparison_rows(results: Sequence[DesignResult]) -> list[dict[str, Any]]:
    """The rows of the comparison table: ``{label, group, cells, status}``, one cell per joint.

    The deployed loop's certificate (verdict, b*, delay margin, contact) comes
    first, then, when a joint is designed for a box, the certificate over its box
    (:func:`_robust_rows`); a joint that is unstable against its contact, or needs
    more damping than the contact brings, is marked ✗ (red).
    """
    v = format_value
    heads = [headline(r) for r in results]
    deployed = [r.certificates.deployed_loop for r in results]
    rows = [
        _row(
            "verdict on its own (B = 0)",
            [h.verdict_line for h in heads],
            group="The deployed controller, on the loop that runs",
            status=[True if c.passive else None for c in deployed],
        ),
        _row(
            "b*: environment damping needed",
            [h.b_star_bracket for h in heads],
            group="The deployed controller, on the loop that runs",
            status=[False if c.needs_more_than_contact else None for c in deployed],
        ),
        _row(
            "delay margin with the contact's least damping",
            [f"{h.delay_margin} (b ≥ {h.contact_damping_text})" for h in heads],
            group="The deployed controller, on the loop that runs",
            status=[
                None
                if c.delay_margin_s is None or c.total_delay_s is None
                else c.delay_margin_s >= c.total_delay_s
                for c in deployed
            ],
        ),
        _row(
            "contact stability",
            [f"{h.contact_family}: {h.contact}" for h in heads],
            group="The deployed controller, on the loop that runs",
            status=[h.contact_stable for h in heads],
        ),
        *_robust_rows(results),
        _row("demanded", [v(r.demands.wd_hz, "Hz") for r in results], group="Bandwidth"),
        _row(
            "reached on the bench (−3 dB)",
            [h.bandwidth for h in heads],
            group="Bandwidth",
            status=[
                r.bench.bandwidth_hz is not None
                and abs(r.bench.bandwidth_hz / r.demands.wd_hz - 1.0) <= 0.03
                for r in results
            ],
        ),
        _row("peak of τ_k/τ_d (bench)", [h.peak for h in heads], group="Bandwidth"),
        _row(
            "sampled model",
            [v(r.bench.model_bandwidth_hz, "Hz") for r in results],
            group="Bandwidth",
        ),
        _row(
            "same gains, delay-free continuous model (context)",
            [v(r.bench.delay_free_bandwidth_hz, "Hz") for r in results],
            group="Bandwidth",
        ),
        _row(
            "tuning",
            [r.deployed.method for r in results],
            group="Deployed gains",
        ),
        _row(
            "K_P, K_D [s]",
            [f"{h.kp}, {h.kd}" for h in heads],
            group="Deployed gains",
        ),
        _row(
            "α",
            [f"{h.alpha} ({r.deployed.alpha_source})" for h, r in zip(heads, results)],
            group="Deployed gains",
            status=[r.certificates.alpha_passive_delay_free for r in results],
        ),
        _row(
            "the paper's corrected gains on the loop that runs",
            [
                f"K_P {r.paper.kp:.5g}, K_D {r.paper.kd:.5g} s: {v(r.paper.bandwidth_hz, 'Hz')}, "
                f"{r.paper.peak_db:+.2f} dB"
                if r.paper.feasible
                and r.paper.kp is not None
                and r.paper.kd is not None
                and r.paper.peak_db is not None
                else f"refused: {r.paper.reason}"
                for r in results
            ],
            group="Deployed gains",
        ),
        _row(
            "α_max, delay-free model (context)",
            [v(r.certificates.delay_free.alpha) for r in results],
            group="Deployed gains",
        ),
        _row("j_m", [v(r.actuator.jm, "kg·m²") for r in results], group="Actuator"),
        _row("b_m", [v(r.actuator.bm, "N·m·s/rad") for r in results], group="Actuator"),
        _row("k", [v(r.actuator.k, "N·m/rad") for r in results], group="Actuator"),
        _row(
            "T_i, T_o",
            [f"{v(r.actuator.ti, 's')}, {v(r.actuator.to, 's')}" for r in results],
            group="Actuator",
        ),
        _row("τ_max", [v(r.actuator.tau_max, "N·m") for r in results], group="Actuator"),
        _row(
            "ω_d, ζ_d",
            [f"{v(r.demands.wd_hz, 'Hz')}, {v(r.demands.zd)}" for r in results],
            group="Demands",
        ),
        _row(
            "ω_q, ζ_q",
            [f"{v(r.demands.wq_hz, 'Hz')}, {v(r.demands.zq)}" for r in results],
            group="Demands",
        ),
        _row("rate", [v(r.demands.rate_hz, "Hz") for r in results], group="Demands"),
        _row(
            "step overshoot",
            [f"{r.bench.step.overshoot_pct:.2f} %" for r in results],
            group="Step",
        ),
        _row("2 % settling", [v(r.bench.step.settling_time_s, "s") for r in results], group="Step"),
        _row(
            "samples at τ_max",
            [f"{100 * r.bench.step.saturation_fraction:.1f} %" for r in results],
            group="Step",
        ),
        _row(
            "warnings that need action",
            [str(r.n_action) for r in results],
            group="Warnings",
            status=[r.n_action == 0 for r in results],
        ),
    ]
    return rows


#: The cell of a joint designed for its nominal plant, in the rows of the robust ones.
NOMINAL_CELL = "— (designed for the nominal plant)"


def _robust_rows(results: Sequence[DesignResult]) -> list[dict[str, Any]]:
    """The rows of the joints designed for a box (none when no joint is): the box, the
    robust b*, delay margin and contact verdict for every plant and delay of the box, and
    how the gains were tuned (:func:`~sea_design.report.content.robust_headline`)."""
    heads = [robust_headline(r) for r in results]
    if all(h is None for h in heads):
        return []
    group = "The deployed controller over its box (every plant and delay)"

    def cells(text) -> list[str]:
        return [NOMINAL_CELL if h is None else text(h) if h.ok else f"failed: {h.error}"
                for h in heads]  # fmt: skip

    return [
        _row("the box", cells(lambda h: f"{h.box} ({h.source})"), group=group),
        _row(
            "robust b*: damping needed by every plant",
            cells(lambda h: f"{h.b_star_bracket}; worst plant {h.witness}"),
            group=group,
            status=[
                None if h is None else False if not h.ok or h.needs_more_than_contact else None
                for h in heads
            ],
        ),
        _row(
            "robust delay margin with the contact's least damping",
            cells(lambda h: f"{h.delay_margin} (b ≥ {h.contact_damping_text})"),
            group=group,
        ),
        _row(
            "contact stability, whole box",
            cells(lambda h: f"{h.contact_family}: {h.contact}"),
            group=group,
            status=[None if h is None else h.contact_stable if h.ok else False for h in heads],
        ),
        _row("gains", cells(lambda h: h.tuned), group=group),
    ]


def index_figures(r: Any) -> list[Figure]:
    """Torque Bode and identified impedance of every joint, overlaid."""
    label = lambda fr, name: dataclasses.replace(fr, label=name)
    torque = [label(j.run.torque, j.spec.name) for j in r.joints]
    models = [j.run.models["torque"] for j in r.joints]
    fig = plot_identification(
        torque,
        models,
        logx=True,
        title="torque transfer τ_k/τ_d of every joint (markers: bench, lines: sampled model)",
    )
    imped = [label(j.run.impedance, j.spec.name) for j in r.joints]
    zmod = [j.run.models["impedance"] for j in r.joints]
    fig_z = plot_identification(
        imped,
        zmod,
        title="apparent impedance of every joint at its α (markers: bench, lines: sampled model)",
    )
    return [
        Figure(
            "torque",
            "Torque transfer of every joint",
            "Log frequency axis; dashed black: −3 dB.",
            data_uri(svg_text(fig)),
        ),
        Figure(
            "impedance",
            "Apparent impedance of every joint",
            "Red dashed: ±90°, the passivity limit of the phase.",
            data_uri(svg_text(fig_z)),
        ),
    ]


def render_index(
    r: Any,
    *,
    files: Sequence[dict[str, Any]] = (),
    command: str = "",
    figures: Sequence[Figure] | None = None,
) -> str:
    """The HTML text of ``index.html``."""
    results = [j.run.result for j in r.joints]
    joints = []
    for j, res in zip(r.joints, results):
        h = headline(res)
        c = res.certificates.deployed_loop
        joints.append(
            {
                "name": j.spec.name,
                "prefix": j.spec.prefix,
                "actuator": j.spec.actuator_source,
                "warnings": list(res.warnings),
                "n_action": res.n_action,
                "h": h,
                "rh": robust_headline(res),
                "unstable": h.contact_stable is False,
                "needs_more": c.needs_more_than_contact,
            }
        )
    # the warnings as a matrix: one row per distinct finding, one column per joint
    titles = dict.fromkeys(
        (w.severity, w.title)
        for sev in ("action", "caution")
        for j in joints
        for w in j["warnings"]
        if w.severity == sev
    )
    matrix = [
        {
            "severity": sev,
            "title": title,
            "cells": [any(w.title == title for w in j["warnings"]) for j in joints],
        }
        for sev, title in titles
    ]
    ctx = {
        "title": f"{r.config.name}: {len(r.joints)} joints",
        "matrix": matrix,
        "robot": r.config.name,
        "config": r.config,
        "joints": joints,
        "rows": comparison_rows(results),
        "figures": index_figures(r) if figures is None else list(figures),
        "files": list(files),
        "command": command,
        "versions": versions(),
    }
    return str(html_environment().get_template("robot_index.html.j2").render(**ctx))


def write_index(
    r: Any,
    out_dir: str | Path,
    written: Sequence[Path],
    *,
    command: str = "",
    manifest: dict[str, str] | None = None,
) -> Path:
    """Write ``index.html`` into ``out_dir``, listing the library files of ``written``.

    ``manifest``: {file in ``c/``: sha256} the library recorded (its design.json).
    """
    out = Path(out_dir)
    lib = [p for p in written if p.parent == out / "c"]
    rows = file_entries(out, lib, manifest)
    return write_text(out / INDEX_NAME, render_index(r, files=rows, command=command))
