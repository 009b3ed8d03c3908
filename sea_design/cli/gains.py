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
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_allow_large_flag(p)
    p.set_defaults(run=run)


def _tune(a: argparse.Namespace, act):
    if a.method != "implemented":
        if a.rate is not None or a.d_filter_hz is not None or a.peak_db is not None:
            raise UsageError(
                "sea-design gains: --rate/--d-filter-hz/--peak-db need --method implemented"
            )
    return tune_from_args(
        a,
        act,
        "gains",
        alpha=a.alpha,
        d_filter_hz=a.d_filter_hz,
        kp_max=a.kp_max,
        kd_max=a.kd_max,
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
    print_table(rows, title=f"PD gains ({d.method}, solver {d.solver})")
    print(f"  {gains_line(d)}")
    print(f"  {actuator_line(act)}")
    return 0
