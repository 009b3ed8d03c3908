"""Benchmark (issue 22): a b* map of the deployed controller, engine vs one point at a time.

The benchmark grid of the issue: j_m/b_m 0.2:5 (log) × ω_d 20:50 × ζ_d 0.7:1.1 at 1 kHz
with Table I's delays; at each point the gains ``sea-design design`` deploys (tuned on the
loop that runs, ``method="implemented"``, at the certified α fixed point) and the b*
bracket of the sampled-data certificate. Side by side in one run:

* **engine** — ``sampled_map(..., metric="env-damping", method="implemented")`` on the
  sweep engine, in-process and with 2 worker processes;
* **public API, one point at a time** — ``tune_pd(..., method="implemented")`` then
  ``check_passivity(..., model="implemented", margins=True)`` (b*, the verdict and the
  delay margin), serially: what a user's own loop over the grid costs.

Both compute every point's b* bracket; the run reports the largest difference between
the two (the same certificate: identical brackets expected). Wall times (the machine is
shared; run it quiet). Run: ``python benchmarks/bench_sampled_map.py [--n 3,4,3]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import sea_design as sd
from sea_design.model.gains import DobFilter
from sea_design.sweeps import sampled_map

RATE = 1000.0


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--n", default="3,4,3", help="points along jm/bm, wd, zd (default 3,4,3)")
    a = p.parse_args()
    n1, n2, n3 = (int(x) for x in a.n.split(","))
    jm_bm = np.geomspace(0.2, 5.0, n1)
    wd = np.linspace(20.0, 50.0, n2)
    zd = np.linspace(0.7, 1.1, n3)
    base = sd.Actuator.symbitron()
    size = n1 * n2 * n3
    print(
        f"b* map of the deployed controller: {n1} x {n2} x {n3} = {size} points, "
        f"{RATE:g} Hz, T_i = {base.ti * 1e3:g} ms, T_o = {base.to * 1e3:g} ms"
    )
    # warm-up (imports, CasADi function construction, caches) outside the timings
    sampled_map(jm_bm[:1], wd[:1], zd[:1], rate_hz=RATE, method="implemented")
    rows = []
    maps = {}
    for workers in (None, 2):
        t0 = time.perf_counter()
        ds = sampled_map(jm_bm, wd, zd, rate_hz=RATE, method="implemented", workers=workers)
        dt = time.perf_counter() - t0
        maps[workers] = ds
        label = f"engine, {'in-process' if workers is None else f'{workers} workers'}"
        rows.append((label, dt, size / dt))
    q = DobFilter(10.0)
    upper = np.full((n1, n2, n3), math.nan)
    t0 = time.perf_counter()
    for i, r in enumerate(jm_bm):
        act = sd.Actuator(r * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
        for j, w in enumerate(wd):
            for k, z in enumerate(zd):
                try:
                    pd = sd.tune_pd(act, w, z, method="implemented", rate_hz=RATE, q=q)
                except sd.InfeasibleDesign:
                    continue
                v = sd.check_passivity(
                    act, pd, pd.alpha, q, model="implemented", sample_rate_hz=RATE, margins=True
                )
                if v.env_damping_needed is not None:
                    upper[i, j, k] = v.env_damping_needed
    dt = time.perf_counter() - t0
    rows.append(("public API, one point at a time (tune_pd + check_passivity)", dt, size / dt))
    head = f"{'path':<62} {'wall s':>8} {'points/s':>9} {'x per-point':>12}"
    print(head)
    print("-" * len(head))
    per_point = rows[-1][2]
    for label, dt, rate in rows:
        print(f"{label:<62} {dt:>8.2f} {rate:>9.2f} {rate / per_point:>12.2f}")
    mine = maps[2]["env_damping_needed"].values
    both = np.isfinite(mine) & np.isfinite(upper)
    diff = float(np.max(np.abs(mine[both] / upper[both] - 1.0))) if both.any() else math.nan
    same = np.array_equal(np.isfinite(mine), np.isfinite(upper))
    print(
        f"b* upper end, engine vs public API: {int(both.sum())} points, largest relative "
        f"difference {diff:.2e}; the same points feasible: {same}"
    )


if __name__ == "__main__":
    main()
