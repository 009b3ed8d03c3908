"""The robust implemented tuning proven for every plant of the box, not only the sampled ones.

The robust tuning (:mod:`.robust`) verifies its gains on sampled plants.
:func:`prove_tuning` then covers the whole box and delay interval with the
Taylor-model cells of :mod:`sea_design.passivity.sampled_box` (the torque
transfer T = τ_k/τ_d of the loop that runs, the exported controller on the
ZOH plant with T_i = ``ti_fraction`` · T_d):

* bandwidth ≥ f_d (1 − band): |T(θ)|² ≥ |T(0)|²/2 for every θ ≤ 2π f_d (1 − band);
* bandwidth ≤ f_d (1 + band): |T|² < |T(0)|²/2 at θ = 2π f_d (1 + band), so the
  first −3 dB crossing is no later;
* peak: |T(θ)|²/|T(0)|² ≤ 10^{(target + tol)/10} on [0, π/T], with
  D_K + P_d N_K ≠ 0 there (no closed-loop pole crosses |z| = 1) and the box's
  centre plant proven stable (exact Schur–Cohn): every plant of the box is stable.

A refutation names a plant and delay of the box where a proven condition fails
(for "bandwidth high", a plant still above −3 dB at f_d (1 + band): its first
crossing may yet be earlier, so that one is a failed sufficient condition); the
tuning adds it to its scenarios and solves again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from ..passivity.robust_box import UncertaintyBox
from ..passivity.robust_sampled import BOX_METHOD, BoxProof, PlantPoint, cover_box
from ..passivity.sampled_box import BoxKernel
from ..passivity.sampled_operator import SampledOperator
from ..passivity.sampled_port import actuator_port, dob_controller

__all__ = ["TuningProof", "prove_tuning"]

ProofStatus = Literal["proven", "refuted", "undecided"]


@dataclass(frozen=True)
class TuningProof:
    """The box proof of a robust tuning (see the module docstring).

    Attributes
    ----------
    status : {"proven", "refuted", "undecided"}
    failed : str
        The first property not proven: "bandwidth low", "bandwidth high", "peak",
        "stability" ("" when proven).
    counterexample : PlantPoint or None
        A plant and delay of the box where ``failed`` is proven to fail.
    cells : int
        Cells evaluated by the three covers.
    proofs : dict
        Per property, :meth:`~sea_design.passivity.robust_sampled.BoxProof.to_dict`.
    """

    status: ProofStatus
    failed: str
    counterexample: PlantPoint | None
    cells: int
    proofs: dict[str, Any]

    @property
    def proven(self) -> bool:
        return self.status == "proven"

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "failed": self.failed,
            "counterexample": None if (c := self.counterexample) is None else c.to_dict(),
            "cells": self.cells,
            "method": BOX_METHOD,
            "proofs": self.proofs,
        }


def prove_tuning(
    design: Any,
    box: UncertaintyBox,
    ti_fraction: float,
    bandwidth_hz: float,
    bandwidth_band: float,
    peak_max_db: float,
    *,
    budget: int = 60_000,
) -> TuningProof:
    """Prove the demand of a robust tuning for every plant and delay of ``box``.

    Parameters
    ----------
    design : DiscreteControllerDesign
        The exported controller of the gains.
    box : UncertaintyBox
        Plants (j_m, b_m, k) and total delays T_d (s).
    ti_fraction : float
        T_i/T_d of every plant.
    bandwidth_hz, bandwidth_band : float
        The demand f_d (Hz) and the allowed relative error.
    peak_max_db : float
        The largest allowed peak of |τ_k/τ_d| re DC, dB.
    budget : int
        Cells per cover.
    """
    ker = BoxKernel(dob_controller(design), float(design.rate_hz))
    frac = float(ti_fraction)
    w_lo = 2.0 * math.pi * bandwidth_hz * (1.0 - bandwidth_band)
    w_hi = 2.0 * math.pi * bandwidth_hz * (1.0 + bandwidth_band)
    peak = 10.0 ** (peak_max_db / 10.0)
    questions = (
        ("bandwidth low", (0.0, w_lo), 0.5, "above"),
        ("bandwidth high", (w_hi, w_hi), 0.5 * (1.0 - 1e-9), "below"),
        ("peak", ker.band, peak, "below"),
    )
    proofs: dict[str, Any] = {}
    cells = 0
    centre = PlantPoint.centre(box)
    st = SampledOperator(actuator_port(design, centre.actuator())).stability(radius=False)
    if st.stable is not True:
        return TuningProof(
            "refuted" if st.stable is False else "undecided", "stability",
            centre if st.stable is False else None, 0, {},
        )  # fmt: skip
    for name, band, level, side in questions:
        pr: BoxProof = cover_box(
            lambda c, lv=level, sd=side: ker.transfer_bounds(c, frac, lv, sd),  # type: ignore[misc]
            box, band, max(level, 0.5), budget=budget,
        )  # fmt: skip
        proofs[name] = {**pr.to_dict(), "aliases": ker.aliases}
        cells += pr.cells
        if not pr.proven:
            cex = None if pr.status != "refuted" or pr.counterexample is None else pr.counterexample
            return TuningProof(pr.status, name, None if cex is None else cex.plant, cells, proofs)
    return TuningProof("proven", "", None, cells, proofs)
