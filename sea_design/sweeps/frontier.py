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
* ``lowest_impedance``: the lowest worst apparent impedance max |Ĝ_00(jω)| over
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
import shlex
from dataclasses import asdict, astuple, dataclass, field
from typing import Any

import numpy as np

from .._limits import check_budget
from .._validate import in_range, instance, integer, physical
from .._version import __version__
from ..discrete.design import discretize
from ..errors import InvalidParameter, SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter, PDGains
from ..passivity.certify import check_passivity
from ..passivity.sampled import env_damping_bracket
from ..passivity.sampled_operator import SampledOperator
from ..passivity.sampled_port import actuator_port
from ..tuning.pd import tune_pd
from .engine import MAX_CHUNK_SIZE, axis, estimate_procs, run_map

__all__ = [
    "FRONTIER_VARIABLES",
    "FrontierSpec",
    "FrontDesign",
    "FrontPoint",
    "FrontierResult",
    "frontier_spec",
    "frontier",
    "frontier_point",
    "IMPEDANCE_GRID_POINTS",
    "SECONDS_PER_POINT",
    "DEFAULT_WD_HZ",
    "DEFAULT_ALPHA",
    "DEFAULT_CHUNK_SIZE",
]

#: Frequencies of the worst-|Z| estimate over the band (log-spaced).
IMPEDANCE_GRID_POINTS = 400
#: A grid point (implemented tuning at a fixed α, discretization, b* bracket), per
#: process, for the size guard (measured on Table I at 1 kHz: about 0.1 s; ×2 margin).
SECONDS_PER_POINT = 0.2
#: Points per chunk (the unit of work and of checkpointing).
DEFAULT_CHUNK_SIZE = 4
#: The default grid: demanded bandwidths (Hz) and DOB gains.
DEFAULT_WD_HZ = (10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0)
DEFAULT_ALPHA = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)

#: Per grid point (dims ``wd_hz`` × ``alpha``): name -> (long name, units).
FRONTIER_VARIABLES = {
    "feasible": ("the implemented tuning met the demand and the loop is stable (proven)", "1"),
    "kp": ("K_P tuned on the loop that runs for this alpha", "1"),
    "kd": ("K_D tuned on the loop that runs for this alpha", "s"),
    "bandwidth_hz": ("-3 dB bandwidth of the loop that runs (measured)", "Hz"),
    "peak_db": ("resonant peak of the loop that runs (measured)", "dB"),
    "env_damping_needed": (
        "b*: proven upper bound of the damping for a passive coupling",
        "N m s/rad",
    ),
    "env_damping_needed_lower": ("proven lower bound of b* (a witness below it)", "N m s/rad"),
    "omega_witness": ("frequency of the witness of the lower bound", "rad/s"),
    "certified": ("both ends of the b* bracket are proven", "1"),
    "worst_impedance": ("max |G00(jw)| over the band (estimate, 400-point grid)", "N m s/rad"),
    "delay_free_passive": (
        "the delay-free continuous model (eq. 28, ideal PD) is passive at this alpha, the "
        "check export-c makes before writing (else it needs --allow-nonpassive)",
        "1",
    ),
}


@dataclass(frozen=True)
class FrontierSpec:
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
        (lo, hi) of the worst-|Z| band, Hz.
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

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def n_chunks(self) -> int:
        return max(1, math.ceil(self.size / self.chunk_size))

    def chunk_len(self, i: int) -> int:
        return max(0, min((i + 1) * self.chunk_size, self.size) - i * self.chunk_size)

    def variables(self) -> dict[str, tuple[str, str]]:
        return FRONTIER_VARIABLES

    def to_dict(self) -> dict:
        d = asdict(self)
        d["actuator"] = {k: v for k, v in d["actuator"].items() if k != "name"}
        d["map"] = self.map_name
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @property
    def q(self) -> DobFilter:
        return DobFilter(self.q_cutoff_hz, self.q_damping)

    def compute_chunk(self, i: int) -> dict[str, np.ndarray]:
        """Chunk ``i`` (C order over ``wd_hz`` × ``alpha``): a pure function of the spec."""
        flat = np.arange(i * self.chunk_size, min((i + 1) * self.chunk_size, self.size))
        rows = []
        for x, y in zip(*np.unravel_index(flat, self.shape)):
            rows.append(frontier_point(self, self.wd_hz[int(x)], self.alpha[int(y)]))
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
    out = dict.fromkeys(FRONTIER_VARIABLES, math.nan)
    out["feasible"] = out["certified"] = 0.0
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
        op = SampledOperator(actuator_port(design, act))
        br = env_damping_bracket(op.port, operator=op)
    except SeaDesignError:  # an infeasible demand (peak, stability, rate) is not a design
        return out
    omega = 2.0 * math.pi * np.geomspace(*spec.band_hz, IMPEDANCE_GRID_POINTS)
    assert pd.bandwidth_hz_achieved is not None and pd.peak_db_achieved is not None
    out.update(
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
    return out


@dataclass(frozen=True)
class FrontDesign:
    """A design on the front: exportable (``export_command``), with its certificate.

    Attributes
    ----------
    wd_hz, zd, alpha : float
        The demand (Hz, –) and the DOB gain: ``export-c --method implemented`` with
        these rebuilds the controller.
    kp, kd : float
        The gains tuned on the loop that runs (–, s).
    bandwidth_hz, peak_db : float
        Measured on the loop that runs, Hz and dB.
    worst_impedance : float
        max |Ĝ_00| over the band (estimate), N·m·s/rad.
    env_damping_needed, env_damping_needed_lower : float
        The proven b* bracket, N·m·s/rad: passive with any environment of damping
        ≥ ``env_damping_needed``; a witness proves it is not below the lower end.
    omega_witness : float
        Where the witness of the lower end sits, rad/s.
    delay_free_passive : bool
        The delay-free continuous model is passive at this α (the check ``export-c``
        makes; the export command adds ``--allow-nonpassive`` when it is not: this
        design's certificate is the sampled one with the contact's damping).
    """

    wd_hz: float
    zd: float
    alpha: float
    kp: float
    kd: float
    bandwidth_hz: float
    peak_db: float
    worst_impedance: float
    env_damping_needed: float
    env_damping_needed_lower: float
    omega_witness: float
    delay_free_passive: bool

    def export_command(self, spec: FrontierSpec, output: str = "front_c") -> str:
        """The ``sea-design export-c`` command that writes this design's C."""
        act = spec.actuator
        argv = [
            "sea-design", "export-c", "--method", "implemented",
            "--rate", f"{spec.rate_hz:g}", "--wd", f"{self.wd_hz:.17g}", "--zd", f"{self.zd:.17g}",
            "--alpha", f"{self.alpha:.17g}", "--wq", f"{spec.q_cutoff_hz:.17g}",
            "--zq", f"{spec.q_damping:.17g}", "--jm", f"{act.jm:.17g}", "--bm", f"{act.bm:.17g}",
            "--k", f"{act.k:.17g}", "--ti", f"{act.ti:.17g}", "--to", f"{act.to:.17g}",
        ]  # fmt: skip
        if spec.peak_db is not None:
            argv += ["--peak-db", f"{spec.peak_db:.17g}"]
        if not self.delay_free_passive:
            # export-c checks the delay-free continuous model; this design's certificate
            # is the sampled one with the contact's damping (b* <= B)
            argv.append("--allow-nonpassive")
        return shlex.join([*argv, "-o", output])

    def to_dict(self, spec: FrontierSpec | None = None) -> dict[str, Any]:
        d: dict[str, Any] = asdict(self)
        if spec is not None:
            d["export_command"] = self.export_command(spec)
        return d


#: The grid variables a :class:`FrontDesign` carries.
_DESIGN_FIELDS = (
    "kp",
    "kd",
    "bandwidth_hz",
    "peak_db",
    "worst_impedance",
    "env_damping_needed",
    "env_damping_needed_lower",
    "omega_witness",
)


@dataclass(frozen=True)
class FrontPoint:
    """The best certified designs for a contact of damping ``env_damping`` (N·m·s/rad).

    ``None`` where no grid design has b* ≤ B proven.
    """

    env_damping: float
    highest_bandwidth: FrontDesign | None
    lowest_impedance: FrontDesign | None
    candidates: int

    def to_dict(self, spec: FrontierSpec | None = None) -> dict[str, Any]:
        return {
            "env_damping": self.env_damping,
            "candidates": self.candidates,
            "highest_bandwidth": None
            if self.highest_bandwidth is None
            else self.highest_bandwidth.to_dict(spec),
            "lowest_impedance": None
            if self.lowest_impedance is None
            else self.lowest_impedance.to_dict(spec),
        }


@dataclass(frozen=True, eq=False)
class FrontierResult:
    """The certified front (:attr:`points`, one per B) and the grid it was read from.

    Attributes
    ----------
    spec : FrontierSpec
    grid : dict of ndarray
        :data:`FRONTIER_VARIABLES` over ``wd_hz`` × ``alpha``.
    """

    spec: FrontierSpec
    grid: dict[str, np.ndarray] = field(repr=False)

    def _design(self, i: int, j: int) -> FrontDesign:
        g, s = self.grid, self.spec
        vals = {k: float(g[k][i, j]) for k in _DESIGN_FIELDS}
        return FrontDesign(
            wd_hz=s.wd_hz[i],
            zd=s.zd,
            alpha=s.alpha[j],
            **vals,
            delay_free_passive=bool(g["delay_free_passive"][i, j] > 0),
        )

    @property
    def points(self) -> tuple[FrontPoint, ...]:
        """For each B: the certified designs with b* ≤ B, the best of each kind.

        Bandwidths are compared as demanded (a feasible design meets its demand, to the
        tuning's tolerance); ties go to the lower worst |Z|, then to the smaller b*.
        """
        g = self.grid
        ok = (g["feasible"] > 0) & (g["certified"] > 0)
        upper = np.where(ok, g["env_damping_needed"], np.inf)
        out = []
        for b in self.spec.env_damping:
            idx = np.argwhere(upper <= b)
            if idx.size == 0:
                out.append(FrontPoint(b, None, None, 0))
                continue
            cells = [(int(i), int(j)) for i, j in idx]
            wd = np.asarray(self.spec.wd_hz)
            best_bw = max(cells, key=lambda c: (wd[c[0]], -g["worst_impedance"][c], -upper[c]))
            best_z = min(cells, key=lambda c: (g["worst_impedance"][c], upper[c]))
            out.append(FrontPoint(b, self._design(*best_bw), self._design(*best_z), len(cells)))
        return tuple(out)

    def attrs(self) -> dict[str, Any]:
        """What the front is about (NetCDF attributes, the JSON ``frontier`` object)."""
        s, act = self.spec, self.spec.actuator
        return {
            "title": "sea-design: certified trade-off front of the loop that runs",
            "gains_method": "implemented",
            "gains": "tuned on the implemented loop at rate_hz with the delays ti, to "
            "(tune_pd method='implemented') for each alpha of the grid",
            "gains_rate_hz": s.rate_hz,
            "gains_d_filter": "default rule of sea_design.discrete (at the gains found)",
            "rate_hz": s.rate_hz,
            "zd": s.zd,
            "peak_db": "the paper's design's peak at (wd, zd)" if s.peak_db is None else s.peak_db,
            "q_cutoff_hz": s.q_cutoff_hz,
            "q_damping": s.q_damping,
            "jm": act.jm,
            "bm": act.bm,
            "k": act.k,
            "ti": act.ti,
            "to": act.to,
            "band_hz": list(s.band_hz),
            "model": "implemented: exported coefficients, ZOH plant with the delays (sampled-data)",
            "certificate": "b* <= B proven by the sampled-data certificate "
            "(sea_design.passivity.sampled.METHOD); passive with any passive environment "
            "of damping >= B",
            "impedance": f"max |G00| over band_hz on a {IMPEDANCE_GRID_POINTS}-point log grid "
            "(float64 estimate, not a bound)",
            "sea_design_version": __version__,
        }

    def to_dict(self) -> dict[str, Any]:
        g = self.grid
        n_ok = int(np.sum(g["feasible"] > 0))
        return {
            "attributes": self.attrs(),
            "grid": {
                "wd_hz": list(self.spec.wd_hz),
                "alpha": list(self.spec.alpha),
                "points": self.spec.size,
                "feasible": n_ok,
                "certified": int(np.sum((g["feasible"] > 0) & (g["certified"] > 0))),
            },
            "front": [p.to_dict(self.spec) for p in self.points],
        }

    def to_dataset(self):
        """An xarray.Dataset: the grid (``wd_hz`` × ``alpha``) and the front (``env_damping``)."""
        import xarray as xr

        s = self.spec
        data: dict[str, Any] = {
            k: (("wd_hz", "alpha"), self.grid[k], {"long_name": long, "units": units})
            for k, (long, units) in FRONTIER_VARIABLES.items()
        }
        pts = self.points
        for kind in ("highest_bandwidth", "lowest_impedance"):
            for name, units in (
                ("bandwidth_hz", "Hz"),
                ("worst_impedance", "N m s/rad"),
                ("env_damping_needed", "N m s/rad"),
                ("alpha", "1"),
                ("wd_hz", "Hz"),
            ):
                vals = [
                    math.nan if getattr(p, kind) is None else getattr(getattr(p, kind), name)
                    for p in pts
                ]
                data[f"{kind}_{name}"] = (
                    ("env_damping",),
                    np.array(vals, dtype=float),
                    {"long_name": f"{name} of the {kind.replace('_', ' ')} design", "units": units},
                )
        coords = {
            "wd_hz": (
                "wd_hz",
                np.asarray(s.wd_hz),
                {"long_name": "demanded bandwidth", "units": "Hz"},
            ),
            "alpha": ("alpha", np.asarray(s.alpha), {"long_name": "DOB gain", "units": "1"}),
            "env_damping": (
                "env_damping",
                np.asarray(s.env_damping),
                {"long_name": "contact damping B", "units": "N m s/rad"},
            ),
        }
        ds = xr.Dataset(data, coords=coords)
        ds.attrs.update({k: _attr(v) for k, v in self.attrs().items()})
        return ds


def _attr(v: Any) -> Any:
    """A NetCDF attribute (lists of numbers stay arrays)."""
    return np.asarray(v, dtype=float) if isinstance(v, list) else v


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
        Band of the worst |Z|, Hz.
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
