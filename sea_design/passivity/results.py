"""The results of the passivity certificates: what was proven (:class:`Certificate`), the
certified maximal DOB gain (:class:`AlphaMaxResult`) and a verdict (:class:`PassivityResult`).

Every model (:mod:`.certify` dispatches) returns these types, or subclasses of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

__all__ = ["ALPHA_STATUSES", "AlphaStatus", "Certificate", "AlphaMaxResult", "PassivityResult"]

#: What an α_max result is (see :class:`AlphaMaxResult`):
#:
#: * ``"bracketed"``: alpha ≤ α_max < alpha_upper, alpha proven passive and alpha_upper
#:   proven not passive;
#: * ``"capped"``: alpha = 1 proven passive (α_max is capped at 1; no upper bound);
#: * ``"none-passive"``: proven not passive at α = 0, so no range [0, α] is passive
#:   (delay-free: K_D < 0 makes Re Z < 0 at high frequency for every α); alpha is None;
#: * ``"unstable"``: Z_DOB proven unstable (delay-free: for every α, its poles do not
#:   depend on α; with delays: at α = 0); alpha is None;
#: * ``"undecided"``: no proof either way (``certified`` is False).
AlphaStatus = Literal["bracketed", "capped", "none-passive", "unstable", "undecided"]
ALPHA_STATUSES: tuple[str, ...] = get_args(AlphaStatus)


def _derived_status(alpha, alpha_upper, certified) -> str:
    if alpha is None:
        return "none-passive" if certified else "undecided"
    if alpha_upper is not None:
        return "bracketed"
    return "capped" if alpha == 1.0 else "undecided"


@dataclass(frozen=True)
class Certificate:
    """What was proven, by which method, on which band.

    Attributes
    ----------
    method : str
        The proof technique.
    band : tuple of float
        (ω_lo, ω_hi) in rad/s over which the statement holds (ω_hi may be inf).
    statement : str
        The proven claim in words.
    model : str
        ``"eq. (28) delay-free"`` or ``"eq. (7) with delays"``.
    margin : float or None
        For α_max: the width of the certified bracket α_upper − alpha.
    details : dict
        Method-specific figures (interval counts, precision, ...).
    """

    method: str
    band: tuple[float, float]
    statement: str
    model: str
    margin: float | None = None
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "band_rad_s": list(self.band),
            "statement": self.statement,
            "model": self.model,
            "margin": self.margin,
            **self.details,
        }


@dataclass(frozen=True)
class AlphaMaxResult:
    """Certified maximal DOB gain.

    Attributes
    ----------
    alpha : float or None
        Certified α_max ∈ [0, 1]: Z_DOB is proven passive at this α (on the
        certificate's band) and it never exceeds the true α_max. None when no α
        is passive (``status`` "none-passive" or "unstable") or nothing is known.
    alpha_upper : float or None
        A proven upper bound of the true α_max; set exactly when ``status`` is
        "bracketed" (None when capped at 1 or when no α is passive).
    omega_critical : float or None
        Frequency where the bound is attained, rad/s (None unless bracketed;
        for "none-passive" with delays a counterexample frequency may be given).
    certified : bool
        The status (and the numbers it promises) is a proof.
    certificate : Certificate
    kp, kd : float
        The gains analysed.
    status : AlphaStatus
        One of :data:`ALPHA_STATUSES` (derived from the other fields when omitted).
    """

    alpha: float | None
    alpha_upper: float | None
    omega_critical: float | None
    certified: bool
    certificate: Certificate
    kp: float
    kd: float
    status: AlphaStatus | None = None

    def __post_init__(self) -> None:
        if self.status is None:
            st = _derived_status(self.alpha, self.alpha_upper, self.certified)
            object.__setattr__(self, "status", st)
        elif self.status not in ALPHA_STATUSES:
            raise ValueError(f"status={self.status!r}: must be one of {ALPHA_STATUSES}")

    @property
    def passive_alpha_exists(self) -> bool:
        """Some α (at least ``alpha``) is proven passive."""
        return self.certified and self.status in ("bracketed", "capped")

    def to_dict(self) -> dict:
        return {
            "alpha_max": self.alpha,
            "alpha_status": self.status,
            "alpha_upper": self.alpha_upper,
            "omega_critical": self.omega_critical,
            "certified": self.certified,
            "kp": self.kp,
            "kd": self.kd,
            "certificate": self.certificate.to_dict(),
        }


@dataclass(frozen=True)
class PassivityResult:
    """Verdict on Re Z_DOB(jω) ≥ 0 (and stability) at a given α.

    Attributes
    ----------
    passive : bool
    certified : bool
        The verdict is a proof on the certificate's band.
    min_re : float
        Worst (lowest) Re Z found, N·m·s/rad (0 with ``omega_worst = inf``
        when the infimum is the high-frequency limit).
    omega_worst : float
        rad/s.
    deficit : float
        0 when passive; otherwise the least environment damping, N·m·s/rad,
        with which coupling is still guaranteed stable (Z + deficit is
        positive real); certified as an upper bound when ``deficit_certified``.
    certificate : Certificate
    model : str
        ``"delay-free"``, ``"delayed"`` or ``"implemented"``.
    env_damping : float
        B, N·m·s/rad: the environment damping the verdict assumes (in parallel).
    env_damping_needed : float or None
        b*: the least environment damping for a passive coupling, a proven upper
        bound (``deficit`` for the continuous models, the bracket's upper end for
        the implemented loop); inf when unstable.
    env_damping_needed_lower : float or None
        A lower bound of b* (proven for the implemented loop by a witness).
    env_damping_certified : bool
    delay_margin_s : float or None
        The largest total loop delay for which the loop stays passive with B
        (None: none, or not computed); see ``delay_margin`` for the bracket.
    delay_margin : dict or None
    witness : dict or None
        The implemented loop's proof of "not passive" (kind, frequency, ...).
    """

    passive: bool
    certified: bool
    min_re: float
    omega_worst: float
    deficit: float
    deficit_certified: bool
    certificate: Certificate
    alpha: float
    kp: float
    kd: float
    model: str = ""
    env_damping: float = 0.0
    env_damping_needed: float | None = None
    env_damping_needed_lower: float | None = None
    env_damping_certified: bool = False
    delay_margin_s: float | None = None
    delay_margin: dict | None = None
    witness: dict | None = None

    def to_dict(self) -> dict:
        return {
            "passive": self.passive,
            "certified": self.certified,
            "model": self.model,
            "min_re": self.min_re,
            "omega_worst": self.omega_worst,
            "deficit": self.deficit,
            "deficit_certified": self.deficit_certified,
            "env_damping": self.env_damping,
            "env_damping_needed": self.env_damping_needed,
            "env_damping_needed_lower": self.env_damping_needed_lower,
            "env_damping_certified": self.env_damping_certified,
            "delay_margin_s": self.delay_margin_s,
            "delay_margin": self.delay_margin,
            "witness": self.witness,
            "alpha": self.alpha,
            "kp": self.kp,
            "kd": self.kd,
            "certificate": self.certificate.to_dict(),
        }
