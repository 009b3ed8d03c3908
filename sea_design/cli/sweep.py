"""``sea-design sweep``: certified α_max maps (Fig. 6)."""

from __future__ import annotations

import argparse
import math
import signal
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from ._common import UsageError, add_allow_large_flag, count, quantity
from ._uncertainty import add_uncertainty_flag, parse_uncertainty

if TYPE_CHECKING:  # the parser answers --help without numpy
    import numpy as np

__all__ = ["register", "parse_range"]

_KINDS = {"jm-bm": "time_constant", "wd": "frequency", "zd": "damping_ratio"}


def _range_spec(
    text: str, name: str, default_n: int, allow_zero: bool = False
) -> tuple[float, float, int]:
    """``START:STOP[:N]`` or a single number -> (start, stop, n), validated, nothing allocated.

    Bounds must be > 0 (``allow_zero``: >= 0).
    """
    field = name.replace("-", "_")

    def bad(why: str) -> UsageError:
        return UsageError(f"sea-design sweep: argument --{name}: {text!r}: {why}", field=field)

    parts = text.split(":")
    if len(parts) not in (1, 2, 3):
        raise bad("expected START:STOP[:N]")
    try:
        vals = [float(p) for p in parts[:2]]
    except ValueError:
        raise bad("not a number") from None
    if not all(math.isfinite(v) for v in vals):
        raise bad("bounds must be finite")
    if any(v < 0 or (v == 0 and not allow_zero) for v in vals):
        raise bad("bounds must be >= 0" if allow_zero else "bounds must be > 0")
    kind = _KINDS.get(name)
    if kind is not None:
        from .._validate import PHYSICAL_RANGES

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
            n = int(parts[2])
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
    text: str, name: str, *, log: bool, default_n: int, allow_zero: bool = False
) -> np.ndarray:
    """``START:STOP[:N]`` or a single number; log-spaced when ``log``; ``allow_zero``: >= 0."""
    return _build(_range_spec(text, name, default_n, allow_zero), log=log)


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
    p.add_argument("--jm-bm", default="0.1:10:25", help="j_m/b_m range, s (default %(default)s)")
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
        "~0.1 s (measured median 56 ms + the exact certificate) against ~0.1 ms: ~1000x "
        "slower, so the size guard refuses grids estimated over 1 h (--allow-large; "
        "--workers divides it), and the map is no longer normalized (b_m, k of Table I, "
        "j_m = jm_bm * b_m). --map implemented: the same as --tune (also ~0.1 s a point). "
        "--map env-damping|alpha-implemented: not slower (measured 0.27 s against 0.57 s "
        "a b* point). The output and the file's attributes (gains_method, gains_*) name "
        "the gains used",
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
        "--delay-ms", default="0:4:5", help="total delay T_i + T_o, ms (linear; %(default)s)"
    )
    g.add_argument(
        "--ti-fraction",
        type=quantity("fraction"),
        default=1.0 / 3.0,
        help="T_i / (T_i + T_o) (Table I: 1/3)",
    )
    g.add_argument(
        "--alpha",
        default="max",
        help="DOB gain, or max: certified alpha_max of the paper's gains / the implemented "
        "fixed point (default max)",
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
        help="points per chunk/checkpoint (default 16384; 32 with --method implemented)",
    )
    p.add_argument(
        "--checkpoint",
        default=None,
        help="checkpoint folder: new, empty or this sweep's (default: OUTPUT.chunks)",
    )
    p.add_argument("--resume", action="store_true", help="finish an interrupted sweep")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_allow_large_flag(p)
    add_uncertainty_flag(p)
    g = p.add_argument_group(
        "--map env-damping | alpha-implemented (sampled-data certificate; seconds per point); "
        "--ti/--to also for --method implemented"
    )
    g.add_argument(
        "--env-damping",
        type=quantity("environment_damping"),
        default=0.0,
        help="environment damping for --map alpha-implemented, N*m*s/rad (0)",
    )
    g.add_argument(
        "--ti", type=quantity("delay"), default=1e-3, help="delay controller->motor, s (0.001)"
    )
    g.add_argument(
        "--to", type=quantity("delay"), default=2e-3, help="delay sensor->controller, s (0.002)"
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


def _sigterm(signum, frame):  # finished chunks are already on disk
    raise KeyboardInterrupt


def _run_sampled(a: argparse.Namespace) -> int:
    """``--map env-damping|alpha-implemented``: b* or alpha_max(B) of the implemented loop."""
    from .._outputs import check_file
    from ..sweeps.sampled import sampled_map
    from ..sweeps.store import DATA_FORMATS, write_dataset

    jm_bm = parse_range(a.jm_bm, "jm-bm", log=True, default_n=25)
    wd = parse_range(a.wd, "wd", log=False, default_n=31)
    zd = parse_range(a.zd, "zd", log=False, default_n=5)
    rate = parse_range("1000" if a.rate is None else a.rate, "rate", log=True, default_n=1)
    if rate.size != 1:
        raise UsageError(f"sea-design sweep: --rate {a.rate!r}: one rate for --map {a.map}")
    out = check_file(
        "sampled_map.nc" if a.output is None else a.output, field="output", suffixes=DATA_FORMATS
    )
    act = _map_actuator(a)
    metric: Literal["env-damping", "alpha-max"] = (
        "env-damping" if a.map == "env-damping" else "alpha-max"
    )
    ds = sampled_map(
        jm_bm,
        wd,
        zd,
        a.wq,
        a.zq,
        rate_hz=float(rate[0]),
        actuator=act,
        metric=metric,
        env_damping=a.env_damping,
        workers=a.workers,
        method=a.method,
    )
    write_dataset(ds, out)
    n = int(ds["feasible"].size)
    ok = int(ds["feasible"].sum())
    cert = int(ds["certified"].sum())
    var = "env_damping_needed" if metric == "env-damping" else "alpha_max"
    if not a.quiet:
        print(
            f"sweep (implemented loop, {var}): {n} points, {ok} feasible, {cert} certified; "
            f"{var} in [{float(ds[var].min()):.4g}, {float(ds[var].max()):.4g}] -> {out}"
        )
        print(f"  {_gains_line(a.method, ds, float(rate[0]), act)}")
    return 0 if cert == ok else 1


def _report(log: list[warnings.WarningMessage]) -> None:
    """One stderr line per distinct warning of the run (checkpoint notes first)."""
    from ..sweeps.store import CheckpointWarning

    seen = set()
    for w in sorted(log, key=lambda w: not issubclass(w.category, CheckpointWarning)):
        text = " ".join(str(w.message).split())
        if text in seen:
            continue
        seen.add(text)
        kind = "note" if issubclass(w.category, CheckpointWarning) else "warning"
        print(f"sea-design sweep: {kind}: {text}", file=sys.stderr)


def _run_implemented(a: argparse.Namespace) -> int:
    import numpy as np  # lazy: keeps --help free of numpy

    from .._outputs import check_file
    from ..model.gains import DobFilter
    from ..sweeps.implemented import implemented_map
    from ..sweeps.store import DATA_FORMATS, write_dataset

    rates = parse_range("500:4000:7" if a.rate is None else a.rate, "rate", log=True, default_n=7)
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
    tune = a.tune or a.method == "implemented"
    out = check_file(
        "implemented_map.nc" if a.output is None else a.output,
        field="output",
        suffixes=DATA_FORMATS,
    )
    ds = implemented_map(
        rates,
        delays * 1e-3,
        wd,
        zd,
        ti_fraction=a.ti_fraction,
        q=DobFilter(a.wq, a.zq),
        alpha=alpha,
        tune=tune,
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
        print(
            "  gains: corrected (paper_*: eq. 13 on the delay-free model; not at any rate), "
            f"K_P in {_span(ds['paper_kp'])}, K_D in {_span(ds['paper_kd'])} s"
        )
        if tune:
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


def run(a: argparse.Namespace) -> int:
    import numpy as np  # lazy: keeps --help free of numpy

    from .._limits import check_sweep
    from .._outputs import check_distinct, check_file, check_folder
    from ..plotting.figure import FIGURE_FORMATS
    from ..sweeps.engine import sweep_spec
    from ..sweeps.store import DATA_FORMATS, ChunkStore, remove_checkpoint, write_dataset

    _check_method(a)
    if a.map == "implemented":
        return _run_implemented(a)
    if a.map in ("env-damping", "alpha-implemented"):
        return _run_sampled(a)
    rate_hz = _alpha_map_rate(a)
    act = _map_actuator(a)
    if a.chunk_size is None:
        a.chunk_size = 32 if a.method == "implemented" else 16384
    if a.output is None:
        a.output = "alpha_map.nc"
    ranges = {
        "jm-bm": _range_spec(a.jm_bm, "jm-bm", 25),
        "wd": _range_spec(a.wd, "wd", 31),
        "zd": _range_spec(a.zd, "zd", 5),
    }
    shape = [r[2] for r in ranges.values()]
    check_sweep("grid", " x ".join(map(str, shape)), float(np.prod(shape, dtype=float)))
    # every output path is checked before anything is computed or created
    out = check_file(a.output, field="output", suffixes=DATA_FORMATS)
    plot = None
    if not a.no_plot:
        target = a.plot if a.plot is not None else out.with_suffix(".png")
        plot = check_file(target, field="plot", suffixes=FIGURE_FORMATS)
    ckpt = Path(a.checkpoint) if a.checkpoint is not None else Path(str(out) + ".chunks")
    check_folder(a.checkpoint if a.checkpoint is not None else ckpt, field="checkpoint")
    check_distinct({"output": out, "plot": plot, "checkpoint": ckpt})
    if a.resume and not ckpt.is_dir():
        raise UsageError(
            f"sea-design sweep: --resume: no checkpoint folder {str(ckpt)!r}", field="resume"
        )
    axes = (
        _build(ranges["jm-bm"], log=True),
        _build(ranges["wd"], log=False),
        _build(ranges["zd"], log=False),
    )
    box = _relative_box(a.uncertainty)
    gains_kw = {"method": a.method, "rate_hz": rate_hz}
    if a.method == "implemented":
        gains_kw["actuator"] = act
    spec = sweep_spec(
        *axes,
        a.wq,
        a.zq,
        omega_n=a.omega_n,
        chunk_size=a.chunk_size,
        uncertainty=box,
        workers=a.workers,
        distributed=a.scheduler is not None,
        **gains_kw,
    )
    ChunkStore.check(ckpt, spec, resume=a.resume)
    from ..sweeps.engine import sweep

    old = signal.signal(signal.SIGTERM, _sigterm)
    try:
        with warnings.catch_warnings(record=True) as log:
            warnings.simplefilter("always")
            ds = sweep(
                *axes,
                a.wq,
                a.zq,
                omega_n=a.omega_n,
                chunk_size=a.chunk_size,
                workers=a.workers,
                scheduler=a.scheduler,
                checkpoint=str(ckpt),
                resume=a.resume,
                progress=not a.quiet,
                uncertainty=box,
                **gains_kw,
            )
    except KeyboardInterrupt:
        print(
            f"sea-design sweep: interrupted; finished chunks kept in {str(ckpt)!r}, "
            "rerun with --resume",
            file=sys.stderr,
        )
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    _report(log)
    write_dataset(ds, out)
    if plot is not None:
        from ..plotting import plot_sweep_map

        plot_sweep_map(ds, plot)
    remove_checkpoint(ckpt)  # the result is written: remove what the sweep wrote, nothing else
    n = ds.sizes["jm_bm"] * ds.sizes["wd_hz"] * ds.sizes["zd"]
    cert = int(ds["certified"].sum())
    kd = int(ds["kd_feasible"].sum())
    if not a.quiet:
        print(
            f"sweep: {n} points, {kd} with K_D >= 0, {cert} certified; "
            f"alpha_max in [{float(ds.alpha_max.min()):.4f}, {float(ds.alpha_max.max()):.4f}] "
            f"-> {out}"
        )
        print(f"  {_gains_line(a.method, ds, rate_hz, act)}")
    return 0 if cert == kd else 1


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
    from ..model.actuator import Actuator

    t = Actuator.symbitron()
    return Actuator(t.jm, t.bm, t.k, a.ti, a.to, t.tau_max)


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
