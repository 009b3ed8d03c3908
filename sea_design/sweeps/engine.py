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
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass

import numpy as np

from .._validate import positive
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING
from ..passivity.vectorized import alpha_max_arrays
from ..tuning.vectorized import corrected_omega_c

__all__ = ["SweepSpec", "sweep", "compute_chunk", "VARIABLES"]

#: output variables: name -> (long name, units)
VARIABLES = {
    "alpha_max": (
        "certified maximal DOB gain with passive Z_DOB (eq. 28); NaN unless "
        "alpha_status is bracketed or capped",
        "1",
    ),
    "alpha_upper": (
        "proven upper bound of the true alpha_max (NaN unless bracketed); "
        "alpha_upper - alpha_max <= 2^-35 alpha_upper (exact fallback: 2^-38)",
        "1",
    ),
    "alpha_status": (
        "state of alpha_max: 0 bracketed, 1 capped at 1, 2 none-passive (no passive "
        "alpha), 3 unstable, 4 undecided, -1 not computed (the demand needs K_D < 0)",
        "1",
    ),
    "certified": ("alpha_status (and alpha_max) is proven, never above the true value", "1"),
    "omega_critical": ("frequency where the alpha bound is attained", "rad/s"),
    "omega_c": ("natural frequency of the PD-controlled plant", "rad/s"),
    "feasible": ("K_D >= 0 and K_P > 0 for the actuator's natural frequency", "1"),
    "kd_feasible": (
        "the demand is reachable with K_D >= 0 (decided exactly for "
        "sigma_n = the float just above b_m/(2 j_m))",
        "1",
    ),
    "exact_fallback": ("settled by the exact rational path", "1"),
}


@dataclass(frozen=True)
class SweepSpec:
    """A sweep's axes and fixed parameters (what a checkpoint must match)."""

    jm_bm: tuple[float, ...]
    wd_hz: tuple[float, ...]
    zd: tuple[float, ...]
    q_cutoff_hz: float
    q_damping: float
    omega_n: float
    chunk_size: int

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.jm_bm), len(self.wd_hz), len(self.zd))

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def n_chunks(self) -> int:
        return max(1, math.ceil(self.size / self.chunk_size))

    def chunk_points(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        flat = np.arange(i * self.chunk_size, min((i + 1) * self.chunk_size, self.size))
        a, b, c = np.unravel_index(flat, self.shape)
        return (np.asarray(self.jm_bm)[a], np.asarray(self.wd_hz)[b], np.asarray(self.zd)[c])

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


def compute_chunk(spec: SweepSpec, i: int) -> dict[str, np.ndarray]:
    """All output variables for chunk ``i`` (a pure function of the spec).

    Every point's outputs depend on that point alone (not on the chunking). σ_n is
    the float just above b_m/(2 j_m) = 1/(2 τ) (one ulp above the rounded quotient),
    so the tuning's exact K_D ≥ 0 (ζ_d ω_c ≥ σ_n) implies 2 ζ_d ω_c ≥ 1/τ, the
    K_D ≥ 0 of the design the kernel analyses exactly.
    """
    tau, fd, zd = spec.chunk_points(i)
    wd = 2.0 * math.pi * fd
    sigma = np.nextafter(0.5 / tau, np.inf)
    wc, kd_ok = corrected_omega_c(wd, zd, sigma)
    wq = 2.0 * math.pi * spec.q_cutoff_hz
    r = alpha_max_arrays(tau, wc, zd, wq, spec.q_damping)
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


def _compute_chunk_task(args):
    spec, i = args
    return i, compute_chunk(spec, i)


class _Progress:
    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done = total, 0
        self.enabled = enabled and sys.stderr.isatty()

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.enabled:
            pct = 100.0 * self.done / self.total
            bar = "#" * int(pct // 5)
            sys.stderr.write(f"\rsweep [{bar:<20}] {self.done}/{self.total} chunks ({pct:5.1f}%)")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def _axis(name: str, values) -> tuple[float, ...]:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name}: must be a non-empty 1-D array")
    for v in arr:
        positive(name, v)
    return tuple(float(v) for v in arr)


def sweep(
    jm_bm,
    wd_hz,
    zd,
    q_cutoff_hz: float = 10.0,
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
        The Q filter (Hz, ζ_q).
    actuator : Actuator, optional
        Supplies the natural frequency for ``feasible`` (default Table I).
    omega_n : float, optional
        Overrides the natural frequency, rad/s.
    chunk_size : int
        Points per chunk (the unit of work and of checkpointing).
    workers : int, optional
        Local processes (None or 1: in-process).
    scheduler : str or dask.distributed.Client, optional
        Run the chunks on a Dask distributed cluster.
    checkpoint : str, optional
        Folder where finished chunks are stored as they complete.
    resume : bool
        Reuse finished chunks found in ``checkpoint`` (the spec must match).
    progress : bool
        Progress bar on stderr (only when it is a terminal).

    Returns
    -------
    xarray.Dataset
        Dims ``jm_bm``, ``wd_hz``, ``zd``; variables :data:`VARIABLES`;
        ``alpha_max`` is NaN where the demand needs K_D < 0.
    """
    from . import store as sweep_store

    if omega_n is None:
        omega_n = (actuator or Actuator.symbitron()).omega_n
    spec = SweepSpec(
        _axis("jm_bm", jm_bm),
        _axis("wd_hz", wd_hz),
        _axis("zd", zd),
        positive("q_cutoff_hz", q_cutoff_hz),
        positive("q_damping", q_damping),
        positive("omega_n", omega_n),
        int(positive("chunk_size", chunk_size)),
    )
    store = sweep_store.ChunkStore(checkpoint, spec, resume=resume) if checkpoint else None
    results: dict[int, dict[str, np.ndarray]] = {}
    if store is not None:
        results.update(store.load_finished())
    todo = [i for i in range(spec.n_chunks) if i not in results]
    bar = _Progress(spec.n_chunks, progress)
    if results:
        bar.update(len(results))

    def finish(i: int, chunk: dict[str, np.ndarray]) -> None:
        results[i] = chunk
        if store is not None:
            store.save(i, chunk)
        bar.update()

    if scheduler is not None:
        from dask.distributed import Client, as_completed

        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futures = client.map(compute_chunk, [spec] * len(todo), todo, pure=False)
            index = {f.key: i for f, i in zip(futures, todo)}
            for fut in as_completed(futures):
                finish(index[fut.key], fut.result())
        finally:
            if client is not scheduler:
                client.close()
    elif workers and workers > 1 and len(todo) > 1:
        with ProcessPoolExecutor(max_workers=int(workers)) as pool:
            for i, chunk in pool.map(_compute_chunk_task, [(spec, i) for i in todo]):
                finish(i, chunk)
    else:
        for i in todo:
            finish(i, compute_chunk(spec, i))
    return sweep_store.assemble(spec, results)
