"""Benchmark: the deployed controller certified over a box, side by side with one plant.

The deployed controller is the default of ``sea-design design`` (Table I, 30 Hz,
ζ_d = 1, 10 Hz Butterworth DOB, 1 kHz, implemented tuning). Two boxes of true
plants and total loop delays around it:

* small: ±2 % j_m, ±5 % b_m, ±3 % k, T_d ∈ [2.9, 3.1] ms;
* the issue's: ±10 % j_m, ±30 % b_m, ±5 % k, T_d ∈ [2.8, 3.2] ms.

Per box, side by side:

* **b*** — nominal: ``env_damping_bracket`` on the nominal plant (Table I, T_d = 3 ms;
  the per-plant closed-form certificate); robust: ``robust_env_damping`` (corners and
  centre by the per-plant certificate, then the branch-and-bound box proof);
* **tuning** — nominal: ``tune_pd(..., method="implemented")``; robust: the same with
  ``uncertainty`` (the box's j_m, b_m, k), ``delay_s`` (its delay interval) and a ±25 %
  ``bandwidth_band`` (the conventions of ``bench_robust_tuning.py``: α = 0.6, 10 Hz DOB);
* **corner brackets** — the centre and corner plants' brackets that ``robust_env_damping``
  starts from, certified one by one (``env_damping_bracket``) and together
  (``env_damping_brackets``, as it now does), one run each;
* **robust delay margin** at B = 0.5 (the human contact's least damping) —
  ``robust_delay_margin`` as it runs (its first box proof, 0.1 % below the worst corner's
  margin, with 1/8 of the cell budget) against the same with the whole budget for that
  first proof (``first_budget=budget``, as before), one run each.

Times are the median of ``--repeat`` warm runs (wall, ``time.perf_counter``; CPU,
``time.process_time``, in brackets), the robust b* of ``--robust-repeat`` runs (each takes
seconds). Baseline: the nominal column of the same run.
Run: ``python benchmarks/bench_robust_deployed.py [--repeat 5] [--robust-repeat 1]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import sea_design as sd
from sea_design.export.bundle import design_export
from sea_design.model.gains import DobFilter
from sea_design.passivity.deployed_robust import (
    candidate_plants,
    robust_delay_margin,
    robust_env_damping,
)
from sea_design.passivity.robust_box import UncertaintyBox
from sea_design.passivity.sampled import env_damping_bracket, env_damping_brackets
from sea_design.passivity.sampled_port import actuator_port

BOXES = {
    "small": {"jm": 0.02, "bm": 0.05, "k": 0.03, "delay": (0.0029, 0.0031)},
    "issue": {"jm": 0.10, "bm": 0.30, "k": 0.05, "delay": (0.0028, 0.0032)},
}


def timed(fn, repeat: int, warm: bool = True):
    """(median wall s, median CPU s, the last result)."""
    if warm:
        fn()  # warm-up: CasADi functions, caches
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--robust-repeat", type=int, default=1)
    a = p.parse_args()
    act = sd.Actuator.symbitron()
    des = design_export(act, 30.0, 1.0, 10.0, rate_hz=1000.0, method="implemented").design
    kw = dict(method="implemented", rate_hz=1000.0, alpha=0.6, q=DobFilter(10.0))

    t_nb, c_nb, nb = timed(lambda: env_damping_bracket(actuator_port(des, act)), a.repeat)
    t_nt, c_nt, nt = timed(lambda: sd.tune_pd(act, 30.0, 1.0, **kw), a.repeat)
    rows = []
    margins = []
    corner_rows = []
    for name, spec in BOXES.items():
        box = UncertaintyBox.from_spec(act, spec)
        t_rb, c_rb, rb = timed(
            lambda box=box: robust_env_damping(des, box), a.robust_repeat, warm=False
        )
        unc = {key: spec[key] for key in ("jm", "bm", "k")}
        t_rt, c_rt, rt = timed(
            lambda unc=unc, td=box.delay: sd.tune_pd(
                act, 30.0, 1.0, **kw, uncertainty=unc, delay_s=td, bandwidth_band=0.25
            ),
            a.repeat,
        )
        rows.append((name, box, t_rb, c_rb, rb, t_rt, c_rt, rt))
        ports = [actuator_port(des, p.actuator()) for p in candidate_plants(box)]
        corner_rows.append(
            (
                name,
                len(ports),
                timed(lambda ports=ports: [env_damping_bracket(x) for x in ports], 1),
                timed(lambda ports=ports: env_damping_brackets(ports), 1),
            )
        )
        margins.append(
            (
                name,
                timed(lambda box=box: robust_delay_margin(des, box, 0.5), 1, warm=False),
                timed(
                    lambda box=box: robust_delay_margin(des, box, 0.5, first_budget=100_000),
                    1,
                    warm=False,
                ),
            )
        )

    print(
        "deployed controller: Table I, 30 Hz zeta_d 1, 10 Hz DOB, 1 kHz, implemented; "
        f"nominal median of {a.repeat}, robust b* median of {a.robust_repeat}"
    )
    print(f"{'b*':<16} {'time s (CPU)':>16} {'lower':>9} {'upper':>9} {'cells':>7} {'plants':>6}")
    print(
        f"{'nominal':<16} {t_nb:>7.3f} ({c_nb:>6.3f}) {nb.lower:>9.5f} {nb.upper:>9.5f} "
        f"{'-':>7} {1:>6}"
    )
    for name, _, t_rb, c_rb, rb, *_ in rows:
        cells = rb.proof.get("cells", 0)
        print(
            f"{'robust ' + name:<16} {t_rb:>7.3f} ({c_rb:>6.3f}) {rb.lower:>9.5f} "
            f"{rb.upper:>9.5f} {cells:>7} {rb.candidates:>6}"
        )
    print()
    print(f"{'corner brackets':<16} {'plants':>6} {'one by one s':>13} {'together s':>11}")
    for name, n, (t_one, _, one), (t_all, _, together) in corner_rows:
        print(
            f"{'robust ' + name:<16} {n:>6} {t_one:>13.3f} {t_all:>11.3f} "
            f"same brackets: {one == together}"
        )
    print()
    print(f"{'tuning':<16} {'time s (CPU)':>16} {'K_P':>9} {'K_D s':>9}")
    print(f"{'nominal':<16} {t_nt:>7.3f} ({c_nt:>6.3f}) {nt.kp:>9.4f} {nt.kd:>9.5f}")
    for name, *_, t_rt, c_rt, rt in rows:
        print(f"{'robust ' + name:<16} {t_rt:>7.3f} ({c_rt:>6.3f}) {rt.kp:>9.4f} {rt.kd:>9.5f}")
    print()
    print(f"{'delay margin':<16} {'time s':>8} {'whole budget first':>19} {'lower ms':>9}")
    for name, (t_m, _, m), (t_f, _, f) in margins:
        same = m.lower == f.lower and m.upper == f.upper
        low = "-" if m.lower is None else f"{m.lower * 1e3:.5g}"
        print(f"{'robust ' + name:<16} {t_m:>8.2f} {t_f:>17.2f} s {low:>9} same margin: {same}")
    print()
    for name, box, *_, rb, _, _, rt in rows:
        w = rb.witness
        r = rt.robust
        print(
            f"{name}: box jm {box.jm[0]:.4g}-{box.jm[1]:.4g}, bm {box.bm[0]:.4g}-{box.bm[1]:.4g}, "
            f"k {box.k[0]:.5g}-{box.k[1]:.5g}, T_d {box.delay[0] * 1e3:.3g}-"
            f"{box.delay[1] * 1e3:.3g} ms; robust b* / nominal b* = {rb.upper / nb.upper:.3f}; "
            f"witness jm={w.jm:.5g} bm={w.bm:.5g} k={w.k:.5g} T_d={w.delay_s * 1e3:.4g} ms "
            f"at {rb.witness_omega:.1f} rad/s; robust gains on {r.verified_plants} plants: "
            f"worst bandwidth error {100 * r.worst_bandwidth_error:.1f} %, worst peak "
            f"{r.worst_peak_db:+.3f} dB"
        )


if __name__ == "__main__":
    main()
