"""``sea-design sweep``: certified α_max maps (Fig. 6)."""

from __future__ import annotations

import argparse
import math
import signal
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._limits import check_sweep
from .._outputs import check_distinct, check_file, check_folder
from .._validate import PHYSICAL_RANGES, in_range
from ._common import (
    UsageError,
    add_allow_large_flag,
    count,
    interrupt_on_sigterm,
    parse_float,
    parse_int,
    quantity,
)
from ._uncertainty import add_uncertainty_flag, parse_uncertainty

if TYPE_CHECKING:  # the parser answers --help without numpy
    import numpy as np

__all__ = ["register", "parse_range"]

_KINDS = {
    "jm-bm": "time_constant",
    "wd": "frequency",
    "zd": "damping_ratio",
    "rate": "rate",
    "alpha": "fraction",
    "env-damping": "environment_damping",
}


def _range_spec(
    text: str, name: str, default_n: int, allow_zero: bool = False, command: str = "sweep"
) -> tuple[float, float, int]:
    """``START:STOP[:N]`` or a single number -> (start, stop, n), validated, nothing allocated.

    Bounds must be > 0 (``allow_zero``: >= 0).
    """
    field = name.replace("-", "_")

    def bad(why: str) -> UsageError:
        return UsageError(f"sea-design {command}: argument --{name}: {text!r}: {why}", field=field)

    parts = text.split(":")
    if len(parts) not in (1, 2, 3):
        raise bad("expected START:STOP[:N]")
    try:
        vals = [parse_float(p) for p in parts[:2]]
    except ValueError:
        raise bad("not a number") from None
    if not all(math.isfinite(v) for v in vals):
        raise bad("bounds must be finite")
    if any(v < 0 or (v == 0 and not allow_zero) for v in vals):
        raise bad("bounds must be >= 0" if allow_zero else "bounds must be > 0")
    kind = _KINDS.get(name)
    if kind is not None:
        r = PHYSICAL_RANGES[kind]
        if not all(r.contains(v) for v in vals):
            raise bad(f"outside the physical range {r.text()} of a {r.what}")
    if len(parts) == 1:
        return vals[0], vals[0], 1
    start, stop = vals
    if stop < start:
        raise bad("STOP < START")
    n = default_n
    if len(parts) == 3:
        try:
            n = parse_int(parts[2])
        except ValueError:
            raise bad("N must be an integer") from None
        if n < 1:
            raise bad("N must be >= 1")
    if start == stop:
        n = 1
    return start, stop, n


def _build(spec: tuple[float, float, int], *, log: bool) -> np.ndarray:
    import numpy as np  # lazy: keeps --help free of numpy

    start, stop, n = spec
    if n == 1:
        return np.array([start])
    return np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)


def parse_range(
    text: str,
    name: str,
    *,
    log: bool,
    default_n: int,
    allow_zero: bool = False,
    command: str = "sweep",
) -> np.ndarray:
    """``START:STOP[:N]`` or a single number; log-spaced when ``log``; ``allow_zero``: >= 0;
    errors name ``sea-design COMMAND``."""
    return _build(_range_spec(text, name, default_n, allow_zero, command), log=log)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="certified alpha_max maps (Fig. 6); --map implemented: the implemented loop",
        description="Certified alpha_max (eq. 28) on a grid. Ranges are "
        "START:STOP[:N]; jm/bm log-spaced, the others linear. The data format "
        "follows the extension of -o (.nc NetCDF, .csv CSV). --map implemented: the "
        "bandwidth and peak of the paper's gains on the implemented loop (and with --tune "
        "the implemented tuning) over rate x delay x wd x zd. --method implemented (every "
        "map): the gains tuned on the loop that runs, those 'sea-design design' deploys, "
        "instead of the paper's corrected ones. The output and the file's attributes "
        "(gains_method, gains_*) name the gains used.",
    )
    p.add_argument(
        "--jm-bm", default=None, help="j_m/b_m range, s (default 0.1:10:25; not --map implemented)"
    )
    p.add_argument("--wd", default="20:50:31", help="bandwidth range, Hz (default %(default)s)")
    p.add_argument("--zd", default="0.7:1.5:5", help="damping range (default %(default)s)")
    p.add_argument(
        "--wq", type=quantity("frequency"), default=10.0, help="Q cutoff, Hz (default 10)"
    )
    p.add_argument(
        "--zq", type=quantity("damping_ratio"), default=1 / math.sqrt(2), help="Q damping"
    )
    p.add_argument(
        "--omega-n",
        type=quantity("angular_frequency"),
        default=None,
        help="natural frequency sqrt(k/jm) for K_P > 0, rad/s (default Table I)",
    )
    p.add_argument(
        "--map",
        choices=("alpha", "implemented", "env-damping", "alpha-implemented"),
        default="alpha",
        help="alpha: certified alpha_max (Fig. 6); implemented: the paper's gains (and with "
        "--tune the implemented tuning) on the implemented loop over --rate x --delay-ms x "
        "--wd x --zd (see docs/implemented_tuning.md); env-damping: b*, the environment "
        "damping the implemented loop needs, and alpha-implemented: its alpha_max with "
        "--env-damping, over --jm-bm x --wd x --zd at one --rate (docs/sampled_passivity.md)",
    )
    p.add_argument(
        "--method",
        choices=("corrected", "implemented"),
        default=None,
        help="the gains at every point: corrected (default: the paper's eq. 13 on the "
        "delay-free model) or implemented (tuned on the loop that runs at --rate with "
        "--ti/--to, for the DOB gain it is deployed with: the gains 'sea-design design' "
        "deploys). --map alpha: needs one --rate (no default); one IPOPT tuning a point, "
        "~0.05 s (measured mean 48 ms with the exact certificate) against ~0.1 ms: ~500x "
        "slower, so the size guard refuses grids estimated over 1 h (--allow-large; "
        "--workers divides it), and the map is no longer normalized (b_m, k of Table I, "
        "j_m = jm_bm * b_m). --map implemented: the same as --tune (also ~0.1 s a point). "
        "--map env-damping|alpha-implemented: a b* point measured 74 ms against 38 ms, "
        "tuning included, its chunk's brackets certified together. The output and the "
        "file's attributes (gains_method, gains_*) name the gains used",
    )
    g = p.add_argument_group("--map implemented")
    g.add_argument(
        "--rate",
        default=None,
        help="control rates, Hz (log; default 500:4000:7; one rate for env-damping and "
        "alpha-implemented, default 1000; one rate, required, for --map alpha "
        "--method implemented)",
    )
    g.add_argument(
        "--delay-ms", default=None, help="total delay T_i + T_o, ms (linear; default 0:4:5)"
    )
    g.add_argument(
        "--ti-fraction",
        type=quantity("fraction"),
        default=None,
        help="T_i / (T_i + T_o) (default Table I: 1/3)",
    )
    g.add_argument(
        "--alpha",
        default=None,
        help="DOB gain, or max: certified alpha_max of the paper's gains / the implemented "
        "fixed point (default max; --map implemented and env-damping)",
    )
    g.add_argument(
        "--tune",
        action="store_true",
        help="also tune on the loop at every point (= --method implemented)",
    )
    p.add_argument(
        "-o",
        "--output",
        default=None,
        help="NetCDF (.nc) or CSV (.csv) (default alpha_map.nc; implemented_map.nc)",
    )
    p.add_argument("--plot", default=None, help="map image (PNG/SVG); default: next to -o")
    p.add_argument("--no-plot", action="store_true", help="do not write the map image")
    p.add_argument("--workers", type=count(1, 4096), default=None, help="local worker processes")
    p.add_argument("--scheduler", default=None, help="Dask distributed scheduler address")
    p.add_argument(
        "--chunk-size",
        type=count(1, 10**8),
        default=None,
        help="points per chunk/checkpoint (default 16384; 32 with --method implemented; "
        "env-damping and alpha-implemented: 1/8 of the map, 8 to 32; --map implemented: "
        "one (rate, delay) pair)",
    )
    p.add_argument(
        "--checkpoint",
        default=None,
        help="checkpoint folder: new, empty or this sweep's (default: OUTPUT.chunks)",
    )
    p.add_argument("--resume", action="store_true", help="finish an interrupted sweep")
    p.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress (a bar with ETA on a terminal, else a line every 10 s) or summary",
    )
    add_allow_large_flag(p)
    add_uncertainty_flag(p)
    g = p.add_argument_group(
        "--map env-damping | alpha-implemented (sampled-data certificate; seconds per point); "
        "--ti/--to also for --method implemented"
    )
    g.add_argument(
        "--env-damping",
        type=quantity("environment_damping"),
        default=None,
        help="environment damping for --map alpha-implemented, N*m*s/rad (0)",
    )
    g.add_argument(
        "--ti", type=quantity("delay"), default=None, help="delay controller->motor, s (0.001)"
    )
    g.add_argument(
        "--to", type=quantity("delay"), default=None, help="delay sensor->controller, s (0.002)"
    )
    p.set_defaults(run=run)


def _relative_box(text: str | None) -> tuple[float, float] | None:
    """--uncertainty for a normalized map: relative jm and bm half-widths only."""
    if text is None:
        return None
    spec = parse_uncertainty(text, "sea-design sweep")
    rel: dict[str, float] = {}
    for key, value in spec.items():
        if isinstance(value, tuple):
            raise UsageError(
                f"sea-design sweep: --uncertainty {key}: a map over j_m/b_m needs relative "
                "half-widths (e.g. jm=10%), not absolute intervals"
            )
        if key == "delay":
            raise UsageError("sea-design sweep: --uncertainty delay: the map is delay-free")
        if key in ("jm", "bm") and value >= 1.0:
            raise UsageError(f"sea-design sweep: --uncertainty {key}: must be < 100%")
        rel[key] = value
    # k does not change the sign of Re Z (see docs/robust_alpha.md): accepted, not needed
    return (rel.get("jm", 0.0), rel.get("bm", 0.0))


def _report(log: list[warnings.WarningMessage]) -> None:
    """One stderr line per distinct warning of the run (checkpoint notes first)."""
    from ..sweeps.store import CheckpointWarning  # lazy: keeps --help free of the design stack

    seen = set()
    for w in sorted(log, key=lambda w: not issubclass(w.category, CheckpointWarning)):
        text = " ".join(str(w.message).split())
        if text in seen:
            continue
        seen.add(text)
        kind = "note" if issubclass(w.category, CheckpointWarning) else "warning"
        print(f"sea-design sweep: {kind}: {text}", file=sys.stderr)


#: flag (dest) -> the maps it applies to (every other flag applies to every map)
_APPLIES = {
    "jm_bm": ("alpha", "env-damping", "alpha-implemented"),
    "delay_ms": ("implemented",),
    "ti_fraction": ("implemented",),
    "alpha": ("implemented", "env-damping"),
    "env_damping": ("alpha-implemented",),
    "ti": ("alpha", "env-damping", "alpha-implemented"),
    "to": ("alpha", "env-damping", "alpha-implemented"),
    "omega_n": ("alpha",),
    "uncertainty": ("alpha",),
    "chunk_size": ("alpha", "env-damping", "alpha-implemented"),
}
_WHY = {
    "jm_bm": "(its axes are --rate x --delay-ms x --wd x --zd, at Table I's j_m/b_m)",
    "delay_ms": "(the delays are --ti/--to)",
    "ti_fraction": "(the delays are --ti/--to)",
    "env_damping": "(only --map alpha-implemented certifies against an environment damping)",
    "omega_n": "(only the alpha map of the corrected gains decides K_P > 0 at omega_n)",
    "uncertainty": "(only the alpha map has a robust variant)",
    "chunk_size": "(a chunk is one (rate, delay) pair)",
}


def _check_flags(a: argparse.Namespace) -> None:
    """Refuse every flag given that does not apply to the chosen map, naming it."""
    for dest, maps in _APPLIES.items():
        if getattr(a, dest, None) is None or a.map in maps:
            continue
        why = _WHY.get(dest, "")
        if dest == "alpha" and a.map == "alpha-implemented":
            why = "(alpha_max is the map's variable)"
        elif dest in ("ti", "to") and a.map == "implemented":
            why = "(the delays are the --delay-ms axis split by --ti-fraction)"
        elif dest == "alpha" and a.map == "alpha":
            why = "(alpha_max is the map's variable)"
        raise UsageError(
            f"sea-design sweep: --{dest.replace('_', '-')}: does not apply to --map {a.map}"
            + (f" {why}" if why else ""),
            field=dest,
        )
    if a.map == "alpha" and a.method != "implemented":
        for dest in ("ti", "to"):
            if getattr(a, dest) is not None:
                raise UsageError(
                    f"sea-design sweep: --{dest}: does not apply to the alpha map of the "
                    "corrected gains (delay-free); --method implemented tunes with the delays",
                    field=dest,
                )


def _alpha_arg(a: argparse.Namespace):
    """--alpha: None (max) or a DOB gain in [0, 1)."""
    if a.alpha is None or a.alpha == "max":
        return None
    try:
        value = float(a.alpha)
    except ValueError:
        raise UsageError(
            f"sea-design sweep: --alpha {a.alpha!r}: a number or max", field="alpha"
        ) from None
    return in_range("alpha", value, 0.0, 1.0, hi_open=True)


def _guard_ranges(ranges: dict[str, tuple[float, float, int]]) -> None:
    """The memory guard on the grid's size, before any axis is built."""
    import numpy as np

    shape = [r[2] for r in ranges.values()]
    check_sweep("grid", " x ".join(map(str, shape)), float(np.prod(shape, dtype=float)))


def _map_spec(a: argparse.Namespace) -> tuple[Any, dict[str, Any], str]:
    """(spec, sweep keywords, default output) of the chosen map: validated and size-guarded
    (memory, and the estimated run time), before anything is computed or written."""
    # lazy: keeps --help free of the design stack
    from .. import model, sweeps

    distributed = a.scheduler is not None
    if a.map == "implemented":
        ranges = {
            "rate": _range_spec("500:4000:7" if a.rate is None else a.rate, "rate", 7),
            "delay-ms": _range_spec(
                "0:4:5" if a.delay_ms is None else a.delay_ms, "delay-ms", 5, allow_zero=True
            ),
            "wd": _range_spec(a.wd, "wd", 31),
            "zd": _range_spec(a.zd, "zd", 5),
        }
        _guard_ranges(ranges)
        alpha = _alpha_arg(a)
        spec = sweeps.implemented.implemented_spec(
            _build(ranges["rate"], log=True),
            _build(ranges["delay-ms"], log=False) * 1e-3,
            _build(ranges["wd"], log=False),
            _build(ranges["zd"], log=False),
            ti_fraction=1.0 / 3.0 if a.ti_fraction is None else a.ti_fraction,
            q=model.gains.DobFilter(a.wq, a.zq),
            alpha="max" if alpha is None else alpha,
            tune=a.tune or a.method == "implemented",
            workers=a.workers,
            distributed=distributed,
        )
        return spec, {}, "implemented_map.nc"
    ranges = {
        "jm-bm": _range_spec("0.1:10:25" if a.jm_bm is None else a.jm_bm, "jm-bm", 25),
        "wd": _range_spec(a.wd, "wd", 31),
        "zd": _range_spec(a.zd, "zd", 5),
    }
    _guard_ranges(ranges)
    axes = (
        _build(ranges["jm-bm"], log=True),
        _build(ranges["wd"], log=False),
        _build(ranges["zd"], log=False),
    )
    act = _map_actuator(a)
    if a.map == "alpha":
        rate_hz = _alpha_map_rate(a)
        if a.chunk_size is None:
            a.chunk_size = 32 if a.method == "implemented" else 16384
        kw: dict[str, Any] = {
            "omega_n": a.omega_n,
            "chunk_size": a.chunk_size,
            "uncertainty": _relative_box(a.uncertainty),
            "method": a.method,
            "rate_hz": rate_hz,
        }
        if a.method == "implemented":
            kw["actuator"] = act
        alpha_spec = sweeps.engine.sweep_spec(
            *axes, a.wq, a.zq, workers=a.workers, distributed=distributed, **kw
        )
        return alpha_spec, {"axes": axes, **kw}, "alpha_map.nc"
    rate = _range_spec("1000" if a.rate is None else a.rate, "rate", 1)
    if rate[2] != 1:
        raise UsageError(
            f"sea-design sweep: --rate {a.rate!r}: one rate for --map {a.map}", field="rate"
        )
    sampled = sweeps.sampled.sampled_spec(
        *axes,
        a.wq,
        a.zq,
        rate_hz=rate[0],
        actuator=act,
        metric="env-damping" if a.map == "env-damping" else "alpha-max",
        env_damping=0.0 if a.env_damping is None else a.env_damping,
        alpha=_alpha_arg(a),
        method=a.method,
        chunk_size=a.chunk_size,
        workers=a.workers,
        distributed=distributed,
    )
    return sampled, {}, "sampled_map.nc"


def run(a: argparse.Namespace) -> int:
    # lazy: keeps --help free of the design stack
    from .. import plotting, sweeps

    _check_method(a)
    _check_flags(a)
    # everything is validated and size-guarded, and every output path checked, before
    # anything is computed or created (a refusal writes nothing)
    spec, kw, default_out = _map_spec(a)
    target = default_out if a.output is None else a.output
    out = check_file(target, field="output", suffixes=sweeps.store.DATA_FORMATS)
    plot = None
    if not a.no_plot:
        target = a.plot if a.plot is not None else out.with_suffix(".png")
        plot = check_file(target, field="plot", suffixes=plotting.figure.FIGURE_FORMATS)
    ckpt = Path(a.checkpoint) if a.checkpoint is not None else Path(str(out) + ".chunks")
    check_folder(a.checkpoint if a.checkpoint is not None else ckpt, field="checkpoint")
    check_distinct({"output": out, "plot": plot, "checkpoint": ckpt})
    if a.resume and not ckpt.is_dir():
        raise UsageError(
            f"sea-design sweep: --resume: no checkpoint folder {str(ckpt)!r}", field="resume"
        )
    sweeps.store.ChunkStore.check(ckpt, spec, resume=a.resume)
    client = sweeps.engine.connect(a.scheduler) if a.scheduler is not None else None
    old = signal.signal(signal.SIGTERM, interrupt_on_sigterm)
    try:
        with warnings.catch_warnings(record=True) as log:
            warnings.simplefilter("always")
            run_kw: dict[str, Any] = {
                "workers": a.workers,
                "scheduler": client,
                "checkpoint": str(ckpt),
                "resume": a.resume,
                "progress": not a.quiet,
            }
            if a.map == "alpha":
                jm, wd, zd = kw.pop("axes")
                ds = sweeps.engine.sweep(jm, wd, zd, a.wq, a.zq, **kw, **run_kw)
            else:
                ds = spec.assemble(sweeps.engine.run_map(spec, **run_kw))
    except KeyboardInterrupt:
        print(
            f"sea-design sweep: interrupted; finished chunks kept in {str(ckpt)!r}, "
            "rerun with --resume",
            file=sys.stderr,
        )
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
        if client is not None:
            client.close()
    _report(log)
    sweeps.store.write_dataset(ds, out)
    if plot is not None:
        plotting.plot_sweep_map(ds, plot)
    sweeps.store.remove_checkpoint(
        ckpt
    )  # the result is written: remove what the sweep wrote, nothing else
    if a.map == "implemented":
        return _summary_implemented(a, ds, out)
    if a.map != "alpha":
        return _summary_sampled(a, ds, out, spec)
    n = ds.sizes["jm_bm"] * ds.sizes["wd_hz"] * ds.sizes["zd"]
    cert = int(ds["certified"].sum())
    kd = int(ds["kd_feasible"].sum())
    if not a.quiet:
        print(
            f"sweep: {n} points, {kd} with K_D >= 0, {cert} certified; "
            f"alpha_max in [{float(ds.alpha_max.min()):.4f}, {float(ds.alpha_max.max()):.4f}] "
            f"-> {out}"
        )
        print(f"  {_gains_line(a.method, ds, kw.get('rate_hz'), _map_actuator(a))}")
    return 0 if cert == kd else 1


def _summary_sampled(a: argparse.Namespace, ds, out: Path, spec) -> int:
    """``--map env-damping|alpha-implemented``: b* or alpha_max(B) of the implemented loop."""
    n = int(ds["feasible"].size)
    ok = int(ds["feasible"].sum())
    cert = int(ds["certified"].sum())
    var = "env_damping_needed" if spec.metric == "env-damping" else "alpha_max"
    if not a.quiet:
        print(
            f"sweep (implemented loop, {var}): {n} points, {ok} feasible, {cert} certified; "
            f"{var} in [{float(ds[var].min()):.4g}, {float(ds[var].max()):.4g}] -> {out}"
        )
        print(f"  {_gains_line(a.method, ds, spec.rate_hz, spec.actuator)}")
    return 0 if cert == ok else 1


def _summary_implemented(a: argparse.Namespace, ds, out: Path) -> int:
    import numpy as np  # lazy: keeps --help free of numpy

    if not a.quiet:
        rates, delays = ds["rate_hz"].values, ds["delay_s"].values * 1e3
        err = ds["paper_bandwidth_error"].values
        print("paper's gains on the implemented loop: median bandwidth error over wd x zd, %")
        print("  rate Hz \\ delay ms " + " ".join(f"{d:>7.3g}" for d in delays))
        for i, r in enumerate(rates):
            med = []
            for j in range(len(delays)):
                cell = err[i, j][np.isfinite(err[i, j])]
                med.append(float(np.median(cell)) * 100 if cell.size else math.nan)
            print(f"  {r:>17.6g} " + " ".join(f"{m:>+7.1f}" for m in med))
        print(
            "  gains: corrected (paper_*: eq. 13 on the delay-free model; not at any rate), "
            f"K_P in {_span(ds['paper_kp'])}, K_D in {_span(ds['paper_kd'])} s"
        )
        if "implemented_feasible" in ds:
            ok = ds["implemented_feasible"]
            print(
                f"implemented tuning: {int(np.nansum(ok.values))} of "
                f"{int(np.sum(np.isfinite(ok.values)))} demands feasible"
            )
            print(
                "  gains: implemented (implemented_*: tuned at each point's rate_hz and "
                f"delay_s), K_P in {_span(ds['implemented_kp'])}, "
                f"K_D in {_span(ds['implemented_kd'])} s"
            )
        print(f"-> {out}")
    return 0


def _check_method(a: argparse.Namespace) -> None:
    """Resolve ``--method`` (default corrected) and refuse what does not apply to it."""
    if a.tune:
        if a.map != "implemented":
            raise UsageError("sea-design sweep: --tune needs --map implemented", field="tune")
        if a.method == "corrected":
            raise UsageError(
                "sea-design sweep: --tune is --method implemented, not corrected", field="tune"
            )
    if a.method is None:
        a.method = "corrected"
    if a.method != "implemented" or a.map != "alpha":
        if a.map == "alpha" and a.rate is not None:
            raise UsageError(
                "sea-design sweep: --rate: the alpha map of the corrected gains is "
                "delay-free and rate-free; --method implemented tunes at a --rate",
                field="rate",
            )
        return
    for flag, given in (("--omega-n", a.omega_n), ("--uncertainty", a.uncertainty)):
        if given is not None:
            raise UsageError(
                f"sea-design sweep: {flag}: not with --method implemented (the map of the "
                "implemented gains is nominal; the tuning decides feasibility)",
                field=flag.lstrip("-").replace("-", "_"),
            )


def _alpha_map_rate(a: argparse.Namespace) -> float | None:
    """The one rate of ``--map alpha --method implemented`` (None for corrected)."""
    if a.method != "implemented":
        return None
    if a.rate is None:
        raise UsageError(
            "sea-design sweep: --method implemented needs --rate (one rate, Hz: the rate "
            "the gains are tuned at)",
            field="rate",
        )
    rate = parse_range(a.rate, "rate", log=True, default_n=1)
    if rate.size != 1:
        raise UsageError(
            f"sea-design sweep: --rate {a.rate!r}: one rate for --map alpha --method implemented",
            field="rate",
        )
    return float(quantity("rate")(str(rate[0])))


def _map_actuator(a: argparse.Namespace):
    """Table I's b_m, k with the delays --ti/--to (the plant of the implemented tuning)."""
    from ..model.actuator import Actuator  # lazy: keeps --help free of the design stack

    t = Actuator.symbitron()
    ti = 1e-3 if a.ti is None else a.ti
    to = 2e-3 if a.to is None else a.to
    return Actuator(t.jm, t.bm, t.k, ti, to, t.tau_max)


def _span(da) -> str:
    import numpy as np  # lazy: keeps --help free of numpy

    v = np.asarray(da.values, dtype=float)
    v = v[np.isfinite(v)]
    return "[-]" if v.size == 0 else f"[{v.min():.4g}, {v.max():.4g}]"


def _gains_line(method: str, ds, rate_hz: float | None, act) -> str:
    """One line naming the gains of a map: method, K_P/K_D (range) and the rate."""
    if method != "implemented":
        kp = f", K_P in {_span(ds['kp'])}, K_D in {_span(ds['kd'])} s" if "kp" in ds else ""
        return (
            "gains: corrected (eq. 13, tuned on the delay-free model at every point, "
            f"not at any rate){kp}"
        )
    return (
        f"gains: implemented, tuned at every point on the loop at {rate_hz:g} Hz, "
        f"T_i={act.ti * 1e3:g} ms, T_o={act.to * 1e3:g} ms (alpha: the fixed point), "
        f"K_P in {_span(ds['kp'])}, K_D in {_span(ds['kd'])} s"
    )
