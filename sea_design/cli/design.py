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
    add_actuator_flags,
    add_design_flags,
    add_dob_flags,
    number,
    positive_number,
    print_table,
)

__all__ = ["register", "run"]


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
    add_actuator_flags(p, delays_default=True)
    add_design_flags(p, wd_required=False, wd_default=30.0, zd_default=1.0)
    add_dob_flags(p, wq_required=False)
    p.add_argument(
        "--alpha",
        type=number,
        default=None,
        help="DOB gain in [0, 1] (default: the certified delay-free alpha_max)",
    )
    p.add_argument("--rate", type=positive_number, default=1000.0, help="control rate, Hz (1000)")
    p.add_argument(
        "--d-filter-hz",
        type=positive_number,
        default=None,
        help="D-filter cutoff, Hz (default of sea_design.discrete)",
    )
    p.add_argument("--step-amplitude", type=number, default=70.0, help="step, N*m (70)")
    p.add_argument(
        "--step-filter-hz", type=positive_number, default=20.0, help="step low-pass corner, Hz (20)"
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
    p.add_argument("--force", action="store_true", help="write into any non-empty folder")
    p.add_argument(
        "-o",
        "--output",
        default="sea-design-out",
        metavar="DIR",
        help="output folder (default ./sea-design-out)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p.add_argument(
        "--config",
        metavar="ROBOT.toml",
        default=None,
        help="design every joint of a robot file (one [joint.NAME] table per joint): one "
        "folder per joint, one C library, index.html; the design flags come from the file",
    )
    p.set_defaults(run=run)


def run(a: argparse.Namespace) -> int:
    if a.config is not None:
        from .design_robot import run_robot

        return run_robot(a)
    if a.periods < 2.25:
        raise UsageError(
            "sea-design design: --periods must be >= 2.25 (the first period and "
            "the last quarter are dropped)"
        )
    from ..pipeline import build_design, check_design_dir, write_design

    out = Path(a.output)
    check_design_dir(out, a.force)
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
        step_amplitude=a.step_amplitude,
        step_filter_hz=a.step_filter_hz,
        periods=a.periods,
        progress=None if a.quiet else _progress(),
    )
    write_design(r, out)
    s = r.summary
    dl = s["alpha_max_delayed"]
    if dl.get("status") != "ok":
        dl_txt = dl["status"]
    elif dl.get("certificate", {}).get("no_alpha_passive"):
        dl_txt = "none (not passive for any alpha)"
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
                f"{s['alpha_max_delay_free']['alpha_max']:.6g}",
                "certified, eq. (28)",
            ),
            ("alpha_max (with delays)", dl_txt, "eq. (7), T_i/T_o + D filter"),
            ("alpha used", f"{s['alpha']['value']:.6g}", s["alpha"]["source"]),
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
        ],
        title=f"sea-design design -> {out}/",
    )
    for note in r.notes:
        print(f"note: {note}")
    return 0
