"""The result of :func:`sea_design.sweeps.frontier.frontier`: the front and its grid."""

from __future__ import annotations

import math
import shlex
from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Any, Protocol

import numpy as np

from .._version import __version__
from ..model.actuator import Actuator

__all__ = [
    "FRONTIER_VARIABLES",
    "IMPEDANCE_GRID_POINTS",
    "FrontDesign",
    "FrontPoint",
    "FrontierResult",
    "FrontierSpecLike",
]


class FrontierSpecLike(Protocol):
    """What a result reads of its :class:`sea_design.sweeps.frontier.FrontierSpec` (which
    lives with the computation, and imports this module)."""

    @property
    def wd_hz(self) -> tuple[float, ...]: ...
    @property
    def alpha(self) -> tuple[float, ...]: ...
    @property
    def zd(self) -> float: ...
    @property
    def env_damping(self) -> tuple[float, ...]: ...
    @property
    def q_cutoff_hz(self) -> float: ...
    @property
    def q_damping(self) -> float: ...
    @property
    def rate_hz(self) -> float: ...
    @property
    def actuator(self) -> Actuator: ...
    @property
    def band_hz(self) -> tuple[float, float]: ...
    @property
    def peak_db(self) -> float | None: ...
    @property
    def size(self) -> int: ...


#: Frequencies of the worst-impedance estimate over the band (log-spaced).
IMPEDANCE_GRID_POINTS = 400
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
        max abs(Ĝ_00) over the band (estimate), N·m·s/rad.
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

    def export_command(self, spec: FrontierSpecLike, output: str = "front_c") -> str:
        """The ``sea-design export-c`` command that writes this design's C."""
        act = spec.actuator
        argv = [
            "sea-design", "export-c", "--method", "implemented",
            "--rate", repr(spec.rate_hz), "--wd", repr(self.wd_hz), "--zd", repr(self.zd),
            "--alpha", repr(self.alpha), "--wq", repr(spec.q_cutoff_hz),
            "--zq", repr(spec.q_damping), "--jm", repr(act.jm), "--bm", repr(act.bm),
            "--k", repr(act.k), "--ti", repr(act.ti), "--to", repr(act.to),
        ]  # fmt: skip
        if spec.peak_db is not None:
            argv += ["--peak-db", repr(spec.peak_db)]
        if not self.delay_free_passive:
            # export-c checks the delay-free continuous model; this design's certificate
            # is the sampled one with the contact's damping (b* <= B)
            argv.append("--allow-nonpassive")
        return shlex.join([*argv, "-o", output])

    def to_dict(self, spec: FrontierSpecLike | None = None) -> dict[str, Any]:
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

    def to_dict(self, spec: FrontierSpecLike | None = None) -> dict[str, Any]:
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
    spec : FrontierSpec (or any FrontierSpecLike)
    grid : dict of ndarray
        :data:`FRONTIER_VARIABLES` over ``wd_hz`` × ``alpha``.
    """

    spec: FrontierSpecLike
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

    @cached_property  # read by to_dict, to_dataset and the terminal: selected once
    def points(self) -> tuple[FrontPoint, ...]:
        """For each B: the certified designs with b* ≤ B, the best of each kind.

        Bandwidths are compared as demanded (a feasible design meets its demand, to the
        tuning's tolerance); ties go to the lower worst impedance, then to the smaller b*.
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
