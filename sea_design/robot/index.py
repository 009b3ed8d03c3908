"""``index.html`` of a robot: the joints side by side, from their design summaries.

Rows are read off each joint's summary the way the design report reads them
(:mod:`sea_design.report.content`): gain sets and certificates generically,
so a gain set or a certificate another module adds gets its row without a
template change. Two overlay figures (torque Bode, identified impedance) are
drawn by :func:`sea_design.plotting.plot_identification` and embedded as SVG.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..report.content import (
    certificate_records,
    design_warnings,
    format_value,
    gain_sets,
    versions,
)
from ..report.figures import Figure, data_uri, svg_text
from ..report.html import file_entries, html_environment, run_certificates

__all__ = ["INDEX_NAME", "comparison_rows", "index_figures", "render_index", "write_index"]

#: File name of the robot's page.
INDEX_NAME = "index.html"


def _row(label: str, cells: list[str], *, group: str = "", status: list[bool | None] | None = None):
    return {"label": label, "cells": cells, "group": group, "status": status or [None] * len(cells)}


def comparison_rows(
    summaries: Sequence[dict[str, Any]], records: Sequence[Sequence[Any]] | None = None
) -> list[dict[str, Any]]:
    """The rows of the comparison table: ``{label, group, cells, status}``, one cell per joint.

    ``records``: the certificate records per joint (default: those of the summaries).
    """
    v = format_value
    rows = []
    get = lambda path, unit="": [v(_dig(s, path), unit) for s in summaries]
    rows += [
        _row("j_m", get("actuator.jm", "kg·m²"), group="Actuator"),
        _row("b_m", get("actuator.bm", "N·m·s/rad"), group="Actuator"),
        _row("k", get("actuator.k", "N·m/rad"), group="Actuator"),
        _row(
            "T_i, T_o",
            [
                f"{v(_dig(s, 'actuator.ti'), 's')}, {v(_dig(s, 'actuator.to'), 's')}"
                for s in summaries
            ],
            group="Actuator",
        ),
        _row("τ_max", get("actuator.tau_max", "N·m"), group="Actuator"),
        _row(
            "ω_d, ζ_d",
            [f"{v(_dig(s, 'demands.wd_hz'), 'Hz')}, {v(_dig(s, 'demands.zd'))}" for s in summaries],
            group="Demands",
        ),
        _row(
            "ω_q, ζ_q",
            [f"{v(_dig(s, 'demands.wq_hz'), 'Hz')}, {v(_dig(s, 'demands.zq'))}" for s in summaries],
            group="Demands",
        ),
        _row("rate", get("demands.rate_hz", "Hz"), group="Demands"),
    ]
    # gain sets, by name, in order of first appearance
    sets = [{g.name: g for g in gain_sets(s)} for s in summaries]
    for name in dict.fromkeys(n for gs in sets for n in gs):
        rows.append(
            _row(
                f"K_P, K_D [s] ({name})",
                [f"{v(gs[name].kp)}, {v(gs[name].kd)}" if name in gs else "—" for gs in sets],
                group="Gains",
            )
        )
    rows.append(
        _row(
            "α used",
            [f"{v(_dig(s, 'alpha.value'))} ({_dig(s, 'alpha.source')})" for s in summaries],
            group="Gains",
            status=[_dig(s, "alpha.passive_delay_free") for s in summaries],
        )
    )
    # certificates, by title
    if records is None:
        records = [certificate_records(s) for s in summaries]
    recs = [{r.title: r for r in rs} for rs in records]
    for title in dict.fromkeys(t for rs in recs for t in rs):
        cells: list[str] = []
        status: list[bool | None] = []
        for rs in recs:
            r = rs.get(title)
            if r is None:
                cells.append("—")
                status.append(None)
                continue
            margins = [
                f"{lab} = {val}"
                for lab, val in r.short_margins
                if not (lab == "α_max" and r.verdict.startswith(("α_max", "not passive for any")))
            ]
            cells.append(r.verdict + (f"; {', '.join(margins)}" if margins else ""))
            status.append(r.ok)
        rows.append(_row(title, cells, group="Certificates", status=status))
    bw = []
    for s in summaries:
        ti = s.get("torque_identification", {})
        b = ti.get("bandwidth_hz")
        top = max(ti.get("frequencies_hz") or [0.0])
        bw.append(v(b, "Hz") if b is not None else f"> {top:g} Hz")
    rows += [
        _row("demanded", get("demands.wd_hz", "Hz"), group="Bandwidth"),
        _row("reached on the bench (−3 dB)", bw, group="Bandwidth"),
        _row(
            "sampled model",
            get("torque_identification.model_bandwidth_hz_sampled", "Hz"),
            group="Bandwidth",
        ),
        _row(
            "delay-free model",
            get("torque_identification.model_bandwidth_hz_delay_free", "Hz"),
            group="Bandwidth",
        ),
        _row("peak of τ_k/τ_d", get("torque_identification.peak_db", "dB"), group="Bandwidth"),
        _row(
            "step overshoot",
            [f"{_dig(s, 'step.overshoot_pct'):.2f} %" for s in summaries],
            group="Step",
        ),
        _row("2 % settling", get("step.settling_time_s", "s"), group="Step"),
        _row(
            "samples at τ_max",
            [f"{100 * _dig(s, 'step.saturation_fraction'):.1f} %" for s in summaries],
            group="Step",
        ),
        _row(
            "impedance max phase (bench)",
            [f"{_dig(s, 'impedance_identification.max_phase_deg'):.1f}°" for s in summaries],
            group="Passivity margins",
            status=[_dig(s, "impedance_identification.max_phase_deg") <= 90.0 for s in summaries],
        ),
    ]
    warn = [design_warnings(s) for s in summaries]
    rows.append(
        _row(
            "warnings that need action",
            [str(sum(w.severity == "action" for w in ws)) for ws in warn],
            group="Warnings",
            status=[not any(w.severity == "action" for w in ws) for ws in warn],
        )
    )
    return rows


def _dig(d: Any, path: str) -> Any:
    for part in path.split("."):
        if not isinstance(d, dict):
            return None
        d = d.get(part)
    return d


def index_figures(r: Any) -> list[Figure]:
    """Torque Bode and identified impedance of every joint, overlaid."""
    from ..plotting import plot_identification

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
    summaries = [j.run.summary for j in r.joints]
    joints = []
    for j in r.joints:
        ws = design_warnings(j.run.summary)
        joints.append(
            {
                "name": j.spec.name,
                "prefix": j.spec.prefix,
                "actuator": j.spec.actuator_source,
                "warnings": ws,
                "n_action": sum(w.severity == "action" for w in ws),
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
        "rows": comparison_rows(summaries, [run_certificates(j.run) for j in r.joints]),
        "figures": index_figures(r) if figures is None else list(figures),
        "files": list(files),
        "command": command,
        "versions": versions(),
        "generated": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
    }
    return str(html_environment().get_template("robot_index.html.j2").render(**ctx))


def write_index(r: Any, out_dir: str | Path, written: Sequence[Path], *, command: str = "") -> Path:
    """Write ``index.html`` into ``out_dir``, listing the library files of ``written``."""
    out = Path(out_dir)
    lib = [p for p in written if p.parent == out / "c"]
    import json

    manifest = json.loads((out / "c" / "design.json").read_text(encoding="utf-8")).get("files")
    rows = file_entries(out, lib, manifest)
    path = out / INDEX_NAME
    path.write_text(render_index(r, files=rows, command=command), encoding="utf-8", newline="\n")
    return path
