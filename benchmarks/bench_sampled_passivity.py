"""Benchmark (issue 13): the implemented-loop certificate side by side with the baselines.

For the paper's 19 conditions of Table I (deployed α = delay-free α_max, 1 kHz),
on the delay-free actuator and with the measured delays (38 designs):

* **implemented verdict** — ``check_sampled(port)`` (B = 0: stability, the
  first-harmonic witness or the aliasing minor; target ≤ 10 ms median);
* **b*** — ``env_damping_bracket(port)`` (estimate, band proof of the upper
  end, witness of the lower end; target ≤ 50 ms median);
* **continuous delayed certificate** — ``check_passivity(..., sample_rate_hz=1000)``
  (eq. 7 on [0, Nyquist], interval grid and argument principle);
* **python-control ``ispassive``** on a discretized model: the loop closed in
  discrete time with the load velocity *held* between samples (ZOH on both
  plant inputs, the delays as whole samples, the controller's realization),
  mapped to continuous time by the bilinear transform (which preserves
  positive realness; ``ispassive`` itself ignores ``dt``) and checked with
  the cvxopt LMI. It cannot see the aliases or the intersample motion.

The verdict and b* are also timed with the **reference implementation** (the
certificate's modules as they were before the speed work of issue 22, read from git at
:data:`REF` into a temporary copy of the package, ``sea_design_ref``), design by design
in the same run, and their results compared (verdicts identical; the brackets both
certified and intersecting, as two proofs must: the b* search's float estimates now come
from the split criterion of ``passivity.sampled_estimate`` by another path of its regula
falsi, so the brackets, placed around the estimates, differ by their rounding and within
the search's tolerance). ``--no-reference`` skips it (no git checkout).

Times are CPU seconds (``time.process_time``; the machine is shared, wall
times vary). Run: ``python benchmarks/bench_sampled_passivity.py [--designs N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg import expm

import sea_design as sd
from sea_design.model.gains import DobFilter
from sea_design.model.sampled import controller_state_space
from sea_design.passivity.sampled import check_sampled, env_damping_bracket
from sea_design.passivity.sampled_port import actuator_port

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the reference copy is shared with the test
from reference_certificate import reference_package  # noqa: E402


def reference_modules(name: str = "sea_design_ref"):
    """(sampled, sampled_port) of a copy of the package with the certificate at REF."""
    return reference_package(Path(tempfile.mkdtemp(prefix="sd_ref_")), name)


CONDITIONS = [
    (wd, zd)
    for wd in (20.0, 30.0, 40.0, 50.0)
    for zd in (0.7, 0.9, 1.1, 1.3, 1.5)
    if not (wd == 20.0 and zd == 1.5)
]


def discretized_impedance(design, act):
    """(A, B, C, D) of v[n] = −ω_l (held) → τ_k[n], the loop closed in discrete time."""
    rate = design.rate_hz
    jm, bm, k = act.jm, act.bm, act.k
    a = np.array([[0.0, 1.0], [-k / jm, -bm / jm]])
    b = np.array([[0.0, 1.0], [1.0 / jm, 0.0]])  # columns: motor torque u, port velocity v
    m = np.zeros((4, 4))
    m[:2, :2], m[:2, 2:] = a / rate, b / rate
    e = expm(m)
    ad, bu, bv = e[:2, :2], e[:2, 2], e[:2, 3]
    ni, no = round(act.ti * rate), round(act.to * rate)
    ss = controller_state_space(design)
    nc = ss.a.shape[0]
    n = 2 + nc + ni + no
    big = np.zeros((n, n))
    bin_ = np.zeros(n)
    ck = np.array([k, 0.0])
    yr = np.zeros(n)
    if no == 0:
        yr[:2] = ck
    else:
        yr[2 + nc + ni + no - 1] = 1.0
    ur = np.zeros(n)
    ur[2 : 2 + nc] = ss.c[0]
    ur += ss.d[0, 1] * yr
    um = ur if ni == 0 else np.eye(n)[2 + nc + ni - 1]
    big[:2, :2] = ad
    big[:2] += np.outer(bu, um)
    bin_[:2] = bv
    big[2 : 2 + nc, 2 : 2 + nc] = ss.a
    big[2 : 2 + nc] += np.outer(ss.b[:, 1], yr)
    if ni:
        big[2 + nc] = ur
        for i in range(1, ni):
            big[2 + nc + i, 2 + nc + i - 1] = 1.0
    if no:
        big[2 + nc + ni, :2] = ck
        for i in range(1, no):
            big[2 + nc + ni + i, 2 + nc + ni + i - 1] = 1.0
    c = np.zeros((1, n))
    c[0, :2] = ck
    return big, bin_.reshape(-1, 1), c, np.zeros((1, 1))


def control_verdict(design, act) -> bool:
    """python-control ispassive of the bilinear (Cayley) image of the discretized model."""
    import control

    ad, bd, cd, dd = discretized_impedance(design, act)
    n = ad.shape[0]
    inv = np.linalg.inv(ad + np.eye(n))
    ac = inv @ (ad - np.eye(n))
    bc = math.sqrt(2.0) * inv @ bd
    cc = math.sqrt(2.0) * cd @ inv
    dc = dd - cd @ inv @ bd
    return bool(control.ispassive(control.ss(ac, bc, cc, dc)))


def cpu(fun):
    t0 = time.process_time()
    out = fun()
    return out, time.process_time() - t0


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--designs", type=int, default=38, help="how many of the 38 designs")
    p.add_argument("--no-control", action="store_true", help="skip python-control")
    p.add_argument("--no-reference", action="store_true", help="skip the reference code")
    a = p.parse_args()
    ref = None if a.no_reference else reference_modules()
    if not a.no_control:
        try:
            import cvxopt  # type: ignore[import-untyped]  # noqa: F401  (ispassive needs it)
        except ModuleNotFoundError:
            print("python-control ispassive skipped: cvxopt missing (pip install '.[bench]')")
            a.no_control = True
    t_act = sd.Actuator.symbitron()
    cases = []
    for act in (t_act.without_delays(), t_act):
        for wd, zd in CONDITIONS:
            cases.append((act, wd, zd))
    cases = cases[: a.designs]
    # pass 1: the implemented-loop certificates, new and reference (alternating which
    # runs first); pass 2: the baselines (cvxopt's BLAS threads may keep spinning after
    # an LMI and bill CPU time to whatever is timed next)
    designs: list[Any] = []
    certs: list[Any] = []
    for n, (act, wd, zd) in enumerate(cases):
        free = act.without_delays()
        pd = sd.tune_pd(free, wd, zd)
        alpha = sd.alpha_max(free, pd, 10.0).alpha
        design = sd.discretize(act, pd, alpha, DobFilter(10.0), 1000.0)
        designs.append((act, wd, zd, pd, alpha, design))
        port = actuator_port(design, act)

        def new(port=port):
            chk, t_v = cpu(lambda: check_sampled(port))
            br, t_b = cpu(lambda: env_damping_bracket(port))
            return chk, br, t_v, t_b

        def reference(design=design, act=act):
            if ref is None:
                return (None, None, math.nan, math.nan)
            rport = ref[1].actuator_port(design, act)
            o_chk, o_tv = cpu(lambda: ref[0].check_sampled(rport))
            o_br, o_tb = cpu(lambda: ref[0].env_damping_bracket(rport))
            return o_chk, o_br, o_tv, o_tb

        if n % 2:
            old, mine = reference(), new()
        else:
            mine, old = new(), reference()
        certs.append((mine, old))
    rows: list[Any] = []
    for (act, wd, zd, pd, alpha, design), ((chk, br, t_v, t_b), old) in zip(designs, certs):
        gains = sd.model.gains.PDGains(pd.kp, pd.kd, design.d_filter_tau)
        act_d = act if act.has_delays else sd.Actuator(act.jm, act.bm, act.k, 0.0, 1e-9)
        cont, t_c = cpu(
            lambda g=gains, a_=act_d, al=alpha: sd.check_passivity(
                a_, g, al, 10.0, sample_rate_hz=1000.0
            )
        )
        pc, t_p = (None, math.nan)
        if not a.no_control:
            pc, t_p = cpu(lambda d=design, a_=act: control_verdict(d, a_))
        rows.append((act.has_delays, wd, zd, chk, br, cont, pc, t_v, t_b, t_c, t_p, *old))

    def med(i):
        v = [r[i] for r in rows if not math.isnan(r[i])]
        return (statistics.median(v), max(v)) if v else (math.nan, math.nan)

    print(f"{len(rows)} designs (Table I conditions x {{delay-free, 1+2 ms delays}}), 1 kHz")
    print("| what | median CPU | max CPU | target | verdicts |")
    print("|---|---|---|---|---|")
    n_np = sum(not r[3].passive for r in rows)
    n_cert = sum(r[3].certified for r in rows)
    print(
        f"| implemented verdict (check_sampled, B = 0) | {med(7)[0] * 1e3:.1f} ms | "
        f"{med(7)[1] * 1e3:.1f} ms | <= 10 ms | {n_np}/{len(rows)} not passive, "
        f"{n_cert} certified |"
    )
    tight = sum(r[4].certified and r[4].tight for r in rows)
    print(
        f"| b* bracket (env_damping_bracket) | {med(8)[0] * 1e3:.0f} ms | {med(8)[1] * 1e3:.0f} ms"
        f" | <= 50 ms | {tight}/{len(rows)} certified within 1 % |"
    )
    if ref is not None:
        same = sum(
            r[3].passive == r[11].passive
            and r[3].certified == r[11].certified
            and (r[3].witness and r[3].witness.kind) == (r[11].witness and r[11].witness.kind)
            for r in rows
        )
        agree = sum(
            r[4].certified == r[12].certified
            and max(r[4].lower, r[12].lower) < min(r[4].upper, r[12].upper)
            for r in rows
        )
        print(
            f"| reference verdict (before issue 22, same run) | {med(13)[0] * 1e3:.1f} ms | "
            f"{med(13)[1] * 1e3:.1f} ms | - | {same}/{len(rows)} verdicts identical |"
        )
        print(
            f"| reference b* bracket (before issue 22, same run) | {med(14)[0] * 1e3:.0f} ms | "
            f"{med(14)[1] * 1e3:.0f} ms | - | {agree}/{len(rows)} brackets certified alike "
            "and intersecting |"
        )
        ratio = [r[14] / r[8] for r in rows]
        print(
            f"| b* speed-up, design by design (reference / new) | median "
            f"{statistics.median(ratio):.2f}x | min {min(ratio):.2f}x | - | - |"
        )
    cp = sum(r[5].passive for r in rows)
    print(
        f"| continuous delayed certificate (eq. 7, check_passivity) | {med(9)[0] * 1e3:.0f} ms | "
        f"{med(9)[1] * 1e3:.0f} ms | - | {cp}/{len(rows)} passive |"
    )
    if not a.no_control:
        pcp = sum(bool(r[6]) for r in rows)
        print(
            f"| python-control ispassive, discretized model (bilinear image, LMI) | "
            f"{med(10)[0] * 1e3:.0f} ms | {med(10)[1] * 1e3:.0f} ms | - | "
            f"{pcp}/{len(rows)} passive |"
        )
    print()
    print(
        "| delays | wd | zd | implemented | b* bracket | b* ms | reference b* bracket | "
        "reference ms | eq. (7) | python-control (discretized) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        d, wd, zd, chk, br, cont, pc = r[:7]
        kind = chk.witness.kind if chk.witness else "-"
        o_br = r[12]
        old = "-" if o_br is None else f"[{o_br.lower:.5g}, {o_br.upper:.5g}]"
        print(
            f"| {'1+2 ms' if d else 'none'} | {wd:g} | {zd:g} | "
            f"{'passive' if chk.passive else 'not passive'} ({kind}) | "
            f"[{br.lower:.5g}, {br.upper:.5g}] | {r[8] * 1e3:.0f} | {old} | "
            f"{'-' if o_br is None else f'{r[14] * 1e3:.0f}'} | "
            f"{'passive' if cont.passive else 'not passive'} | "
            f"{'-' if pc is None else ('passive' if pc else 'not passive')} |"
        )


if __name__ == "__main__":
    main()
