"""Benchmark (issue 16): the cost of bound, verified checkpoints.

Side by side in one run, on the same grid: the sweep without a checkpoint
(the baseline), with a checkpoint (every chunk packed with its binding and
SHA-256, written atomically), and the resume of the complete checkpoint
(every chunk read back and verified, nothing computed).

Run: ``python benchmarks/bench_checkpoint.py [--n 40] [--chunk 200] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from sea_design.sweeps import remove_checkpoint, sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=40, help="points per axis (grid n^3)")
    ap.add_argument("--chunk", type=int, default=200, help="points per chunk")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    axes = (np.geomspace(0.1, 10, a.n), np.linspace(20, 50, a.n), np.linspace(0.7, 1.5, a.n))
    n_points = a.n**3
    n_chunks = -(-n_points // a.chunk)
    rows = {"no checkpoint (baseline)": [], "with checkpoint": [], "resume, all verified": []}
    for _ in range(a.repeat):
        t = time.perf_counter()
        ref = sweep(*axes, chunk_size=a.chunk)
        rows["no checkpoint (baseline)"].append(time.perf_counter() - t)
        folder = Path(tempfile.mkdtemp()) / "ck"
        t = time.perf_counter()
        sweep(*axes, chunk_size=a.chunk, checkpoint=str(folder))
        rows["with checkpoint"].append(time.perf_counter() - t)
        t = time.perf_counter()
        again = sweep(*axes, chunk_size=a.chunk, checkpoint=str(folder), resume=True)
        rows["resume, all verified"].append(time.perf_counter() - t)
        assert again.identical(ref)
        remove_checkpoint(folder)
        shutil.rmtree(folder.parent, ignore_errors=True)
    base = min(rows["no checkpoint (baseline)"])
    print(f"grid {a.n}^3 = {n_points} points, {n_chunks} chunks of {a.chunk}; best of {a.repeat}")
    print(f"  {'':28} {'time [s]':>9} {'points/s':>10} {'vs baseline':>12}")
    for name, ts in rows.items():
        best = min(ts)
        print(f"  {name:28} {best:9.3f} {n_points / best:10.0f} {best / base:11.3f}x")
    per_chunk = (min(rows["with checkpoint"]) - base) / n_chunks
    print(f"  checkpoint overhead per chunk: {per_chunk * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
