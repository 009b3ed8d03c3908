"""``sea-design design``: tune, certify, simulate, plot and export one controller.

The pipeline itself is :mod:`sea_design.pipeline`; this module parses and prints.
The output folder may be reused if it holds a previous ``sea-design design``
result; any other non-empty folder needs ``--force``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from ..model.gains import DobFilter
from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    add_design_flags,
    add_dob_flags,
    number,
    positive_number,
    print_table,
    quantity,
)

__all__ = ["register", "run", "print_methods"]


def print_methods(m: dict) -> None:
    """The paper's (corrected) and the implemented gains side by side (on the implemented loop)."""
    cols = [
        ("paper (corrected)", m.get("corrected", {})),
        ("implemented", m.get("implemented", {})),
    ]

    def cell(d: dict, key: str, fmt: str) -> str:
        v = d.get(key)
        return "-" if v is None else format(v, fmt)

    rows = [
        ("K_P", "kp", ".6g", "-"),
        ("K_D", "kd", ".6g", "s"),
        ("alpha", "alpha", ".4g", "-"),
        ("bandwidth", "bandwidth_hz", ".4g", "Hz (implemented loop)"),
        ("peak", "peak_db", "+.3f", "dB"),
        ("stable", "stable", "", "exact Schur-Cohn"),
    ]
    w = max(len(c[0]) for c in cols)
    print(f"  {'gains side by side':<12}  " + "  ".join(f"{c[0]:>{w}}" for c in cols))
    for name, key, fmt, unit in rows:
        vals = []
        for _, d in cols:
            vals.append(cell(d, key, fmt) if d.get("feasible") else "refused")
        print(f"  {name:<18}  " + "  ".join(f"{v:>{w}}" for v in vals) + f"  {unit}")
    for label, d in cols:
        if not d.get("feasible", True):
            print(f"  {label}: {d.get('reason')}")


def _fmt_alpha(entry: dict) -> str:
    a = entry.get("alpha_max")
    return f"{a:.6g}" if a is not None else f"none ({entry.get('alpha_status')})"


def _progress():
    t0 = time.perf_counter()

    def say(i: int, n: int, what: str) -> None:
        print(f"[{i}/{n} {time.perf_counter() - t0:5.1f} s] {what}", file=sys.stderr, flush=True)

    return say


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "design",
        help="tune, certify, simulate, plot and export one design",
        description="The whole pipeline for one actuator and demand: PD tuning, "
        "certified alpha_max, discrete controller, virtual-bench "
        "step and identification, figures, design.json and the C "
        "export, into -o DIR (default ./sea-design-out).",
    )
    add_actuator_flags(p)
    add_design_flags(
        p, wd_required=False, wd_default=30.0, zd_default=1.0, method_default="implemented"
    )
    add_dob_flags(p, wq_required=False)
    p.add_argument(
        "--alpha",
        type=number,
        default=None,
        help="DOB gain in [0, 1] (default: the certified delay-free alpha_max; with "
        "--method implemented the fixed point alpha = alpha_max(gains))",
    )
    p.add_argument("--rate", type=quantity("rate"), default=1000.0, help="control rate, Hz (1000)")
    p.add_argument(
        "--d-filter-hz",
        type=quantity("frequency"),
        default=None,
        help="D-filter cutoff, Hz (default of sea_design.discrete; the implemented "
        "tuning tunes for it)",
    )
    p.add_argument("--step-amplitude", type=quantity("torque"), default=70.0, help="step, N*m (70)")
    p.add_argument(
        "--step-filter-hz",
        type=quantity("frequency"),
        default=20.0,
        help="step low-pass corner, Hz (20)",
    )
    p.add_argument(
        "--periods",
        type=positive_number,
        default=10.0,
        help="periods per identification sine (10; >= 2.25)",
    )
    p.add_argument(
        "--allow-nonpassive",
        action="store_true",
        help="accept an alpha certified non-passive (delay-free)",
    )
    p.add_argument(
        "--passivity-layer",
        action="store_true",
        help="export and simulate the runtime passivity layer (PREFIX_step_pc; defaults of "
        "export-c --passivity-layer), see docs/passivity_layer.md",
    )
    p.add_argument("--force", action="store_true", help="write into any non-empty folder")
    p.add_argument(
        "-o",
        "--output",
        default="sea-design-out",
        metavar="DIR",
        help="output folder (default ./sea-design-out)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    add_allow_large_flag(p)
    p.add_argument(
        "--config",
        metavar="ROBOT.toml",
        default=None,
        help="design every joint of a robot file (one [joint.NAME] table per joint): one "
        "folder per joint, one C library, index.html; the design flags come from the file",
    )
    p.set_defaults(run=run)


def _deployed_rows(im: dict) -> list[tuple[str, str, str]]:
    """The deployed loop's certificate: verdict, b*, delay margin, human contact."""
    if im.get("status") != "ok":
        return [("deployed loop", im.get("status", "not computed"), "")]
    w = im.get("witness") or {}
    verdict = "passive" if im["passive"] else "not passive"
    why = f"{w.get('kind', '')} witness at {w.get('omega', float('nan')):.4g} rad/s" if w else ""
    mg = im.get("delay_margin") or {}
    dm = im.get("delay_margin_s")
    cs = im.get("coupled_stability", {})
    fh = im["env_damping_needed_first_harmonic"]
    return [
        ("deployed loop", verdict, f"sampled, with delays ({why})" if why else "sampled"),
        (
            "b* (env damping needed)",
            f"{im['env_damping_needed']:.4g}",
            f"N*m*s/rad, proven (first harmonic alone: {fh:.3g})",
        ),
        (
            "delay margin",
            f"{dm * 1e3:.3g}" if dm is not None else "none",
            f"ms with b >= {mg.get('env_damping', 0):g} N*m*s/rad",
        ),
        ("human contact", cs.get("verdict", "-"), cs.get("family", {}).get("name", "")),
    ]


def run(a: argparse.Namespace) -> int:
    if a.config is not None:
        from .design_robot import run_robot

        return run_robot(a)
    if a.periods < 2.25:
        raise UsageError(
            "sea-design design: --periods must be >= 2.25 (the first period and "
            "the last quarter are dropped)"
        )
    from ..pipeline import build_design, check_design_budget, check_design_dir, write_design

    out = Path(a.output)
    check_design_dir(out, a.force)
    check_design_budget(a.rate, a.periods, field="rate")
    act = actuator_from_args(a)
    r = build_design(
        act,
        a.wd,
        a.zd,
        DobFilter(a.wq, a.zq),
        rate_hz=a.rate,
        alpha=a.alpha,
        d_filter_hz=a.d_filter_hz,
        method=a.method,
        solver=a.solver,
        allow_nonpassive=a.allow_nonpassive,
        peak_db=a.peak_db,
        step_amplitude=a.step_amplitude,
        step_filter_hz=a.step_filter_hz,
        periods=a.periods,
        progress=None if a.quiet else _progress(),
        passivity_layer=True if a.passivity_layer else None,
    )
    write_design(r, out)
    s = r.summary
    dl = s["alpha_max_delayed"]
    if dl.get("status") != "ok":
        dl_txt = dl["status"]
    elif dl.get("certificate", {}).get("no_alpha_passive"):
        dl_txt = "none (not passive for any alpha)"
    elif dl.get("alpha_max") is None:
        dl_txt = f"none ({dl.get('alpha_status')})"
    else:
        dl_txt = f"{dl['alpha_max']:.6g}"
    st, ti = s["step"], s["torque_identification"]
    bw = ti["bandwidth_hz"]
    ts = st["settling_time_s"]
    print_table(
        [
            ("K_P", f"{s['gains']['kp']:.6g}", "-"),
            ("K_D", f"{s['gains']['kd']:.6g}", "s"),
            (
                "alpha_max (delay-free)",
                _fmt_alpha(s["alpha_max_delay_free"]),
                "certified, eq. (28)",
            ),
            ("alpha_max (with delays)", dl_txt, "eq. (7), T_i/T_o + D filter"),
            ("alpha used", f"{s['alpha']['value']:.6g}", s["alpha"]["source"]),
            *_deployed_rows(s.get("implemented_loop", {})),
            ("step overshoot", f"{st['overshoot_pct']:.2f}", "%"),
            (
                "step 2% settling",
                f"{ts * 1e3:.1f}" if ts is not None and math.isfinite(ts) else "never",
                "ms",
            ),
            ("identified bandwidth", f"{bw:.4g}" if bw is not None else "> 60", "Hz (-3 dB, sim)"),
            (
                "model bandwidth",
                f"{ti['model_bandwidth_hz_delay_free']:.4g}",
                "Hz (delay-free eq. 4/6)",
            ),
            (
                "impedance max phase",
                f"{s['impedance_identification']['max_phase_deg']:.1f}",
                "deg (sim; > 90: not passive)",
            ),
            ("C export", "c/" if r.c_files is not None else "skipped", ""),
            (
                "passivity layer",
                "on" if s.get("passivity_layer") else "off",
                "PREFIX_step_pc, simulated" if s.get("passivity_layer") else "",
            ),
        ],
        title=f"sea-design design -> {out}/ (method {s['gains']['method']})",
    )
    print_methods(s["methods"])
    print(f"  {actuator_line(act)}")
    for note in r.notes:
        print(f"note: {note}")
    return 0
