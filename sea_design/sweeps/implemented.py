"""Maps of the implemented loop: the paper's gains and the implemented tuning vs rate and delay.

For every sample rate and total delay T_i + T_o (split with a fixed fraction
``ti_fraction`` into T_i), and every demand (ω_d, ζ_d):

* the paper's corrected gains (:func:`~sea_design.tuning.tune_pd_arrays`,
  delay-free) on the implemented loop — bandwidth, its relative error
  against the demand, and the peak — computed *vectorized* over the demands
  and a frequency grid with :class:`~sea_design.tuning.loop_model.LoopModel`
  (NumPy), the crossing refined by vectorized bisection, the peak by a
  parabola through the grid maximum in log frequency; closed-loop stability
  of each point is decided exactly (:func:`~sea_design.tuning.certify_loop_stability`);
* optionally (``tune=True``) the implemented tuning itself at every point
  (:func:`~sea_design.tuning.tune_implemented`, one IPOPT problem per point),
  with its refusals (``lowest_peak_db``).

The (rate, delay) pairs are the chunks of work of the sweep engine
(:func:`sea_design.sweeps.engine.run_map`): in-process, on local processes
(``workers``) or a Dask cluster, checkpointed and resumable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np

from .._limits import check_budget
from .._units import TWO_PI
from .._validate import in_range, instance
from .._version import __version__
from ..discrete.bilinear import MIN_RATE_FACTOR
from ..discrete.design import discretize
from ..errors import InfeasibleDesign, InvalidParameter, SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import DobFilter, PDGains
from ..passivity.vectorized import alpha_max_arrays
from ..tuning.implemented import tune_implemented
from ..tuning.loop_model import LoopModel, delay_free_peak_db
from ..tuning.stability import certify_loop_stability
from ..tuning.vectorized import tune_pd_arrays
from .engine import IMPLEMENTED_SECONDS_PER_POINT, axis, estimate_procs, run_map
from .spec import ChunkedGrid

__all__ = [
    "ImplementedMapSpec",
    "implemented_map",
    "implemented_spec",
    "IMPLEMENTED_VARIABLES",
    "SECONDS_PER_POINT",
]

_LEVEL_DB = -10.0 * math.log10(2.0)

#: output variables: name -> (long name, units); the ``implemented_*`` ones need ``tune``
IMPLEMENTED_VARIABLES = {
    "paper_kp": ("K_P of the paper's corrected tuning (delay-free)", "1"),
    "paper_kd": ("K_D of the paper's corrected tuning (delay-free)", "s"),
    "paper_alpha": ("DOB gain used with the paper's gains", "1"),
    "target_peak_db": ("peak of the paper's delay-free design (the damping's meaning)", "dB"),
    "paper_bandwidth_hz": ("-3 dB bandwidth of the paper's gains on the implemented loop", "Hz"),
    "paper_bandwidth_error": ("paper_bandwidth_hz / wd_hz - 1", "1"),
    "paper_peak_db": ("resonant peak of the paper's gains on the implemented loop", "dB"),
    "paper_stable": ("the paper's gains stabilize the implemented loop (exact)", "1"),
    "implemented_feasible": ("the implemented tuning meets the demand", "1"),
    "implemented_kp": ("K_P tuned on the implemented loop", "1"),
    "implemented_kd": ("K_D tuned on the implemented loop", "s"),
    "implemented_alpha": ("DOB gain the implemented gains were tuned for", "1"),
    "implemented_bandwidth_hz": ("bandwidth reached by the implemented gains", "Hz"),
    "implemented_peak_db": ("peak reached by the implemented gains", "dB"),
    "lowest_peak_db": ("refused demands: the lowest peak reachable at wd_hz", "dB"),
}


@dataclass(frozen=True)
class ImplementedMapSpec(ChunkedGrid):
    """Axes and fixed parameters of an implemented-loop map."""

    rate_hz: tuple[float, ...]
    delay_s: tuple[float, ...]
    wd_hz: tuple[float, ...]
    zd: tuple[float, ...]
    actuator: Actuator
    ti_fraction: float
    q: DobFilter
    alpha: float | Literal["max"]
    tune: bool

    map_name = "implemented"

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return (len(self.rate_hz), len(self.delay_s), len(self.wd_hz), len(self.zd))

    @property
    def n_chunks(self) -> int:
        """A chunk is one (rate, delay) pair: all its demands (wd × zd)."""
        return len(self.rate_hz) * len(self.delay_s)

    def chunk_len(self, i: int) -> int:
        return len(self.wd_hz) * len(self.zd)

    def variables(self) -> dict[str, tuple[str, str]]:
        return {
            n: v
            for n, v in IMPLEMENTED_VARIABLES.items()
            if self.tune or not n.startswith(("implemented_", "lowest_"))
        }

    def compute_chunk(self, i: int) -> dict[str, np.ndarray]:
        """Chunk ``i`` = the (rate, delay) pair ``divmod(i, len(delay_s))``, flattened."""
        ir, idl = divmod(i, len(self.delay_s))
        out = _chunk(self, ir, idl)
        return {n: np.asarray(out[n], dtype=float).ravel() for n in self.variables()}

    def assemble(self, results: dict[int, dict[str, np.ndarray]]):
        """The xarray.Dataset of the finished map."""
        return _dataset(self, results)

    def actuator_at(self, delay_s: float) -> Actuator:
        ti = self.ti_fraction * delay_s
        return replace(self.actuator, ti=ti, to=delay_s - ti, tau_max=None)


def _paper(spec: ImplementedMapSpec) -> dict[str, np.ndarray]:
    """Paper's gains, α and target peak per (wd, zd) (shape (nW, nZ))."""
    act = spec.actuator
    wd, zd = np.meshgrid(spec.wd_hz, spec.zd, indexing="ij")
    g = tune_pd_arrays(act.jm, act.bm, act.k, wd, zd)
    ok = g.feasible
    if spec.alpha == "max":
        r = alpha_max_arrays(
            act.jm / act.bm,
            np.where(ok, g.omega_c, np.nan),
            zd,
            spec.q.omega_q,
            spec.q.damping,
        )
        alpha = np.where(ok, r["alpha"], np.nan)
    else:
        alpha = np.where(ok, float(spec.alpha), np.nan)
    peak = np.full(wd.shape, np.nan)
    for i in zip(*np.nonzero(ok)):
        peak[i] = delay_free_peak_db(act, float(g.kp[i]), float(g.kd[i]))
    return {"kp": g.kp, "kd": g.kd, "alpha": alpha, "peak": peak, "ok": ok}


def _measure(model: Any, kp: np.ndarray, kd: np.ndarray, alpha: np.ndarray, rate_hz: float):
    """Vectorized bandwidth (Hz) and peak (dB) of the loop for 1-D arrays of gains and α."""
    f = np.geomspace(1e-2, 0.499 * rate_hz, 1200)
    grid = replace(model, alpha=alpha[:, None])
    with np.errstate(all="ignore"):
        h = grid.magnitude_db(kp[:, None], kd[:, None], TWO_PI * f[None, :])
    below = h < _LEVEL_DB
    has = below.any(axis=1)
    i = np.maximum(np.where(has, np.argmax(below, axis=1), 1), 1)
    lo, hi = np.log(f[i - 1]), np.log(f[i])
    point = replace(model, alpha=alpha)
    for _ in range(40):  # bisection on log f, all points at once
        mid = 0.5 * (lo + hi)
        with np.errstate(all="ignore"):
            up = point.magnitude_db(kp, kd, TWO_PI * np.exp(mid)) >= _LEVEL_DB
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    bw = np.where(has, np.exp(0.5 * (lo + hi)), np.inf)
    idx = np.arange(kp.size)
    j = np.clip(np.argmax(h, axis=1), 1, f.size - 2)
    y0, y1, y2 = h[idx, j - 1], h[idx, j], h[idx, j + 1]
    den = y0 - 2.0 * y1 + y2
    with np.errstate(all="ignore"):
        t = np.where(den < 0, 0.5 * (y0 - y2) / den, 0.0)
    return bw, np.maximum(y1 - 0.25 * (y0 - y2) * t, h.max(axis=1))


def _chunk(spec: ImplementedMapSpec, ir: int, idl: int) -> dict[str, np.ndarray]:
    """All variables at one (rate, delay) pair, each of shape (nW, nZ)."""
    rate, delay = spec.rate_hz[ir], spec.delay_s[idl]
    act = spec.actuator_at(delay)
    pp = _paper(spec)
    shape = pp["kp"].shape
    wd = np.broadcast_to(np.asarray(spec.wd_hz)[:, None], shape)
    ok = pp["ok"] & (rate >= 10.0 * wd)
    out = {n: np.full(shape, np.nan) for n in IMPLEMENTED_VARIABLES}
    out["paper_kp"], out["paper_kd"], out["paper_alpha"] = pp["kp"], pp["kd"], pp["alpha"]
    out["target_peak_db"] = pp["peak"]
    sel = np.nonzero(ok)
    if sel[0].size:
        kp, kd, al = pp["kp"][sel], pp["kd"][sel], pp["alpha"][sel]
        model = replace(LoopModel.of(act, rate, 1.0, spec.q), dob=bool(np.any(al != 0.0)))
        bw, pk = _measure(model, kp, kd, al, rate)
        stable = np.array(
            [
                certify_loop_stability(
                    discretize(act, PDGains(float(a), float(b)), float(c), spec.q, rate), act
                ).stable
                for a, b, c in zip(kp, kd, al)
            ]
        )
        out["paper_stable"][sel] = stable
        out["paper_bandwidth_hz"][sel] = np.where(stable, bw, np.nan)
        out["paper_peak_db"][sel] = np.where(stable, pk, np.nan)
        out["paper_bandwidth_error"][sel] = out["paper_bandwidth_hz"][sel] / wd[sel] - 1.0
    if spec.tune:
        _tune_chunk(spec, act, rate, ok, out)
    return out


def _tune_chunk(
    spec: ImplementedMapSpec, act: Actuator, rate: float, ok: np.ndarray, out: dict
) -> None:
    out["implemented_feasible"][ok] = 0.0
    for i, j in zip(*np.nonzero(ok)):
        try:
            d = tune_implemented(
                act, spec.wd_hz[i], spec.zd[j], rate_hz=rate, alpha=spec.alpha, q=spec.q
            )
        except InfeasibleDesign as exc:
            out["lowest_peak_db"][i, j] = exc.details.get("lowest_peak_db", math.nan)
            continue
        except SeaDesignError:  # e.g. the gains it reaches break the rate rule at this rate
            continue
        out["implemented_feasible"][i, j] = 1.0
        out["implemented_kp"][i, j] = d.kp
        out["implemented_kd"][i, j] = d.kd
        out["implemented_alpha"][i, j] = d.alpha
        out["implemented_bandwidth_hz"][i, j] = d.bandwidth_hz_achieved
        out["implemented_peak_db"][i, j] = d.peak_db_achieved


#: One (rate, delay, demand) point of the paper's gains (vectorized measurement and the
#: exact stability check), per process, for the size guard (measured ~5-50 ms).
SECONDS_PER_POINT = 0.02


def implemented_spec(
    rate_hz: Any,
    delay_s: Any,
    wd_hz: Any,
    zd: Any,
    *,
    actuator: Actuator | None = None,
    ti_fraction: float = 1.0 / 3.0,
    q: DobFilter | None = None,
    alpha: float | Literal["max"] = "max",
    tune: bool = False,
    workers: int | None = None,
    distributed: bool = False,
) -> ImplementedMapSpec:
    """The validated :class:`ImplementedMapSpec` of :func:`implemented_map`; checks the size
    guard (memory, and the run time unless on a cluster) before anything is computed.

    Raises
    ------
    InvalidParameter, InvalidType
        Naming the parameter (ranges: ``docs/input_ranges.md``); also a rate below
        10 × every demanded bandwidth (nothing of the map could be computed at it).
    sea_design.errors.TooLarge
        Over the memory or time limit (``with sea_design.allow_large():``).
    """
    if not (alpha == "max" or isinstance(alpha, (int, float))):
        raise InvalidParameter("alpha", alpha, "a number in [0, 1) or 'max'")
    sizes = [
        np.size(v) if not isinstance(v, (str, bytes)) else 1 for v in (rate_hz, delay_s, wd_hz, zd)
    ]
    n = float(np.prod(sizes, dtype=float))
    per_point = (IMPLEMENTED_SECONDS_PER_POINT if tune else 0.0) + SECONDS_PER_POINT
    procs = estimate_procs(workers)
    check_budget(
        "grid",
        " x ".join(map(str, sizes)),
        what=f"{n:.3g} points"
        + (" tuned on the implemented loop" if tune else " of the paper's gains on the loop")
        + f" (~{per_point:g} s a point, {procs} process(es))",
        memory_bytes=n * 8.0 * len(IMPLEMENTED_VARIABLES) * 3,
        seconds=n * per_point / procs,
        check_time=not distributed,
    )
    rates = axis("rate_hz", rate_hz, "rate")
    wds = axis("wd_hz", wd_hz, "frequency")
    slow = [r for r in rates if r < MIN_RATE_FACTOR * min(wds)]
    if slow:
        raise InvalidParameter(
            "rate_hz",
            slow[0],
            f"below {MIN_RATE_FACTOR:g} x every demanded bandwidth (the lowest is "
            f"{min(wds):g} Hz): nothing of the map can be computed at this rate",
        )
    if actuator is not None:
        instance("actuator", actuator, Actuator, "an Actuator")
    if q is not None:
        instance("q", q, DobFilter, "a DobFilter")
    return ImplementedMapSpec(
        rates,
        axis("delay_s", delay_s, "delay"),
        wds,
        axis("zd", zd, "damping_ratio"),
        actuator or Actuator.symbitron(),
        in_range("ti_fraction", ti_fraction, 0.0, 1.0),
        q or DobFilter(),
        alpha if alpha == "max" else in_range("alpha", float(alpha), 0.0, 1.0 - 1e-9),
        bool(tune),
    )


def implemented_map(
    rate_hz: Any,
    delay_s: Any,
    wd_hz: Any,
    zd: Any,
    *,
    actuator: Actuator | None = None,
    ti_fraction: float = 1.0 / 3.0,
    q: DobFilter | None = None,
    alpha: float | Literal["max"] = "max",
    tune: bool = False,
    workers: int | None = None,
    scheduler=None,
    checkpoint: str | None = None,
    resume: bool = False,
    progress: bool = False,
):
    """The paper's gains (and optionally the implemented tuning) on the implemented loop.

    Runs on the sweep engine (:func:`sea_design.sweeps.engine.run_map`): a chunk is one
    (rate, delay) pair, in-process, on ``workers`` local processes or a Dask
    ``scheduler``, checkpointed into ``checkpoint`` and resumable (``resume``).

    Parameters
    ----------
    rate_hz : array
        Control rates, Hz.
    delay_s : array
        Total delays T_i + T_o, s (≥ 0).
    wd_hz, zd : array
        Demanded bandwidths (Hz) and damping ratios.
    actuator : Actuator, optional
        j_m, b_m, k (default Table I); its own delays are replaced by the axis.
    ti_fraction : float
        T_i / (T_i + T_o) (Table I: 1/3).
    q : DobFilter, optional
        DOB filter (default 10 Hz Butterworth).
    alpha : float or "max"
        DOB gain: fixed, or the certified α_max of the paper's gains (for the
        implemented tuning: its fixed point).
    tune : bool
        Also run the implemented tuning at every point (one NLP each).
    workers : int, optional
        Local processes over the (rate, delay) pairs.
    scheduler, checkpoint, resume, progress
        As in :func:`~sea_design.sweeps.engine.sweep`.

    Returns
    -------
    xarray.Dataset
        Dims ``rate_hz``, ``delay_s``, ``wd_hz``, ``zd``; variables
        :data:`IMPLEMENTED_VARIABLES` (NaN where not computed: infeasible
        paper demand, rate below 10 wd, unstable loop, or ``tune=False``).
    """
    spec = implemented_spec(
        rate_hz,
        delay_s,
        wd_hz,
        zd,
        actuator=actuator,
        ti_fraction=ti_fraction,
        q=q,
        alpha=alpha,
        tune=tune,
        workers=workers,
        distributed=scheduler is not None,
    )
    results = run_map(
        spec,
        workers=workers,
        scheduler=scheduler,
        checkpoint=checkpoint,
        resume=resume,
        progress=progress,
    )
    return spec.assemble(results)


def _dataset(spec: ImplementedMapSpec, results: dict[int, dict[str, np.ndarray]]):
    import xarray as xr

    names = spec.variables()
    data = {
        n: np.concatenate([results[i][n] for i in range(spec.n_chunks)]).reshape(spec.shape)
        for n in names
    }
    dims = ("rate_hz", "delay_s", "wd_hz", "zd")
    ds = xr.Dataset(
        {n: (dims, data[n], {"long_name": long, "units": u}) for n, (long, u) in names.items()},
        coords={
            "rate_hz": ("rate_hz", list(spec.rate_hz), {"units": "Hz"}),
            "delay_s": ("delay_s", list(spec.delay_s), {"units": "s"}),
            "wd_hz": ("wd_hz", list(spec.wd_hz), {"units": "Hz"}),
            "zd": ("zd", list(spec.zd), {"units": "1"}),
        },
    )
    a = spec.actuator
    ds.attrs.update(
        title="sea-design: the paper's gains and the implemented tuning on the implemented loop",
        jm=a.jm,
        bm=a.bm,
        k=a.k,
        ti_fraction=spec.ti_fraction,
        q_cutoff_hz=spec.q.cutoff_hz,
        q_damping=spec.q.damping,
        alpha=str(spec.alpha),
        tuned=int(spec.tune),
        sea_design_version=__version__,
        gains_method="implemented" if spec.tune else "corrected",
        gains="paper_*: the paper's corrected tuning (eq. 13, delay-free)"
        + (
            "; implemented_*: tuned on the implemented loop at each point (tune_pd "
            "method='implemented') at its rate_hz with its delay_s"
            if spec.tune
            else ""
        ),
    )
    if spec.tune:
        ds.attrs.update(
            gains_rate_hz="the rate_hz axis",
            gains_delays=f"the delay_s axis: ti = {spec.ti_fraction:g} delay_s, to = the rest",
            gains_alpha=(
                "max: the fixed point alpha = alpha_max(gains(alpha))"
                if spec.alpha == "max"
                else str(spec.alpha)
            ),
            gains_d_filter="default rule of sea_design.discrete (at the gains found)",
            gains_peak_db="that of the paper's delay-free design at (wd_hz, zd)",
        )
    return ds
