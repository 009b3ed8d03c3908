"""Benchmark (issue 23): the robust implemented tuning side by side with the nominal one.

Table I, 30 Hz, ζ_d = 1, 1 kHz, α = 0.6, 10 Hz Butterworth DOB; the box ±10 % j_m,
±30 % b_m, ±5 % k and T_d ∈ [2.8, 3.2] ms; a ±25 % bandwidth band (±5 % is refused for
this box: no PD gains hold it, see docs/implemented_tuning.md). Both tunings are timed
(median of ``--repeat`` warm runs) and their gains measured on the robust record's
verification set (the worst bandwidth error and peak over its 241 plants).
Run: ``python benchmarks/bench_robust_tuning.py [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import sea_design as sd
from sea_design.model.gains import DobFilter

BOX = {"jm": 0.10, "bm": 0.30, "k": 0.05}
DELAY_S = (2.8e-3, 3.2e-3)


def timed(fn, repeat: int):
    fn()  # warm-up: CasADi functions, caches
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    act = sd.Actuator.symbitron()
    kw = dict(method="implemented", rate_hz=1000.0, alpha=0.6, q=DobFilter(10.0))
    t_nom, nom = timed(lambda: sd.tune_pd(act, 30.0, 1.0, **kw), a.repeat)
    t_rob, rob = timed(
        lambda: sd.tune_pd(
            act, 30.0, 1.0, **kw, uncertainty=BOX, delay_s=DELAY_S, bandwidth_band=0.25
        ),
        a.repeat,
    )
    r = rob.robust
    print(
        "robust implemented tuning, Table I 30 Hz zeta_d 1, 1 kHz, alpha 0.6; box +-10 % jm, "
        f"+-30 % bm, +-5 % k, T_d 2.8-3.2 ms, band +-25 %; median of {a.repeat}"
    )
    print(f"{'tuning':<10} {'time s':>8} {'K_P':>9} {'K_D s':>9}")
    print(f"{'nominal':<10} {t_nom:>8.3f} {nom.kp:>9.4f} {nom.kd:>9.5f}")
    print(f"{'robust':<10} {t_rob:>8.3f} {rob.kp:>9.4f} {rob.kd:>9.5f}")
    print(
        f"robust gains on {r.verified_plants} verification plants: worst bandwidth error "
        f"{100 * r.worst_bandwidth_error:.1f} %, worst peak {r.worst_peak_db:+.3f} dB "
        f"(target {r.peak_target_db:+.3f} + {r.peak_tol_db:g} dB); {r.scenario_count} scenarios, "
        f"{r.rounds} round(s)"
    )


if __name__ == "__main__":
    main()
