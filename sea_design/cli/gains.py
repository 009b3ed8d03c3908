"""``sea-design gains``: PD tuning of eqs. (9)–(14)."""

from __future__ import annotations

import argparse

from ..tuning.pd import tune_pd
from ._common import (
    actuator_from_args,
    add_actuator_flags,
    add_design_flags,
    emit_json,
    print_table,
)

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "gains",
        help="tune the inner PD loop for a bandwidth and damping",
        description="Tune K_P, K_D so that H_c has bandwidth --wd (Hz) and "
        "damping --zd (eqs. 10, 11, 13, 14; or 9-11 with --method naive).",
    )
    add_actuator_flags(p)
    add_design_flags(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(a: argparse.Namespace) -> int:
    act = actuator_from_args(a)
    # an infeasible demand raises InfeasibleDesign: main() reports it (exit 2)
    d = tune_pd(act, a.wd, a.zd, method=a.method, solver=a.solver)
    if a.json:
        emit_json({"feasible": True, **d.to_dict(), "actuator": act.to_dict()})
        return 0
    print_table(
        [
            ("K_P", f"{d.kp:.6g}", "-"),
            ("K_D", f"{d.kd:.6g}", "s"),
            ("omega_c", f"{d.omega_c:.6g}", "rad/s"),
            ("delta_zeta", f"{d.delta_zeta:.6g}", "-"),
            ("bandwidth demanded", f"{d.bandwidth_hz:.6g}", "Hz"),
            (
                "bandwidth achieved",
                f"{d.bandwidth_hz_achieved:.6g}",
                "Hz (-3 dB of H_c, found on H_c)",
            ),
            ("damping", f"{d.damping:.6g}", "-"),
        ],
        title=f"PD gains ({d.method}, solver {d.solver}) for jm={act.jm:g} kg*m^2, "
        f"bm={act.bm:g} N*m*s/rad, k={act.k:g} N*m/rad",
    )
    return 0
