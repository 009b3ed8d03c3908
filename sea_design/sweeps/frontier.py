"""The certified trade-off front of the loop that runs: what a contact of damping B allows.

No sampled controller is passive at the continuous port without help from the
environment (aliasing: ``docs/sampled_passivity.md``), so a design is made for a
contact: "the wearer's limb brings at least B of damping". For each B the front
names the best designs whose coupling with *every* passive environment of
damping ≥ B is proven passive, b* ≤ B, by the sampled-data certificate of the
exported controller (:func:`~sea_design.passivity.sampled.env_damping_bracket`:
its exact coefficients, the ZOH plant, the delays, every alias):

* ``highest_bandwidth``: the largest −3 dB bandwidth of the loop that runs,
  reached with the demanded peak (the implemented tuning of
  :func:`~sea_design.tuning.tune_pd`, ``method="implemented"``);
* ``lowest_impedance``: the lowest worst apparent impedance max abs(Ĝ_00(jω)) over
  the stated band (default 0.1–10 Hz): what a load motion at ω feels. This is an
  estimate on a dense grid (float64; 400 log-spaced frequencies), a performance
  number; the safety claim is b* ≤ B, which is proven.

The search space is a grid over the demanded bandwidth ω_d and the DOB gain α
(ζ_d and the Q filter fixed): each grid point is tuned on the loop that runs for
its α (the gains ``sea-design design`` would deploy with that α), discretized as
exported and certified. The grid runs on the sweep engine
(:func:`~sea_design.sweeps.engine.run_map`: chunks, bound checkpoints,
``resume``, local processes or Dask, the size guard, progress). A point on the
front is only as good as the grid: a finer grid can find a better design, never
invalidate a certified one.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

import numpy as np

from .._limits import check_budget
from .._validate import in_range, instance, integer, physical
from ..discrete.design import discretize
from ..errors import InvalidParameter, SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter, PDGains
from ..passivity.certify import check_passivity
from ..passivity.sampled import env_damping_brackets_or_none
from ..passivity.sampled_operator import SampledOperator
from ..passivity.sampled_port import actuator_port
from ..tuning.pd import tune_pd
from .engine import MAX_CHUNK_SIZE, axis, estimate_procs, run_map
from .frontier_result import (
    FRONTIER_VARIABLES,
    IMPEDANCE_GRID_POINTS,
    FrontDesign,
    FrontierResult,
    FrontPoint,
)
from .spec import ChunkedGrid

__all__ = [
    "FRONTIER_VARIABLES",
    "FrontierSpec",
    "FrontDesign",
    "FrontPoint",
    "FrontierResult",
    "frontier_spec",
    "frontier",
    "frontier_point",
    "frontier_points",
    "IMPEDANCE_GRID_POINTS",
    "SECONDS_PER_POINT",
    "DEFAULT_WD_HZ",
    "DEFAULT_ALPHA",
    "DEFAULT_CHUNK_SIZE",
]

#: A grid point (implemented tuning at a fixed α, discretization, b* bracket), per
#: process, for the size guard (measured on Table I at 1 kHz: about 0.1 s; ×2 margin).
SECONDS_PER_POINT = 0.2
#: Points per chunk (the unit of work and of checkpointing).
DEFAULT_CHUNK_SIZE = 4
#: The default grid: demanded bandwidths (Hz) and DOB gains.
DEFAULT_WD_HZ = (10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0)
DEFAULT_ALPHA = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)


@dataclass(frozen=True)
class FrontierSpec(ChunkedGrid):
    """The frontier's grid and fixed parameters (what a checkpoint must match).

    Attributes
    ----------
    wd_hz : tuple of float
        Demanded bandwidths, Hz (the loop that runs).
    alpha : tuple of float
        DOB gains in [0, 1).
    zd : float
        Demanded damping ratio (it sets the target peak unless ``peak_db``).
    env_damping : tuple of float
        The contact dampings B of the front, N·m·s/rad (sorted).
    q_cutoff_hz, q_damping : float
        The DOB filter.
    rate_hz : float
        Controller rate, Hz.
    actuator : Actuator
        The plant with the delays it has.
    band_hz : tuple of float
        (lo, hi) of the worst-impedance band, Hz.
    peak_db : float or None
        Resonant peak to reach, dB (None: the paper's design's at (ω_d, ζ_d)).
    chunk_size : int
    """

    wd_hz: tuple[float, ...]
    alpha: tuple[float, ...]
    zd: float
    env_damping: tuple[float, ...]
    q_cutoff_hz: float
    q_damping: float
    rate_hz: float
    actuator: Actuator
    band_hz: tuple[float, float]
    peak_db: float | None
    chunk_size: int

    map_name = "frontier"

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.wd_hz), len(self.alpha))

    def variables(self) -> dict[str, tuple[str, str]]:
        return FRONTIER_VARIABLES

    @property
    def q(self) -> DobFilter:
        return DobFilter(self.q_cutoff_hz, self.q_damping)

    def compute_chunk(self, i: int) -> dict[str, np.ndarray]:
        """Chunk ``i`` (C order over ``wd_hz`` × ``alpha``): a pure function of the spec."""
        pairs = [(self.wd_hz[int(x)], self.alpha[int(y)]) for x, y in zip(*self.chunk_indices(i))]
        rows = frontier_points(self, pairs)
        return {k: np.array([r[k] for r in rows], dtype=float) for k in FRONTIER_VARIABLES}

    def assemble(self, results: dict[int, dict[str, np.ndarray]]) -> FrontierResult:
        """The :class:`FrontierResult` of the finished grid."""
        grid = {
            k: np.concatenate([results[i][k] for i in range(self.n_chunks)]).reshape(self.shape)
            for k in FRONTIER_VARIABLES
        }
        return FrontierResult(self, grid)


def frontier_point(spec: FrontierSpec, wd_hz: float, alpha: float) -> dict[str, float]:
    """One grid point: tune on the loop that runs for ``alpha``, discretize, certify b*."""
    return frontier_points(spec, [(wd_hz, alpha)])[0]


def frontier_points(spec: FrontierSpec, pairs: list[tuple[float, float]]) -> list[dict]:
    """Grid points (ω_d Hz, α) each as :func:`frontier_point` gives it: tuned one by one,
    their b* brackets certified together
    (:func:`~sea_design.passivity.sampled.env_damping_brackets`: the same brackets)."""
    outs, designs = [], []
    for wd_hz, alpha in pairs:
        out = dict.fromkeys(FRONTIER_VARIABLES, math.nan)
        out["feasible"] = out["certified"] = 0.0
        outs.append(out)
        designs.append(_tuned(spec, wd_hz, alpha))
    todo = [(i, d) for i, d in enumerate(designs) if d is not None]
    ops = [op for _, (_, _, op) in todo]
    brackets = env_damping_brackets_or_none([op.port for op in ops], operators=ops)
    act = spec.actuator
    omega = 2.0 * math.pi * np.geomspace(*spec.band_hz, IMPEDANCE_GRID_POINTS)
    for (i, (pd, alpha, op)), br in zip(todo, brackets):
        if br is None:
            continue
        assert pd.bandwidth_hz_achieved is not None and pd.peak_db_achieved is not None
        outs[i].update(
            feasible=1.0,
            kp=pd.kp,
            kd=pd.kd,
            bandwidth_hz=float(pd.bandwidth_hz_achieved),
            peak_db=float(pd.peak_db_achieved),
            env_damping_needed=br.upper,
            env_damping_needed_lower=br.lower,
            omega_witness=br.omega,
            certified=float(br.certified),
            worst_impedance=float(np.max(np.abs(op.first_harmonic_float(omega)))),
            delay_free_passive=float(
                check_passivity(
                    act.without_delays(), PDGains(pd.kp, pd.kd), alpha, *astuple(spec.q)
                ).passive
            ),
        )
    return outs


def _tuned(spec: FrontierSpec, wd_hz: float, alpha: float):
    """(gains, α, the sampled operator of the discretized design), or None when the demand
    is infeasible (peak, stability, rate: not a design)."""
    act = spec.actuator
    try:
        pd = tune_pd(
            act,
            wd_hz,
            spec.zd,
            method="implemented",
            rate_hz=spec.rate_hz,
            alpha=alpha,
            q=spec.q,
            peak_db=spec.peak_db,
        )
        design = discretize(act, pd, alpha, spec.q, spec.rate_hz)
        return pd, alpha, SampledOperator(actuator_port(design, act))
    except SeaDesignError:
        return None


def frontier_spec(
    env_damping,
    *,
    rate_hz: float = 1000.0,
    wd_hz=DEFAULT_WD_HZ,
    alpha=DEFAULT_ALPHA,
    zd: float = 1.0,
    q_cutoff_hz: float = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    actuator: Actuator | None = None,
    band_hz: tuple[float, float] = (0.1, 10.0),
    peak_db: float | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    workers: int | None = None,
    distributed: bool = False,
) -> FrontierSpec:
    """The validated :class:`FrontierSpec`; checks the size guard before anything runs.

    Raises
    ------
    InvalidParameter, InvalidType
        Naming the parameter (ranges: ``docs/input_ranges.md``).
    sea_design.errors.TooLarge
        Over the time or memory limit (``with sea_design.allow_large():``).
    """
    wd = axis("wd_hz", wd_hz, "frequency")
    al = axis("alpha", alpha, "fraction")
    for a in al:
        if a >= 1.0:
            raise InvalidParameter("alpha", a, "must be < 1 (the loop has no DC gain at 1)")
    bs = tuple(sorted(axis("env_damping", env_damping, "environment_damping")))
    rate = physical("rate_hz", rate_hz, "rate")
    if actuator is not None:
        instance("actuator", actuator, Actuator, "an Actuator")
    if isinstance(band_hz, (str, bytes)) or len(band_hz) != 2:
        raise InvalidParameter("band_hz", band_hz, "must be (lo, hi) in Hz")
    lo = physical("band_hz[0]", band_hz[0], "frequency")
    hi = physical("band_hz[1]", band_hz[1], "frequency")
    if not lo < hi:
        raise InvalidParameter("band_hz", band_hz, "needs lo < hi")
    if peak_db is not None:
        peak_db = in_range("peak_db", peak_db, 0.0, 20.0)
    n = float(len(wd) * len(al))
    procs = estimate_procs(workers)
    check_budget(
        "grid",
        f"{len(wd)} x {len(al)}",
        what=f"{n:.3g} designs tuned and certified on the sampled loop "
        f"(~{SECONDS_PER_POINT:g} s a design, {procs} process(es))",
        memory_bytes=n * 8.0 * len(FRONTIER_VARIABLES) * 4,
        seconds=n * SECONDS_PER_POINT / procs,
        check_time=not distributed,
    )
    return FrontierSpec(
        wd,
        al,
        physical("zd", zd, "damping_ratio"),
        bs,
        physical("q_cutoff_hz", q_cutoff_hz, "frequency"),
        physical("q_damping", q_damping, "damping_ratio"),
        rate,
        actuator or Actuator.symbitron(),
        (lo, hi),
        peak_db,
        integer("chunk_size", chunk_size, 1, MAX_CHUNK_SIZE),
    )


def frontier(
    env_damping,
    *,
    rate_hz: float = 1000.0,
    wd_hz=DEFAULT_WD_HZ,
    alpha=DEFAULT_ALPHA,
    zd: float = 1.0,
    q_cutoff_hz: float = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    actuator: Actuator | None = None,
    band_hz: tuple[float, float] = (0.1, 10.0),
    peak_db: float | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    workers: int | None = None,
    scheduler=None,
    checkpoint: str | None = None,
    resume: bool = False,
    progress: bool = False,
) -> FrontierResult:
    """The certified trade-off front of the loop that runs (see the module docstring).

    Parameters
    ----------
    env_damping : array
        Contact dampings B, N·m·s/rad.
    rate_hz : float
        Controller rate, Hz.
    wd_hz, alpha : array
        The grid: demanded bandwidths (Hz) and DOB gains in [0, 1).
    zd : float
        Demanded damping ratio.
    q_cutoff_hz, q_damping : float
        The DOB filter.
    actuator : Actuator, optional
        With the delays it has (default Table I with its delays).
    band_hz : (float, float)
        Band of the worst impedance, Hz.
    peak_db : float, optional
        Resonant peak to reach, dB.
    chunk_size, workers, scheduler, checkpoint, resume, progress
        As in :func:`~sea_design.sweeps.engine.run_map`.

    Returns
    -------
    FrontierResult
    """
    spec = frontier_spec(
        env_damping,
        rate_hz=rate_hz,
        wd_hz=wd_hz,
        alpha=alpha,
        zd=zd,
        q_cutoff_hz=q_cutoff_hz,
        q_damping=q_damping,
        actuator=actuator,
        band_hz=band_hz,
        peak_db=peak_db,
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
