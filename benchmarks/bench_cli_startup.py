"""Benchmark: wall time of the CLI's answers that need only the parser.

``sea-design --help``, ``--version``, ``design --help`` and an argument error
(exit 2, one line), each run ``--repeat`` times (default 5) as a fresh process;
the median is reported next to a bare interpreter start (``python -c pass``)
for scale. Then ``python -X importtime`` of ``main(["--help"])``: the modules
that cost the most, by their own time and with what they import.

Run: ``python benchmarks/bench_cli_startup.py [--repeat N] [--top N]``. The
target of issue 22 is ``sea-design --help`` <= 0.5 s (median of 5).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

CASES = (
    ("--help", ["--help"], 0),
    ("--version", ["--version"], 0),
    ("design --help", ["design", "--help"], 0),
    ("argument error (gains --wd abc)", ["gains", "--wd", "abc", "--zd", "1"], 2),
)

HEAVY = ("numpy", "scipy", "casadi", "cvxpy", "flint", "matplotlib", "sympy", "xarray", "dask")


def _entry_point() -> list[str]:
    """The installed ``sea-design`` script (the one next to this interpreter, else PATH)."""
    here = Path(sysconfig.get_path("scripts")) / "sea-design"
    if here.is_file() and os.access(here, os.X_OK):
        return [str(here)]
    found = shutil.which("sea-design")
    if found:
        return [found]
    return [sys.executable, "-m", "sea_design"]


def _wall(cmd: list[str], expect: int) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, check=False)
    dt = time.perf_counter() - t0
    if proc.returncode != expect:
        raise SystemExit(f"{' '.join(cmd)}: exit {proc.returncode}, expected {expect}")
    return dt


def _median(cmd: list[str], expect: int, repeat: int) -> tuple[float, float, float]:
    times = [_wall(cmd, expect) for _ in range(repeat)]
    return statistics.median(times), min(times), max(times)


def _importtime(top: int) -> None:
    code = (
        "import contextlib, io, sys\n"
        "from sea_design.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    main(['--help'])\n"
        f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", code], capture_output=True, text=True, check=True
    )
    rows = []
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        self_us, cum_us, name = line[len("import time:") :].split("|")
        rows.append((int(self_us), int(cum_us), name.rstrip()))
    total = sum(r[0] for r in rows)
    print(f"\npython -X importtime, main(['--help']): {len(rows)} modules, {total / 1e3:.1f} ms")
    print(f"heavy libraries imported: {proc.stdout.strip()}")
    print(f"\ntop {top} by own time:")
    for s, c, name in sorted(rows, reverse=True)[:top]:
        print(f"  {s / 1e3:7.1f} ms  (cumulative {c / 1e3:7.1f} ms)  {name.strip()}")
    print(f"\ntop {top} top-level imports by cumulative time:")
    tops = [r for r in rows if not r[2].startswith("  ")]
    for _s, c, name in sorted(tops, key=lambda r: r[1], reverse=True)[:top]:
        print(f"  {c / 1e3:7.1f} ms  {name.strip()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per case (median; default 5)")
    ap.add_argument("--top", type=int, default=12, help="modules listed from importtime")
    a = ap.parse_args()
    cmd = _entry_point()
    print(f"command: {' '.join(cmd)}  ({a.repeat} runs each; median [min, max])")
    med, lo, hi = _median([sys.executable, "-c", "pass"], 0, a.repeat)
    print(f"  {'python -c pass (interpreter start)':<36} {med:6.3f} s  [{lo:.3f}, {hi:.3f}]")
    for label, args, expect in CASES:
        med, lo, hi = _median([*cmd, *args], expect, a.repeat)
        print(f"  {'sea-design ' + label:<36} {med:6.3f} s  [{lo:.3f}, {hi:.3f}]")
    _importtime(a.top)


if __name__ == "__main__":
    main()
