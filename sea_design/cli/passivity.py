"""``sea-design alpha-max`` and ``sea-design check``: certified passivity of Z_DOB."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..errors import InvalidParameter
from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    add_design_flags,
    add_dob_flags,
    emit_json,
    gains_line,
    gains_record,
    guard_implemented,
    number,
    print_table,
    quantity,
    tune_from_args,
    verdict_exit_code,
)
from ._uncertainty import (
    add_delay_interval_flag,
    add_uncertainty_flag,
    format_params,
    parse_delay_ms,
    parse_uncertainty,
)

__all__ = ["register"]


def _common(p: argparse.ArgumentParser) -> None:
    add_actuator_flags(p)
    add_design_flags(p)
    add_dob_flags(p)
    p.add_argument(
        "--rate",
        type=quantity("rate"),
        default=None,
        help="controller sample rate, Hz: with delays the band is [0, Nyquist]; "
        "the implemented model needs it",
    )
    p.add_argument(
        "--model",
        choices=("auto", "delay-free", "delayed", "implemented"),
        default="auto",
        help="auto: eq. (28) without delays, eq. (7) with; implemented: the exported "
        "controller at --rate on the sampled plant with the delays (sampled-data criterion)",
    )
    p.add_argument(
        "--env-damping",
        type=quantity("environment_damping"),
        default=0.0,
        help="environment damping in parallel with the port, N*m*s/rad (default 0)",
    )
    p.add_argument(
        "--d-filter-hz",
        type=quantity("frequency"),
        default=None,
        help="D-filter cutoff of the implemented controller, Hz (default of sea_design.discrete)",
    )
    p.add_argument(
        "--precision",
        choices=("double", "float"),
        default="double",
        help="coefficients of the implemented controller as C double or float",
    )
    add_uncertainty_flag(p)
    add_delay_interval_flag(p, "--model implemented: every delay of the interval is certified")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_allow_large_flag(p)


def _uncertainty(a: argparse.Namespace, command: str):
    if a.uncertainty is None:
        return None
    return parse_uncertainty(a.uncertainty, f"sea-design {command}")


def _delay_interval(a: argparse.Namespace, command: str) -> tuple[float, float] | None:
    if a.delay_ms is None:
        return None
    if a.model != "implemented":
        raise UsageError(
            f"sea-design {command}: --delay-ms needs --model implemented (the loop that runs)",
            field="delay_ms",
        )
    return parse_delay_ms(a.delay_ms, f"sea-design {command}")


def _model_options(a: argparse.Namespace, unc, command: str) -> dict[str, Any]:
    """The keywords alpha_max and check_passivity share: model, rate, B, box, discretization."""
    return {
        "sample_rate_hz": a.rate,
        "uncertainty": unc,
        "delay_s": _delay_interval(a, command),
        "model": a.model,
        "env_damping": a.env_damping,
        "d_filter_hz": a.d_filter_hz,
        "precision": a.precision,
    }


def _robust_rows(r) -> list[tuple[str, str, str]]:
    """Extra table rows of a robust (uncertainty-box) result."""
    if not getattr(r, "uncertainty", None):
        return []
    box = r.uncertainty.to_dict()
    rows = [(f"true {k}", f"[{box[k][0]:.6g}, {box[k][1]:.6g}]", "box") for k in ("jm", "bm", "k")]
    implemented = r.certificate.model.startswith("implemented")
    if implemented:
        lo, hi = box["delay"]
        rows.append(("total delay", f"[{lo * 1e3:.6g}, {hi * 1e3:.6g}]", "ms (interval)"))
    rows.append(("worst plant", format_params(r.worst_params), ""))
    if hasattr(r, "nominal_alpha") and not implemented:
        rows.insert(0, ("nominal alpha_max", _fmt(r.nominal_alpha), "certified (eq. 28)"))
        rows.append(
            (
                "sampled estimate",
                _fmt(r.sampled_alpha),
                f"{r.sampled_plants} plants (corners + random), "
                f"overestimate {r.sampled_overestimate:+.3g}",
            )
        )
    return rows


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "alpha-max",
        help="certified maximal DOB gain with passive impedance",
        description="Certified alpha_max of Appendix B: exact for the delay-free "
        "model (eq. 28), certified grid on [0, Nyquist] with delays. The gains: "
        "--method corrected (default, the paper's eq. 13 on the delay-free model) or "
        "--method implemented --rate R (tuned on the loop that runs at R for the certified "
        "fixed point alpha = alpha_max(gains): the gains 'sea-design design' deploys). "
        "The output names the gains used.",
    )
    _common(p)
    p.set_defaults(run=run_alpha_max)
    c = sub.add_parser(
        "check",
        help="certified passivity verdict at a given DOB gain",
        description="Is Re Z_DOB(jw) >= 0 for every w (and Z_DOB stable)? The gains: "
        "--method corrected (default, the paper's eq. 13 on the delay-free model) or "
        "--method implemented --rate R (tuned on the loop that runs at R for --alpha and "
        "--d-filter-hz: the gains 'sea-design design --alpha A' deploys). The output names "
        "the gains used.",
    )
    _common(c)
    c.add_argument("--alpha", type=number, required=True, help="DOB gain in [0, 1]")
    c.add_argument(
        "--env",
        type=_env_family,
        default=None,
        metavar="m=LO:HI,b=LO:HI,k=LO:HI",
        help="coupled stability against an environment family (implemented model): "
        "mass kg*m^2, damping N*m*s/rad, stiffness N*m/rad, e.g. m=0:0.5,b=0.5:5,k=0:1e5",
    )
    c.add_argument(
        "--no-margins",
        action="store_true",
        help="skip b* and the delay margin (faster)",
    )
    c.set_defaults(run=run_check)


def _design(a: argparse.Namespace, command: str):
    """The actuator and the PD gains ``--method`` names (those ``design`` deploys with
    ``implemented``: tuned at ``--rate`` for ``--alpha`` -- alpha-max: the certified
    fixed point -- and ``--d-filter-hz``); an infeasible demand raises (exit 2)."""
    act = actuator_from_args(a)
    if command == "check":
        guard_implemented(command, a, act, certificate="check" if a.no_margins else "margins")
    else:
        cert = "alpha_max" if a.env_damping > 0 else "check"  # B = 0: no bisection
        guard_implemented(command, a, act, certificate=cert)
    d_filter = a.d_filter_hz if a.method == "implemented" else None
    return act, tune_from_args(
        a, act, command, alpha=getattr(a, "alpha", "max"), d_filter_hz=d_filter
    )


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.10g}"


def _env_family(text: str):
    # lazy: parses --env only when it is given; --help stays free of the design stack
    from ..passivity.environments import parse_environment_family

    try:
        return parse_environment_family(text)
    except InvalidParameter as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def nonnegative_number(text: str) -> float:
    x = number(text)
    if x < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return x


def _certify():
    """:mod:`sea_design.passivity.certify` on first use (keeps --help free of the design stack)."""
    from ..passivity import certify

    return certify


def run_alpha_max(a: argparse.Namespace) -> int:
    alpha_max = _certify().alpha_max
    unc = _uncertainty(a, "alpha-max")
    act, d = _design(a, "alpha-max")
    r = alpha_max(act, d, a.wq, a.zq, **_model_options(a, unc, "alpha-max"))
    # exit 0 only for a proven passive alpha (bracketed or capped); "no passive alpha"
    # (none-passive, unstable) is a certified failure, exit 1 like "not certified"
    rc = 0 if r.passive_alpha_exists else 1
    if a.json:
        emit_json(
            {
                "feasible": True,
                **r.to_dict(),
                "omega_c": d.omega_c,
                "gains": gains_record(d),
                "q_cutoff_hz": a.wq,
                "q_damping": a.zq,
                "actuator": act.to_dict(),
                "model": _model_name(a, act, d),
                "env_damping": a.env_damping,
            }
        )
        return rc
    print_table(
        [
            ("K_P", f"{d.kp:.6g}", "-"),
            ("K_D", f"{d.kd:.6g}", "s"),
            ("alpha_max", _fmt(r.alpha), "certified" if r.certified else "NOT certified"),
            ("status", r.status or "-", "no passive alpha" if r.alpha is None else ""),
            ("upper bound", _fmt(r.alpha_upper), "(proven)" if r.alpha_upper is not None else ""),
            ("omega_critical", _fmt(r.omega_critical), "rad/s"),
            ("model", r.certificate.model, ""),
            ("band", f"[{r.certificate.band[0]:g}, {r.certificate.band[1]:g}]", "rad/s"),
            ("env damping", f"{a.env_damping:g}", "N*m*s/rad (in parallel with the port)"),
            *_robust_rows(r),
        ],
        title=f"{'robust ' if unc else ''}alpha_max for wd={a.wd:g} Hz, zd={a.zd:g}, "
        f"wq={a.wq:g} Hz, zq={a.zq:.4g}",
    )
    print(f"  {r.certificate.statement}")
    print(f"  {gains_line(d)}")
    print(f"  {actuator_line(act)}")
    return rc


def _model_name(a: argparse.Namespace, act, d) -> str:
    if a.model != "auto":
        return a.model
    return "delay-free" if not act.has_delays and not d.d_filter_tau else "delayed"


def run_check(a: argparse.Namespace) -> int:
    check_passivity = _certify().check_passivity
    unc = _uncertainty(a, "check")
    act, d = _design(a, "check")
    if a.env is not None and a.model != "implemented":
        raise UsageError("sea-design check: --env needs --model implemented")
    r = check_passivity(
        act, d, a.alpha, a.wq, a.zq, **_model_options(a, unc, "check"), margins=not a.no_margins
    )
    coupled = None
    if a.env is not None:
        coupled = _coupled(act, d, a)
    if a.json:
        emit_json(
            {
                "feasible": True,
                **r.to_dict(),
                "omega_c": d.omega_c,
                "gains": gains_record(d),
                "actuator": act.to_dict(),
                **({} if coupled is None else {"coupled_stability": coupled.to_dict()}),
            }
        )
        return verdict_exit_code(passive=r.passive, certified=r.certified)
    mg = r.delay_margin or {}
    rows = [
        ("K_P", f"{d.kp:.6g}", "-"),
        ("K_D", f"{d.kd:.6g}", "s"),
        ("alpha", f"{a.alpha:g}", "-"),
        ("model", r.model, r.certificate.model),
        ("env damping B", f"{r.env_damping:g}", "N*m*s/rad (in parallel with the port)"),
        ("passive", str(r.passive), "certified" if r.certified else "NOT certified"),
        ("min Re Z", f"{r.min_re:.6g}", "N*m*s/rad (first harmonic for implemented)"),
        (
            "omega_worst",
            "inf" if math.isinf(r.omega_worst) else f"{r.omega_worst:.6g}",
            "rad/s",
        ),
        (
            "b* (env damping needed)",
            _fmt(r.env_damping_needed),
            "N*m*s/rad, proven upper bound"
            + (
                f" (> {r.env_damping_needed_lower:.6g} proven)"
                if r.model == "implemented" and r.env_damping_needed_lower is not None
                else ""
            ),
        ),
        ("delay margin", _fmt(r.delay_margin_s), f"s ({mg.get('note', 'not computed')})"),
    ]
    rows += _robust_rows(r)
    if coupled is not None:
        rows.append(("coupled stability", coupled.verdict, coupled.family.label()))
    print_table(
        rows,
        title=f"{'robust ' if unc else ''}passivity at alpha={a.alpha:g} "
        f"(wd={a.wd:g} Hz, zd={a.zd:g}, wq={a.wq:g} Hz)",
    )
    print(f"  {r.certificate.statement}")
    if coupled is not None:
        print(f"  coupled: {coupled.statement}")
    print(f"  {gains_line(d)}")
    print(f"  {actuator_line(act)}")
    return verdict_exit_code(passive=r.passive, certified=r.certified)


def _coupled(act, d, a: argparse.Namespace):
    # lazy (run_check's --env): keeps --help free of the design stack
    from .. import discrete, model, passivity

    design = discrete.design.discretize(
        act, d, a.alpha, model.gains.DobFilter(a.wq, a.zq), a.rate, a.d_filter_hz
    )
    port = passivity.sampled_port.actuator_port(design, act, a.precision)
    br = passivity.sampled.env_damping_bracket(port) if not a.no_margins else None
    return passivity.environments.coupled_stability(
        port, a.env, bracket=br, actuator=act, design=design
    )
