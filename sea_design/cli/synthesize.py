"""``sea-design synthesize-q``: passivity-certified DOB filter synthesis (cvxpy)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._limits import ANNOUNCE_AFTER_S, check_synthesis, describe_seconds
from .._outputs import check_file, write_text
from ..errors import CertificationError, InfeasibleDesign, InvalidParameter
from ._common import (
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    emit_json,
    number,
    parse_float,
    positive_number,
    quantity,
)
from ._defaults import SAMPLED_MARGIN as DEFAULT_SAMPLED_MARGIN

if TYPE_CHECKING:  # the CLI answers --help without importing the design stack
    from ..synthesis import DesignMetrics, QSynthesis

__all__ = ["register", "KEEP_MARKER"]

#: Text from this line on in an existing ``--markdown`` file is kept (hand-written notes).
KEEP_MARKER = "<!-- hand-written below: kept by sea-design synthesize-q --markdown -->"


def _band(text: str) -> tuple[float, float]:
    # lazy: parses --band only when it is given; --help stays free of the design stack
    from ..synthesis import parse_band

    for part in text.split(":"):
        try:
            parse_float(part)  # the command line's ASCII number syntax (not float()'s)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r}: LO and HI must be numbers (ASCII, e.g. 0.1:10)"
            ) from None
    try:
        lo, hi = parse_band(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    for x in (lo, hi):
        quantity("frequency")(repr(x))
    return lo, hi


def _q0(text: str) -> float | None:
    if text.strip().lower() == "free":
        return None
    x = number(text)
    if not 0.0 <= x <= 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: Q(0) must lie in [0, 1] or be 'free'")
    return x


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "synthesize-q",
        help="synthesize a certified passive DOB filter Q (beyond the paper)",
        description="Minimise the apparent impedance |Z| = |Z_c (1 - Q)| over a band with a "
        "free DOB filter Q (fixed-pole basis, cvxpy), subject to Re Z >= 0 "
        "(delay-free, certified exactly) and |Q dH| <= robustness (dH with the "
        "actuator's delays); compares with PD only and the Butterworth Q at "
        "alpha_max. Several --wd/--zd values run their grid. --rate adds a "
        "sampled-data design margin (Re Z_s >= mu |Z_s| for the first-harmonic "
        "model of the discrete controller; designed and float-checked, the exact "
        "certificate stays delay-free and continuous). --model implemented poses "
        "the passivity constraint on the loop that runs (exported controller, ZOH "
        "plant, the actuator's delays, all aliases) with environment damping "
        "--env-damping and certifies the result with the sampled-data certificate "
        "(docs/q_synthesis_implemented.md).",
    )
    add_actuator_flags(p)
    p.add_argument(
        "--wd",
        type=quantity("frequency"),
        nargs="+",
        required=True,
        help="demanded bandwidth(s), Hz",
    )
    p.add_argument(
        "--zd",
        type=quantity("damping_ratio"),
        nargs="+",
        required=True,
        help="demanded damping ratio(s)",
    )
    p.add_argument(
        "--method",
        choices=("corrected", "naive", "implemented"),
        default=None,
        help="PD tuning: bandwidth equation of the paper (corrected, the default of "
        "--model continuous) or on the loop that runs at --rate with the Butterworth "
        "DOB (implemented: the gains of the deployed design, the default of --model "
        "implemented)",
    )
    p.add_argument(
        "--model",
        choices=("continuous", "implemented"),
        default="continuous",
        help="what the passivity constraint and the certificate are about: the "
        "delay-free continuous model (default) or the loop that runs (needs --rate)",
    )
    p.add_argument(
        "--env-damping",
        type=quantity("environment_damping"),
        default=None,
        metavar="B",
        help="--model implemented: environment damping in parallel with the port, "
        "N*m*s/rad (default: b* of the Butterworth design at the same gains)",
    )
    p.add_argument(
        "--free-bandwidth",
        action="store_true",
        help="--model implemented: do not hold the torque response of the loop that runs "
        "at the Butterworth design's -3 dB bandwidth and peak (held by default)",
    )
    p.add_argument(
        "--band",
        type=_band,
        default=(0.1, 10.0),
        metavar="LO:HI",
        help="band of the |Z| objective, Hz (default 0.1:10)",
    )
    p.add_argument(
        "--robustness", type=positive_number, default=0.5, help="bound on |Q dH| (default 0.5)"
    )
    p.add_argument(
        "--objective",
        choices=("worst", "integral"),
        default="worst",
        help="worst-case |Z| over the band, or its log-frequency mean",
    )
    p.add_argument(
        "--q0",
        type=_q0,
        default=1.0,
        metavar="Q0|free",
        help="DC gain Q(0) (the DOB gain alpha; default 1), or 'free' in [0, 1]",
    )
    p.add_argument(
        "--rate",
        type=quantity("rate"),
        default=None,
        metavar="HZ",
        help="sample rate of the discrete controller, Hz: add the sampled-data "
        "design margin (ZOH, Tustin, D filter; delay-free actuator)",
    )
    p.add_argument(
        "--d-filter",
        type=quantity("frequency"),
        default=None,
        metavar="HZ",
        help="D-filter cutoff of the discrete controller, Hz (with --rate; default "
        "the controller's)",
    )
    p.add_argument(
        "--sampled-margin",
        type=number,
        default=DEFAULT_SAMPLED_MARGIN,
        metavar="MU",
        help="relative margin mu of Re Z_s >= mu |Z_s| (with --rate; "
        f"default {DEFAULT_SAMPLED_MARGIN:g})",
    )
    p.add_argument(
        "--markdown",
        type=Path,
        default=None,
        metavar="FILE",
        help="also write the comparison as a Markdown report to FILE (with a "
        "limits study at the first --wd/--zd pair; with --rate the table is "
        "of the designs without it, and a section gives the designs with it "
        "and the cost). Text after the line " + KEEP_MARKER + " in an "
        "existing FILE is kept",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_allow_large_flag(p)
    p.set_defaults(run=run)


def _row(m: DesignMetrics) -> str:
    return (
        f"  {m.label:<38} {m.worst_abs_z:>9.4g} {m.worst_freq_hz:>7.3g} {m.abs_z_1hz:>8.4g} "
        f"{m.min_re_z:>10.3g} {m.max_q_dh:>7.3g} {'yes' if m.passive_certified else 'NO':>5} "
        f"{m.worst_abs_z_delayed:>9.4g} {m.min_re_z_delayed:>9.3g}"
    )


def synthesize_q(*args: Any, **kwargs: Any) -> QSynthesis:
    """:func:`sea_design.synthesis.synthesize_q`, imported when a run reaches it.

    The one computing entry point of ``synthesize-q`` (tests replace it to
    prove that bad input is refused before the synthesis).
    """
    from ..synthesis import synthesize_q as compute  # lazy: keeps --help free of cvxpy

    return compute(*args, **kwargs)


def _progress(n: int, seconds: float):
    """Progress on stderr, one line a condition, for runs estimated over ANNOUNCE_AFTER_S."""
    import sys
    import time

    if seconds <= ANNOUNCE_AFTER_S:
        return lambda what: None
    print(
        f"sea-design synthesize-q: {n} conditions, estimated ~{describe_seconds(seconds)}",
        file=sys.stderr,
        flush=True,
    )
    t0, done = time.perf_counter(), [0]

    def say(what: str) -> None:
        done[0] += 1
        print(
            f"[{done[0]}/{n} {time.perf_counter() - t0:7.1f} s] {what}", file=sys.stderr, flush=True
        )

    return say


def _method(a: argparse.Namespace) -> str:
    """The PD tuning of the run (--method, defaulting by --model)."""
    if a.model == "implemented":
        if a.rate is None:
            raise InvalidParameter("--rate", a.rate, "--model implemented needs it (Hz)")
        if a.markdown is not None:
            raise InvalidParameter("--markdown", str(a.markdown), "not with --model implemented")
        if a.sampled_margin != DEFAULT_SAMPLED_MARGIN:
            raise InvalidParameter(
                "--sampled-margin", a.sampled_margin, "not used by --model implemented"
            )
        return a.method or "implemented"
    if a.method == "implemented":
        raise InvalidParameter("--method", a.method, "needs --model implemented")
    if a.env_damping is not None:
        raise InvalidParameter("--env-damping", a.env_damping, "needs --model implemented")
    if a.free_bandwidth:
        raise InvalidParameter("--free-bandwidth", True, "needs --model implemented")
    return a.method or "corrected"


def _tune(act, wd: float, zd: float, method: str, a: argparse.Namespace):
    from .. import synthesis, tuning  # lazy: keeps --help free of the design stack

    if method != "implemented":
        return tuning.pd.tune_pd(act, wd, zd, method="naive" if method == "naive" else "corrected")
    # the gains of the deployed design (the reference of a Q on the loop that runs)
    return synthesis.implemented.deployed_gains(act, wd, zd, rate_hz=a.rate, d_filter_hz=a.d_filter)


def run(a: argparse.Namespace) -> int:
    method = _method(a)
    if a.model == "implemented":
        return _run_implemented(a, method)
    a.method = method
    if a.markdown is not None:
        check_file(a.markdown, field="markdown")
    act = actuator_from_args(a)
    conditions = [(wd, zd) for wd in a.wd for zd in a.zd]
    solves = 2 if a.markdown is not None and a.rate is not None else 1
    seconds = check_synthesis(
        "wd",
        f"{len(a.wd)} --wd x {len(a.zd)} --zd",
        conditions=len(conditions),
        sampled=a.rate is not None,
        solves=solves,
    )
    say = _progress(len(conditions), seconds)
    # every demand is tuned before any synthesis: an infeasible one raises
    # InfeasibleDesign at once (main() reports it, exit 2)
    tuned = [_tune(act, wd, zd, a.method, a) for wd, zd in conditions]
    results, done = [], []
    for (wd, zd), gains in zip(conditions, tuned):
        try:
            res = synthesize_q(
                act,
                gains,
                a.band,
                a.robustness,
                objective=a.objective,
                dc_gain=a.q0,
                **_sampled_kwargs(a),
            )
        except CertificationError as exc:  # the solver broke down or found no solution
            raise InfeasibleDesign(
                f"no certified Q for the demand --wd {wd:g} Hz, --zd {zd:g} "
                f"(K_P = {gains.kp:.6g}, K_D = {gains.kd:.6g} s): {exc}",
                constraint="solver",
            ) from None
        results.append(res)
        done.append((wd, zd))
        say(f"wd = {wd:g} Hz, zd = {zd:g}")
    ok = all(r.certified and (r.sampled is None or r.sampled.margin_ok) for r in results)
    if a.markdown is not None:
        _write_markdown(a, act, results, done)
    if a.json:
        emit_json(
            {
                "feasible": True,
                "actuator": act.to_dict(),
                "band_hz": list(a.band),
                "robustness": a.robustness,
                "objective": a.objective,
                "designs": [
                    {"wd": wd, "zd": zd, **r.to_dict()} for (wd, zd), r in zip(done, results)
                ],
            }
        )
        return 0 if ok else 1
    print(
        f"DOB filter synthesis, band {a.band[0]:g}-{a.band[1]:g} Hz, |Q dH| <= "
        f"{a.robustness:g}, objective {a.objective}, Q(0) "
        f"{'free' if a.q0 is None else f'= {a.q0:g}'} (|Z| in N*m*s/rad, delay-free unless "
        f"'delayed')" + (f"; sampled-data margin at {a.rate:g} Hz" if a.rate else "")
    )
    hdr = (
        f"  {'design':<38} {'worst|Z|':>9} {'at Hz':>7} {'|Z|1Hz':>8} {'min Re Z':>10} "
        f"{'|QdH|':>7} {'pass':>5} {'delayed':>9} {'ReZ dly':>9}"
    )
    for (wd, zd), r in zip(done, results):
        print(
            f"\nwd = {wd:g} Hz, zd = {zd:g}: K_P = {r.kp:.6g}, K_D = {r.kd:.6g} s; "
            f"improvement over Butterworth {r.improvement:.2f}x"
        )
        print(hdr)
        for m in r.comparison:
            print(_row(m))
        print(f"  certificate: {r.certificate.statement}")
        if r.sampled is not None:
            print(f"  sampled: {r.sampled.statement}")
        print(
            f"  robustness: max |Q dH| = {r.robust.max_grid:.4g} on "
            f"{r.robust.grid[2]} grid points, tail bound {r.robust.tail:.3g}"
            f" ({'ok' if r.robust.ok else 'VIOLATED'})"
        )
        print(
            f"  Q: degree {len(r.num) - 1}/{len(r.den) - 1}, Q(0) = {r.q_dc:.6g}, scale "
            f"{r.scale:g}, {r.rounds} round(s), solve {r.solve_time_s:.2f} s ({r.solver})"
        )
        for n in r.notes:
            print(f"  note: {n}")
    print(f"\n{actuator_line(act)}")
    if a.markdown is not None:
        print(f"\nwrote {a.markdown}")
    return 0 if ok else 1


def _command(a: argparse.Namespace) -> str:
    parts = [
        "sea-design synthesize-q",
        "--wd",
        *(f"{v:g}" for v in a.wd),
        "--zd",
        *(f"{v:g}" for v in a.zd),
        f"--band {a.band[0]:g}:{a.band[1]:g}",
        f"--robustness {a.robustness:g}",
        f"--objective {a.objective}",
    ]
    if a.q0 != 1.0:
        parts.append("--q0 " + ("free" if a.q0 is None else f"{a.q0:g}"))
    if a.rate is not None:
        parts.append(f"--rate {a.rate:g}")
        if a.d_filter is not None:
            parts.append(f"--d-filter {a.d_filter:g}")
        if a.sampled_margin != DEFAULT_SAMPLED_MARGIN:
            parts.append(f"--sampled-margin {a.sampled_margin:g}")
    return " ".join(parts)


def _sampled_kwargs(a: argparse.Namespace) -> dict:
    if a.rate is None:
        if a.d_filter is not None or a.sampled_margin != DEFAULT_SAMPLED_MARGIN:
            raise InvalidParameter("--d-filter/--sampled-margin", a.d_filter, "need --rate")
        return {}
    return {"sample_rate_hz": a.rate, "d_filter_hz": a.d_filter, "sampled_margin": a.sampled_margin}


def _write_markdown(a: argparse.Namespace, act, results: list, done: list) -> None:
    """The report; with --rate, ``results`` go to the sampled section next to re-solved
    designs without the option. Text after :data:`KEEP_MARKER` in FILE is kept."""
    # lazy: keeps --help free of the design stack
    from .. import synthesis, tuning

    sampled = None
    if a.rate is not None:
        sampled = results
        results = [
            synthesize_q(
                act,
                tuning.pd.tune_pd(act, wd, zd, method=a.method),
                a.band,
                a.robustness,
                objective=a.objective,
                dc_gain=a.q0,
            )
            for wd, zd in done
        ]
    text = synthesis.markdown_report(act, results, done, command=_command(a), sampled=sampled)
    if a.markdown.is_file():
        old = a.markdown.read_text()
        if KEEP_MARKER in old:
            text = text.rstrip("\n") + "\n\n" + old[old.index(KEEP_MARKER) :]
    write_text(a.markdown, text, field="markdown")


def _run_implemented(a: argparse.Namespace, method: str) -> int:
    """``--model implemented``: Q synthesized and certified on the loop that runs."""
    act = actuator_from_args(a)
    conditions = [(wd, zd) for wd in a.wd for zd in a.zd]
    seconds = check_synthesis(
        "wd", f"{len(a.wd)} --wd x {len(a.zd)} --zd", conditions=len(conditions), sampled=True
    )
    say = _progress(len(conditions), seconds)
    tuned = [_tune(act, wd, zd, method, a) for wd, zd in conditions]
    results = []
    for (wd, zd), gains in zip(conditions, tuned):
        try:
            res = synthesize_q(
                act,
                gains,
                a.band,
                a.robustness,
                objective=a.objective,
                dc_gain=a.q0,
                model="implemented",
                rate_hz=a.rate,
                env_damping=a.env_damping,
                d_filter_hz=a.d_filter,
                match_bandwidth=not a.free_bandwidth,
            )
        except CertificationError as exc:
            raise InfeasibleDesign(
                f"no Q for the demand --wd {wd:g} Hz, --zd {zd:g} on the loop that runs: {exc}",
                constraint="solver",
            ) from None
        chk = res.implemented
        assert chk is not None
        if not chk.grid_feasible and not chk.certified:
            raise InfeasibleDesign(
                f"--env-damping {chk.env_damping:g} N*m*s/rad is too small for --wd {wd:g} Hz, "
                f"--zd {zd:g}: the synthesis found no Q that meets the sampled-data criterion "
                f"at {a.rate:g} Hz even on its grid (min {chk.min_criterion_grid:.3g} "
                f"N*m*s/rad; PD alone needs b* = {_pd_b_star(chk)}); the Q it reached: "
                f"{chk.statement}",
                constraint="env_damping",
            )
        results.append(res)
        say(f"wd = {wd:g} Hz, zd = {zd:g}")
    ok = all(r.certified for r in results)
    if a.json:
        emit_json(
            {
                "feasible": True,
                "model": "implemented",
                "actuator": act.to_dict(),
                "band_hz": list(a.band),
                "rate_hz": a.rate,
                "method": method,
                "designs": [
                    {"wd": wd, "zd": zd, **r.to_dict()} for (wd, zd), r in zip(conditions, results)
                ],
            }
        )
        return 0 if ok else 1
    print(
        f"DOB filter synthesis on the loop that runs ({a.rate:g} Hz, exported controller, ZOH "
        f"plant, T_i + T_o = {act.total_delay * 1e3:g} ms, all aliases), band "
        f"{a.band[0]:g}-{a.band[1]:g} Hz, gains tuned {method} (|Z|: first harmonic, N*m*s/rad)"
    )
    for (wd, zd), r in zip(conditions, results):
        chk = r.implemented
        assert chk is not None
        imp = r.improvement
        print(
            f"\nwd = {wd:g} Hz, zd = {zd:g}: K_P = {r.kp:.6g}, K_D = {r.kd:.6g} s; B = "
            f"{chk.env_damping:.6g} N*m*s/rad ({chk.env_damping_source})"
            + ("" if imp is None else f"; improvement over Butterworth {imp:.2f}x")
        )
        print(
            f"  {'design':<38} {'worst|Z|':>9} {'at Hz':>7} {'|Z|1Hz':>8} {'b* in':>20} "
            f"{'bw Hz':>7} {'peak dB':>8}"
        )
        for m in (*chk.comparison, chk.design):
            print(
                f"  {m.label:<38} {m.worst_abs_z:>9.4g} {m.worst_freq_hz:>7.3g} "
                f"{m.abs_z_1hz:>8.4g} {f'({m.b_star_lower:.5g}, {m.b_star_upper:.5g}]':>20} "
                f"{m.bandwidth_hz:>7.4g} {m.peak_db:>+8.3f}"
            )
        word = "CERTIFIED" if chk.certified else "NOT CERTIFIED"
        print(f"  {word} with B = {chk.env_damping:.6g}: {chk.statement}")
        if chk.witness is not None:
            w = chk.witness
            print(f"  witness: {w['kind']} at {w['omega']:.6g} rad/s (bound {w['bound']:.3g})")
        print(
            f"  Q: degree {len(r.num) - 1}/{len(r.den) - 1}, Q(0) = {r.q_dc:.6g}, "
            f"{chk.rounds} round(s), {chk.certificate_rounds} certificate pass(es), "
            f"{r.solve_time_s:.2f} s ({r.solver})"
        )
        for n in r.notes:
            print(f"  note: {n}")
    print(f"\n{actuator_line(act)}")
    return 0 if ok else 1


def _pd_b_star(chk: Any) -> str:
    pd = [m for m in chk.comparison if m.label.startswith("PD")]
    return f"{pd[0].b_star_upper:.4g}" if pd else "not computed"
