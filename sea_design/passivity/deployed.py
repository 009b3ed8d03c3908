"""The certificate of the deployed controller, as one typed result.

:func:`certify_deployed` asks every question a user of the exported
controller has, on the loop that runs (its exact coefficients, the ZOH plant
with the loop delays, a continuous environment port; the sampled-data
criterion of :mod:`.sampled`, necessary and sufficient):

* is the port passive on its own (B = 0), and if not, what proves it (the witness);
* b*, the least environment damping that makes it passive (a proven bracket);
* the delay margin with the contact's least damping;
* the coupled stability with a contact family (default: a human contact).

The result, :class:`DeployedCertificate`, is what ``design.json``, the
terminal, ``report.html`` and the robot's ``index.html`` all report.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Literal

from ..errors import SeaDesignError
from ..model.actuator import Actuator
from .environments import HUMAN_CONTACT, EnvironmentFamily, coupled_stability
from .implemented import DelayMargin, delay_margin_sampled
from .sampled import METHOD, check_sampled, env_damping_bracket
from .sampled_operator import SampledOperator
from .sampled_port import Precision, actuator_port

__all__ = [
    "MODEL_TEXT",
    "Witness",
    "ContactVerdict",
    "DeployedCertificate",
    "certify_deployed",
]

#: What the deployed-loop certificate is about, in words.
MODEL_TEXT = (
    "the loop that runs: exported coefficients, ZOH plant with the loop delays, continuous "
    "port (sampled-data criterion, necessary and sufficient)"
)

ContactWord = Literal["stable", "unstable", "undecided"]


@dataclass(frozen=True)
class Witness:
    """What proves "not passive": a motion of the load that extracts energy.

    Attributes
    ----------
    kind : str
        ``"sinusoid"``, ``"two-tone"``, ``"aliased"`` or ``"unstable"`` (see
        :class:`~sea_design.passivity.sampled.SampledWitness`).
    omega : float
        Baseband frequency, rad/s.
    harmonic : int
        The second tone's harmonic (0 for a sinusoid).
    bound : float
        Rigorous upper bound (< 0) of the quantity that proves it, N·m·s/rad.
    """

    kind: str
    omega: float
    harmonic: int
    bound: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "omega": self.omega,
            "harmonic": self.harmonic,
            "bound": self.bound,
        }


@dataclass(frozen=True)
class ContactVerdict:
    """Stability of the deployed loop coupled to every member of a contact family.

    Attributes
    ----------
    family : str
        The family's name (``"human contact"``).
    mass, damping, stiffness : tuple of float
        The family's ranges (kg·m², N·m·s/rad, N·m/rad).
    verdict : {"stable", "unstable", "undecided"}
    certified : bool
        ``"stable"`` is a proof; ``"unstable"`` names a member (a float check).
    method, statement : str
    spectral_radius : float or None
        Of the unstable member's closed loop (> 1), when one was found.
    member : dict or None
        The unstable member (mass, damping, stiffness).
    """

    family: str
    mass: tuple[float, float]
    damping: tuple[float, float]
    stiffness: tuple[float, float]
    verdict: ContactWord
    certified: bool
    method: str
    statement: str
    spectral_radius: float | None = None
    member: dict[str, Any] | None = None

    @property
    def stable(self) -> bool | None:
        """True: proven stable; False: an unstable member; None: undecided."""
        return {"stable": True, "unstable": False}.get(self.verdict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "family": {
                "name": self.family,
                "mass": list(self.mass),
                "damping": list(self.damping),
                "stiffness": list(self.stiffness),
            },
            "verdict": self.verdict,
            "certified": self.certified,
            "method": self.method,
            "statement": self.statement,
            "spectral_radius": self.spectral_radius,
            "member": self.member,
        }


@dataclass(frozen=True)
class DeployedCertificate:
    """The certificate of the controller that runs (see the module docstring).

    Attributes
    ----------
    ok : bool
        False when the certificate could not be computed (``error`` says why;
        every other field is then None).
    error : str
    rate_hz : float
        The controller's sample rate, Hz.
    total_delay_s : float
        T_i + T_o, s.
    passive : bool or None
        Passive with no environment damping (B = 0), proven either way when ``certified``.
    certified : bool or None
    statement : str
    witness : Witness or None
        The proof of "not passive".
    min_re, omega_worst : float or None
        Lowest first-harmonic Re Z of the port, N·m·s/rad, and where, rad/s.
    b_star, b_star_lower : float or None
        b* ∈ (b_star_lower, b_star], N·m·s/rad: the least environment damping
        for a passive coupling. ``b_star`` is the certified (upper) value.
    b_star_first_harmonic : float or None
        What a single sinusoid sees (−min Re Z), N·m·s/rad.
    b_star_certified : bool or None
    contact_damping : float or None
        The contact family's least damping, N·m·s/rad: the B of the delay margin.
    delay_margin : DelayMargin or None
        The largest total loop delay with a passive coupling at ``contact_damping``.
    contact : ContactVerdict or None
    seconds : float
        Run time of the certificate (not part of the design).
    """

    ok: bool
    error: str = ""
    rate_hz: float | None = None
    total_delay_s: float | None = None
    passive: bool | None = None
    certified: bool | None = None
    statement: str = ""
    witness: Witness | None = None
    min_re: float | None = None
    omega_worst: float | None = None
    b_star: float | None = None
    b_star_lower: float | None = None
    b_star_first_harmonic: float | None = None
    b_star_certified: bool | None = None
    contact_damping: float | None = None
    delay_margin: DelayMargin | None = None
    contact: ContactVerdict | None = None
    seconds: float = 0.0

    model: str = MODEL_TEXT
    method: str = METHOD

    @property
    def delay_margin_s(self) -> float | None:
        """The proven passive end of the delay margin, s (None: no margin)."""
        return None if self.delay_margin is None else self.delay_margin.lower

    @property
    def needs_more_than_contact(self) -> bool:
        """b* (certified) exceeds the contact family's least damping."""
        return (
            self.b_star is not None
            and self.contact_damping is not None
            and self.b_star > self.contact_damping
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready; the layout of ``design.json``'s ``certificates.deployed_loop``."""
        if not self.ok:
            return {"ok": False, "error": self.error}
        return {
            "ok": True,
            "model": self.model,
            "method": self.method,
            "rate_hz": self.rate_hz,
            "total_delay_s": self.total_delay_s,
            "passive": self.passive,
            "certified": self.certified,
            "statement": self.statement,
            "witness": None if self.witness is None else self.witness.to_dict(),
            "min_re": self.min_re,
            "omega_worst": self.omega_worst,
            "b_star": self.b_star,
            "b_star_lower": self.b_star_lower,
            "b_star_first_harmonic": self.b_star_first_harmonic,
            "b_star_certified": self.b_star_certified,
            "contact_damping": self.contact_damping,
            "delay_margin": None if self.delay_margin is None else self.delay_margin.to_dict(),
            "contact": None if self.contact is None else self.contact.to_dict(),
        }


def _contact(cs: Any) -> ContactVerdict:
    fam: EnvironmentFamily = cs.family
    member = cs.member if isinstance(cs.member, dict) else None
    rho = None
    if member is not None and member.get("spectral_radius") is not None:
        rho = float(member["spectral_radius"])
    return ContactVerdict(
        family=fam.name,
        mass=tuple(fam.mass),  # type: ignore[arg-type]
        damping=tuple(fam.damping),  # type: ignore[arg-type]
        stiffness=tuple(fam.stiffness),  # type: ignore[arg-type]
        verdict=cs.verdict,
        certified=bool(cs.certified),
        method=cs.method,
        statement=cs.statement,
        spectral_radius=rho,
        member=member,
    )


def certify_deployed(
    design: Any,
    actuator: Actuator,
    family: EnvironmentFamily | None = None,
    *,
    precision: Precision = "double",
) -> DeployedCertificate:
    """The deployed controller's certificate (see the module docstring).

    Parameters
    ----------
    design : DiscreteControllerDesign
        The exported controller.
    actuator : Actuator
        The plant with its delays.
    family : EnvironmentFamily, optional
        The contact (default :data:`~sea_design.passivity.environments.HUMAN_CONTACT`).
    precision : {"double", "float"}
        The coefficients as the C holds them.

    A failure of the certificate is returned (``ok=False``, the reason in
    ``error``), not raised: a design reports it instead of stopping.
    """
    fam = HUMAN_CONTACT if family is None else family
    t0 = time.perf_counter()
    try:
        port = actuator_port(design, actuator, precision)
        op = SampledOperator(port)
        chk = check_sampled(port, 0.0, operator=op)
        br = env_damping_bracket(port, operator=op)
        b_ref = float(fam.damping[0])
        mg = delay_margin_sampled(port, b_ref) if b_ref > 0 else None
        cs = coupled_stability(port, fam, bracket=br, operator=op, actuator=actuator, design=design)
    except (SeaDesignError, ArithmeticError) as exc:
        return DeployedCertificate(ok=False, error=f"{type(exc).__name__}: {exc}")
    w = chk.witness
    return DeployedCertificate(
        ok=True,
        rate_hz=float(design.rate_hz),
        total_delay_s=actuator.total_delay,
        passive=chk.passive,
        certified=chk.certified,
        statement=chk.statement,
        witness=None if w is None else Witness(w.kind, w.omega, w.harmonic, w.bound),
        min_re=chk.min_re,
        omega_worst=chk.omega_worst,
        b_star=br.upper,
        b_star_lower=br.lower,
        b_star_first_harmonic=br.first_harmonic,
        b_star_certified=br.certified,
        contact_damping=b_ref,
        delay_margin=mg,
        contact=_contact(cs),
        seconds=time.perf_counter() - t0,
    )
