"""``sea-design sweep``: certified α_max maps (Fig. 6)."""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from pathlib import Path
from typing import Literal

import numpy as np

from ._common import UsageError, positive_number

__all__ = ["register", "parse_range"]


def parse_range(
    text: str, name: str, *, log: bool, default_n: int, allow_zero: bool = False
) -> np.ndarray:
    """``START:STOP[:N]`` or a single number; log-spaced when ``log``; ``allow_zero``: >= 0."""
    parts = text.split(":")
    if len(parts) not in (1, 2, 3):
        raise UsageError(f"sea-design sweep: --{name} {text!r}: expected START:STOP[:N]")
    try:
        vals = [float(p) for p in parts[:2]]
    except ValueError:
        raise UsageError(f"sea-design sweep: --{name} {text!r}: not a number") from None
    if not all(math.isfinite(v) for v in vals):
        raise UsageError(f"sea-design sweep: --{name} {text!r}: bounds must be finite")
    if any(v < 0 or (v == 0 and not allow_zero) for v in vals):
        bound = ">= 0" if allow_zero else "> 0"
        raise UsageError(f"sea-design sweep: --{name} {text!r}: bounds must be {bound}")
    if len(parts) == 1:
        return np.array(vals)
    start, stop = vals
    if stop < start:
        raise UsageError(f"sea-design sweep: --{name} {text!r}: STOP < START")
    n = default_n
    if len(parts) == 3:
        try:
            n = int(parts[2])
        except ValueError:
            raise UsageError(f"sea-design sweep: --{name} {text!r}: N must be an integer") from None
        if n < 1:
            raise UsageError(f"sea-design sweep: --{name} {text!r}: N must be >= 1")
    if n == 1 or start == stop:
        return np.array([start])
    return np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="certified alpha_max maps (Fig. 6); --map implemented: the implemented loop",
        description="Certified alpha_max (eq. 28) on a grid. Ranges are "
        "START:STOP[:N]; jm/bm log-spaced, the others linear. --map implemented: the "
        "bandwidth and peak of the paper's gains on the implemented loop (and with --tune "
        "the implemented tuning) over rate x delay x wd x zd.",
    )
    p.add_argument("--jm-bm", default="0.1:10:25", help="j_m/b_m range, s (default %(default)s)")
    p.add_argument("--wd", default="20:50:31", help="bandwidth range, Hz (default %(default)s)")
    p.add_argument("--zd", default="0.7:1.5:5", help="damping range (default %(default)s)")
    p.add_argument("--wq", type=positive_number, default=10.0, help="Q cutoff, Hz (default 10)")
    p.add_argument("--zq", type=positive_number, default=1 / math.sqrt(2), help="Q damping")
    p.add_argument(
        "--omega-n",
        type=positive_number,
        default=None,
        help="natural frequency sqrt(k/jm) for K_P > 0, rad/s (default Table I)",
    )
    p.add_argument(
        "--map",
        choices=("alpha", "implemented"),
        default="alpha",
        help="alpha: certified alpha_max (Fig. 6); implemented: the paper's gains (and with "
        "--tune the implemented tuning) on the implemented loop over --rate x --delay-ms x "
        "--wd x --zd (see docs/implemented_tuning.md)",
    )
    g = p.add_argument_group("--map implemented")
    g.add_argument("--rate", default="500:4000:7", help="control rates, Hz (log; %(default)s)")
    g.add_argument(
        "--delay-ms", default="0:4:5", help="total delay T_i + T_o, ms (linear; %(default)s)"
    )
    g.add_argument(
        "--ti-fraction", type=float, default=1.0 / 3.0, help="T_i / (T_i + T_o) (Table I: 1/3)"
    )
    g.add_argument(
        "--alpha",
        default="max",
        help="DOB gain, or max: certified alpha_max of the paper's gains / the implemented "
        "fixed point (default max)",
    )
    g.add_argument("--tune", action="store_true", help="also tune on the loop at every point")
    p.add_argument("-o", "--output", default=None, help="NetCDF (.nc) or CSV (.csv)")
    p.add_argument("--plot", default=None, help="map image (PNG/SVG); default: next to -o")
    p.add_argument("--no-plot", action="store_true", help="do not write the map image")
    p.add_argument("--workers", type=int, default=None, help="local worker processes")
    p.add_argument("--scheduler", default=None, help="Dask distributed scheduler address")
    p.add_argument("--chunk-size", type=int, default=16384, help="points per chunk/checkpoint")
    p.add_argument("--checkpoint", default=None, help="checkpoint folder (default: OUTPUT.chunks)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted sweep")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def _sigterm(signum, frame):  # finished chunks are already on disk
    raise KeyboardInterrupt


def _run_implemented(a: argparse.Namespace) -> int:
    from ..model.gains import DobFilter
    from ..sweeps.implemented import implemented_map
    from ..sweeps.store import write_dataset

    rates = parse_range(a.rate, "rate", log=True, default_n=7)
    delays = parse_range(a.delay_ms, "delay-ms", log=False, default_n=5, allow_zero=True)
    wd = parse_range(a.wd, "wd", log=False, default_n=31)
    zd = parse_range(a.zd, "zd", log=False, default_n=5)
    if a.alpha == "max":
        alpha: float | Literal["max"] = "max"
    else:
        try:
            alpha = float(a.alpha)
        except ValueError:
            raise UsageError(f"sea-design sweep: --alpha {a.alpha!r}: a number or max") from None
    if a.workers is not None and a.workers < 1:
        raise UsageError(f"sea-design sweep: --workers {a.workers}: must be >= 1")
    out = Path(a.output or "implemented_map.nc")
    if not out.parent.exists():
        raise UsageError(f"sea-design sweep: -o {out}: folder {str(out.parent)!r} does not exist")
    ds = implemented_map(
        rates,
        delays * 1e-3,
        wd,
        zd,
        ti_fraction=a.ti_fraction,
        q=DobFilter(a.wq, a.zq),
        alpha=alpha,
        tune=a.tune,
        workers=a.workers,
    )
    write_dataset(ds, out)
    if not a.quiet:
        err = ds["paper_bandwidth_error"]
        print("paper's gains on the implemented loop: median bandwidth error over wd x zd, %")
        print("  rate Hz \\ delay ms " + " ".join(f"{d:>7.3g}" for d in delays))
        for i, r in enumerate(rates):
            med = [float(np.nanmedian(err.values[i, j])) * 100 for j in range(len(delays))]
            print(f"  {r:>17.6g} " + " ".join(f"{m:>+7.1f}" for m in med))
        if a.tune:
            ok = ds["implemented_feasible"]
            print(
                f"implemented tuning: {int(np.nansum(ok.values))} of "
                f"{int(np.sum(np.isfinite(ok.values)))} demands feasible"
            )
        print(f"-> {out}")
    return 0


def run(a: argparse.Namespace) -> int:
    from ..sweeps.engine import sweep
    from ..sweeps.store import write_dataset

    if a.map == "implemented":
        return _run_implemented(a)
    a.output = a.output or "alpha_map.nc"

    jm_bm = parse_range(a.jm_bm, "jm-bm", log=True, default_n=25)
    wd = parse_range(a.wd, "wd", log=False, default_n=31)
    zd = parse_range(a.zd, "zd", log=False, default_n=5)
    if a.workers is not None and a.workers < 1:
        raise UsageError(f"sea-design sweep: --workers {a.workers}: must be >= 1")
    if a.chunk_size < 1:
        raise UsageError(f"sea-design sweep: --chunk-size {a.chunk_size}: must be >= 1")
    out = Path(a.output)
    if not out.parent.exists():
        raise UsageError(
            f"sea-design sweep: -o {a.output}: folder {str(out.parent)!r} does not exist"
        )
    ckpt = a.checkpoint or str(out) + ".chunks"
    if a.resume and not os.path.isdir(ckpt):
        raise UsageError(f"sea-design sweep: --resume: no checkpoint folder {ckpt!r}")
    old = signal.signal(signal.SIGTERM, _sigterm)
    try:
        ds = sweep(
            jm_bm,
            wd,
            zd,
            a.wq,
            a.zq,
            omega_n=a.omega_n,
            chunk_size=a.chunk_size,
            workers=a.workers,
            scheduler=a.scheduler,
            checkpoint=ckpt,
            resume=a.resume,
            progress=not a.quiet,
        )
    except KeyboardInterrupt:
        print(
            f"sea-design sweep: interrupted; finished chunks kept in {ckpt!r}, rerun with --resume",
            file=sys.stderr,
        )
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    write_dataset(ds, out)
    if not a.no_plot:
        from ..plotting import plot_sweep_map

        plot_sweep_map(ds, a.plot or str(out.with_suffix(".png")))
    import shutil

    shutil.rmtree(ckpt, ignore_errors=True)  # the result is written: the checkpoint is done
    n = ds.sizes["jm_bm"] * ds.sizes["wd_hz"] * ds.sizes["zd"]
    cert = int(ds["certified"].sum())
    kd = int(ds["kd_feasible"].sum())
    if not a.quiet:
        print(
            f"sweep: {n} points, {kd} with K_D >= 0, {cert} certified; "
            f"alpha_max in [{float(ds.alpha_max.min()):.4f}, {float(ds.alpha_max.max()):.4f}] "
            f"-> {out}"
        )
    return 0 if cert == kd else 1
