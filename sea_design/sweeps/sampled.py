"""Maps of the implemented loop over j_m/b_m, ω_d and ζ_d: b* or α_max(B).

Unlike the normalized α_max of eq. (28), the sampled loop depends on the
absolute parameters: at each point the actuator is the given one with
j_m = (j_m/b_m)·b_m (b_m and k kept), the PD is tuned for (ω_d, ζ_d)
(``method="corrected"``: the paper's eq. 13 on the delay-free model;
``"implemented"``: on the loop that runs at ``rate_hz`` with the delays, for
the DOB gain it is deployed with, as ``sea-design design`` tunes), the
controller is discretized at ``rate_hz`` with the DOB gain ``alpha`` (default:
the point's certified delay-free α_max; implemented: the fixed point
α = α_max(gains(α)) the gains were tuned for; a b* map takes that controller from
:func:`~sea_design.tuning.implemented.implemented_controller`, the tuning without the
re-measurement of its bandwidth and peak) and certified with
:mod:`sea_design.passivity.sampled`; the b* brackets of a chunk's points are certified
together (:func:`~sea_design.passivity.sampled.env_damping_brackets`), point by point the
bracket each gets alone. A point takes up to a second (measured on the benchmark grid of
``benchmarks/bench_sampled_map.py``, 5 × 7 × 5 points, Table I at 1 kHz, b*, tuning
included, two runs of one day: 15–20 ms a point with the corrected gains and 25–29 ms with
the implemented ones in chunks of 22, against 43–59 and 51–54 ms one point a chunk): maps run
on the sweep engine (chunks, checkpoints, ``--resume``, local processes or Dask, the size
guard, progress).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._limits import check_budget
from .._validate import in_range, instance, integer, physical
from .._version import __version__
from ..discrete.bilinear import MIN_RATE_FACTOR
from ..discrete.design import discretize
from ..errors import InvalidParameter, SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter
from ..passivity.certify import alpha_max as certified_alpha_max
from ..passivity.implemented import alpha_max_sampled
from ..passivity.sampled import env_damping_brackets_or_none
from ..passivity.sampled_port import SampledPort, actuator_port
from ..tuning.implemented import implemented_controller
from ..tuning.pd import tune_pd
from .engine import MAX_CHUNK_SIZE, axis, estimate_procs, run_map
from .spec import ChunkedGrid

__all__ = [
    "SAMPLED_VARIABLES",
    "SampledMapSpec",
    "sampled_map",
    "sampled_point",
    "sampled_points",
    "sampled_spec",
    "SECONDS_PER_POINT",
    "DEFAULT_CHUNK_SIZE",
    "default_chunk_size",
]

Metric = Literal["env-damping", "alpha-max"]

#: A point's certificate (tuning, discretization, b* bracket or α_max(B)) per process,
#: by map (metric, gains), for the size guard's estimate: about twice what was measured
#: (process time: a b* point 0.018 s with the corrected gains and 0.026 s with the
#: implemented ones over the default grid on 2 workers; an α_max(B) point 0.078 s and
#: 0.155 s on a 36-point map in-process, with the test suite running on the other core).
SECONDS_PER_POINT: dict[tuple[str, str], float] = {
    ("env-damping", "corrected"): 0.04,
    ("env-damping", "implemented"): 0.1,
    ("alpha-max", "corrected"): 0.15,
    ("alpha-max", "implemented"): 0.3,
}
#: Points per chunk of a large sampled map: a b* map certifies a chunk's brackets
#: together (:func:`~sea_design.passivity.sampled.env_damping_brackets`), and a round of
#: the band proof costs nearly as much for one design as for many: measured on 171 designs
#: (``benchmarks/bench_sampled_map.py --n 5,7,5``), 38 ms a bracket alone, 21 ms in chunks
#: of 4, 16 ms in chunks of 8 and of 16 and 13 ms all 171 together (on 141
#: designs, an earlier run: 15.3 ms in chunks of 32 and 14.7 ms in chunks of 64). A
#: smaller map has smaller chunks (:func:`default_chunk_size`).
DEFAULT_CHUNK_SIZE = 32
#: The least default chunk, and the chunks a map is cut into at least above it (to share
#: among processes and to show progress).
MIN_DEFAULT_CHUNK_SIZE, MIN_CHUNKS = 8, 8

#: output variables: name -> (long name, units)
SAMPLED_VARIABLES = {
    "env_damping_needed": (
        "b*: proven upper bound of the damping for a passive coupling",
        "N m s/rad",
    ),
    "env_damping_needed_lower": ("proven lower bound of b*", "N m s/rad"),
    "env_damping_first_harmonic": ("damping a single sinusoid needs, -min Re G00", "N m s/rad"),
    "alpha_max": ("alpha_max of the implemented loop with the environment damping", "1"),
    "alpha_upper": ("alpha proven not passive with the environment damping", "1"),
    "alpha": ("DOB gain of the deployed controller (b* maps)", "1"),
    "certified": ("both ends of the reported bracket are proven", "1"),
    "feasible": ("the PD demand is feasible (K_P > 0, K_D >= 0) and discretizable", "1"),
    "kp": ("K_P of the certified controller", "1"),
    "kd": ("K_D of the certified controller", "s"),
}


def default_chunk_size(n_points: int) -> int:
    """Points per chunk of a map of ``n_points`` when none is given: :data:`MIN_CHUNKS`
    chunks, each between :data:`MIN_DEFAULT_CHUNK_SIZE` and :data:`DEFAULT_CHUNK_SIZE`
    points (a function of the map alone: a resumed map has the chunks it had)."""
    return max(MIN_DEFAULT_CHUNK_SIZE, min(DEFAULT_CHUNK_SIZE, math.ceil(n_points / MIN_CHUNKS)))


def sampled_point(args: tuple) -> dict[str, float]:
    """One grid point (a pure function of its arguments; picklable for worker processes)."""
    return sampled_points([args])[0]


def sampled_points(points: list[tuple]) -> list[dict[str, float]]:
    """Grid points (:func:`sampled_point`'s arguments each): tuned one by one, their b*
    brackets certified together (:func:`~sea_design.passivity.sampled.env_damping_brackets`:
    point by point the bracket :func:`sampled_point` gives alone)."""
    outs, ports, alphas = [], [], []
    for args in points:
        out, port, a = _tuned_point(args)
        outs.append(out)
        ports.append(port)
        alphas.append(a)
    todo = [(i, p) for i, p in enumerate(ports) if p is not None]
    brackets = env_damping_brackets_or_none([p for _, p in todo])
    for (i, _), br in zip(todo, brackets):
        if br is None:
            continue
        outs[i].update(
            env_damping_needed=br.upper,
            env_damping_needed_lower=br.lower,
            env_damping_first_harmonic=br.first_harmonic,
            alpha=alphas[i],
            certified=float(br.certified),
            feasible=1.0,
        )
    return outs


def _tuned_point(args: tuple) -> tuple[dict[str, float], SampledPort | None, float]:
    """A point's outputs without its b* (an α_max(B) point: complete), the sampled port
    whose b* it needs (None: none, or infeasible) and its DOB gain."""
    base, tau, wd, zd, q, rate, metric, b, alpha, method = args
    nan = math.nan
    out = dict.fromkeys(SAMPLED_VARIABLES, nan)
    out["certified"] = 0.0
    out["feasible"] = 0.0
    act = Actuator(tau * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
    try:
        if method == "implemented" and metric == "env-damping":
            # the controller tune_pd deploys (the same gains, alpha and discretization),
            # without the re-measurement of its bandwidth and peak, which a b* map does not use
            design = implemented_controller(
                act, wd, zd, rate_hz=rate, alpha="max" if alpha is None else alpha, q=q
            )
            out.update(kp=design.kp, kd=design.kd)
            return out, actuator_port(design, act), design.alpha
        if method == "implemented":  # as design_export(method="implemented") tunes
            pd = tune_pd(
                act,
                wd,
                zd,
                method="implemented",
                rate_hz=rate,
                alpha="max" if alpha is None else alpha,
                q=q,
            )
            tuned_for = pd.alpha if alpha is None else alpha
            assert tuned_for is not None  # the implemented tuning records its alpha
            a = float(tuned_for)
        else:
            pd = tune_pd(act.without_delays(), wd, zd)
            if alpha is None:  # the point's certified delay-free alpha_max (0: none passive)
                a = (
                    certified_alpha_max(act.without_delays(), pd, q.cutoff_hz, q.damping).alpha
                    or 0.0
                )
            else:
                a = alpha
        out.update(kp=pd.kp, kd=pd.kd)
        if metric == "env-damping":
            return out, actuator_port(discretize(act, pd, a, q, rate), act), a
        r = alpha_max_sampled(act, pd, q, rate, b)
        out.update(
            alpha_max=r.alpha,
            alpha_upper=nan if r.alpha_upper is None else r.alpha_upper,
            certified=float(r.certified),
            feasible=1.0,
        )
    except SeaDesignError:
        pass
    return out, None, nan


@dataclass(frozen=True)
class SampledMapSpec(ChunkedGrid):
    """A map of the implemented loop (b* or α_max(B)): its axes and fixed parameters.

    What a checkpoint must match; a chunk is ``chunk_size`` consecutive grid points
    (C order over ``jm_bm`` × ``wd_hz`` × ``zd``), each evaluated by :func:`sampled_point`.
    """

    jm_bm: tuple[float, ...]
    wd_hz: tuple[float, ...]
    zd: tuple[float, ...]
    q_cutoff_hz: float
    q_damping: float
    rate_hz: float
    metric: str
    env_damping: float
    alpha: float | None
    method: str
    actuator: Actuator
    chunk_size: int

    map_name = "sampled"

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.jm_bm), len(self.wd_hz), len(self.zd))

    def variables(self) -> dict[str, tuple[str, str]]:
        return SAMPLED_VARIABLES

    def point_args(self, i: int) -> list[tuple]:
        """The :func:`sampled_point` arguments of chunk ``i``'s points."""
        a, b, c = self.chunk_indices(i)
        q = DobFilter(self.q_cutoff_hz, self.q_damping)
        return [
            (
                self.actuator,
                self.jm_bm[x],
                self.wd_hz[y],
                self.zd[z],
                q,
                self.rate_hz,
                self.metric,
                self.env_damping,
                self.alpha,
                self.method,
            )
            for x, y, z in zip(a.tolist(), b.tolist(), c.tolist())
        ]

    def compute_chunk(self, i: int) -> dict[str, np.ndarray]:
        """Chunk ``i``: the per-point certificate of each of its points (a pure function)."""
        rows = sampled_points(self.point_args(i))
        return {k: np.array([r[k] for r in rows], dtype=float) for k in SAMPLED_VARIABLES}

    def assemble(self, results: dict[int, dict[str, np.ndarray]]):
        """The xarray.Dataset of the finished map (the layout of every sweep's NetCDF)."""
        import xarray as xr

        data = {
            k: (
                ("jm_bm", "wd_hz", "zd"),
                np.concatenate([results[i][k] for i in range(self.n_chunks)]).reshape(self.shape),
                {"long_name": long, "units": units},
            )
            for k, (long, units) in SAMPLED_VARIABLES.items()
        }
        ds = xr.Dataset(data, coords=grid_coords(self.jm_bm, self.wd_hz, self.zd))
        ds.attrs.update(self.attrs())
        return ds

    def attrs(self) -> dict:
        base, method, alpha = self.actuator, self.method, self.alpha
        return {
            "title": "sea-design: map of the implemented loop (sampled-data certificate)",
            "metric": self.metric,
            "gains_method": method,
            "gains": (
                "tuned on the implemented loop at rate_hz with the delays ti, to "
                "(tune_pd method='implemented'), for alpha"
                if method == "implemented"
                else "the paper's corrected tuning (eq. 13) on the delay-free model"
            ),
            "gains_rate_hz": self.rate_hz
            if method == "implemented"
            else "none (delay-free tuning)",
            "gains_ti": base.ti if method == "implemented" else 0.0,
            "gains_to": base.to if method == "implemented" else 0.0,
            "gains_alpha": (
                ("max: the fixed point alpha = alpha_max(gains(alpha))" if alpha is None else alpha)
                if method == "implemented"
                else "none (the tuning has no DOB)"
            ),
            "gains_d_filter": "default rule of sea_design.discrete (at the gains found)",
            "alpha_used": (
                "each point's delay-free alpha_max"
                if alpha is None and method == "corrected"
                else "the fixed point the gains were tuned for"
                if alpha is None
                else alpha
            )
            if self.metric == "env-damping"
            else "the variable (alpha_max)",
            "rate_hz": self.rate_hz,
            "env_damping": self.env_damping,
            "q_cutoff_hz": self.q_cutoff_hz,
            "q_damping": self.q_damping,
            "bm": base.bm,
            "k": base.k,
            "ti": base.ti,
            "to": base.to,
            "model": "implemented: exported coefficients, ZOH plant with the delays (sampled-data)",
            "sea_design_version": __version__,
        }


def grid_coords(jm_bm, wd_hz, zd) -> dict:
    """The coordinates (with long names and units) of a map over j_m/b_m × ω_d × ζ_d."""
    return {
        "jm_bm": (
            "jm_bm",
            np.asarray(jm_bm, dtype=float),
            {"long_name": "motor inertia / damping j_m/b_m", "units": "s"},
        ),
        "wd_hz": (
            "wd_hz",
            np.asarray(wd_hz, dtype=float),
            {"long_name": "demanded bandwidth", "units": "Hz"},
        ),
        "zd": (
            "zd",
            np.asarray(zd, dtype=float),
            {"long_name": "demanded damping ratio", "units": "1"},
        ),
    }


def sampled_spec(
    jm_bm,
    wd_hz,
    zd,
    q_cutoff_hz: float = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    rate_hz: float = 1000.0,
    actuator: Actuator | None = None,
    metric: Metric = "env-damping",
    env_damping: float = 0.0,
    alpha: float | None = None,
    method: str = "corrected",
    chunk_size: int | None = None,
    workers: int | None = None,
    distributed: bool = False,
) -> SampledMapSpec:
    """The validated :class:`SampledMapSpec` of :func:`sampled_map`; checks the size guard
    (memory, and the run time at :data:`SECONDS_PER_POINT` of its map a point and process
    unless it runs on a cluster) before anything is computed.

    Raises
    ------
    InvalidParameter, InvalidType
        Naming the parameter (ranges: ``docs/input_ranges.md``); also a rate below
        10 × every demanded bandwidth (no point of the map could be discretized).
    sea_design.errors.TooLarge
        Over the memory or time limit (``with sea_design.allow_large():``).
    """
    if metric not in ("env-damping", "alpha-max"):
        raise InvalidParameter("metric", metric, "must be 'env-damping' or 'alpha-max'")
    if method not in ("corrected", "implemented"):
        raise InvalidParameter("method", method, "must be 'corrected' or 'implemented'")
    sizes = [np.size(v) if not isinstance(v, (str, bytes)) else 1 for v in (jm_bm, wd_hz, zd)]
    n = float(np.prod(sizes, dtype=float))
    procs = estimate_procs(workers)
    per_point = SECONDS_PER_POINT[(metric, method)]
    check_budget(
        "grid",
        " x ".join(map(str, sizes)),
        what=f"{n:.3g} points certified on the sampled loop "
        f"(~{per_point:g} s a point, {procs} process(es))",
        memory_bytes=n * 8.0 * len(SAMPLED_VARIABLES) * 4,
        seconds=n * per_point / procs,
        check_time=not distributed,
    )
    axes = (
        axis("jm_bm", jm_bm, "time_constant"),
        axis("wd_hz", wd_hz, "frequency"),
        axis("zd", zd, "damping_ratio"),
    )
    rate = physical("rate_hz", rate_hz, "rate")
    if rate < MIN_RATE_FACTOR * min(axes[1]):
        raise InvalidParameter(
            "rate_hz",
            rate_hz,
            f"below {MIN_RATE_FACTOR:g} x every demanded bandwidth (the lowest is "
            f"{min(axes[1]):g} Hz): no point of the map can be discretized",
        )
    if actuator is not None:
        instance("actuator", actuator, Actuator, "an Actuator")
    if alpha is not None:
        alpha = in_range("alpha", alpha, 0.0, 1.0, hi_open=True)
    return SampledMapSpec(
        *axes,
        physical("q_cutoff_hz", q_cutoff_hz, "frequency"),
        physical("q_damping", q_damping, "damping_ratio"),
        rate,
        metric,
        physical("env_damping", env_damping, "environment_damping"),
        alpha,
        method,
        actuator or Actuator.symbitron(),
        default_chunk_size(int(n))
        if chunk_size is None
        else integer("chunk_size", chunk_size, 1, MAX_CHUNK_SIZE),
    )


def sampled_map(
    jm_bm,
    wd_hz,
    zd,
    q_cutoff_hz: float = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    rate_hz: float = 1000.0,
    actuator: Actuator | None = None,
    metric: Metric = "env-damping",
    env_damping: float = 0.0,
    alpha: float | None = None,
    workers: int | None = None,
    method: str = "corrected",
    chunk_size: int | None = None,
    scheduler=None,
    checkpoint: str | None = None,
    resume: bool = False,
    progress: bool = False,
):
    """b* (``metric="env-damping"``) or α_max(B) (``"alpha-max"``) of the implemented loop.

    Runs on the sweep engine (:func:`sea_design.sweeps.engine.run_map`): chunks of
    ``chunk_size`` points, in-process, on ``workers`` local processes or a Dask
    ``scheduler``, checkpointed into ``checkpoint`` and resumable (``resume``), as
    :func:`~sea_design.sweeps.engine.sweep`.

    Parameters
    ----------
    jm_bm, wd_hz, zd : array
        Axes: j_m/b_m (s), bandwidth (Hz), damping ratio.
    q_cutoff_hz, q_damping : float
        The DOB filter.
    rate_hz : float
        Controller sample rate, Hz.
    actuator : Actuator, optional
        b_m, k and the delays (default Table I with its delays).
    metric : {"env-damping", "alpha-max"}
    env_damping : float
        B for ``"alpha-max"``, N·m·s/rad.
    alpha : float, optional
        DOB gain for ``"env-damping"`` (default: each point's delay-free α_max).
    workers : int, optional
        Local processes.
    method : {"corrected", "implemented"}
        The gains certified: the paper's corrected ones (default) or those tuned on
        the implemented loop at ``rate_hz`` with the actuator's delays (the ones
        ``sea-design design`` deploys; tuned for ``alpha``, default the fixed point).
    chunk_size : int, optional
        Points per chunk (the unit of work and of checkpointing; default
        :func:`default_chunk_size` of the map's size).
    scheduler, checkpoint, resume, progress
        As in :func:`~sea_design.sweeps.engine.sweep`.

    Returns
    -------
    xarray.Dataset
        Dims ``jm_bm``, ``wd_hz``, ``zd``; variables :data:`SAMPLED_VARIABLES`.
    """
    spec = sampled_spec(
        jm_bm,
        wd_hz,
        zd,
        q_cutoff_hz,
        q_damping,
        rate_hz=rate_hz,
        actuator=actuator,
        metric=metric,
        env_damping=env_damping,
        alpha=alpha,
        method=method,
        chunk_size=chunk_size,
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
