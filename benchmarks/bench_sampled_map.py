"""Benchmark (issue 22): a b* map of the deployed controller, engine vs one point at a time.

The benchmark grid of the issue: j_m/b_m 0.2:5 (log) × ω_d 20:50 × ζ_d 0.7:1.1 at 1 kHz
with Table I's delays; at each point the gains and the b* bracket of the sampled-data
certificate. Two gains, each its own table (``--method``): those ``sea-design design``
deploys (tuned on the loop that runs, ``method="implemented"``, at the certified α fixed
point) and the paper's corrected gains at the delay-free α_max (the deployed controller
of the issue's baseline: ``tune_pd``, ``alpha_max``, ``check_passivity``). Side by side in
one run:

* **engine, one point a chunk** — ``sampled_map(..., chunk_size=1)``: every bracket
  certified alone, as before the batched kernel;
* **engine, batched** — the default chunks (``default_chunk_size``: 1/8 of the map, 8 to
  32 points), whose brackets are certified together
  (``env_damping_brackets``: band proofs in lockstep, designs of one structure enclosed
  in one pass), in-process and with 2 worker processes;
* **public API, one point at a time** — ``tune_pd`` (and ``alpha_max``) then
  ``check_passivity(..., model="implemented", margins=True)`` (b*, the verdict and the
  delay margin), serially: what a user's own loop over the grid costs;
* **the issue's baseline** — the same loop on the whole package as it was at
  ``REF`` (``tests/reference_certificate.py``: where the speed work started, 166 ms a
  point when the issue was filed), read with ``git archive`` and run in a process of its
  own (``_api_map.py``); ``--no-reference`` skips it (no git checkout).

Every path computes every point's b* bracket; the run reports whether each path's upper
ends equal the public API's (the same certificate: identical brackets expected), and how
far the baseline's are from them (another certificate of the same b*: within the search's
tolerance). Speed-ups are given against both the API and the baseline.

Then the brackets alone (``--brackets``, on by default): the corrected designs' b*
brackets by ``env_damping_brackets`` in chunks of 1, 4, 8, 16 and all, ms a bracket (what
``DEFAULT_CHUNK_SIZE`` is chosen from), with the b* search's float estimates from the split
criterion (``passivity.sampled_estimate.CriterionGrid``) and, as the baseline, from the
closed forms at every damping (the search before it; the same proofs); the brackets of the
two are compared (both certified; their ends differ by the estimates' rounding).

Last, the machine's own 2-process speed-up on a trivially parallel pure-Python loop (no
numpy, no shared state): the most 2 workers can give over one process here.

``--pairs N``: then, per gain set, N alternating pairs of the engine on 2 workers and the
baseline back to back, each pair's ratio and their median (in the main table the two run a
minute or more apart, and this machine's speed drifts within minutes).

Wall times (the machine is shared; run it quiet). Run:
``python benchmarks/bench_sampled_map.py [--n 3,4,3] [--method implemented,corrected]
[--no-brackets] [--no-reference] [--pairs N]``.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from _api_map import RATE, api_map, benchmark_axes

import sea_design as sd
from sea_design.model.gains import DobFilter
from sea_design.passivity import sampled_damping
from sea_design.passivity.sampled import env_damping_brackets
from sea_design.passivity.sampled_estimate import ALIAS_ORDERS, CriterionGrid
from sea_design.passivity.sampled_port import actuator_port
from sea_design.sweeps import sampled_map
from sea_design.sweeps.sampled import default_chunk_size

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))  # the reference commit is the test's
from reference_certificate import REF, whole_package  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--n", default="3,4,3", help="points along jm/bm, wd, zd (default 3,4,3)")
    p.add_argument(
        "--method", default="implemented,corrected", help="gains: implemented, corrected or both"
    )
    p.add_argument(
        "--no-brackets", action="store_true", help="skip the brackets-by-chunk-size table"
    )
    p.add_argument(
        "--no-reference",
        action="store_true",
        help=f"skip the public API at {REF[:10]} (the issue's baseline; needs git)",
    )
    p.add_argument(
        "--pairs",
        type=int,
        default=0,
        help="then N alternating pairs (engine on 2 workers, the baseline): each pair's ratio",
    )
    a = p.parse_args()
    jm_bm, wd, zd = benchmark_axes(a.n)
    base = sd.Actuator.symbitron()
    size = jm_bm.size * wd.size * zd.size
    print(
        f"b* map of the deployed controller: {a.n.replace(',', ' x ')} = {size} points, "
        f"{RATE:g} Hz, T_i = {base.ti * 1e3:g} ms, T_o = {base.to * 1e3:g} ms"
    )
    with tempfile.TemporaryDirectory(prefix="sd_ref_api_") as tmp:
        ref_root = None if a.no_reference else whole_package(Path(tmp))
        for method in a.method.split(","):
            _bench(method, jm_bm, wd, zd, size, a.n, ref_root)
        if ref_root is not None and a.pairs > 0:
            for method in a.method.split(","):
                _pairs(method, jm_bm, wd, zd, a.n, ref_root, a.pairs)
    if not a.no_brackets:
        _brackets(jm_bm, wd, zd)
    _machine_scaling()


def _reference_api(root: Path, n: str, method: str) -> tuple[float, np.ndarray]:
    """(seconds, b* upper ends) of :func:`_api_map.api_map` on the package at ``root``, in
    a process of its own (its modules must not meet today's)."""
    out = root / f"upper_{method}.npy"
    run = subprocess.run(
        [sys.executable, str(HERE / "_api_map.py"), "--package-root", str(root), "--n", n,
         "--method", method, "--out", str(out)],
        capture_output=True, text=True, check=True, cwd=root,
    )  # fmt: skip
    return float(json.loads(run.stdout.strip().splitlines()[-1])["seconds"]), np.load(out)


def _pairs(method: str, jm_bm, wd, zd, n: str, ref_root: Path, pairs: int) -> None:
    """The engine on 2 workers and the baseline, back to back, ``pairs`` times: each pair's
    ratio and their median (in the main table the two run a minute or more apart, and this
    shared machine's speed drifts within minutes: the median is the figure to quote)."""
    print(f"\ngains: {method}, {pairs} pairs (engine on 2 workers, then the baseline)")
    ratios = []
    for i in range(pairs):
        t0 = time.perf_counter()
        sampled_map(jm_bm, wd, zd, rate_hz=RATE, method=method, workers=2)
        engine = time.perf_counter() - t0
        baseline, _ = _reference_api(ref_root, n, method)
        ratios.append(baseline / engine)
        print(
            f"  pair {i + 1}: engine {engine:.2f} s, baseline {baseline:.2f} s, {ratios[-1]:.2f}x"
        )
    print(
        f"  median {float(np.median(ratios)):.2f}x (least {min(ratios):.2f}x, most "
        f"{max(ratios):.2f}x)"
    )


def _spin(n: int) -> int:
    acc = 0
    for i in range(n):
        acc += i * i % 7
    return acc


def _machine_scaling(n: int = 3_000_000, repeats: int = 5) -> None:
    """Two equal pure-Python loops, one after the other and on 2 processes, alternately
    ``repeats`` times (the least of each: the machine's speed drifts)."""
    serial = both = math.inf
    with ProcessPoolExecutor(2) as pool:
        list(pool.map(_spin, [1000, 1000]))  # the processes started outside the timing
        for _ in range(repeats):
            t0 = time.perf_counter()
            _spin(n), _spin(n)
            serial = min(serial, time.perf_counter() - t0)
            t0 = time.perf_counter()
            list(pool.map(_spin, [n, n]))
            both = min(both, time.perf_counter() - t0)
    print(
        f"\nthis machine, 2 processes of a pure-Python loop: {serial / both:.2f}x one process "
        f"({serial:.2f} s serial, {both:.2f} s on 2, the least of {repeats} each): the most "
        "2 workers can give here"
    )


class _ClosedForms(CriterionGrid):
    """The baseline estimate: the closed forms at every damping (no alias order is enough,
    so no alias tables are built and every damping goes to the closed forms)."""

    def _decay_bounds(self) -> list[float]:
        return [math.inf] * len(ALIAS_ORDERS)


def _corrected_ports(jm_bm, wd, zd) -> list:
    base = sd.Actuator.symbitron()
    q = DobFilter(10.0)
    ports = []
    for r in jm_bm:
        act = sd.Actuator(r * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
        free = act.without_delays()
        for w in wd:
            for z in zd:
                try:
                    pd = sd.tune_pd(free, w, z)
                    alpha = sd.alpha_max(free, pd, q.cutoff_hz).alpha
                    ports.append(actuator_port(sd.discretize(act, pd, alpha, q, RATE), act))
                except sd.SeaDesignError:
                    continue
    return ports


def _brackets(jm_bm, wd, zd) -> None:
    ports = _corrected_ports(jm_bm, wd, zd)
    n = len(ports)
    env_damping_brackets(ports[:2])  # warm-up
    print(f"\nb* brackets of the {n} corrected designs, ms a bracket (env_damping_brackets)")
    sizes = (1, 4, 8, 16, n)
    head = f"{'float estimates':<44}" + "".join(f"{f'chunks of {c}':>14}" for c in sizes)
    print(head)
    print("-" * len(head))
    found = {}
    for label, grid in (
        ("split criterion (sampled_estimate)", CriterionGrid),
        ("closed forms at every damping (baseline)", _ClosedForms),
    ):
        sampled_damping.CriterionGrid = grid
        try:
            cells = []
            for chunk in sizes:
                t0 = time.perf_counter()
                out = []
                for i in range(0, n, chunk):
                    out += env_damping_brackets(ports[i : i + chunk])
                cells.append(1e3 * (time.perf_counter() - t0) / n)
                found[label] = out
        finally:
            sampled_damping.CriterionGrid = CriterionGrid
        print(f"{label:<44}" + "".join(f"{c:>14.1f}" for c in cells))
    split, closed = found.values()
    rel = max(abs(a.upper - b.upper) / b.upper for a, b in zip(split, closed))
    print(
        f"all certified: {all(b.certified for b in split + closed)}; upper ends differ by "
        f"at most {rel:.1e} (relative)"
    )


def _bench(method: str, jm_bm, wd, zd, size: int, n: str, ref_root: Path | None) -> None:
    # warm-up (imports, CasADi function construction, caches) outside the timings
    sampled_map(jm_bm[:1], wd[:1], zd[:2], rate_hz=RATE, method=method)
    rows = []
    maps = {}
    cases = [
        ("engine, in-process, one point a chunk (each bracket alone)", None, 1),
        (f"engine, in-process, batched (chunks of {default_chunk_size(size)})", None, None),
        ("engine, 2 workers, batched", 2, None),
    ]
    for label, workers, chunk in cases:
        t0 = time.perf_counter()
        ds = sampled_map(
            jm_bm,
            wd,
            zd,
            rate_hz=RATE,
            method=method,
            workers=workers,
            chunk_size=chunk,
        )
        dt = time.perf_counter() - t0
        maps[label] = ds["env_damping_needed"].values
        rows.append((label, dt, size / dt))
    t0 = time.perf_counter()
    upper = api_map(jm_bm, wd, zd, method)
    dt = time.perf_counter() - t0
    api_rate = base_rate = size / dt
    rows.append(("public API, one point at a time (tune_pd + check_passivity)", dt, api_rate))
    ref_upper = None
    if ref_root is not None:
        dt, ref_upper = _reference_api(ref_root, n, method)
        base_rate = size / dt
        rows.append((f"public API at {REF[:10]} (the issue's baseline)", dt, base_rate))
    print(f"\ngains: {method}")
    head = f"{'path':<62} {'wall s':>8} {'points/s':>9} {'x API':>7} {'x baseline':>11}"
    print(head)
    print("-" * len(head))
    for label, dt, rate in rows:
        print(
            f"{label:<62} {dt:>8.2f} {rate:>9.2f} {rate / api_rate:>7.2f} "
            f"{rate / base_rate if ref_upper is not None else math.nan:>11.2f}"
        )
    for label, mine in maps.items():
        both = np.isfinite(mine) & np.isfinite(upper)
        same = np.array_equal(np.isfinite(mine), np.isfinite(upper))
        equal = bool(np.array_equal(mine[both], upper[both]))
        print(
            f"b* upper end, {label} vs public API: {int(both.sum())} points, identical: "
            f"{equal}; the same points feasible: {same}"
        )
    if ref_upper is not None:  # two certificates of one b*: each upper end is ≥ b*
        both = np.isfinite(ref_upper) & np.isfinite(upper)
        rel = np.max(np.abs(ref_upper[both] - upper[both]) / upper[both]) if both.any() else 0.0
        print(
            f"b* upper end, public API vs at {REF[:10]}: {int(both.sum())} points, the same "
            f"points feasible: {np.array_equal(np.isfinite(ref_upper), np.isfinite(upper))}, "
            f"largest relative difference {rel:.2g}"
        )


if __name__ == "__main__":
    main()
