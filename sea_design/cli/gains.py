"""``sea-design gains``: PD tuning of eqs. (9)–(14), or on the implemented loop."""

from __future__ import annotations

import argparse
import math

from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    add_design_flags,
    emit_json,
    gains_line,
    gains_record,
    guard_implemented,
    number,
    positive_number,
    print_table,
    tune_from_args,
)
from ._uncertainty import (
    add_bandwidth_band_flag,
    add_delay_interval_flag,
    add_uncertainty_flag,
    format_params,
    parse_bandwidth_band,
    parse_delay_ms,
    parse_uncertainty,
)

__all__ = ["register", "d_filter_arg", "alpha_arg"]


def d_filter_arg(text: str) -> float | str:
    """A D-filter cutoff in Hz (> 0) or ``free``."""
    if text == "free":
        return text
    return positive_number(text)


def alpha_arg(text: str) -> float | str:
    """A DOB gain in [0, 1) or ``max`` (the certified fixed point)."""
    if text == "max":
        return text
    x = number(text)
    if not 0.0 <= x < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: alpha must lie in [0, 1)")
    return x


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "gains",
        help="tune the inner PD loop for a bandwidth and damping",
        description="Tune K_P, K_D so that H_c has bandwidth --wd (Hz) and "
        "damping --zd (eqs. 10, 11, 13, 14; or 9-11 with --method naive). "
        "--method implemented tunes on the loop that runs: ZOH plant at --rate with "
        "the actuator's delays, the exported controller (Tustin PD with its D filter, "
        "feedforward, DOB with Q and alpha): -3 dB at --wd and the resonant peak of "
        "the paper's delay-free design at --wd/--zd (or --peak-db).",
    )
    add_actuator_flags(p)
    add_design_flags(p)
    g = p.add_argument_group("implemented method")
    g.add_argument("--rate", type=positive_number, default=None, help="control rate, Hz")
    g.add_argument(
        "--d-filter-hz",
        type=d_filter_arg,
        default=None,
        help="D-filter cutoff, Hz, or 'free' (default: the rule of sea_design.discrete)",
    )
    g.add_argument(
        "--alpha",
        type=alpha_arg,
        default="max",
        help="DOB gain the gains are tuned for, or 'max': the certified fixed point "
        "alpha = alpha_max(gains) (default max)",
    )
    g.add_argument("--wq", type=positive_number, default=10.0, help="DOB filter cutoff, Hz (10)")
    g.add_argument(
        "--zq", type=positive_number, default=1.0 / math.sqrt(2.0), help="DOB filter damping"
    )
    g.add_argument("--kp-max", type=positive_number, default=None, help="upper limit of K_P")
    g.add_argument("--kd-max", type=positive_number, default=None, help="upper limit of K_D, s")
    r = p.add_argument_group(
        "robust (implemented method)",
        "gains for every plant of a box and every total delay: bandwidth within the band "
        "and peak <= target + tolerance, verified on sampled plants, then proven for every "
        "plant and delay of the box (branch-and-bound cover) or said not proven",
    )
    add_uncertainty_flag(r)
    add_delay_interval_flag(r, "split in the actuator's ratio")
    add_bandwidth_band_flag(
        r, "allowed bandwidth error over the box, e.g. 5%% or 0.05 (default 5%%)"
    )
    r.add_argument(
        "--peak-tol-db",
        type=positive_number,
        default=None,
        help="allowance of the peak over its target on every plant, dB (default 0.1)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_allow_large_flag(p)
    p.set_defaults(run=run)


def _tune(a: argparse.Namespace, act):
    if a.method != "implemented":
        if a.rate is not None or a.d_filter_hz is not None or a.peak_db is not None:
            raise UsageError(
                "sea-design gains: --rate/--d-filter-hz/--peak-db need --method implemented"
            )
    robust: dict = {}
    if a.uncertainty is not None:
        robust["uncertainty"] = parse_uncertainty(a.uncertainty, "sea-design gains")
    if a.delay_ms is not None:
        robust["delay_s"] = parse_delay_ms(a.delay_ms, "sea-design gains")
    extra = {"bandwidth_band": a.bandwidth_band, "peak_tol_db": a.peak_tol_db}
    if robust:
        if a.method != "implemented":
            raise UsageError(
                "sea-design gains: --uncertainty/--delay-ms need --method implemented",
                field="uncertainty" if a.uncertainty is not None else "delay_ms",
            )
        if a.bandwidth_band is not None:
            robust["bandwidth_band"] = parse_bandwidth_band(a.bandwidth_band, "sea-design gains")
        if a.peak_tol_db is not None:
            robust["peak_tol_db"] = a.peak_tol_db
    elif any(v is not None for v in extra.values()):
        raise UsageError(
            "sea-design gains: --bandwidth-band/--peak-tol-db need --uncertainty or --delay-ms",
            field="bandwidth_band" if a.bandwidth_band is not None else "peak_tol_db",
        )
    return tune_from_args(
        a,
        act,
        "gains",
        alpha=a.alpha,
        d_filter_hz=a.d_filter_hz,
        kp_max=a.kp_max,
        kd_max=a.kd_max,
        **robust,
    )


def run(a: argparse.Namespace) -> int:
    act = actuator_from_args(a)
    guard_implemented("gains", a, act)
    # an infeasible demand raises InfeasibleDesign: main() reports it (exit 2)
    d = _tune(a, act)
    if a.json:
        emit_json(
            {"feasible": True, **d.to_dict(), "gains": gains_record(d), "actuator": act.to_dict()}
        )
        return 0
    rows = [
        ("K_P", f"{d.kp:.6g}", "-"),
        ("K_D", f"{d.kd:.6g}", "s"),
        ("omega_c", f"{d.omega_c:.6g}", "rad/s"),
    ]
    if d.method == "implemented":
        st = d.stability
        rows += [
            ("bandwidth demanded", f"{d.bandwidth_hz:.6g}", "Hz"),
            ("bandwidth achieved", f"{d.bandwidth_hz_achieved:.6g}", "Hz (implemented loop)"),
            ("peak target", f"{d.peak_db:+.4f}", "dB"),
            ("peak achieved", f"{d.peak_db_achieved:+.4f}", f"dB at {d.peak_hz:.4g} Hz"),
            ("alpha", f"{d.alpha:.6g}", d.alpha_source or ""),
            ("D filter", f"{d.d_filter_hz:.6g}", "Hz"),
            ("rate", f"{d.rate_hz:.6g}", "Hz"),
            (
                "stable",
                str(st.stable),
                f"exact Schur-Cohn; spectral radius {st.spectral_radius:.6f}",
            ),
        ]
    else:
        rows += [
            ("delta_zeta", f"{d.delta_zeta:.6g}", "-"),
            ("bandwidth demanded", f"{d.bandwidth_hz:.6g}", "Hz"),
            (
                "bandwidth achieved",
                f"{d.bandwidth_hz_achieved:.6g}",
                "Hz (-3 dB of H_c, found on H_c)",
            ),
        ]
    rows.append(("damping", f"{d.damping:.6g}", "-"))
    rb = getattr(d, "robust", None)
    if rb is not None:
        rows += [
            ("robust: band", f"+-{100 * rb.bandwidth_band:.4g}", "% of the demand"),
            ("robust: worst bandwidth error", f"{100 * rb.worst_bandwidth_error:.4g}", "%"),
            ("robust: worst peak", f"{rb.worst_peak_db:+.4f}", f"dB (<= {rb.peak_target_db:+.4f} "
             f"+ {rb.peak_tol_db:g})"),
            ("robust: scenarios", str(rb.scenario_count), f"minimax, {rb.rounds} round(s)"),
            ("robust: verified plants", str(rb.verified_plants), "sampled"),
            ("robust: box proof", "-" if rb.proof is None else rb.proof.status,
             "band, peak, stability for every plant" if rb.proof is None or rb.proof.proven
             else f"{rb.proof.failed} not proven"),
            ("robust: binding plant", format_params(rb.binding_plant), rb.binding),
        ]  # fmt: skip
    print_table(rows, title=f"PD gains ({d.method}, solver {d.solver})")
    print(f"  {gains_line(d)}")
    print(f"  {actuator_line(act)}")
    return 0
