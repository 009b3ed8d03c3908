"""``check_passivity`` and ``alpha_max`` of the implemented loop over a box of plants and delays.

The controller is the one exported for the *nominal* actuator (its exact
coefficients at the rate); the true plant ranges over the box and the total
delay over its interval. Verdicts come from the box proof of
:mod:`.robust_sampled` (a cover of the whole box by Taylor-model cells), with
one member's own certificate for stability and every "not passive" confirmed
by the per-plant certificate of the counterexample plant.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from ..discrete.design import discretize
from ..errors import InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from .deployed_robust import (
    PlantPoint,
    RobustDampingBracket,
    RobustDelayMargin,
    robust_delay_margin,
    robust_env_damping,
)
from .results import Certificate
from .robust import RobustAlphaMaxResult, RobustPassivityResult
from .robust_box import UncertaintyBox
from .robust_sampled import BOX_METHOD, BoxProof, prove_box
from .sampled import SampledCheck, check_sampled
from .sampled_box import BoxKernel
from .sampled_port import Precision, actuator_port, dob_controller

__all__ = ["MODEL_TEXT", "check_implemented_robust", "alpha_max_implemented_robust"]

MODEL_TEXT = (
    "implemented, true plant in a box and total delay in an interval: the exported "
    "coefficients (built on the nominal model), ZOH plant, continuous port"
)


class BoxVerdict(NamedTuple):
    """The verdict at one B for the whole box (see :func:`_verdict`)."""

    passive: bool
    certified: bool
    statement: str
    witness: PlantPoint | None  # the plant shown not passive
    omega: float | None  # where, rad/s
    proof: BoxProof | None
    centre: SampledCheck  # the centre plant's own certificate (stability)


def _verdict(design: Any, box: UncertaintyBox, b: float, precision: Precision) -> BoxVerdict:
    """Passive with damping ``b`` for every plant and delay of ``box``?"""
    centre = PlantPoint.centre(box)
    c0 = check_sampled(actuator_port(design, centre.actuator(), precision), b)
    w0 = None if c0.witness is None else c0.witness.omega
    if not c0.passive:
        what = "proven" if c0.certified else "not proven"
        text = f"not passive for the box's centre plant ({what}): {c0.statement}"
        return BoxVerdict(False, c0.certified, text, centre, w0, None, c0)
    if not c0.certified:
        text = f"the centre plant is undecided: {c0.statement}"
        return BoxVerdict(False, False, text, None, None, None, c0)
    ker = BoxKernel(dob_controller(design, precision), float(design.rate_hz))
    pr = prove_box(ker, box, b)
    if pr.proven:
        text = (
            f"proven passive with B = {b:g} for every plant and delay of the box ({pr.cells} "
            f"cells; {BOX_METHOD}); the centre plant proven stable"
        )
        return BoxVerdict(True, True, text, None, None, pr, c0)
    if pr.status == "refuted" and pr.counterexample is not None:
        c = pr.counterexample
        p = c.plant
        cc = check_sampled(actuator_port(design, p.actuator(), precision), b)
        text = f"not passive for the plant {p.text()} of the box: {cc.statement}"
        om = c.omega if cc.witness is None else cc.witness.omega
        return BoxVerdict(False, cc.certified and not cc.passive, text, p, om, pr, c0)
    text = f"undecided: the box proof did not close ({pr.cells} cells)"
    return BoxVerdict(False, False, text, None, None, pr, c0)


def _box(actuator: Actuator, spec: Any, delay_s: tuple[float, float] | None) -> UncertaintyBox:
    box = UncertaintyBox.from_spec(actuator, spec if spec is not None else {})
    if delay_s is not None:
        lo, hi = (float(x) for x in delay_s)
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or lo > hi:
            raise InvalidParameter("delay_s", delay_s, "must be (lo, hi) with 0 <= lo <= hi, s")
        box = UncertaintyBox(box.jm, box.bm, box.k, (lo, hi))
    return box


def check_implemented_robust(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    rate_hz: float,
    env_damping: float,
    d_filter_hz: float | None,
    precision: Precision,
    margins: bool,
    uncertainty: Any,
    delay_s: tuple[float, float] | None,
) -> RobustPassivityResult:
    """The implemented-loop verdict at α for every plant and delay of the box (see the module)."""
    box = _box(actuator, uncertainty, delay_s)
    design = discretize(actuator, gains, alpha, q, rate_hz, d_filter_hz)
    v = _verdict(design, box, env_damping, precision)
    passive, certified, statement, witness, proof, c0 = (
        v.passive, v.certified, v.statement, v.witness, v.proof, v.centre
    )  # fmt: skip
    br: RobustDampingBracket | None = None
    mg: RobustDelayMargin | None = None
    if margins:
        br = robust_env_damping(design, box, precision=precision)
        if env_damping > 0 and br.certified:
            mg = robust_delay_margin(design, box, env_damping, precision=precision)
    details: dict[str, Any] = {
        "box_proof": None if proof is None else proof.to_dict(),
        "robust_b_star": None if br is None else br.to_dict(),
        "robust_delay_margin": None if mg is None else mg.to_dict(),
        "precision": precision,
        "rate_hz": float(design.rate_hz),
    }
    cert = Certificate(BOX_METHOD, (0.0, math.pi * rate_hz), statement, MODEL_TEXT, None, details)
    needed = None if br is None else br.upper
    worst = witness if witness is not None else (None if br is None else br.witness)
    return RobustPassivityResult(
        passive=passive,
        certified=certified,
        min_re=c0.min_re,
        omega_worst=c0.omega_worst,
        deficit=math.nan if needed is None else max(0.0, needed - env_damping),
        deficit_certified=bool(br is not None and br.certified),
        certificate=cert,
        alpha=float(alpha),
        kp=float(gains.kp),
        kd=float(gains.kd),
        model="implemented",
        env_damping=float(env_damping),
        env_damping_needed=needed,
        env_damping_needed_lower=None if br is None else br.lower,
        env_damping_certified=bool(br is not None and br.certified),
        delay_margin_s=None if mg is None else mg.lower,
        delay_margin=None if mg is None else mg.to_dict(),
        witness=None if witness is None else witness.to_dict(),
        worst_params=None if worst is None else worst.to_dict(),
        uncertainty=box,
    )


def alpha_max_implemented_robust(
    actuator: Actuator,
    gains: Gains,
    q: DobFilter,
    rate_hz: float,
    env_damping: float,
    d_filter_hz: float | None,
    precision: Precision,
    uncertainty: Any,
    delay_s: tuple[float, float] | None,
    *,
    tol: float = 5e-3,
) -> RobustAlphaMaxResult:
    """Largest α with the implemented loop passive at B for every plant and delay of the box.

    Bisection in α on box proofs: ``alpha`` is proven for the whole box,
    ``alpha_upper`` is not passive for a plant of the box (its own
    certificate); ``tol``: the width of the bracket.
    """
    box = _box(actuator, uncertainty, delay_s)
    b = float(env_damping)
    kp, kd = float(gains.kp), float(gains.kd)
    lo: float = 0.0
    hi: float | None = None
    hi_plant: PlantPoint | None = None
    hi_certified = False
    lo_proof: BoxProof | None = None
    omega_hi: float | None = None

    def verdict(a: float):
        try:
            d = discretize(actuator, gains, a, q, rate_hz, d_filter_hz)
        except InvalidParameter:
            return None
        return _verdict(d, box, b, precision)

    v1 = verdict(1.0)
    if v1 is not None and v1.passive:
        lo, lo_proof = 1.0, v1.proof
    else:
        v0 = verdict(0.0)
        if v0 is None or not v0.passive:
            hi = 0.0
            if v0 is not None:
                hi_plant, hi_certified, omega_hi = v0.witness, v0.certified, v0.omega
        else:
            lo, lo_proof, hi = 0.0, v0.proof, 1.0
            if v1 is not None:
                hi_plant, hi_certified, omega_hi = v1.witness, v1.certified, v1.omega
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                v = verdict(mid)
                if v is not None and v.passive:
                    lo, lo_proof = mid, v.proof
                else:
                    hi = mid
                    hi_plant = None if v is None else v.witness
                    hi_certified = v is not None and v.certified
                    omega_hi = None if v is None else v.omega
    certified = (lo_proof is not None or hi == 0.0) and (hi is None or hi_certified)
    none_passive = hi == 0.0
    note = (
        "no alpha in [0, 1] is passive for the whole box"
        if none_passive
        else f"passive proven for every plant and delay of the box at alpha = {lo:.6g}"
        + ("" if hi is None else f"; a plant of the box is not passive at {hi:.6g}")
    )
    cert = Certificate(
        "bisection in alpha on box proofs (" + BOX_METHOD + ")",
        (0.0, math.pi * rate_hz),
        note,
        MODEL_TEXT + f", environment damping {b:g} N·m·s/rad",
        None if hi is None else hi - lo,
        {
            "env_damping": b,
            "no_alpha_passive": none_passive,
            "precision": precision,
            "box_proof": None if lo_proof is None else lo_proof.to_dict(),
        },
    )
    return RobustAlphaMaxResult(
        alpha=None if none_passive else lo,
        alpha_upper=hi,
        omega_critical=omega_hi,
        certified=certified,
        certificate=cert,
        kp=kp,
        kd=kd,
        status=("none-passive" if none_passive else ("capped" if hi is None else "bracketed")),
        nominal_alpha=None,
        worst_params=None if hi_plant is None else hi_plant.to_dict(),
        sampled_alpha=math.nan,
        sampled_overestimate=math.nan,
        random_alpha=math.nan,
        sampled_plants=0,
        uncertainty=box,
    )
