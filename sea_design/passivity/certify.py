"""Certified passivity of the DOB-controlled apparent impedance (Sections II-D/E, App. B).

Two models:

* delay-free (T_i = T_o = 0, no D filter): eq. (28), decided exactly in rational
  arithmetic for every ω ∈ [0, ∞) (:mod:`sea_design.passivity.rational`);
* with delays and/or a D filter: eq. (7), certified on a stated band
  [0, ω_max] by an adaptive grid with rigorous interval enclosures
  (:mod:`sea_design.passivity.delayed`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .._validate import finite, in_range, positive
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter, Gains

__all__ = [
    "Certificate",
    "AlphaMaxResult",
    "PassivityResult",
    "alpha_max",
    "check_passivity",
    "default_band",
]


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
    alpha : float
        Certified α_max ∈ [0, 1]: Z_DOB is proven passive at this α (on the
        certificate's band) and it never exceeds the true α_max.
    alpha_upper : float or None
        A proven upper bound of the true α_max (None when capped at 1).
    omega_critical : float or None
        Frequency where the bound is attained, rad/s (None when capped at 1).
    certified : bool
    certificate : Certificate
    kp, kd : float
        The gains analysed.
    """

    alpha: float
    alpha_upper: float | None
    omega_critical: float | None
    certified: bool
    certificate: Certificate
    kp: float
    kd: float

    def to_dict(self) -> dict:
        return {
            "alpha_max": self.alpha,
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

    def to_dict(self) -> dict:
        return {
            "passive": self.passive,
            "certified": self.certified,
            "min_re": self.min_re,
            "omega_worst": self.omega_worst,
            "deficit": self.deficit,
            "deficit_certified": self.deficit_certified,
            "alpha": self.alpha,
            "kp": self.kp,
            "kd": self.kd,
            "certificate": self.certificate.to_dict(),
        }


def _delay_free(act: Actuator, gains: Gains) -> bool:
    return not act.has_delays and not gains.d_filter_tau


def default_band(
    act: Actuator, q: DobFilter, sample_rate_hz: float | None, omega_max: float | None
) -> float:
    """ω_max of the certified band for the delayed model, rad/s.

    The Nyquist frequency π·f_s when a controller sample rate is given, else
    the explicit ``omega_max``, else 2π·1 kHz (reported in the certificate).
    """
    if omega_max is not None:
        return positive("omega_max", omega_max)
    if sample_rate_hz is not None:
        return math.pi * positive("sample_rate_hz", sample_rate_hz)
    return 2.0 * math.pi * 1000.0


def _filter(q_cutoff_hz: float, q_damping: float) -> DobFilter:
    return DobFilter(cutoff_hz=q_cutoff_hz, damping=q_damping)


def alpha_max(
    actuator: Actuator,
    gains: Gains,
    q_cutoff_hz: float = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    sample_rate_hz: float | None = None,
    omega_max: float | None = None,
) -> AlphaMaxResult:
    """Certified largest DOB gain α ∈ [0, 1] with a passive apparent impedance.

    Parameters
    ----------
    actuator : Actuator
        With delays, the general model eq. (7) is used on a band.
    gains : Gains
        K_P, K_D (e.g. a :class:`~sea_design.tuning.PDDesign`).
    q_cutoff_hz : float
        DOB filter cutoff ω_q/2π, Hz.
    q_damping : float
        DOB filter damping ζ_q.
    sample_rate_hz, omega_max : float, optional
        Band of the delayed-model certificate (see :func:`default_band`).

    Returns
    -------
    AlphaMaxResult

    Examples
    --------
    The paper's Fig. 5 design (the paper quotes 0.702; the model gives 0.6485, see
    the derivations page):

    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron(delays=False)
    >>> r = sd.alpha_max(act, sd.tune_pd(act, 30.0, 1.0), q_cutoff_hz=10.0)
    >>> round(r.alpha, 4), r.certified
    (0.6485, True)
    >>> r.alpha <= r.alpha_upper
    True
    >>> r.certificate.model
    'eq. (28) delay-free'
    """
    q = _filter(q_cutoff_hz, q_damping)
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    if _delay_free(actuator, gains):
        from .rational import alpha_max_rational, rational_model

        m = rational_model(actuator.jm, actuator.bm, actuator.k, kp, kd, q.omega_q, q.damping)
        r = alpha_max_rational(m)
        margin = None if r.alpha_upper is None else r.alpha_upper - r.alpha
        cert = Certificate(
            r.method,
            (0.0, math.inf),
            r.statement,
            "eq. (28) delay-free",
            margin,
            {"stable": r.stable, "passive_at_zero": r.passive_at_zero, "omega_q": q.omega_q},
        )
        return AlphaMaxResult(r.alpha, r.alpha_upper, r.omega_critical, r.certified, cert, kp, kd)
    from .delayed import alpha_max_delay

    w_max = default_band(actuator, q, sample_rate_hz, omega_max)
    r = alpha_max_delay(actuator, gains, q, w_max)
    cert = Certificate(
        r.method,
        (0.0, w_max),
        r.statement,
        "eq. (7) with delays",
        None if r.alpha_upper is None else r.alpha_upper - r.alpha,
        dict(r.details),
    )
    return AlphaMaxResult(r.alpha, r.alpha_upper, r.omega_critical, r.certified, cert, kp, kd)


def check_passivity(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q_cutoff_hz: float = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    sample_rate_hz: float | None = None,
    omega_max: float | None = None,
) -> PassivityResult:
    """Certified verdict on the passivity of Z_DOB at DOB gain ``alpha``.

    See :func:`alpha_max` for the parameters; ``alpha`` must lie in [0, 1].

    Examples
    --------
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron(delays=False)
    >>> v = sd.check_passivity(act, sd.tune_pd(act, 30.0, 1.0), 0.702, q_cutoff_hz=10.0)
    >>> v.passive, v.certified
    (False, True)
    >>> round(v.deficit, 3)  # N·m·s/rad of environment damping still needed
    0.208
    """
    alpha = in_range("alpha", alpha, 0.0, 1.0)
    q = _filter(q_cutoff_hz, q_damping)
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    if _delay_free(actuator, gains):
        from .rational import check_rational, rational_model

        m = rational_model(actuator.jm, actuator.bm, actuator.k, kp, kd, q.omega_q, q.damping)
        c = check_rational(m, alpha)
        cert = Certificate(
            "exact rational (flint/Arb real-root isolation; Routh-Hurwitz)",
            (0.0, math.inf),
            c.statement,
            "eq. (28) delay-free",
            None,
            {"stable": c.stable, "touches_zero": c.touch, "omega_q": q.omega_q},
        )
        return PassivityResult(
            c.passive,
            True,
            c.min_re,
            c.omega_worst,
            c.deficit,
            c.deficit_certified,
            cert,
            alpha,
            kp,
            kd,
        )
    from .delayed import check_delay

    w_max = default_band(actuator, q, sample_rate_hz, omega_max)
    c = check_delay(actuator, gains, alpha, q, w_max)
    cert = Certificate(
        c.method, (0.0, w_max), c.statement, "eq. (7) with delays", None, dict(c.details)
    )
    return PassivityResult(
        c.passive,
        c.certified,
        c.min_re,
        c.omega_worst,
        c.deficit,
        c.deficit_certified,
        cert,
        alpha,
        kp,
        kd,
    )
