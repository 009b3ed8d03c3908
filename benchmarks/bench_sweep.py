"""Benchmark (issues 5, 16): sweep points per second, certified, against the plain
numpy baseline — α_max as the minimum of Re Z_c / Re(Q Z_c) on a fixed
2,000-frequency log grid, vectorized over design points (uncertified; it
misses narrow dips) — in the same run, on the same grids:

* ``paper``: 48×48×48, j_m/b_m 0.1-10 s, ω_d 20-50 Hz, ζ_d 0.7-1.5, Butterworth Q
  (the ranges of Fig. 6);
* ``wide``: 32×32×32, j_m/b_m 1e-3-1e3 s, ω_d 1-200 Hz (log), ζ_d 0.1-3, with
  ζ_q = 1/√2 and ζ_q = 0.3 (issue 16: 7-10 % of these points used to need the
  exact fallback);
* ``zq=0.01``, ``zq=0.001``: the paper ranges with a lightly damped Q, 32×32×32
  (issue 16: 33 % fallback at ζ_q = 0.01);

then a 64×64×64 sweep on 2 local workers. For each grid it prints where the
points were settled (float certificate, double-double certificate, exact
rational fallback), the certified sweep's and the baseline's points per
second (best wall time of ``--repeat`` runs, and CPU time: the machine may be
shared) and the speed-up.

Run: ``python benchmarks/bench_sweep.py [--repeat N] [--quick]``. Times
exclude imports (warm-up). ``--quick`` uses 16-point axes.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from sea_design.passivity.vectorized import alpha_max_arrays
from sea_design.sweeps.engine import sweep
from sea_design.tuning.vectorized import corrected_omega_c

BUTTERWORTH = 1 / math.sqrt(2)


def baseline(jm_bm, wd_hz, zd, fq=10.0, zq=BUTTERWORTH, n_freq=2000, block=512):
    tau, fd, z = (a.ravel() for a in np.meshgrid(jm_bm, wd_hz, zd, indexing="ij"))
    wc, _ = corrected_omega_c(2 * math.pi * fd, z, 0.5 / tau)
    w = np.geomspace(2 * math.pi * 0.01, 2 * math.pi * 1000, n_freq)
    s = 1j * w[None, :]
    wq = 2 * math.pi * fq
    q = wq**2 / (s * s + 2 * zq * wq * s + wq**2)
    out = np.empty(tau.size)
    for i in range(0, tau.size, block):
        sl = slice(i, i + block)
        with np.errstate(divide="ignore", invalid="ignore"):  # NaN ω_c: K_D < 0 demands
            zc = (s + 1 / tau[sl, None]) / (
                s * s + 2 * z[sl, None] * wc[sl, None] * s + wc[sl, None] ** 2
            )
            num, den = zc.real, (q * zc).real
            ratio = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf)
        out[sl] = np.minimum(ratio.min(axis=1), 1.0)
    return out


def timed(f, *args, repeat=3, **kw):
    """(best wall time, best CPU time, result)."""
    best, best_cpu, res = math.inf, math.inf, None
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        res = f(*args, **kw)
        best = min(best, time.perf_counter() - t)
        best_cpu = min(best_cpu, time.process_time() - c)
    return best, best_cpu, res


def stages(axes, zq, fq=10.0):
    """How many K_D-feasible points each stage settled (counted separately, untimed)."""
    tau, fd, z = (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))
    wc, ok = corrected_omega_c(2 * math.pi * fd, z, np.nextafter(0.5 / tau, np.inf))
    r = alpha_max_arrays(tau[ok], wc[ok], z[ok], 2 * math.pi * fq, zq)
    st = r.get("stage")
    if st is None:  # the kernel before issue 16 had no double-double stage
        return int(ok.sum()), int((~r["exact"]).sum()), 0, int(r["exact"].sum())
    return int(ok.sum()), *(int((st == k).sum()) for k in (0, 1, 2))


def grids(n_paper: int, n: int):
    paper = (np.geomspace(0.1, 10, n_paper), np.linspace(20, 50, n_paper))
    paper += (np.linspace(0.7, 1.5, n_paper),)
    narrow = (np.geomspace(0.1, 10, n), np.linspace(20, 50, n), np.linspace(0.7, 1.5, n))
    wide = (np.geomspace(1e-3, 1e3, n), np.geomspace(1, 200, n), np.linspace(0.1, 3, n))
    return [
        ("paper, Butterworth", paper, BUTTERWORTH),
        ("wide, Butterworth", wide, BUTTERWORTH),
        ("wide, zq = 0.3", wide, 0.3),
        ("paper ranges, zq = 0.01", narrow, 0.01),
        ("paper ranges, zq = 0.001", narrow, 0.001),
    ]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per grid (best counts)")
    ap.add_argument("--quick", action="store_true", help="16-point axes (smoke test)")
    a = ap.parse_args(argv)
    n_paper, n = (16, 16) if a.quick else (48, 32)
    sweep(np.geomspace(0.1, 10, 2), [20.0, 50.0], [0.7, 1.5])  # warm-up
    rows = []
    head = (
        f"{'grid':26s} {'points':>7s} {'K_D>=0':>7s} {'float':>7s} {'dd':>6s} {'exact':>6s} "
        f"{'certified/s':>12s} {'(cpu)':>9s} {'baseline/s':>11s} {'(cpu)':>8s} "
        f"{'speed-up':>9s} {'(cpu)':>7s}"
    )
    print(head)
    for name, axes, zq in grids(n_paper, n):
        pts = int(np.prod([len(x) for x in axes]))
        kd, s0, s1, s2 = stages(axes, zq)
        t_s, c_s, ds = timed(sweep, *axes, 10.0, zq, repeat=a.repeat)
        t_b, c_b, base = timed(baseline, *axes, zq=zq, repeat=1)
        if int(ds["certified"].sum()) != int(ds["kd_feasible"].sum()):
            print(f"  ({name}: not every K_D-feasible point is certified)")
        diff = base - ds["alpha_max"].values.ravel()
        rows.append((name, float(np.nanmin(diff)), float(np.nanmax(diff))))
        print(
            f"{name:26s} {pts:7d} {kd:7d} {s0:7d} {s1:6d} {s2:6d} "
            f"{pts / t_s:12,.0f} {pts / c_s:9,.0f} {pts / t_b:11,.0f} {pts / c_b:8,.0f} "
            f"{t_b / t_s:8.1f}x {c_b / c_s:6.1f}x",
            flush=True,
        )
    print("\nbaseline - certified alpha (a sampled minimum is never below the true one):")
    for name, lo, hi in rows:
        print(f"  {name:26s} min {lo:.2e}, max {hi:.2e}")
    m = 16 if a.quick else 64
    axes64 = (np.geomspace(0.1, 10, m), np.linspace(20, 50, m), np.linspace(0.7, 1.5, m))
    t1, _, _ = timed(sweep, *axes64, repeat=1)
    t2, _, _ = timed(sweep, *axes64, repeat=1, workers=2)
    print(
        f"\n{m}^3 = {m**3} points: in-process {t1:.3f} s, 2 workers {t2:.3f} s "
        "(includes pool start)"
    )


if __name__ == "__main__":
    main()
