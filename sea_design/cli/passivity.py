"""``sea-design alpha-max`` and ``sea-design check``: certified passivity of Z_DOB."""

from __future__ import annotations

import argparse
import math

from ..model.gains import DobFilter
from ..passivity.certify import alpha_max, check_passivity
from ..tuning.pd import tune_pd
from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_design_flags,
    add_dob_flags,
    emit_json,
    number,
    print_table,
    quantity,
    verdict_exit_code,
)
from ._uncertainty import add_uncertainty_flag, format_params, parse_uncertainty

__all__ = ["register"]


def _common(p: argparse.ArgumentParser) -> None:
    add_actuator_flags(p)
    add_design_flags(p)
    add_dob_flags(p)
    p.add_argument(
        "--rate",
        type=quantity("rate"),
        default=None,
        help="controller sample rate, Hz: with delays the band is [0, Nyquist]",
    )
    add_uncertainty_flag(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _uncertainty(a: argparse.Namespace, command: str):
    if a.uncertainty is None:
        return None
    return parse_uncertainty(a.uncertainty, f"sea-design {command}")


def _robust_rows(r) -> list[tuple[str, str, str]]:
    """Extra table rows of a robust (uncertainty-box) result."""
    if not getattr(r, "uncertainty", None):
        return []
    box = r.uncertainty.to_dict()
    rows = [(f"true {k}", f"[{box[k][0]:.6g}, {box[k][1]:.6g}]", "box") for k in ("jm", "bm", "k")]
    rows.append(("worst plant", format_params(r.worst_params), ""))
    if hasattr(r, "nominal_alpha"):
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
        "model (eq. 28), certified grid on [0, Nyquist] with delays.",
    )
    _common(p)
    p.set_defaults(run=run_alpha_max)
    c = sub.add_parser(
        "check",
        help="certified passivity verdict at a given DOB gain",
        description="Is Re Z_DOB(jw) >= 0 for every w (and Z_DOB stable)?",
    )
    _common(c)
    c.add_argument("--alpha", type=number, required=True, help="DOB gain in [0, 1]")
    c.set_defaults(run=run_check)


def _design(a: argparse.Namespace, command: str):
    """The actuator and the tuned PD; an infeasible demand raises (main() reports it, exit 2)."""
    act = actuator_from_args(a)
    # an infeasible demand raises InfeasibleDesign: main() reports it (exit 2)
    if a.method == "implemented":
        if a.rate is None:
            raise UsageError(f"sea-design {command}: --method implemented needs --rate")
        return act, tune_pd(
            act,
            a.wd,
            a.zd,
            method="implemented",
            rate_hz=a.rate,
            alpha=getattr(a, "alpha", "max"),
            q=DobFilter(a.wq, a.zq),
            peak_db=a.peak_db,
        )
    return act, tune_pd(act, a.wd, a.zd, method=a.method, solver=a.solver)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.10g}"


def run_alpha_max(a: argparse.Namespace) -> int:
    unc = _uncertainty(a, "alpha-max")
    act, d = _design(a, "alpha-max")
    r = alpha_max(act, d, a.wq, a.zq, sample_rate_hz=a.rate, uncertainty=unc)
    # exit 0 only for a proven passive alpha (bracketed or capped); "no passive alpha"
    # (none-passive, unstable) is a certified failure, exit 1 like "not certified"
    rc = 0 if r.passive_alpha_exists else 1
    if a.json:
        emit_json(
            {
                "feasible": True,
                **r.to_dict(),
                "omega_c": d.omega_c,
                "q_cutoff_hz": a.wq,
                "q_damping": a.zq,
                "actuator": act.to_dict(),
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
            *_robust_rows(r),
        ],
        title=f"{'robust ' if unc else ''}alpha_max for wd={a.wd:g} Hz, zd={a.zd:g}, "
        f"wq={a.wq:g} Hz, zq={a.zq:.4g}",
    )
    print(f"  {r.certificate.statement}")
    print(f"  {actuator_line(act)}")
    return rc


def run_check(a: argparse.Namespace) -> int:
    unc = _uncertainty(a, "check")
    act, d = _design(a, "check")
    r = check_passivity(act, d, a.alpha, a.wq, a.zq, sample_rate_hz=a.rate, uncertainty=unc)
    if a.json:
        emit_json(
            {"feasible": True, **r.to_dict(), "omega_c": d.omega_c, "actuator": act.to_dict()}
        )
        return verdict_exit_code(passive=r.passive, certified=r.certified)
    print_table(
        [
            ("K_P", f"{d.kp:.6g}", "-"),
            ("K_D", f"{d.kd:.6g}", "s"),
            ("alpha", f"{a.alpha:g}", "-"),
            ("passive", str(r.passive), "certified" if r.certified else "NOT certified"),
            ("min Re Z", f"{r.min_re:.6g}", "N*m*s/rad"),
            (
                "omega_worst",
                "inf" if math.isinf(r.omega_worst) else f"{r.omega_worst:.6g}",
                "rad/s",
            ),
            ("deficit", f"{r.deficit:.6g}", "N*m*s/rad of environment damping needed"),
            *_robust_rows(r),
        ],
        title=f"{'robust ' if unc else ''}passivity at alpha={a.alpha:g} "
        f"(wd={a.wd:g} Hz, zd={a.zd:g}, wq={a.wq:g} Hz)",
    )
    print(f"  {r.certificate.statement}")
    print(f"  {actuator_line(act)}")
    return verdict_exit_code(passive=r.passive, certified=r.certified)
