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

from .._aliases import renamed_keywords
from .._validate import finite, in_range, instance, physical, positive
from ..errors import InvalidType
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter, Gains
from .results import ALPHA_STATUSES, AlphaMaxResult, AlphaStatus, Certificate, PassivityResult
from .robust_box import UncertaintySpec

__all__ = [
    "ALPHA_STATUSES",
    "AlphaStatus",
    "Certificate",
    "AlphaMaxResult",
    "PassivityResult",
    "alpha_max",
    "check_passivity",
    "default_band",
]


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


def _filter(q_cutoff_hz: float | DobFilter, q_damping: float) -> DobFilter:
    """The DOB filter: given as a :class:`DobFilter` (``q=``), or by cutoff (Hz) and damping."""
    if isinstance(q_cutoff_hz, DobFilter):
        return q_cutoff_hz
    return DobFilter(cutoff_hz=q_cutoff_hz, damping=q_damping)


def _check_inputs(
    actuator: object, gains: object, sample_rate_hz: object, omega_max: object
) -> None:
    """Types and ranges of the arguments shared by :func:`alpha_max` and :func:`check_passivity`.

    The rate and band are checked even when the delay-free model does not use them.
    """
    instance("actuator", actuator, Actuator, "an Actuator")
    if not (hasattr(gains, "kp") and hasattr(gains, "kd")):
        raise InvalidType("gains", gains, "must be PD gains with kp and kd (PDGains, PDDesign)")
    if sample_rate_hz is not None:
        physical("sample_rate_hz", sample_rate_hz, "rate")
    if omega_max is not None:
        physical("omega_max", omega_max, "angular_frequency")


@renamed_keywords(q="q_cutoff_hz")
def alpha_max(
    actuator: Actuator,
    gains: Gains,
    q_cutoff_hz: float | DobFilter = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    sample_rate_hz: float | None = None,
    omega_max: float | None = None,
    uncertainty: UncertaintySpec | None = None,
) -> AlphaMaxResult:
    """Certified largest DOB gain α ∈ [0, 1] with a passive apparent impedance.

    Parameters
    ----------
    actuator : Actuator
        With delays, the general model eq. (7) is used on a band.
    gains : Gains
        K_P, K_D (e.g. a :class:`~sea_design.tuning.PDDesign`).
    q_cutoff_hz : float or DobFilter
        DOB filter cutoff ω_q/2π, Hz, or the filter itself (also as ``q=``).
    q_damping : float
        DOB filter damping ζ_q (ignored when a DobFilter is given).
    sample_rate_hz, omega_max : float, optional
        Band of the delayed-model certificate (see :func:`default_band`).
    uncertainty : mapping or UncertaintyBox, optional
        A box of true plants around ``actuator`` (which stays the DOB's model):
        ``{"jm": 0.1, "bm": 0.3, "k": 0.05}`` (relative half-widths) or absolute
        intervals ``{"jm": (lo, hi)}``; see :mod:`sea_design.passivity.robust`.

    Returns
    -------
    AlphaMaxResult
        A :class:`~sea_design.passivity.robust.RobustAlphaMaxResult` with ``uncertainty``.
    """
    _check_inputs(actuator, gains, sample_rate_hz, omega_max)
    q = _filter(q_cutoff_hz, q_damping)
    if uncertainty is not None:
        from .robust import robust_alpha_max

        return robust_alpha_max(actuator, gains, q, uncertainty)
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    if _delay_free(actuator, gains):
        from .rational import alpha_max_rational, rational_model

        m = rational_model(actuator.jm, actuator.bm, actuator.k, kp, kd, q.omega_q, q.damping)
        r = alpha_max_rational(m)
        margin = None if r.alpha_upper is None or r.alpha is None else r.alpha_upper - r.alpha
        cert = Certificate(
            r.method,
            (0.0, math.inf),
            r.statement,
            "eq. (28) delay-free",
            margin,
            {"stable": r.stable, "passive_at_zero": r.passive_at_zero, "omega_q": q.omega_q},
        )
        return AlphaMaxResult(
            r.alpha, r.alpha_upper, r.omega_critical, r.certified, cert, kp, kd, r.status
        )
    from .delayed import alpha_max_delay

    w_max = default_band(actuator, q, sample_rate_hz, omega_max)
    rd = alpha_max_delay(actuator, gains, q, w_max)
    cert = Certificate(
        rd.method,
        (0.0, w_max),
        rd.statement,
        "eq. (7) with delays",
        None if rd.alpha_upper is None or rd.alpha is None else rd.alpha_upper - rd.alpha,
        dict(rd.details),
    )
    return AlphaMaxResult(
        rd.alpha, rd.alpha_upper, rd.omega_critical, rd.certified, cert, kp, kd, rd.status
    )


@renamed_keywords(q="q_cutoff_hz")
def check_passivity(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q_cutoff_hz: float | DobFilter = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    sample_rate_hz: float | None = None,
    omega_max: float | None = None,
    uncertainty: UncertaintySpec | None = None,
) -> PassivityResult:
    """Certified verdict on the passivity of Z_DOB at DOB gain ``alpha``.

    See :func:`alpha_max` for the parameters; ``alpha`` must lie in [0, 1]. With
    ``uncertainty`` the verdict covers every true plant in the box.
    """
    _check_inputs(actuator, gains, sample_rate_hz, omega_max)
    alpha = in_range("alpha", alpha, 0.0, 1.0)
    q = _filter(q_cutoff_hz, q_damping)
    if uncertainty is not None:
        from .robust import robust_check

        return robust_check(actuator, gains, alpha, q, uncertainty)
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
    cd = check_delay(actuator, gains, alpha, q, w_max)
    cert = Certificate(
        cd.method, (0.0, w_max), cd.statement, "eq. (7) with delays", None, dict(cd.details)
    )
    return PassivityResult(
        cd.passive,
        cd.certified,
        cd.min_re,
        cd.omega_worst,
        cd.deficit,
        cd.deficit_certified,
        cert,
        alpha,
        kp,
        kd,
    )
