"""Print the Table I table of docs/sampled_passivity.md (the paper's 19 conditions).

    PYTHONPATH=$PWD python docs/make_sampled_passivity_table.py [--workers 2]

For each condition (ω_d ∈ {20, 30, 40, 50} Hz × ζ_d ∈ {0.7, 0.9, 1.1, 1.3, 1.5},
without (20 Hz, 1.5), which needs K_P < 0): the corrected PD tuning, α = the
certified delay-free α_max (what ``sea-design design`` deploys), the controller
exported at 1 kHz, on the Table I actuator with its delays (T_i = 1 ms,
T_o = 2 ms), certified with the implemented-loop criterion.
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor

CONDITIONS = [
    (wd, zd)
    for wd in (20.0, 30.0, 40.0, 50.0)
    for zd in (0.7, 0.9, 1.1, 1.3, 1.5)
    if not (wd == 20.0 and zd == 1.5)
]


def row(cond: tuple[float, float]) -> dict:
    from sea_design import Actuator, DobFilter, alpha_max, discretize, tune_pd
    from sea_design.passivity.environments import HUMAN_CONTACT, coupled_stability
    from sea_design.passivity.implemented import delay_margin_sampled
    from sea_design.passivity.sampled import check_sampled, env_damping_bracket
    from sea_design.passivity.sampled_operator import SampledOperator
    from sea_design.passivity.sampled_port import actuator_port

    wd, zd = cond
    act = Actuator.symbitron()
    free = act.without_delays()
    pd = tune_pd(free, wd, zd)
    a = alpha_max(free, pd, 10.0).alpha
    design = discretize(act, pd, a, DobFilter(10.0), 1000.0)
    t0 = time.process_time()
    port = actuator_port(design, act)
    op = SampledOperator(port)
    chk = check_sampled(port, operator=op)
    br = env_damping_bracket(port, operator=op)
    t_b = time.process_time() - t0
    mg = delay_margin_sampled(port, HUMAN_CONTACT.damping[0])
    cs = coupled_stability(
        port, HUMAN_CONTACT, bracket=br, operator=op, actuator=act, design=design
    )
    # the same controller on the delay-free plant (what sampling alone costs)
    br0 = env_damping_bracket(actuator_port(design, free))
    return {
        "wd": wd,
        "zd": zd,
        "kp": pd.kp,
        "kd": pd.kd,
        "alpha": a,
        "passive": chk.passive,
        "certified": chk.certified and br.certified,
        "b1": br.first_harmonic,
        "w1": chk.omega_worst,
        "lo": br.lower,
        "up": br.upper,
        "w_star": br.omega,
        "b0": br0.upper,
        "margin": mg.lower,
        "margin_ok": mg.certified,
        "coupled": cs.verdict,
        "member": cs.member,
        "cpu_b": t_b,
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--workers", type=int, default=1)
    a = p.parse_args()
    if a.workers > 1:
        with ProcessPoolExecutor(a.workers) as pool:
            rows = list(pool.map(row, CONDITIONS))
    else:
        rows = [row(c) for c in CONDITIONS]
    print(
        "| ω_d [Hz] | ζ_d | K_P | K_D [s] | α (delay-free α_max) | deployed loop | "
        "first harmonic −min Re Ĝ_00 [N·m·s/rad] at [Hz] | **b*** bracket [N·m·s/rad] | "
        "b* without delays | delay margin with b ≥ 0.5 [ms] | human contact (b ≥ 0.5) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        dm = "none" if r["margin"] is None else f"{r['margin'] * 1e3:.3g}"
        if r["margin"] is not None and not r["margin_ok"]:
            dm += " (not proven)"
        hc = r["coupled"]
        if hc == "unstable" and r["member"]:
            m = r["member"]
            hc += f" (m={m['mass']:.3g}, b={m['damping']:.3g}, k={m['stiffness']:.3g})"
        print(
            f"| {r['wd']:g} | {r['zd']:g} | {r['kp']:.4g} | {r['kd']:.4g} | {r['alpha']:.4f} | "
            f"{'passive' if r['passive'] else 'not passive'} | {r['b1']:.4g} at "
            f"{r['w1'] / (2 * math.pi):.3g} | [{r['lo']:.4g}, **{r['up']:.4g}**] | "
            f"{r['b0']:.4g} | {dm} | {hc} |"
        )
    cpu = sorted(r["cpu_b"] for r in rows)
    print(
        f"\nCPU per b* (verdict + bracket): median {cpu[len(cpu) // 2]:.2f} s, max {cpu[-1]:.2f} s"
    )


if __name__ == "__main__":
    main()
