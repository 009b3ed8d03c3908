"""``sea-design frontier``: the certified trade-off front of the loop that runs."""

from __future__ import annotations

import argparse
import dataclasses
import math
import signal
import sys
from pathlib import Path
from typing import Any

from .._outputs import check_distinct, check_file, check_folder
from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    count,
    emit_json,
    interrupt_on_sigterm,
    number,
    quantity,
)
from .sweep import parse_range

__all__ = ["register"]


def _damping_list(text: str) -> list[float]:
    """``--env-damping``: ``START:STOP[:N]`` (log-spaced) or ``B1,B2,...`` (single values)."""
    parts = text.split(",")
    if len(parts) > 1 and any(":" in p for p in parts):
        raise UsageError(
            f"sea-design frontier: argument --env-damping: {text!r}: a range START:STOP[:N] "
            "or a comma list of values, not both",
            field="env_damping",
        )
    out: list[float] = []
    for part in parts:
        vals = parse_range(part.strip(), "env-damping", log=True, default_n=8, command="frontier")
        out += [float(v) for v in vals]
    return out


def _alphas(text: str) -> list[float]:
    """``--alpha``: ``START:STOP[:N]`` in [0, 1), linear."""
    vals = [
        float(v)
        for v in parse_range(
            text, "alpha", log=False, default_n=10, allow_zero=True, command="frontier"
        )
    ]
    if max(vals) >= 1.0:
        raise UsageError(
            f"sea-design frontier: argument --alpha: {text!r}: must be < 1 (the loop has no "
            "DC gain at alpha = 1)",
            field="alpha",
        )
    return vals


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "frontier",
        help="certified trade-off front of the loop that runs: best designs per contact damping B",
        description="For each contact damping B, the best designs of the loop that runs whose "
        "coupling with every passive environment of damping >= B is proven passive "
        "(b* <= B, the sampled-data certificate of the exported controller): the highest "
        "bandwidth reached with the demanded peak, and the lowest worst |Z| over --band "
        "(an estimate on a 400-point grid). The search is a grid over --wd x --alpha, each "
        "point tuned on the loop that runs for its alpha (--method implemented), on the sweep "
        "engine (chunks, --checkpoint/--resume, --workers, --scheduler, the size guard). "
        "Every design on the front prints the export-c command that writes its C. See "
        "docs/frontier.md.",
    )
    add_actuator_flags(p)
    p.add_argument("--rate", type=quantity("rate"), default=1000.0, help="control rate, Hz (1000)")
    p.add_argument(
        "--delay-ms",
        type=number,
        default=None,
        help="total loop delay T_i + T_o, ms, split as the actuator's (Table I: 1/3 on the "
        "input side); not with --ti/--to",
    )
    p.add_argument(
        "--env-damping",
        default="0.1,0.2,0.5,1",
        help="contact dampings B, N*m*s/rad: START:STOP[:N] (log-spaced, N default 8) or a "
        "comma list (default %(default)s)",
    )
    p.add_argument("--wd", default="10:50:9", help="bandwidth grid, Hz (default %(default)s)")
    p.add_argument("--alpha", default="0:0.9:10", help="DOB gain grid (default %(default)s)")
    p.add_argument(
        "--zd", type=quantity("damping_ratio"), default=1.0, help="demanded damping ratio (1)"
    )
    p.add_argument(
        "--wq", type=quantity("frequency"), default=10.0, help="DOB filter cutoff, Hz (10)"
    )
    p.add_argument(
        "--zq",
        type=quantity("damping_ratio"),
        default=1 / math.sqrt(2),
        help="DOB filter damping (Butterworth 0.7071)",
    )
    p.add_argument("--band", default="0.1:10", help="band of the worst |Z|, Hz (default 0.1:10)")
    p.add_argument(
        "--peak-db",
        type=number,
        default=None,
        help="resonant peak to reach, dB (default: the paper's design's at each --wd, --zd)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", default=None, help="NetCDF (.nc) or CSV (.csv) of grid+front")
    p.add_argument("--plot", default=None, help="figure of the front (PNG/SVG)")
    p.add_argument("--workers", type=count(1, 4096), default=None, help="local worker processes")
    p.add_argument("--scheduler", default=None, help="Dask distributed scheduler address")
    p.add_argument("--chunk-size", type=count(1, 10**8), default=None, help="points per chunk (4)")
    p.add_argument(
        "--checkpoint",
        default=None,
        help="checkpoint folder (default with -o: OUTPUT.chunks; none without -o)",
    )
    p.add_argument("--resume", action="store_true", help="finish an interrupted run")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress, no table")
    add_allow_large_flag(p)
    p.set_defaults(run=run)


def _actuator(a: argparse.Namespace):
    act = actuator_from_args(a)
    if a.delay_ms is None:
        return act
    if a.ti is not None or a.to is not None:
        raise UsageError(
            "sea-design frontier: --delay-ms sets T_i + T_o: give it or --ti/--to, not both",
            field="delay_ms",
        )
    try:
        total = quantity("delay")(repr(a.delay_ms * 1e-3))
    except argparse.ArgumentTypeError as exc:
        raise UsageError(
            f"sea-design frontier: argument --delay-ms: {exc}", field="delay_ms"
        ) from None
    frac = act.ti / (act.ti + act.to) if act.ti + act.to > 0 else 1.0 / 3.0
    return dataclasses.replace(act, ti=total * frac, to=total * (1.0 - frac))


def _band(text: str) -> tuple[float, float]:
    parts = text.split(":")
    if len(parts) != 2:
        raise UsageError(
            f"sea-design frontier: --band {text!r}: expected LO:HI in Hz", field="band"
        )
    try:
        lo, hi = (quantity("frequency")(x) for x in parts)
    except argparse.ArgumentTypeError as exc:
        raise UsageError(f"sea-design frontier: --band: {exc}", field="band") from None
    if not lo < hi:
        raise UsageError(f"sea-design frontier: --band {text!r}: needs LO < HI", field="band")
    return lo, hi


def run(a: argparse.Namespace) -> int:
    # lazy: keeps --help free of the design stack
    from .. import plotting, sweeps

    act = _actuator(a)
    spec = sweeps.frontier_spec(
        _damping_list(a.env_damping),
        rate_hz=a.rate,
        wd_hz=parse_range(a.wd, "wd", log=False, default_n=9, command="frontier"),
        alpha=_alphas(a.alpha),
        zd=a.zd,
        q_cutoff_hz=a.wq,
        q_damping=a.zq,
        actuator=act,
        band_hz=_band(a.band),
        peak_db=a.peak_db,
        chunk_size=a.chunk_size or sweeps.frontier.DEFAULT_CHUNK_SIZE,
        workers=a.workers,
        distributed=a.scheduler is not None,
    )
    # every output is checked before anything is computed (a refusal writes nothing)
    out = (
        None
        if a.output is None
        else check_file(a.output, field="output", suffixes=sweeps.store.DATA_FORMATS)
    )
    plot = (
        None
        if a.plot is None
        else check_file(a.plot, field="plot", suffixes=plotting.FIGURE_FORMATS)
    )
    ckpt = None
    if a.checkpoint is not None:
        ckpt = Path(a.checkpoint)
    elif out is not None:
        ckpt = Path(str(out) + ".chunks")
    if ckpt is not None:
        check_folder(ckpt, field="checkpoint")
        if a.resume and not ckpt.is_dir():
            raise UsageError(
                f"sea-design frontier: --resume: no checkpoint folder {str(ckpt)!r}", field="resume"
            )
        sweeps.store.ChunkStore.check(ckpt, spec, resume=a.resume)
    elif a.resume:
        raise UsageError("sea-design frontier: --resume needs -o or --checkpoint", field="resume")
    check_distinct({"output": out, "plot": plot, "checkpoint": ckpt})
    client = sweeps.engine.connect(a.scheduler) if a.scheduler is not None else None
    old = signal.signal(signal.SIGTERM, interrupt_on_sigterm)
    try:
        result = spec.assemble(
            sweeps.engine.run_map(
                spec,
                workers=a.workers,
                scheduler=client,
                checkpoint=None if ckpt is None else str(ckpt),
                resume=a.resume,
                progress=not (a.quiet or a.json),
            )
        )
    except KeyboardInterrupt:
        where = f"finished chunks kept in {str(ckpt)!r}, rerun with --resume" if ckpt else ""
        print(f"sea-design frontier: interrupted; {where}".rstrip("; "), file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
        if client is not None:
            client.close()
    if out is not None:
        sweeps.store.write_dataset(result.to_dataset(), out)
    if plot is not None:
        plotting.plot_frontier(result, plot)
    if ckpt is not None and a.checkpoint is None:
        sweeps.store.remove_checkpoint(ckpt)  # the result is written: remove what we wrote
    g = result.grid
    feasible = int((g["feasible"] > 0).sum())
    certified = int(((g["feasible"] > 0) & (g["certified"] > 0)).sum())
    rc = 0 if certified == feasible else 1
    if a.json:
        emit_json({**result.to_dict(), "actuator": act.to_dict(), "output": _str(out)})
        return rc
    if not a.quiet:
        _print(result, act, feasible, certified, out, plot)
    return rc


def _str(p: Path | None) -> str | None:
    return None if p is None else str(p)


def _print(result: Any, act: Any, feasible: int, certified: int, out, plot) -> None:
    spec = result.spec
    lo, hi = spec.band_hz
    print(
        f"frontier of the loop that runs: {spec.rate_hz:g} Hz, T_i + T_o = "
        f"{(act.ti + act.to) * 1e3:g} ms, zeta_d = {spec.zd:g}, Q {spec.q_cutoff_hz:g} Hz"
    )
    print(f"  {actuator_line(act)}")
    print(
        f"  grid {len(spec.wd_hz)} bandwidths x {len(spec.alpha)} alphas: {feasible} feasible "
        f"designs, {certified} with a certified b* bracket"
    )
    print(
        f"{'B N*m*s/rad':>12}  {'highest bandwidth (alpha, b*)':<36}  "
        f"{'lowest worst |Z| ' + f'{lo:g}-{hi:g} Hz (wd, alpha, b*)':<44}"
    )
    for p in result.points:
        if p.highest_bandwidth is None:
            print(f"{p.env_damping:>12.4g}  no design of the grid has b* <= B proven")
            continue
        h, z = p.highest_bandwidth, p.lowest_impedance
        assert z is not None  # both exist when one does
        left = f"{h.bandwidth_hz:.2f} Hz (alpha {h.alpha:.3g}, b* <= {h.env_damping_needed:.4g})"
        right = (
            f"{z.worst_impedance:.4g} N*m*s/rad ({z.wd_hz:g} Hz, alpha {z.alpha:.3g}, "
            f"b* <= {z.env_damping_needed:.4g})"
        )
        print(f"{p.env_damping:>12.4g}  {left:<36}  {right}")
    print("  b* <= B is proven (sampled-data certificate); |Z| is an estimate on a grid")
    last = next((p for p in reversed(result.points) if p.highest_bandwidth is not None), None)
    if last is not None:
        assert last.highest_bandwidth is not None
        print(
            f"  export the highest-bandwidth design for B = {last.env_damping:g}:\n    "
            f"{last.highest_bandwidth.export_command(spec)}"
        )
    for label, path in (("data", out), ("figure", plot)):
        if path is not None:
            print(f"  {label} -> {path}")
