"""``sea-design sweep``: certified α_max maps (Fig. 6)."""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from pathlib import Path

import numpy as np

from ._common import UsageError, positive_number

__all__ = ["register", "parse_range"]


def parse_range(text: str, name: str, *, log: bool, default_n: int) -> np.ndarray:
    """``START:STOP[:N]`` or a single number; log-spaced when ``log``."""
    parts = text.split(":")
    if len(parts) not in (1, 2, 3):
        raise UsageError(f"sea-design sweep: --{name} {text!r}: expected START:STOP[:N]")
    try:
        vals = [float(p) for p in parts[:2]]
    except ValueError:
        raise UsageError(f"sea-design sweep: --{name} {text!r}: not a number") from None
    if not all(math.isfinite(v) for v in vals):
        raise UsageError(f"sea-design sweep: --{name} {text!r}: bounds must be finite")
    if any(v <= 0 for v in vals):
        raise UsageError(f"sea-design sweep: --{name} {text!r}: bounds must be > 0")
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
        help="certified alpha_max maps over jm/bm, wd, zd (Fig. 6)",
        description="Certified alpha_max (eq. 28) on a grid. Ranges are "
        "START:STOP[:N]; jm/bm log-spaced, the others linear.",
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
    p.add_argument("-o", "--output", default="alpha_map.nc", help="NetCDF (.nc) or CSV (.csv)")
    p.add_argument("--plot", default=None, help="map image (PNG/SVG); default: next to -o")
    p.add_argument("--no-plot", action="store_true", help="do not write the map image")
    p.add_argument("--workers", type=int, default=None, help="local worker processes")
    p.add_argument("--scheduler", default=None, help="Dask distributed scheduler address")
    p.add_argument("--chunk-size", type=int, default=16384, help="points per chunk/checkpoint")
    p.add_argument("--checkpoint", default=None, help="checkpoint folder (default: OUTPUT.chunks)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted sweep")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    g = p.add_argument_group("implemented loop (sampled, delayed; seconds per point)")
    g.add_argument(
        "--implemented",
        choices=("env-damping", "alpha-max"),
        default=None,
        help="map b* (env-damping) or alpha_max with --env-damping (alpha-max) of the "
        "exported controller at --rate on the sampled plant with --ti/--to",
    )
    g.add_argument("--rate", type=positive_number, default=1000.0, help="sample rate, Hz (1000)")
    g.add_argument(
        "--env-damping", type=float, default=0.0, help="environment damping, N*m*s/rad (0)"
    )
    g.add_argument("--ti", type=float, default=1e-3, help="delay controller->motor, s (0.001)")
    g.add_argument("--to", type=float, default=2e-3, help="delay sensor->controller, s (0.002)")
    p.set_defaults(run=run)


def _sigterm(signum, frame):  # finished chunks are already on disk
    raise KeyboardInterrupt


def _run_implemented(a: argparse.Namespace, jm_bm, wd, zd, out: Path) -> int:
    from ..model.actuator import Actuator
    from ..sweeps.implemented import sweep_implemented
    from ..sweeps.store import write_dataset

    if not (a.env_damping >= 0 and a.ti >= 0 and a.to >= 0):
        raise UsageError("sea-design sweep: --env-damping, --ti and --to must be >= 0")
    t = Actuator.symbitron()
    act = Actuator(t.jm, t.bm, t.k, a.ti, a.to, t.tau_max)
    ds = sweep_implemented(
        jm_bm,
        wd,
        zd,
        a.wq,
        a.zq,
        rate_hz=a.rate,
        actuator=act,
        metric=a.implemented,
        env_damping=a.env_damping,
        workers=a.workers,
    )
    write_dataset(ds, out)
    n = int(ds["feasible"].size)
    ok = int(ds["feasible"].sum())
    cert = int(ds["certified"].sum())
    var = "env_damping_needed" if a.implemented == "env-damping" else "alpha_max"
    if not a.quiet:
        print(
            f"sweep (implemented, {var}): {n} points, {ok} feasible, {cert} certified; "
            f"{var} in [{float(ds[var].min()):.4g}, {float(ds[var].max()):.4g}] -> {out}"
        )
    return 0 if cert == ok else 1


def run(a: argparse.Namespace) -> int:
    from ..sweeps.engine import sweep
    from ..sweeps.store import write_dataset

    jm_bm = parse_range(a.jm_bm, "jm-bm", log=True, default_n=25)
    wd = parse_range(a.wd, "wd", log=False, default_n=31)
    zd = parse_range(a.zd, "zd", log=False, default_n=5)
    if a.implemented is not None:
        out = Path(a.output)
        if not out.parent.exists():
            raise UsageError(
                f"sea-design sweep: -o {a.output}: folder {str(out.parent)!r} does not exist"
            )
        return _run_implemented(a, jm_bm, wd, zd, out)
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
