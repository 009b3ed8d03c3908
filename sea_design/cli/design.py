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
from types import SimpleNamespace
from typing import TYPE_CHECKING

from .._limits import MAX_JITTER_MS
from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    add_design_flags,
    add_dob_flags,
    number,
    print_table,
    quantity,
)
from ._uncertainty import (
    add_bandwidth_band_flag,
    add_delay_interval_flag,
    add_uncertainty_flag,
    box_spec,
    parse_bandwidth_band,
)
from .design_robot import run_robot

if TYPE_CHECKING:  # the CLI answers --help without importing the design stack
    from ..design_result import DesignResult, GainsOnLoop, RobustDemand
    from ..model.actuator import Actuator

__all__ = ["register", "run", "print_methods", "print_robust", "design_rows", "robust_demand"]

PROG = "sea-design design"


def print_methods(r: DesignResult) -> None:
    """The deployed and the paper's (corrected) gains side by side, on the loop that runs."""
    cols = [(f"deployed ({r.deployed.method})", r.deployed.loop), ("paper (corrected)", r.paper)]

    def cell(g: GainsOnLoop, v: object, fmt: str) -> str:
        if not g.feasible:
            return "refused"
        return "-" if v is None else format(v, fmt)

    rows = [
        ("K_P", lambda g: g.kp, ".6g", "-"),
        ("K_D", lambda g: g.kd, ".6g", "s"),
        ("alpha", lambda g: g.alpha, ".4g", "-"),
        ("bandwidth", lambda g: g.bandwidth_hz, ".4g", "Hz (loop that runs, sampled model)"),
        ("peak", lambda g: g.peak_db, "+.3f", "dB"),
        ("stable", lambda g: g.stable, "", "exact Schur-Cohn"),
    ]
    w = max(len(c[0]) for c in cols)
    print(f"  {'gains side by side':<18}  " + "  ".join(f"{c[0]:>{w}}" for c in cols))
    for name, get, fmt, unit in rows:
        vals = [cell(g, get(g), fmt) for _, g in cols]
        print(f"  {name:<18}  " + "  ".join(f"{v:>{w}}" for v in vals) + f"  {unit}")
    for label, g in cols:
        if not g.feasible:
            print(f"  {label}: {g.reason}")


def print_robust(r: DesignResult) -> None:
    """The nominal and the robust certificate of the deployed loop side by side."""
    content = _stack().report.content
    rh = content.robust_headline(r)
    if rh is None:
        return
    h = content.headline(r)
    print(f"  certificate over the box: {rh.box}")
    print(f"    box from: {rh.source}")
    print(f"    deployed gains: {rh.tuned}")
    if not rh.ok:
        print(f"    robust certificate failed: {rh.error}")
        return
    rows = [
        ("b* bracket", h.b_star_bracket, rh.b_star_bracket),
        ("worst plant", "the nominal plant", rh.witness),
        (f"delay margin (b >= {h.contact_damping_text})", h.delay_margin, rh.delay_margin),
        (h.contact_family, h.contact, rh.contact),
    ]
    w0 = max(len(x[0]) for x in rows)
    w1 = max(len(x[1]) for x in rows + [("", "nominal", "")])
    print(f"    {'':<{w0}}  {'nominal':<{w1}}  robust (every plant and delay of the box)")
    for name, nom, rob in rows:
        print(f"    {name:<{w0}}  {nom:<{w1}}  {rob}")
    print(f"    method: {rh.method}")


def design_rows(r: DesignResult) -> list[tuple[str, str, str]]:
    """The terminal table of a design: the loop that runs first, then the context."""
    h = _stack().report.content.headline(r)
    c = r.certificates.deployed_loop
    b = r.bench
    rows = [
        ("K_P", h.kp, "- (deployed)"),
        ("K_D", h.kd, "s (deployed)"),
        ("alpha", h.alpha, r.deployed.alpha_source),
    ]
    if c.ok:
        rows += [
            ("deployed loop", h.verdict, f"sampled, delays ({h.witness})" if h.witness else ""),
            ("b* (env damping needed)", h.b_star, f"proven bracket {h.b_star_bracket}"),
            ("delay margin", h.delay_margin, f"with contact b >= {h.contact_damping_text}"),
            (h.contact_family, h.contact, "coupled stability, whole family"),
        ]  # fmt: skip
    else:
        rows.append(("deployed loop", "failed", c.error))
    st = b.step
    ts = st.settling_time_s
    dl = r.certificates.delayed
    if dl.result is None:
        dl_txt = dl.status
    elif dl.none_passive:
        dl_txt = "none (not passive for any alpha)"
    elif dl.result.alpha is None:
        dl_txt = f"none ({dl.result.status})"
    else:
        dl_txt = f"{dl.result.alpha:.6g}"
    am = r.certificates.delay_free
    rows += [
        ("bandwidth (bench)", h.bandwidth, f"-3 dB, demanded {r.demands.wd_hz:g} Hz"),
        ("peak (bench)", h.peak, "|tau_k/tau_d|"),
        ("step overshoot", f"{st.overshoot_pct:.2f}", "%"),
        ("step 2% settling", f"{ts * 1e3:.1f}" if ts is not None else "never", "ms"),
        ("impedance max phase", f"{b.impedance_max_phase_deg:.1f}", "deg (bench; > 90: active)"),
        (
            "alpha_max (delay-free)",
            f"{am.alpha:.6g}" if am.alpha is not None else f"none ({am.status})",
            "context: continuous eq. (28), these gains",
        ),
        ("alpha_max (with delays)", dl_txt, "context: continuous eq. (7)"),
        (
            "delay-free bandwidth",
            f"{b.delay_free_bandwidth_hz:.4g}" if b.delay_free_bandwidth_hz is not None else "-",
            "Hz, context: these gains on the continuous delay-free model",
        ),
    ]  # fmt: skip
    return rows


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
    p.add_argument(
        "--step-amplitude", type=quantity("step_amplitude"), default=70.0, help="step, N*m (70)"
    )
    p.add_argument(
        "--step-filter-hz",
        type=quantity("frequency"),
        default=20.0,
        help="step low-pass corner, Hz (20)",
    )
    p.add_argument(
        "--periods",
        type=quantity("periods"),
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
    p.add_argument(
        "-q", "--quiet", action="store_true", help="quiet: no progress and no table (errors only)"
    )
    add_allow_large_flag(p)
    g = p.add_argument_group(
        "robust design (a box of true plants and total delays; the deployed loop certified "
        "for all of them, the implemented gains tuned for all of them)"
    )
    add_uncertainty_flag(g)
    add_delay_interval_flag(g, "the box's delay interval")
    g.add_argument(
        "--robust",
        action="store_true",
        help="take the box from --actuator FILE: its [uncertainty] table (the confidence box "
        "written by 'sea-design identify -o'), the delay interval of the fit",
    )
    g.add_argument(
        "--jitter-ms",
        type=number,
        default=None,
        metavar="J",
        help="with --robust: widen the delay interval by +-J ms of computation jitter",
    )
    add_bandwidth_band_flag(
        g,
        "with a box: the robust tuning holds the bandwidth within +-BAND of the demand "
        "on every plant (5%% or 0.05; default 5%%)",
    )
    p.add_argument(
        "--config",
        metavar="ROBOT.toml",
        default=None,
        help="design every joint of a robot file (one [joint.NAME] table per joint): one "
        "folder per joint, one C library, index.html; the design flags come from the file",
    )
    p.set_defaults(run=run)


#: The robust-design flags (refused with --config: a robot file sets its joints' boxes).
ROBUST_FLAGS = ("uncertainty", "delay_ms", "robust", "jitter_ms", "bandwidth_band")


def run(a: argparse.Namespace) -> int:
    if a.config is not None:
        given = [f for f in ROBUST_FLAGS if getattr(a, f) not in (None, False)]
        if given:
            flag = "--" + given[0].replace("_", "-")
            raise UsageError(
                f"{PROG}: {flag} cannot be combined with --config (in the robot file, a joint "
                "with robust = true is designed for its actuator's [uncertainty] box)",
                field=given[0],
            )
        return run_robot(a)
    stack = _stack()
    model, pipeline = stack.model, stack.pipeline
    out = Path(a.output)
    pipeline.check_design_dir(out, a.force)
    pipeline.check_design_budget(a.rate, a.periods, field="rate")
    act = actuator_from_args(a)
    robust = robust_demand(a, act)
    r = pipeline.build_design(
        act,
        a.wd,
        a.zd,
        model.gains.DobFilter(a.wq, a.zq),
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
        robust=robust,
    )
    pipeline.write_design(r, out)
    if a.quiet:
        return 0
    res = r.result
    print_table(
        [
            *design_rows(res),
            ("C export", "c/" if r.c_files is not None else "skipped", ""),
            (
                "passivity layer",
                "on" if res.passivity_layer else "off",
                "PREFIX_step_pc, simulated" if res.passivity_layer else "",
            ),
        ],
        title=f"sea-design design -> {out}/ (deployed gains: {res.deployed.method})",
    )
    print_methods(res)
    print_robust(res)
    print(f"  {actuator_line(act)}")
    for w in res.warnings:
        if w.severity == "action":
            print(f"action: {w.title}")
    for note in res.notes:
        print(f"note: {note}")
    return 0


def _stack() -> SimpleNamespace:
    """sea_design.model, .pipeline and .report, imported on first use (lazy: keeps --help
    free of the design stack)."""
    from .. import model, pipeline, report

    return SimpleNamespace(model=model, pipeline=pipeline, report=report)


def robust_demand(a: argparse.Namespace, act: Actuator) -> RobustDemand | None:
    """The box of ``--uncertainty``/``--delay-ms``, or of ``--robust`` (the actuator file's).

    Raises UsageError (exit 2, one line) on a conflict or a bad value; the
    pipeline's :class:`~sea_design.errors.BoxRefused` when the file's identified
    box failed its whiteness test, InvalidData when the file has no box.
    """
    given = a.uncertainty is not None or a.delay_ms is not None
    if a.robust and given:
        flag = "--uncertainty" if a.uncertainty is not None else "--delay-ms"
        raise UsageError(
            f"{PROG}: --robust takes the box from --actuator FILE; {flag} conflicts with it "
            "(give one of them)",
            field="robust",
        )
    if a.jitter_ms is not None and not a.robust:
        raise UsageError(f"{PROG}: --jitter-ms needs --robust", field="jitter_ms")
    if a.jitter_ms is not None and not (
        math.isfinite(a.jitter_ms) and 0 <= a.jitter_ms <= MAX_JITTER_MS
    ):
        raise UsageError(
            f"{PROG}: --jitter-ms {a.jitter_ms:g}: need a jitter in [0, {MAX_JITTER_MS:g}] ms",
            field="jitter_ms",
        )
    if a.bandwidth_band is not None and not (a.robust or given):
        raise UsageError(
            f"{PROG}: --bandwidth-band needs a box (--uncertainty, --delay-ms or --robust)",
            field="bandwidth_band",
        )
    if not (a.robust or given):
        return None
    band = {}
    if a.bandwidth_band is not None:
        band["bandwidth_band"] = parse_bandwidth_band(a.bandwidth_band, PROG)
    pipeline = _stack().pipeline
    if a.robust:
        if a.actuator is None:
            raise UsageError(
                f"{PROG}: --robust needs --actuator FILE with an [uncertainty] box (as written "
                "by 'sea-design identify -o'), or give the box with --uncertainty/--delay-ms",
                field="robust",
            )
        jitter = 0.0 if a.jitter_ms is None else float(a.jitter_ms) * 1e-3
        return pipeline.robust_from_actuator_file(a.actuator, act, jitter_s=jitter, **band)
    spec = box_spec(a.uncertainty, a.delay_ms, PROG)
    parts = [f"--uncertainty {a.uncertainty}"] if a.uncertainty is not None else []
    parts += [f"--delay-ms {a.delay_ms}"] if a.delay_ms is not None else []
    return pipeline.robust_from_spec(act, spec, source=" ".join(parts), **band)
