"""Sweep engine: certified α_max maps over j_m/b_m, ω_d and ζ_d (Fig. 6).

α_max of eq. (28) depends only on j_m/b_m, ω_d, ζ_d and the Q filter (k and
the absolute scale cancel, see ``derivations/README.md``); the natural
frequency only decides K_P > 0 (``feasible``). Points are computed in
chunks by the vectorized certified kernel (:mod:`sea_design.passivity.vectorized`),
in-process, on local processes (``workers``) or on a Dask distributed
cluster (``scheduler``); each finished chunk is checkpointed so an
interrupted sweep resumes where it stopped (:mod:`sea_design.sweeps.store`).
"""

from __future__ import annotations

import math
import os
import random
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as as_completed_local

import numpy as np

from .._aliases import renamed_keywords
from .._limits import check_budget, check_sweep
from .._validate import PHYSICAL_RANGES, in_range, instance, integer, physical
from ..errors import InvalidParameter, InvalidType, SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter, PDGains
from ..passivity.certify import alpha_max
from ..passivity.results import ALPHA_STATUSES
from ..passivity.robust import robust_alpha_max_normalized
from ..passivity.vectorized import NOT_COMPUTED, alpha_max_arrays
from ..tuning.pd import tune_pd
from ..tuning.vectorized import corrected_omega_c
from . import store as sweep_store
from .runtime import (
    RESUME_CHECK_FRACTION,
    _die_with_parent,
    _Progress,
    connect,
    estimate_procs,
)
from .spec import ROBUST_VARIABLES, VARIABLES, ImplementedGains, SweepSpec, variables

__all__ = [
    "SweepSpec",
    "sweep",
    "sweep_spec",
    "compute_chunk",
    "VARIABLES",
    "ROBUST_VARIABLES",
    "variables",
    "MAX_WORKERS",
    "IMPLEMENTED_SECONDS_PER_POINT",
    "run_map",
    "connect",
    "axis",
    "estimate_procs",
]

#: Most local worker processes a sweep may start.
MAX_WORKERS = 4096
#: Largest chunk (points per unit of work and checkpoint).
MAX_CHUNK_SIZE = 10**8
#: A point of a map with the implemented gains (``method="implemented"``): one IPOPT
#: tuning with the alpha fixed point plus the exact certificate, per process
#: (measured on the reference machine: mean 48 ms over a 4 x 3 x 3 grid at 1 kHz;
#: ~500x the vectorized kernel's 0.1 ms a point; the estimate allows a factor ~2).
IMPLEMENTED_SECONDS_PER_POINT = 0.1


def compute_chunk(spec: SweepSpec, i: int) -> dict[str, np.ndarray]:
    """All output variables for chunk ``i`` (a pure function of the spec).

    Every point's outputs depend on that point alone (not on the chunking). σ_n is
    the float just above b_m/(2 j_m) = 1/(2 τ) (one ulp above the rounded quotient),
    so the tuning's exact K_D ≥ 0 (ζ_d ω_c ≥ σ_n) implies 2 ζ_d ω_c ≥ 1/τ, the
    K_D ≥ 0 of the design the kernel analyses exactly.
    """
    tau, fd, zd = spec.chunk_points(i)
    if spec.gains is not None:
        return _implemented_chunk(spec, tau, fd, zd)
    wd = 2.0 * math.pi * fd
    sigma = np.nextafter(0.5 / tau, np.inf)
    wc, kd_ok = corrected_omega_c(wd, zd, sigma)
    wq = 2.0 * math.pi * spec.q_cutoff_hz
    r = alpha_max_arrays(tau, wc, zd, wq, spec.q_damping)
    if spec.uncertainty is not None:
        return _robust_chunk(spec, tau, wc, zd, wq, kd_ok, r)
    return {
        "alpha_max": r["alpha"],
        "alpha_upper": r["alpha_upper"],
        "alpha_status": r["status"],
        "certified": r["certified"],
        "omega_critical": r["omega_critical"],
        "omega_c": wc,
        "feasible": kd_ok & (wc > spec.omega_n),
        "kd_feasible": kd_ok,
        "exact_fallback": r["exact"],
    }


def _robust_chunk(spec: SweepSpec, tau, wc, zd, wq, kd_ok, nominal) -> dict[str, np.ndarray]:
    """The robust map's chunk: the exact per-point robust kernel (slower, ~20 ms a point)."""
    assert spec.uncertainty is not None
    rj, rb = spec.uncertainty
    out = np.full((4, tau.size), np.nan)
    cert = np.zeros(tau.size, dtype=bool)
    for i in np.flatnonzero(kd_ok & np.isfinite(wc)):
        a, up, w, ok = robust_alpha_max_normalized(
            float(tau[i]), float(wc[i]), float(zd[i]), float(wq), spec.q_damping, rj, rb
        )
        out[:3, i] = a, up, w
        cert[i] = ok
    # states as in the nominal map (codes: the index in ALPHA_STATUSES); a box without
    # a proven passive alpha = 0 stays "undecided" (its certified flag is False)
    code = ALPHA_STATUSES.index
    status = np.select(
        [~(kd_ok & np.isfinite(wc)), ~cert, np.isfinite(out[1]), out[0] == 1.0],
        [NOT_COMPUTED, code("undecided"), code("bracketed"), code("capped")],
        code("undecided"),
    ).astype(np.int8)
    return {
        "alpha_max": out[0],
        "alpha_upper": out[1],
        "alpha_status": status,
        "certified": cert,
        "omega_critical": out[2],
        "omega_c": wc,
        "feasible": kd_ok & (wc > spec.omega_n),
        "kd_feasible": kd_ok,
        "exact_fallback": np.ones(tau.size, dtype=bool),
        "alpha_nominal": nominal["alpha"],
    }


def _implemented_chunk(spec: SweepSpec, tau, fd, zd) -> dict[str, np.ndarray]:
    """The chunk of a map of the implemented gains: per point, tune on the loop, then certify.

    The tuning is the one ``design_export(method="implemented")`` runs (``tune_pd(...,
    method="implemented", alpha="max")``); α_max is the exact delay-free certificate of
    those gains (eq. 28), as ``design_export`` certifies them. A refused demand (no
    gains, no passive fixed point) is ``feasible = False`` and NaN.
    """
    g = spec.gains
    assert g is not None
    q = DobFilter(spec.q_cutoff_hz, spec.q_damping)
    n = tau.size
    f = {k: np.full(n, np.nan) for k in ("alpha_max", "alpha_upper", "omega_critical")}
    f.update({k: np.full(n, np.nan) for k in ("omega_c", "kp", "kd", "alpha_tuned")})
    status = np.full(n, NOT_COMPUTED, dtype=np.int8)
    cert = np.zeros(n, dtype=bool)
    ok = np.zeros(n, dtype=bool)
    for i in range(n):
        act = Actuator(float(tau[i]) * g.bm, g.bm, g.k, g.ti, g.to, None)
        try:
            d = tune_pd(
                act,
                float(fd[i]),
                float(zd[i]),
                method="implemented",
                rate_hz=g.rate_hz,
                alpha="max",
                q=q,
            )
        except SeaDesignError:
            continue
        r = alpha_max(act.without_delays(), PDGains(d.kp, d.kd), q.cutoff_hz, q.damping)
        ok[i] = True
        f["kp"][i], f["kd"][i], f["omega_c"][i] = d.kp, d.kd, d.omega_c
        f["alpha_tuned"][i] = np.nan if d.alpha is None else d.alpha
        f["alpha_max"][i] = np.nan if r.alpha is None else r.alpha
        f["alpha_upper"][i] = np.nan if r.alpha_upper is None else r.alpha_upper
        f["omega_critical"][i] = np.nan if r.omega_critical is None else r.omega_critical
        status[i] = ALPHA_STATUSES.index(r.status)
        cert[i] = bool(r.certified)
    return {
        "alpha_max": f["alpha_max"],
        "alpha_upper": f["alpha_upper"],
        "alpha_status": status,
        "certified": cert,
        "omega_critical": f["omega_critical"],
        "omega_c": f["omega_c"],
        "feasible": ok,
        "kd_feasible": ok.copy(),
        "exact_fallback": ok.copy(),
        "kp": f["kp"],
        "kd": f["kd"],
        "alpha_tuned": f["alpha_tuned"],
    }


def _compute(spec, i: int) -> dict[str, np.ndarray]:
    """Chunk ``i`` of any map (picklable: runs on local processes and Dask workers)."""
    if isinstance(spec, SweepSpec):
        return compute_chunk(spec, i)
    return spec.compute_chunk(i)


def _task(args):
    spec, i = args
    return i, _compute(spec, i)


def _same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    """Bit for bit the same arrays (names, dtypes, shapes, bytes)."""
    if set(a) != set(b):
        return False
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
            return False
    return True


def run_map(
    spec,
    *,
    workers: int | None = None,
    scheduler=None,
    checkpoint: str | None = None,
    resume: bool = False,
    progress: bool = False,
) -> dict[int, dict[str, np.ndarray]]:
    """Every chunk of ``spec`` (any map: a :class:`SweepSpec`, a sampled or an implemented
    map), computed in-process, on ``workers`` local processes or on a Dask cluster
    (``scheduler``: an address or a ``Client``), each finished chunk checkpointed into
    ``checkpoint`` (:class:`~sea_design.sweeps.store.ChunkStore`).

    On ``resume`` the finished chunks are verified (hash, binding), and a random sample
    of them (:data:`RESUME_CHECK_FRACTION`, at least one, drawn from ``os.urandom``) is
    recomputed first: a chunk whose stored values differ from its recomputation is
    refused (:class:`~sea_design.sweeps.store.CheckpointMismatch` naming it) — the hash
    proves integrity, the recomputation that the values are this code's.

    Raises
    ------
    InvalidParameter
        ``workers`` out of range, an unusable ``scheduler`` (before anything is written).
    sea_design.sweeps.store.CheckpointMismatch
        The checkpoint cannot be used, or a recomputed sample disagrees with it.
    """
    if workers is not None:
        workers = integer("workers", workers, 1, MAX_WORKERS)
    if checkpoint is not None and not isinstance(checkpoint, (str, os.PathLike)):
        raise InvalidType("checkpoint", checkpoint, "must be a folder path (str or os.PathLike)")
    client = connect(scheduler) if scheduler is not None else None
    try:
        store = sweep_store.ChunkStore(checkpoint, spec, resume=resume) if checkpoint else None
        results: dict[int, dict[str, np.ndarray]] = {}
        if store is not None:
            results.update(store.load_finished())
        label = "sweep" if isinstance(spec, SweepSpec) else f"sweep ({spec.map_name} map)"
        bar = _Progress(spec.n_chunks, spec.size, progress, label)
        sample: list[int] = []
        if results:
            k = max(1, math.ceil(RESUME_CHECK_FRACTION * len(results)))
            sample = sorted(random.SystemRandom().sample(sorted(results), k))
            reused = [i for i in results if i not in sample]
            bar.reuse(len(reused), sum(spec.chunk_len(i) for i in reused))

        def check(i: int, chunk: dict[str, np.ndarray]) -> None:
            if not _same(results[i], chunk):
                assert store is not None
                raise sweep_store.CheckpointMismatch(
                    f"checkpoint={str(store.folder)!r}: chunk {store.chunk_name(i)} holds "
                    "values that differ from their recomputation (a random spot check on "
                    "resume): it was altered, or written by other code; refusing the "
                    "checkpoint (nothing was deleted): remove it or choose another folder"
                )
            bar.update(spec.chunk_len(i))

        def finish(i: int, chunk: dict[str, np.ndarray]) -> None:
            results[i] = chunk
            if store is not None:
                store.save(i, chunk)
            bar.update(spec.chunk_len(i))

        todo = [i for i in range(spec.n_chunks) if i not in results]
        for indices, done in ((sample, check), (todo, finish)):
            if indices:
                _execute(spec, indices, done, workers, client)
        return results
    finally:
        if client is not None and client is not scheduler:
            client.close()


def _execute(spec, indices: list[int], done, workers: int | None, client) -> None:
    """Compute the chunks ``indices`` of ``spec``, calling ``done(i, chunk)`` as each ends."""
    if client is not None:
        from dask.distributed import as_completed

        futures = client.map(_compute, [spec] * len(indices), indices, pure=False)
        index = {f.key: i for f, i in zip(futures, indices)}
        try:
            for fut in as_completed(futures):
                done(index[fut.key], fut.result())
        finally:
            client.cancel(futures)
    elif workers and workers > 1 and len(indices) > 1:
        with ProcessPoolExecutor(
            max_workers=min(workers, len(indices)),
            initializer=_die_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
            futs = [pool.submit(_task, (spec, i)) for i in indices]
            try:
                for f in as_completed_local(futs):
                    done(*f.result())
            finally:
                for f in futs:
                    f.cancel()
    else:
        for i in indices:
            done(i, _compute(spec, i))


def axis(name: str, values, kind: str) -> tuple[float, ...]:
    """A non-empty 1-D axis of real numbers inside ``PHYSICAL_RANGES[kind]``."""
    if isinstance(values, (str, bytes)) or values is None:
        raise InvalidType(name, values, "must be a 1-D array of real numbers")
    arr = np.atleast_1d(np.asarray(values))
    if arr.dtype.kind not in "iuf":
        raise InvalidType(name, values, "must be a 1-D array of real numbers")
    arr = arr.astype(float)
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidParameter(name, values, "must be a non-empty 1-D array")
    r = PHYSICAL_RANGES[kind]
    bad = ~(np.isfinite(arr) & ((arr > r.lo) if r.lo_open else (arr >= r.lo)) & (arr <= r.hi))
    if bad.any():
        physical(name, float(arr[np.argmax(bad)]), kind)  # raises, naming the first bad value
    return tuple(float(v) for v in arr)


_axis = axis


def _relative(unc) -> tuple[float, float] | None:
    if unc is None:
        return None

    rj, rb = unc
    return (
        in_range("uncertainty['jm']", rj, 0.0, 1.0, hi_open=True),
        in_range("uncertainty['bm']", rb, 0.0, 1.0, hi_open=True),
    )


def sweep_spec(
    jm_bm,
    wd_hz,
    zd,
    q_cutoff_hz: float | DobFilter = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    actuator: Actuator | None = None,
    omega_n: float | None = None,
    chunk_size: int = 16384,
    uncertainty: tuple[float, float] | None = None,
    method: str = "corrected",
    rate_hz: float | None = None,
    workers: int | None = None,
    distributed: bool = False,
) -> SweepSpec:
    """The validated :class:`SweepSpec` of :func:`sweep` (same parameters); checks the size guard.

    ``workers`` and ``distributed`` only enter the run-time estimate of a map of the
    implemented gains (refused over the time limit unless it runs on a cluster).

    Raises
    ------
    InvalidParameter, InvalidType
        Naming the parameter.
    sea_design.errors.TooLarge
        The grid needs more memory than the limit (see :mod:`sea_design._limits`);
        ``method="implemented"``: or more run time than the limit
        (:data:`IMPLEMENTED_SECONDS_PER_POINT` a point and process).
    """
    sizes = [np.size(v) if not isinstance(v, (str, bytes)) else 1 for v in (jm_bm, wd_hz, zd)]
    n_points = float(np.prod(sizes, dtype=float))
    grid_text = " x ".join(str(n) for n in sizes)
    check_sweep("grid", grid_text, n_points)
    gains = _implemented_gains(method, rate_hz, actuator, omega_n, uncertainty)
    if gains is not None:
        procs = estimate_procs(workers)
        check_budget(
            "grid",
            grid_text,
            what=f"{n_points:.3g} points tuned on the implemented loop "
            f"(~{IMPLEMENTED_SECONDS_PER_POINT:g} s a point, {procs} process(es))",
            memory_bytes=n_points * 200.0,
            seconds=n_points * IMPLEMENTED_SECONDS_PER_POINT / procs,
            check_time=not distributed,
        )
    if isinstance(q_cutoff_hz, DobFilter):
        q_damping = q_cutoff_hz.damping
        q_cutoff_hz = q_cutoff_hz.cutoff_hz
    if omega_n is None:
        if actuator is not None:
            instance("actuator", actuator, Actuator, "an Actuator")
        omega_n = (actuator or Actuator.symbitron()).omega_n
    return SweepSpec(
        _axis("jm_bm", jm_bm, "time_constant"),
        _axis("wd_hz", wd_hz, "frequency"),
        _axis("zd", zd, "damping_ratio"),
        physical("q_cutoff_hz", q_cutoff_hz, "frequency"),
        physical("q_damping", q_damping, "damping_ratio"),
        physical("omega_n", omega_n, "angular_frequency"),
        integer("chunk_size", chunk_size, 1, MAX_CHUNK_SIZE),
        _relative(uncertainty),
        gains,
    )


def _implemented_gains(
    method: str, rate_hz, actuator: Actuator | None, omega_n, uncertainty
) -> ImplementedGains | None:
    """The :class:`ImplementedGains` of ``method="implemented"`` (None for corrected)."""
    if method == "corrected":
        if rate_hz is not None:
            raise InvalidParameter("rate_hz", rate_hz, "needs method='implemented'")
        return None
    if method != "implemented":
        raise InvalidParameter("method", method, "must be 'corrected' or 'implemented'")
    if rate_hz is None:
        raise InvalidParameter("rate_hz", rate_hz, "method='implemented' needs the control rate")
    if omega_n is not None:
        raise InvalidParameter(
            "omega_n", omega_n, "not with method='implemented' (the tuning decides feasibility)"
        )
    if uncertainty is not None:
        raise InvalidParameter(
            "uncertainty", uncertainty, "not with method='implemented' (nominal maps only)"
        )
    if actuator is not None:
        instance("actuator", actuator, Actuator, "an Actuator")
    act = actuator or Actuator.symbitron()
    return ImplementedGains(physical("rate_hz", rate_hz, "rate"), act.ti, act.to, act.bm, act.k)


@renamed_keywords(q="q_cutoff_hz", bandwidth_hz="wd_hz", damping="zd")
def sweep(
    jm_bm,
    wd_hz,
    zd,
    q_cutoff_hz: float | DobFilter = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    actuator: Actuator | None = None,
    omega_n: float | None = None,
    chunk_size: int = 16384,
    workers: int | None = None,
    scheduler=None,
    checkpoint: str | None = None,
    resume: bool = False,
    progress: bool = False,
    uncertainty: tuple[float, float] | None = None,
    method: str = "corrected",
    rate_hz: float | None = None,
):
    """Certified α_max over the grid jm_bm × wd_hz × zd.

    Parameters
    ----------
    jm_bm : array
        j_m/b_m values, s.
    wd_hz : array
        Demanded bandwidths, Hz.
    zd : array
        Demanded damping ratios.
    q_cutoff_hz, q_damping : float
        The Q filter (Hz, ζ_q); or ``q_cutoff_hz`` (also ``q=``) a DobFilter.
    actuator : Actuator, optional
        Supplies the natural frequency for ``feasible`` (default Table I).
    omega_n : float, optional
        Overrides the natural frequency, rad/s.
    chunk_size : int
        Points per chunk (the unit of work and of checkpointing).
    workers : int, optional
        Local processes (None or 1: in-process); they end with the calling process.
    scheduler : str or dask.distributed.Client, optional
        Run the chunks on a Dask distributed cluster.
    checkpoint : str, optional
        Folder where finished chunks are stored as they complete (see
        :class:`~sea_design.sweeps.store.ChunkStore`: a new or empty folder,
        or this sweep's checkpoint).
    resume : bool
        Reuse the finished chunks found in ``checkpoint``; each is verified
        against this sweep, and one that is corrupt, of another sweep or
        renamed is discarded (:class:`~sea_design.sweeps.store.CheckpointWarning`)
        and recomputed.
    progress : bool
        Progress bar on stderr (only when it is a terminal).
    uncertainty : (float, float), optional
        Relative half-widths of j_m and b_m of the true plant around each point's
        nominal model: the map is then the robust α_max
        (:func:`sea_design.passivity.robust.robust_alpha_max_normalized`; k does
        not enter) and ``alpha_nominal`` is added.
    method : {"corrected", "implemented"}
        The gains at each point: the paper's corrected eq. (13) (default; the
        normalized, vectorized map), or ``"implemented"``: tuned on the loop that
        runs at ``rate_hz`` (:class:`~sea_design.sweeps.spec.ImplementedGains`: the
        actuator's b_m, k and delays, j_m = (j_m/b_m)·b_m; ``alpha="max"``), the
        gains ``design_export(method="implemented")`` deploys; α_max is their
        certified delay-free value and ``kp``, ``kd``, ``alpha_tuned`` are added.
        One NLP a point: ~1000× slower (:data:`IMPLEMENTED_SECONDS_PER_POINT`).
    rate_hz : float, optional
        The control rate of ``method="implemented"``, Hz (required there).

    Returns
    -------
    xarray.Dataset
        Dims ``jm_bm``, ``wd_hz``, ``zd``; variables :data:`VARIABLES`;
        ``alpha_max`` is NaN where the demand needs K_D < 0.

    Raises
    ------
    InvalidParameter, InvalidType
        Naming the parameter (ranges: ``docs/input_ranges.md``).
    sea_design.errors.TooLarge
        The grid's estimated memory exceeds the limit (lift it inside
        ``with sea_design.allow_large():``).
    sea_design.sweeps.store.CheckpointMismatch
        The checkpoint folder cannot be used for this sweep.
    """
    spec = sweep_spec(
        jm_bm,
        wd_hz,
        zd,
        q_cutoff_hz,
        q_damping,
        actuator=actuator,
        omega_n=omega_n,
        chunk_size=chunk_size,
        uncertainty=uncertainty,
        method=method,
        rate_hz=rate_hz,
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
    return sweep_store.assemble(spec, results)
