"""What a sweep is: its axes and fixed parameters (:class:`SweepSpec`), and its output variables."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np

__all__ = [
    "ChunkedGrid",
    "SweepSpec",
    "ImplementedGains",
    "VARIABLES",
    "ROBUST_VARIABLES",
    "IMPLEMENTED_GAIN_VARIABLES",
    "variables",
]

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

#: extra output of a robust sweep (``uncertainty``): alpha_max etc. then hold for the box
ROBUST_VARIABLES = {
    "alpha_nominal": ("certified alpha_max of the nominal plant (eq. 28)", "1"),
}


#: extra output of a map with the implemented gains (``method="implemented"``); there
#: ``feasible``/``kd_feasible`` mean "the implemented tuning met the demand"
IMPLEMENTED_GAIN_VARIABLES = {
    "kp": ("K_P tuned on the implemented loop (NaN: refused)", "1"),
    "kd": ("K_D tuned on the implemented loop (NaN: refused)", "s"),
    "alpha_tuned": (
        "DOB gain the gains were tuned for and are deployed with: the fixed point "
        "alpha = alpha_max(gains(alpha)), at or below alpha_max",
        "1",
    ),
}

_IMPLEMENTED_FEASIBLE = (
    "the implemented tuning met the demand (K_P, K_D in bounds, stable loop)",
    "1",
)


def variables(spec: SweepSpec) -> dict[str, tuple[str, str]]:
    """The output variables of a sweep: VARIABLES, plus ROBUST_VARIABLES when robust,
    plus IMPLEMENTED_GAIN_VARIABLES with the implemented gains; another map's own."""
    if not isinstance(spec, SweepSpec):
        return spec.variables()
    if spec.gains is not None:
        return {
            **VARIABLES,
            "feasible": _IMPLEMENTED_FEASIBLE,
            "kd_feasible": _IMPLEMENTED_FEASIBLE,
            "exact_fallback": ("settled by the exact rational path (always, per point)", "1"),
            **IMPLEMENTED_GAIN_VARIABLES,
        }
    return {**VARIABLES, **ROBUST_VARIABLES} if spec.uncertainty is not None else VARIABLES


@dataclass(frozen=True)
class ImplementedGains:
    """The implemented tuning of a map's points (``method="implemented"``).

    At each point the actuator is j_m = (j_m/b_m)·b_m with this b_m, k and the
    delays T_i, T_o; the gains are ``tune_pd(..., method="implemented",
    rate_hz=rate_hz, alpha="max", q=Q)`` (the default D-filter rule), the
    gains ``sea-design design`` deploys, and ``alpha_max`` is their certified
    delay-free α_max (eq. 28), what ``design_export`` certifies.
    """

    rate_hz: float
    ti: float
    to: float
    bm: float
    k: float


class ChunkedGrid:
    """What the engine (:func:`~sea_design.sweeps.engine.run_map`) asks of a map's spec,
    for the (dataclass) specs whose chunk ``i`` is ``chunk_size`` consecutive grid points
    in C order over ``shape``."""

    chunk_size: int
    map_name: ClassVar[str] = ""

    @property
    def shape(self) -> tuple[int, ...]:
        raise NotImplementedError

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def n_chunks(self) -> int:
        return max(1, math.ceil(self.size / self.chunk_size))

    def chunk_len(self, i: int) -> int:
        """Points of chunk ``i``."""
        return max(0, min((i + 1) * self.chunk_size, self.size) - i * self.chunk_size)

    def chunk_indices(self, i: int) -> tuple[np.ndarray, ...]:
        """The grid indices of chunk ``i``'s points, one array per axis."""
        flat = np.arange(i * self.chunk_size, min((i + 1) * self.chunk_size, self.size))
        return np.unravel_index(flat, self.shape)

    def to_dict(self) -> dict:
        """The checkpoint binding: every field (the actuator without its name) and the map."""
        d: dict[str, Any] = asdict(self)  # type: ignore[call-overload]  # a dataclass subclass
        if isinstance(d.get("actuator"), dict):
            d["actuator"] = {k: v for k, v in d["actuator"].items() if k != "name"}
        d["map"] = self.map_name
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


@dataclass(frozen=True)
class SweepSpec(ChunkedGrid):
    """A sweep's axes and fixed parameters (what a checkpoint must match)."""

    jm_bm: tuple[float, ...]
    wd_hz: tuple[float, ...]
    zd: tuple[float, ...]
    q_cutoff_hz: float
    q_damping: float
    omega_n: float
    chunk_size: int
    #: relative half-widths (jm, bm) of the true plant's box (None: nominal sweep)
    uncertainty: tuple[float, float] | None = None
    #: the implemented tuning at every point (None: the paper's corrected gains)
    gains: ImplementedGains | None = None

    map_name = "alpha"

    @property
    def gains_method(self) -> str:
        return "corrected" if self.gains is None else "implemented"

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.jm_bm), len(self.wd_hz), len(self.zd))

    def chunk_points(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b, c = self.chunk_indices(i)
        return (np.asarray(self.jm_bm)[a], np.asarray(self.wd_hz)[b], np.asarray(self.zd)[c])

    def to_dict(self) -> dict:
        d = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
        if d["uncertainty"] is None:  # nominal sweeps keep their checkpoint format
            del d["uncertainty"]
        if d["gains"] is None:  # so do sweeps of the corrected gains
            del d["gains"]
        return d
