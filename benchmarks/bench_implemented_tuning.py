"""Benchmark (issue 12): one implemented tuning against the corrected root tuning.

``tune_pd(..., method="implemented")`` = contour scan (NumPy) + IPOPT on the
cached parametric NLP + re-measurement on SampledLoop + exact stability; with
``alpha="max"`` the fixed point repeats the tuning and the certified α_max a
few times, its later steps starting the NLP from the previous step's gains; the
column "a=max, full" times the same fixed point with the full solve (contour scan,
NLP, stability check) at every step, as before the warm start, side by side; the
column "before" the same α = "max" tunings on the package at ``--reference``
(default 246f44d: every NLP solved by IPOPT, before Newton's method on the
equalities was tried first; ``git archive``, a process of its own, same run).
Baseline: ``tune_pd(...)`` (corrected, bracketed root, delay-free).
The first implemented call of a process also builds the NLP's CasADi graph and
IPOPT solver (reported as "cold"). Target: median of one implemented tuning
(fixed α) ≤ 50 ms.

Run: ``python benchmarks/bench_implemented_tuning.py [--repeat N] [--reference REV]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import sea_design as sd
from sea_design.tuning.implemented import _alpha_fixed_point, _finish
from sea_design.tuning.implemented_nlp import make_demand
from sea_design.tuning.paper import tune_paper

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from reference_certificate import whole_package

TABLE_I = sd.Actuator.symbitron()
DEMANDS = [(20.0, 0.7), (30.0, 0.9), (30.0, 1.0), (40.0, 0.7), (50.0, 0.7)]


def _median_ms(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def _cold_ms() -> float:
    """First implemented tuning in a fresh process (imports excluded)."""
    code = (
        "import time, sea_design as sd\n"
        "import casadi, scipy.optimize, flint\n"
        "a = sd.Actuator.symbitron()\n"
        "sd.tune_pd(a, 30, 1.0)\n"
        "t = time.perf_counter()\n"
        "sd.tune_pd(a, 30, 1.0, method='implemented', rate_hz=1000.0, alpha=0.7)\n"
        "print(1e3 * (time.perf_counter() - t))\n"
    )
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    return float(out.stdout.strip().splitlines()[-1])


def _fixed_point_full(wd: float, zd: float):
    """tune_pd(alpha="max") with the full solve at every step of the fixed point."""
    dm = make_demand(TABLE_I, wd, zd, 1000.0, None, None, None, None, None)
    paper = tune_paper(TABLE_I.without_delays(), wd, zd)
    sol, a, a_max, it = _alpha_fixed_point(dm, paper.kp, paper.kd, warm=False)
    return _finish(dm, sol, a, "fixed point", a_max, it)


_REFERENCE_CODE = """
import json, statistics, sys, time
sys.path.insert(0, sys.argv[1])
import sea_design as sd
a, repeat = sd.Actuator.symbitron(), int(sys.argv[2])
kw = dict(method="implemented", rate_hz=1000.0, alpha="max")
sd.tune_pd(a, 30.0, 1.0, **kw)
out = []
for wd, zd in json.loads(sys.argv[3]):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        sd.tune_pd(a, wd, zd, **kw)
        ts.append(time.perf_counter() - t)
    out.append(1e3 * statistics.median(ts))
print(json.dumps(out))
"""


def _reference_ms(rev: str, repeat: int) -> list[float]:
    """Median ms of ``tune_pd(alpha="max")`` per demand on the package at ``rev``."""
    with tempfile.TemporaryDirectory(prefix="sd_ref_tuning_") as tmp:
        root = whole_package(Path(tmp), rev)
        run = subprocess.run(
            [sys.executable, "-c", _REFERENCE_CODE, str(root), str(repeat), json.dumps(DEMANDS)],
            capture_output=True, text=True, check=True, cwd=root,
        )  # fmt: skip
    return json.loads(run.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=15)
    p.add_argument("--reference", default="246f44d", help="git revision of the 'before' column")
    a = p.parse_args()
    # warm up: imports and the cached NLP structures
    sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.7)
    sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha="max")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {a.repeat} repeats")
    print(
        f"{'demand':<16} {'corrected root':>15} {'implemented a=0.7':>18} "
        f"{'implemented a=max':>18} {'a=max, full':>12} {'before':>10} {'ratio':>7}"
    )
    fixed = []
    before = _reference_ms(a.reference, max(3, a.repeat // 3))
    for (wd, zd), old in zip(DEMANDS, before):
        base = _median_ms(lambda wd=wd, zd=zd: sd.tune_pd(TABLE_I, wd, zd), a.repeat)
        impl = _median_ms(
            lambda wd=wd, zd=zd: sd.tune_pd(
                TABLE_I, wd, zd, method="implemented", rate_hz=1000.0, alpha=0.7
            ),
            a.repeat,
        )
        fp = _median_ms(
            lambda wd=wd, zd=zd: sd.tune_pd(
                TABLE_I, wd, zd, method="implemented", rate_hz=1000.0, alpha="max"
            ),
            max(3, a.repeat // 3),
        )
        full = _median_ms(lambda wd=wd, zd=zd: _fixed_point_full(wd, zd), max(3, a.repeat // 3))
        fixed.append(impl)
        print(
            f"{wd:g} Hz, zd {zd:<6g} {base:>12.3f} ms {impl:>15.1f} ms {fp:>15.1f} ms "
            f"{full:>9.1f} ms {old:>7.1f} ms {impl / base:>6.0f}x"
        )
    print(f"median of one implemented tuning (alpha fixed): {statistics.median(fixed):.1f} ms")
    print(f"'before': the package at {a.reference}, the same demands, a process of its own")
    print(f"cold (first call in a process, NLP build included): {_cold_ms():.0f} ms")


if __name__ == "__main__":
    main()
