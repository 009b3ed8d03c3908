"""The record of a robust implemented tuning (:mod:`sea_design.tuning.robust`).

Its own module: :class:`~sea_design.tuning.paper.PDDesign` carries it, and the tuning
that makes it imports the tuning that makes a PDDesign.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from ..passivity.robust_box import UncertaintyBox
from .robust_proof import TuningProof

__all__ = ["RobustTuning", "Binding"]

Binding = Literal["bandwidth", "peak", "stability"]


@dataclass(frozen=True)
class RobustTuning:
    """How a robust implemented tuning was found and verified.

    Attributes
    ----------
    method : str
        The algorithm, in words.
    box : UncertaintyBox
        j_m (kg·m²), b_m (N·m·s/rad), k (N·m/rad), T_d = T_i + T_o (s) intervals.
    ti_fraction : float
        T_i/T_d of every plant (the actuator's ratio).
    bandwidth_band : float
        Allowed relative bandwidth error (0.05: ±5 %).
    peak_target_db, peak_tol_db : float
        Target peak and its allowance, dB: the peak must be ≤ their sum.
    scenario_count : int
        Plants in the minimax at the end (17 + one per re-solve).
    verified_plants : int
        Plants of the verification set (deterministic + ``seed``-ed random).
    rounds : int
        Minimax solves (1 + re-solves after a failed verification).
    seed : int
        Seed of the random verification plants.
    worst_bandwidth_error : float
        max over the verification set of |f_bw/f_d − 1|.
    worst_bandwidth_hz : float
        The achieved bandwidth farthest from the demand, Hz.
    worst_peak_db : float
        Highest peak over the verification set, dB re DC.
    worst_spectral_radius : float
        Largest closed-loop spectral radius over the set (< 1: stable; float eigenvalues).
    worst_violation : float
        max normalized violation v (≤ 1: met).
    binding_plant : dict
        The plant of ``worst_violation``: ``jm``, ``bm``, ``k``, ``delay`` (SI).
    binding : str
        What binds there: "bandwidth", "peak" or "stability".
    guarantee : str
        What the verification does and does not establish.
    proof : TuningProof or None
        The box proof of the band, the peak and stability (None: not attempted).
    """

    method: str
    box: UncertaintyBox
    ti_fraction: float
    bandwidth_band: float
    peak_target_db: float
    peak_tol_db: float
    scenario_count: int
    verified_plants: int
    rounds: int
    seed: int
    worst_bandwidth_error: float
    worst_bandwidth_hz: float
    worst_peak_db: float
    worst_spectral_radius: float
    worst_violation: float
    binding_plant: dict[str, float]
    binding: Binding
    guarantee: str
    proof: TuningProof | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            f: getattr(self, f) for f in self.__dataclass_fields__ if f not in ("box", "proof")
        }
        d["box"] = self.box.to_dict()
        d["proof"] = None if self.proof is None else self.proof.to_dict()
        d["binding_plant"] = dict(self.binding_plant)
        return d
