"""Benchmark: time per sample of the exported C step, ``PREFIX_step`` (baseline) side by side
with ``PREFIX_step_pc`` (the runtime passivity layer), double and float.

Run: ``python benchmarks/bench_c_step.py [--samples N]``. Each variant is compiled with
``-O2 -ffp-contract=off`` into a small program that steps the controller N times on a
deterministic input sequence (a closed loop is not needed for timing) and reports ns/step.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path

from sea_design import Actuator, DobFilter, tune_pd
from sea_design.discrete import discretize
from sea_design.export import render_all

MAIN = r"""
#include <stdio.h>
#include <time.h>
#include "b.h"
int main(void)
{
    b_t c;
    long i, n = %(n)dL;
    volatile b_real sink = 0;
    struct timespec t0, t1;
    b_init(&c);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (i = 0; i < n; ++i) {
        const b_real td = (b_real)((i %% 997) * 0.01), y = (b_real)((i %% 991) * 0.0101);
        sink += %(call)s;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%%.2f\n", ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)n);
    return sink == 12345.0;
}
"""


def time_variant(tmp: Path, precision: str, layer: bool, n: int) -> float:
    act = Actuator.symbitron()
    d = discretize(
        act, tune_pd(act, 30.0, 1.0), 0.6485, DobFilter(10.0), 1000.0, passivity_layer=layer or None
    )
    out = tmp / f"{precision}_{layer}"
    out.mkdir()
    for name, text in render_all(d, "b", precision).items():
        (out / name).write_text(text)
    call = "b_step_pc(&c, td, y, (b_real)((i % 89) * 0.001))" if layer else "b_step(&c, td, y)"
    (out / "main.c").write_text(MAIN % {"n": n, "call": call})
    exe = out / "m"
    subprocess.run(
        [
            "cc",
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            "-D_POSIX_C_SOURCE=199309L",
            str(out / "main.c"),
            str(out / "b.c"),
            "-I",
            str(out),
            "-o",
            str(exe),
        ],
        check=True,
    )
    return float(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=5_000_000)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        print(f"{'precision':>9}  {'PREFIX_step ns':>15}  {'PREFIX_step_pc ns':>18}  ratio")
        for prec in ("double", "float"):
            base = time_variant(tmp, prec, False, a.samples)
            pc = time_variant(tmp, prec, True, a.samples)
            print(f"{prec:>9}  {base:15.1f}  {pc:18.1f}  {pc / base:5.2f}")


if __name__ == "__main__":
    main()
