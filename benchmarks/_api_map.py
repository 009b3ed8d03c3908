"""The b* map of ``bench_sampled_map.py`` through the public API, one point at a time.

Only the public API (``tune_pd``, ``alpha_max``, ``check_passivity``), so that the same
loop runs on another version of the package: run as a script with ``--package-root`` (a
folder holding a ``sea_design`` package, e.g. one read from git), it imports that package
instead of the installed one and prints ``{"seconds": ..., "points": ...}``, saving the
upper ends to ``--out`` (``numpy.save``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

RATE = 1000.0


def benchmark_axes(n: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """j_m/b_m 0.2:5 (log) × ω_d 20:50 Hz × ζ_d 0.7:1.1 with ``n`` = "n1,n2,n3" points."""
    n1, n2, n3 = (int(x) for x in n.split(","))
    return np.geomspace(0.2, 5.0, n1), np.linspace(20.0, 50.0, n2), np.linspace(0.7, 1.1, n3)


def api_map(jm_bm, wd, zd, method: str) -> np.ndarray:
    """The public API one point at a time: b* upper ends (NaN where infeasible)."""
    import sea_design as sd
    from sea_design.model.gains import DobFilter

    base = sd.Actuator.symbitron()
    q = DobFilter(10.0)
    upper = np.full((jm_bm.size, wd.size, zd.size), math.nan)
    for i, r in enumerate(jm_bm):
        act = sd.Actuator(r * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
        for j, w in enumerate(wd):
            for k, z in enumerate(zd):
                try:
                    if method == "implemented":
                        pd = sd.tune_pd(act, w, z, method="implemented", rate_hz=RATE, q=q)
                        alpha = pd.alpha
                    else:
                        free = act.without_delays()
                        pd = sd.tune_pd(free, w, z)
                        alpha = sd.alpha_max(free, pd, q.cutoff_hz).alpha
                except sd.InfeasibleDesign:
                    continue
                v = sd.check_passivity(
                    act, pd, alpha, q, model="implemented", sample_rate_hz=RATE, margins=True
                )
                if v.env_damping_needed is not None:
                    upper[i, j, k] = v.env_damping_needed
    return upper


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--package-root", required=True, help="folder holding the sea_design to use")
    p.add_argument("--n", default="3,4,3")
    p.add_argument("--method", default="corrected")
    p.add_argument("--out", required=True, help="where to save the upper ends (.npy)")
    a = p.parse_args()
    sys.path.insert(0, a.package_root)
    import sea_design

    if not sea_design.__file__.startswith(a.package_root):
        raise SystemExit(f"imported {sea_design.__file__}, not the package in {a.package_root}")
    jm_bm, wd, zd = benchmark_axes(a.n)
    api_map(jm_bm[:1], wd[-1:], zd[:1], a.method)  # warm-up, as the other paths get
    t0 = time.perf_counter()
    upper = api_map(jm_bm, wd, zd, a.method)
    dt = time.perf_counter() - t0
    np.save(a.out, upper)
    print(json.dumps({"seconds": dt, "points": int(upper.size)}))


if __name__ == "__main__":
    main()
