"""The certificate of the deployed controller for every plant of a box and delay of an interval.

The controller is fixed (its exported coefficients, built on the nominal
model); the true plant (j_m, b_m, k) ranges over an
:class:`~.robust_box.UncertaintyBox` and the total loop delay over its
``delay`` interval. :func:`certify_deployed_robust` answers, for all of them at
once:

* robust b*: ``upper`` is proven — the port with damping ``upper`` is passive
  for every plant and delay (:func:`.robust_sampled.prove_box`, a cover of the
  whole box, no corner assumption); ``lower`` is witnessed by one plant and
  delay of the box whose own certificate (:func:`.sampled.env_damping_bracket`,
  the closed-form per-plant proof) shows it not passive below it;
* the robust delay margin at the contact's least damping: passivity proven
  for every plant and every delay in [T_lo, ``lower``]; a plant of the box not
  passive at ``upper``;
* the coupled stability with a contact family for the whole box: stable by
  passivity when the family's least damping covers the robust b*; otherwise
  the per-plant verdict of the worst plant (``unstable`` there is a verdict
  for the box; ``stable`` there is not, so it reads ``undecided``).

The search: the per-plant certificate at the 2⁴ corners and the centre gives
a candidate worst plant; the box proof at (1 + rel) × its b* either holds or
returns a counterexample plant, whose b* becomes the next candidate.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, replace
from typing import Any

from ..errors import SeaDesignError
from .deployed import ContactVerdict, _contact
from .environments import HUMAN_CONTACT, EnvironmentFamily, coupled_stability
from .implemented import delay_margin_sampled
from .robust_box import UncertaintyBox
from .robust_sampled import BOX_METHOD, BoxProof, PlantPoint, prove_box
from .sampled import DampingBracket, env_damping_brackets
from .sampled_box import BoxKernel
from .sampled_port import Precision, actuator_port, dob_controller

__all__ = [
    "BOX_METHOD",
    "PlantPoint",
    "RobustDampingBracket",
    "RobustDelayMargin",
    "RobustDeployedCertificate",
    "candidate_plants",
    "robust_env_damping",
    "robust_delay_margin",
    "certify_deployed_robust",
]


def candidate_plants(box: UncertaintyBox) -> list[PlantPoint]:
    """The plants certified each by its own certificate before a box proof: the centre,
    then every corner (of j_m, b_m, k and the delay)."""
    pts = [PlantPoint.centre(box)]
    ranges = [sorted(set(r)) for r in (box.jm, box.bm, box.k, box.delay)]
    pts += [PlantPoint(*c) for c in itertools.product(*ranges)]
    return pts


@dataclass(frozen=True)
class RobustDampingBracket:
    """Robust b*: lower < max over the box of b* ≤ upper.

    Attributes
    ----------
    lower : float
        N·m·s/rad: the plant ``witness`` is not passive with any damping below it.
    upper : float
        N·m·s/rad: passive with damping ``upper`` for every plant and delay of the
        box (proven); ``inf`` when a plant of the box has an unstable loop or the
        proof did not close (``certified`` False).
    certified : bool
    witness : PlantPoint
        The plant and delay with the largest proven lower bound (the worst found).
    witness_omega : float
        rad/s, the frequency of the witness's proof.
    candidates : int
        Plants certified one by one on the way (corners, centre, counterexamples).
    proof : dict
        The final box proof (:meth:`.robust_sampled.BoxProof.to_dict`).
    note : str
    """

    lower: float
    upper: float
    certified: bool
    witness: PlantPoint
    witness_omega: float
    candidates: int
    proof: dict
    note: str = ""

    @property
    def tight(self) -> bool:
        """upper ≤ 1.02 · lower."""
        return math.isfinite(self.upper) and self.upper <= 1.02 * self.lower

    def to_dict(self) -> dict[str, Any]:
        return {
            "lower": self.lower,
            "upper": self.upper,
            "certified": self.certified,
            "tight": self.tight,
            "witness": self.witness.to_dict(),
            "witness_omega": self.witness_omega,
            "candidates": self.candidates,
            "proof": self.proof,
            "note": self.note,
        }


def _plant_brackets(
    design: Any, plants: list[PlantPoint], precision: Precision
) -> list[DampingBracket]:
    """Each plant's own b* bracket (certified together: the same brackets)."""
    return env_damping_brackets([actuator_port(design, p.actuator(), precision) for p in plants])


def robust_env_damping(
    design: Any,
    box: UncertaintyBox,
    *,
    rel: float = 5e-3,
    budget: int = 400_000,
    precision: Precision = "double",
    kernel: BoxKernel | None = None,
) -> RobustDampingBracket:
    """Robust b* of the deployed controller over ``box`` (see the module docstring).

    Parameters
    ----------
    design : DiscreteControllerDesign
        The exported controller.
    box : UncertaintyBox
        Plants and total delays (s).
    rel : float
        The box proof is tried at (1 + rel) × the worst plant's b* found so far.
    budget : int
        Cells per box proof.
    precision : {"double", "float"}
        The coefficients as the C holds them.
    """
    ker = kernel or BoxKernel(dob_controller(design, precision), float(design.rate_hz))
    best: tuple[float, float, PlantPoint, float] | None = None  # (upper, lower, plant, omega)
    seen = 0

    def consider(plants: list[PlantPoint]) -> None:
        nonlocal best, seen
        for p, br in zip(plants, _plant_brackets(design, plants, precision)):
            seen += 1
            if best is None or br.upper > best[0] or (br.upper == best[0] and br.lower > best[1]):
                best = (br.upper, br.lower, p, br.omega)

    consider(candidate_plants(box))
    assert best is not None
    proof: BoxProof | None = None
    for _ in range(12):
        up, lo, plant, om = best
        if not math.isfinite(up):
            return RobustDampingBracket(
                math.inf, math.inf, False, plant, om, seen, {},
                "a plant of the box has an unstable closed loop (its certificate): no damping "
                "makes the port passive",
            )  # fmt: skip
        b_try = up * (1.0 + rel)
        proof = prove_box(ker, box, b_try, budget=budget)
        if proof.proven:
            return RobustDampingBracket(
                lo, b_try, True, plant, om, seen, proof.to_dict(),
                f"passive with B = {b_try:.6g} for every plant and delay of the box "
                f"({proof.cells} cells); the plant {plant.text()} is not passive below "
                f"{lo:.6g} (its own certificate)",
            )  # fmt: skip
        if proof.status == "undecided" or proof.counterexample is None:
            break
        c = proof.counterexample
        consider([c.plant])
        if best[2] is plant:  # the counterexample's own bracket did not exceed the candidate
            rel *= 2.0
    up, lo, plant, om = best
    return RobustDampingBracket(
        lo, math.inf, False, plant, om, seen, {} if proof is None else proof.to_dict(),
        "the box proof did not close within its budget: no robust upper bound",
    )  # fmt: skip


@dataclass(frozen=True)
class RobustDelayMargin:
    """The largest total delay with a passive port for every plant of the box.

    Attributes
    ----------
    lower : float or None
        s: passive with ``env_damping`` for every plant and every delay in
        [``delay_from``, ``lower``] (proven on the whole interval).
    upper : float or None
        s: the plant ``upper_plant`` is not passive at this delay (its certificate).
    upper_plant : PlantPoint or None
    delay_from : float
        s, the low end of the box's delay interval.
    env_damping : float
        B, N·m·s/rad.
    certified : bool
        Both ends proven.
    note : str
    """

    lower: float | None
    upper: float | None
    upper_plant: PlantPoint | None
    delay_from: float
    env_damping: float
    certified: bool
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "delay_margin_s": self.lower,
            "delay_margin_upper_s": self.upper,
            "upper_plant": None if self.upper_plant is None else self.upper_plant.to_dict(),
            "delay_from_s": self.delay_from,
            "env_damping": self.env_damping,
            "certified": self.certified,
            "note": self.note,
        }


def robust_delay_margin(
    design: Any,
    box: UncertaintyBox,
    env_damping: float,
    *,
    budget: int = 100_000,
    first_budget: int | None = None,
    precision: Precision = "double",
    kernel: BoxKernel | None = None,
) -> RobustDelayMargin:
    """The robust delay margin at damping ``env_damping`` (see the module docstring).

    The per-plant margins of the 2³ plant corners and the centre propose the
    upper end (the smallest); the box proof over [T_lo, D] then proves the lower
    end, D lowered by 2 % steps until it holds (at most 8 tries of at most
    ``budget`` cells; the first, 0.1 % below the upper end, of ``first_budget``,
    default ``max(budget // 8, 5000)``).
    """
    first = max(budget // 8, 5_000) if first_budget is None else int(first_budget)
    ker = kernel or BoxKernel(dob_controller(design, precision), float(design.rate_hz))
    t_lo = box.delay[0]
    worst: tuple[float, PlantPoint] | None = None
    for p in candidate_plants(UncertaintyBox(box.jm, box.bm, box.k, (t_lo, t_lo))):
        mg = delay_margin_sampled(actuator_port(design, p.actuator(), precision), env_damping)
        if mg.upper is not None and (worst is None or mg.upper < worst[0]):
            worst = (mg.upper, replace(p, delay_s=mg.upper))
        if mg.lower is None:
            return RobustDelayMargin(
                None, None if worst is None else worst[0], None if worst is None else worst[1],
                t_lo, env_damping, False,
                f"the plant {p.text()} is not passive with B = {env_damping:g} even at the "
                "interval's smallest delay",
            )  # fmt: skip
    if worst is None:
        return RobustDelayMargin(
            None, None, None, t_lo, env_damping, False,
            "no plant corner loses passivity within the delays examined",
        )  # fmt: skip
    top = worst[0]
    d = top * 0.999
    for i in range(8):
        if d <= t_lo:
            break
        # 0.1 % below the worst corner's own margin φ is ~0 at that corner: the cover
        # rarely closes there, and spent the whole budget (19 of 21 s for an identified
        # box) before the 2 % step proved in 2,600 cells: the first try gets less.
        pr = prove_box(
            ker, replace(box, delay=(t_lo, d)), env_damping, budget=first if i == 0 else budget
        )
        if pr.proven:
            return RobustDelayMargin(
                d, top, worst[1], t_lo, env_damping, True,
                f"passive with B = {env_damping:g} for every plant of the box and every delay in "
                f"[{t_lo * 1e3:.4g}, {d * 1e3:.4g}] ms ({pr.cells} cells); the plant "
                f"{worst[1].text()} is not passive (its certificate)",
            )  # fmt: skip
        d = t_lo + (d - t_lo) * 0.98 if pr.status == "undecided" else min(
            0.98 * d, pr.counterexample.plant.delay_s if pr.counterexample else d
        )  # fmt: skip
    return RobustDelayMargin(
        None, top, worst[1], t_lo, env_damping, False,
        "the box proof did not close: no proven robust delay margin",
    )  # fmt: skip


@dataclass(frozen=True)
class RobustDeployedCertificate:
    """The deployed loop's certificate over a box of plants and a delay interval.

    Attributes
    ----------
    ok : bool
        False when it could not be computed (``error`` says why).
    error : str
    rate_hz : float
    box : UncertaintyBox
    b_star : RobustDampingBracket
    contact_damping : float
        The family's least damping, N·m·s/rad (the B of the delay margin).
    delay_margin : RobustDelayMargin or None
    contact : ContactVerdict or None
        For the whole box.
    seconds : float
    method : str
        How the box was covered.
    """

    ok: bool
    error: str = ""
    rate_hz: float | None = None
    box: UncertaintyBox | None = None
    b_star: RobustDampingBracket | None = None
    contact_damping: float | None = None
    delay_margin: RobustDelayMargin | None = None
    contact: ContactVerdict | None = None
    seconds: float = 0.0
    method: str = BOX_METHOD

    @property
    def needs_more_than_contact(self) -> bool:
        """The robust b* (certified upper end) exceeds the contact's least damping."""
        return (
            self.b_star is not None
            and self.contact_damping is not None
            and self.b_star.upper > self.contact_damping
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (``design.json``'s ``certificates.deployed_loop_robust``)."""
        if not self.ok:
            return {"ok": False, "error": self.error}
        assert self.box is not None and self.b_star is not None
        return {
            "ok": True,
            "method": self.method,
            "rate_hz": self.rate_hz,
            "box": self.box.to_dict(),
            "b_star": self.b_star.to_dict(),
            "contact_damping": self.contact_damping,
            "delay_margin": None if self.delay_margin is None else self.delay_margin.to_dict(),
            "contact": None if self.contact is None else self.contact.to_dict(),
        }


def _robust_contact(
    design: Any,
    fam: EnvironmentFamily,
    br: RobustDampingBracket,
    precision: Precision,
) -> ContactVerdict:
    if br.certified and fam.damping[0] >= br.upper:
        return ContactVerdict(
            family=fam.name,
            mass=tuple(fam.mass),  # type: ignore[arg-type]
            damping=tuple(fam.damping),  # type: ignore[arg-type]
            stiffness=tuple(fam.stiffness),  # type: ignore[arg-type]
            verdict="stable",
            certified=True,
            method="passivity: b_lo >= robust b* (box proof)",
            statement=(
                f"stable for every plant and delay of the box with every environment of damping "
                f">= {fam.damping[0]:g} N·m·s/rad (robust b* <= {br.upper:.4g}), any mass and "
                "stiffness"
            ),
        )
    act = br.witness.actuator()
    port = actuator_port(design, act, precision)
    cs = _contact(coupled_stability(port, fam, actuator=act, design=design))
    if cs.verdict == "unstable":
        return replace(cs, statement=f"unstable at the plant {br.witness.text()}: {cs.statement}")
    return replace(
        cs,
        verdict="undecided",
        certified=False,
        statement=(
            f"robust b* exceeds the contact's least damping; at the worst plant "
            f"({br.witness.text()}) the coupling is {cs.verdict}, not proven for the whole box"
        ),
    )


def certify_deployed_robust(
    design: Any,
    box: UncertaintyBox,
    family: EnvironmentFamily | None = None,
    *,
    precision: Precision = "double",
    margin: bool = True,
) -> RobustDeployedCertificate:
    """The deployed controller's certificate for every plant and delay of ``box``.

    Parameters
    ----------
    design : DiscreteControllerDesign
        The exported controller (built on the nominal model).
    box : UncertaintyBox
        True plants and total delays, s
        (:meth:`~.robust_box.UncertaintyBox.from_spec`).
    family : EnvironmentFamily, optional
        The contact (default human contact).
    precision : {"double", "float"}
    margin : bool
        Also the robust delay margin (its box proofs cost most of the time).

    A failure is returned (``ok=False``), not raised, as for
    :func:`.deployed.certify_deployed`.
    """
    fam = HUMAN_CONTACT if family is None else family
    t0 = time.perf_counter()
    try:
        ker = BoxKernel(dob_controller(design, precision), float(design.rate_hz))
        br = robust_env_damping(design, box, precision=precision, kernel=ker)
        b_ref = float(fam.damping[0])
        mg = None
        if margin and b_ref > 0 and br.certified:
            mg = robust_delay_margin(design, box, b_ref, precision=precision, kernel=ker)
        contact = _robust_contact(design, fam, br, precision)
    except (SeaDesignError, ArithmeticError) as exc:
        return RobustDeployedCertificate(ok=False, error=f"{type(exc).__name__}: {exc}")
    return RobustDeployedCertificate(
        ok=True,
        rate_hz=float(design.rate_hz),
        box=box,
        b_star=br,
        contact_damping=b_ref,
        delay_margin=mg,
        contact=contact,
        seconds=time.perf_counter() - t0,
    )
