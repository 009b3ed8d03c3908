"""Certified passivity of the DOB-controlled apparent impedance (Sections II-D/E, App. B).

Three models (``model=``; default: the first two chosen by the actuator):

* delay-free (T_i = T_o = 0, no D filter): eq. (28), decided exactly in rational
  arithmetic for every ω ∈ [0, ∞) (:mod:`sea_design.passivity.rational`);
* with delays and/or a D filter: eq. (7), certified on a stated band
  [0, ω_max] by an adaptive grid with rigorous interval enclosures
  (:mod:`sea_design.passivity.delayed`);
* ``"implemented"``: the exported controller (its exact coefficients at a
  sample rate) on the zero-order-hold plant with the loop delays, at the
  continuous port — a necessary and sufficient sampled-data criterion proven
  on [0, π/T] (:mod:`sea_design.passivity.sampled`).

Every result also reports the numbers a designer can act on: the least
environment damping for a passive coupling (``env_damping_needed``), the delay
margin (``delay_margin_s``) at the given environment damping, and the witness.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from .._aliases import renamed_keywords
from .._limits import check_implemented
from .._validate import finite, in_range, instance, nonnegative, physical, positive
from ..discrete.design import discretize
from ..errors import InvalidParameter, InvalidType
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter, Gains, PDGains
from ..numerics.exact import halfline_sign, q
from .delayed import alpha_max_delay, check_delay
from .implemented import alpha_max_sampled, check_design
from .implemented_robust import alpha_max_implemented_robust, check_implemented_robust
from .margins import continuous_with_damping, delay_margin_continuous
from .rational import RationalCheck, _r_exact, alpha_max_rational, check_rational, rational_model
from .results import ALPHA_STATUSES, AlphaMaxResult, AlphaStatus, Certificate, PassivityResult
from .robust import robust_alpha_max, robust_check
from .robust_box import UncertaintySpec
from .sampled_port import Precision

#: ``"auto"``: delay-free eq. (28) when the actuator has no delays and no D filter, else eq. (7).
Model = Literal["auto", "delay-free", "delayed", "implemented"]

__all__ = [
    "ALPHA_STATUSES",
    "AlphaStatus",
    "Model",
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


def _robust_options(model: str, env_damping: float, delay_s: object) -> None:
    """The continuous robust certificate (``uncertainty``) is delay-free without damping."""
    if delay_s is not None:
        raise InvalidParameter(
            "delay_s", delay_s, "a delay interval needs model='implemented' (the loop that runs)"
        )
    if env_damping:
        raise InvalidParameter(
            "uncertainty",
            "given",
            "the continuous robust certificate is delay-free without environment damping; "
            "use model='implemented' for a box with damping and delays",
        )


def _robust_implemented_inputs(
    actuator: Actuator, gains: Gains, rate: float | None, env_damping: float, precision: str
) -> tuple[float, float, Precision]:
    """(B, rate, precision) of a robust implemented-model question, validated."""
    if precision not in ("double", "float"):
        raise InvalidParameter("precision", precision, "must be 'double' or 'float'")
    finite("kp", gains.kp)
    finite("kd", gains.kd)
    if rate is None:
        raise InvalidParameter(
            "sample_rate_hz", rate, "the implemented model needs the controller's sample rate"
        )
    rate = positive("sample_rate_hz", rate)
    check_implemented("sample_rate_hz", rate, rate_hz=rate, delay_s=actuator.total_delay)
    return nonnegative("env_damping", env_damping), rate, precision  # type: ignore[return-value]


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
    model: Model = "auto",
    env_damping: float = 0.0,
    d_filter_hz: float | None = None,
    precision: str = "double",
    delay_s: tuple[float, float] | None = None,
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
        Band of the delayed-model certificate (see :func:`default_band`); the
        implemented model needs the rate.
    model : {"auto", "delay-free", "delayed", "implemented"}
        ``"implemented"``: the exported controller at ``sample_rate_hz`` on the
        sampled plant with the actuator's delays, passive with an environment
        damping ``env_damping`` (:func:`~sea_design.passivity.implemented.alpha_max_sampled`).
    env_damping : float
        B ≥ 0, N·m·s/rad (implemented model; with B = 0 no α is passive).
    d_filter_hz, precision
        Discretization of the implemented model (see :func:`sea_design.discretize`).
    uncertainty : mapping or UncertaintyBox, optional
        A box of true plants around ``actuator`` (which stays the DOB's model):
        ``{"jm": 0.1, "bm": 0.3, "k": 0.05}`` (relative half-widths) or absolute
        intervals ``{"jm": (lo, hi)}``; see :mod:`sea_design.passivity.robust`.
        With ``model="implemented"`` the controller is exported for the nominal
        actuator and certified for every plant of the box and every total delay of
        ``delay_s`` (:mod:`sea_design.passivity.implemented_robust`, a
        branch-and-bound cover of the box); the continuous models are delay-free.
    delay_s : (float, float), optional
        Interval of the total loop delay T_i + T_o, s (implemented model only;
        default the actuator's own, or the box's ``delay``).

    Returns
    -------
    AlphaMaxResult
        A :class:`~sea_design.passivity.robust.RobustAlphaMaxResult` with ``uncertainty``.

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
    _check_inputs(actuator, gains, sample_rate_hz, omega_max)
    q = _filter(q_cutoff_hz, q_damping)
    if uncertainty is not None or delay_s is not None:
        if _model(model) == "implemented":
            b, rate, prec = _robust_implemented_inputs(
                actuator, gains, sample_rate_hz, env_damping, precision
            )
            return alpha_max_implemented_robust(
                actuator, gains, q, rate, b, d_filter_hz, prec, uncertainty, delay_s
            )
        _robust_options(model, env_damping, delay_s)
        assert uncertainty is not None
        return robust_alpha_max(actuator, gains, q, uncertainty)
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    model = _model(model)
    if model == "implemented":
        return _alpha_max_implemented(
            actuator, gains, q, sample_rate_hz, env_damping, d_filter_hz, precision, kp, kd
        )
    if model == "delay-free":
        actuator, gains = actuator.without_delays(), _no_filter(gains)
    if model != "delayed" and _delay_free(actuator, gains):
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
    model: Model = "auto",
    env_damping: float = 0.0,
    d_filter_hz: float | None = None,
    precision: str = "double",
    margins: bool = False,
    delay_s: tuple[float, float] | None = None,
) -> PassivityResult:
    """Certified verdict on the passivity of Z_DOB at DOB gain ``alpha``.

    See :func:`alpha_max` for the parameters; ``alpha`` must lie in [0, 1]. With
    ``uncertainty`` the verdict covers every true plant in the box.
    ``env_damping`` B: the verdict is about Z + B (an environment damper in
    parallel). ``margins``: also compute the delay margin at B (and, for the
    implemented model, b*: ``env_damping_needed``; for the continuous models it
    is the deficit, always reported). Seconds instead of milliseconds.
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
    _check_inputs(actuator, gains, sample_rate_hz, omega_max)
    alpha = in_range("alpha", alpha, 0.0, 1.0)
    q = _filter(q_cutoff_hz, q_damping)
    if uncertainty is not None or delay_s is not None:
        if _model(model) == "implemented":
            b, rate, prec = _robust_implemented_inputs(
                actuator, gains, sample_rate_hz, env_damping, precision
            )
            return check_implemented_robust(
                actuator, gains, alpha, q, rate, b, d_filter_hz, prec, margins,
                uncertainty, delay_s,
            )  # fmt: skip
        _robust_options(model, env_damping, delay_s)
        assert uncertainty is not None
        return robust_check(actuator, gains, alpha, q, uncertainty)
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    b = nonnegative("env_damping", env_damping)
    model = _model(model)
    if model == "implemented":
        return _check_implemented(
            actuator, gains, alpha, q, sample_rate_hz, b, d_filter_hz, precision, margins
        )
    if model == "delay-free":
        actuator, gains = actuator.without_delays(), _no_filter(gains)
    if model != "delayed" and _delay_free(actuator, gains):
        m = rational_model(actuator.jm, actuator.bm, actuator.k, kp, kd, q.omega_q, q.damping)
        try:
            c = check_rational(m, alpha)
        except OverflowError:  # gains ~1e150+: the float witness overflows, the proof does not
            c = _check_rational_exact(m, alpha)
        cert = Certificate(
            "exact rational (flint/Arb real-root isolation; Routh-Hurwitz)",
            (0.0, math.inf),
            c.statement,
            "eq. (28) delay-free",
            None,
            {"stable": c.stable, "touches_zero": c.touch, "omega_q": q.omega_q},
        )
        res = PassivityResult(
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
        band = default_band(actuator, q, sample_rate_hz, omega_max)
        return _continuous_extras(res, "delay-free", actuator, gains, q, None, band, b, margins)

    w_max = default_band(actuator, q, sample_rate_hz, omega_max)
    cd = check_delay(actuator, gains, alpha, q, w_max)
    cert = Certificate(
        cd.method, (0.0, w_max), cd.statement, "eq. (7) with delays", None, dict(cd.details)
    )
    res = PassivityResult(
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
    return _continuous_extras(res, "delayed", actuator, gains, q, w_max, w_max, b, margins)


# -- model dispatch (the implemented loop, env damping, delay margins) --------------------


def _check_rational_exact(m: Any, alpha: float) -> Any:
    """The exact verdict of :func:`~.rational.check_rational` without its float witness.

    For models whose coefficients overflow a float (gains of ~1e150 and
    more): stability and the sign of Re Z are decided exactly as always; the
    worst Re Z and the deficit are not estimated (deficit inf, not certified).
    """
    stable = m.stable_exact()
    sign = halfline_sign(_r_exact(m, q(alpha)))
    passive = stable and sign.nonnegative
    if passive:
        statement = (
            "proven: Z_DOB stable (Routh-Hurwitz) and Re Z_DOB(jw) >= 0 for all w >= 0 "
            "(no positive real root of odd multiplicity of its numerator)"
        )
    elif not stable:
        statement = "Z_DOB is unstable: not positive real"
    else:
        roots = ", ".join(f"{math.sqrt(float(x)):.6g}" for x in sign.sign_change_roots)
        statement = (
            f"proven: Re Z_DOB changes sign at w = {roots} rad/s "
            "(the coefficients overflow a float: no estimate of the deficit)"
        )
    return RationalCheck(
        passive,
        stable,
        0.0 if passive else -math.inf,
        math.inf,
        0.0 if passive else math.inf,
        passive or not stable,
        bool(sign.touch_roots),
        statement,
    )


def _model(model: str) -> Model:
    if model not in ("auto", "delay-free", "delayed", "implemented"):
        raise InvalidParameter(
            "model", model, "must be 'auto', 'delay-free', 'delayed' or 'implemented'"
        )
    return model  # type: ignore[return-value]


def _no_filter(gains: Gains) -> Gains:
    return PDGains(gains.kp, gains.kd, 0.0)


def _continuous_extras(
    res: PassivityResult,
    model: str,
    actuator: Actuator,
    gains: Gains,
    q: DobFilter,
    w_cert: float | None,
    w_band: float,
    b: float,
    margins: bool,
) -> PassivityResult:
    """Add B, b* and the delay margin to a continuous-model result."""
    from dataclasses import replace

    passive, certified, cert = res.passive, res.certified, res.certificate
    if b > 0:
        passive, certified, txt = continuous_with_damping(actuator, gains, res.alpha, q, w_cert, b)
        cert = replace(cert, statement=f"{cert.statement}; with B = {b:g}: {txt}")
    mg = None
    if margins:
        try:
            mg = delay_margin_continuous(actuator, gains, res.alpha, q, w_band, b)
        except OverflowError:
            raise InvalidParameter(
                "gains",
                f"kp={gains.kp:g}, kd={gains.kd:g}",
                "too large for the delay margin: the loop's coefficients overflow a float "
                "(the verdict without margins=True is exact)",
            ) from None
    return replace(
        res,
        passive=passive,
        certified=certified,
        certificate=cert,
        model=model,
        env_damping=b,
        env_damping_needed=res.deficit,
        env_damping_needed_lower=max(0.0, -res.min_re),
        env_damping_certified=res.deficit_certified,
        delay_margin_s=None if mg is None else mg.lower,
        delay_margin=None if mg is None else mg.to_dict(),
    )


def _discrete(actuator, gains, alpha, q, rate, d_filter_hz):
    if rate is None:
        raise InvalidParameter(
            "sample_rate_hz", rate, "the implemented model needs the controller's sample rate"
        )
    return discretize(actuator, gains, alpha, q, positive("sample_rate_hz", rate), d_filter_hz)


def _check_implemented(actuator, gains, alpha, q, rate, b, d_filter_hz, precision, margins):
    design = _discrete(actuator, gains, alpha, q, rate, d_filter_hz)
    check_implemented(
        "sample_rate_hz",
        rate,
        rate_hz=rate,
        delay_s=actuator.ti + actuator.to,
        what="margins" if margins else "check",
    )
    return implemented_result(
        check_design(design, actuator, b, precision=precision, bracket=margins, margin=margins),
        alpha,
        gains.kp,
        gains.kd,
    )


def implemented_result(v, alpha: float, kp: float = 0.0, kd: float = 0.0) -> PassivityResult:
    """A :class:`PassivityResult` from an :class:`~.implemented.ImplementedVerdict`."""
    c = v.check
    br, mg = v.bracket, v.margin
    design_rate = v.port.rate_hz
    cert = Certificate(
        c.details["method"],
        c.band,
        c.statement,
        f"implemented: exported coefficients at {design_rate:g} Hz, ZOH plant, "
        f"total loop delay {v.port.total_delay:g} s, continuous port",
        None,
        {
            **c.details,
            **v.details,
            "stable": c.stable,
            "spectral_radius": c.spectral_radius,
            "env_damping_bracket": None if br is None else br.to_dict(),
            "conservatism": "none: the criterion is necessary and sufficient",
        },
    )
    needed = None if br is None else br.upper
    lower = None if br is None else br.lower
    deficit = max(0.0, needed - c.env_damping) if needed is not None else math.nan
    return PassivityResult(
        c.passive,
        c.certified,
        c.min_re,
        c.omega_worst,
        deficit,
        bool(br is not None and br.certified),
        cert,
        alpha,
        float(kp),
        float(kd),
        model="implemented",
        env_damping=c.env_damping,
        env_damping_needed=needed,
        env_damping_needed_lower=lower,
        env_damping_certified=bool(br is not None and br.certified),
        delay_margin_s=None if mg is None else mg.lower,
        delay_margin=None if mg is None else mg.to_dict(),
        witness=None if c.witness is None else c.witness.to_dict(),
    )


def _alpha_max_implemented(actuator, gains, q, rate, b, d_filter_hz, precision: Any, kp, kd):
    if rate is None:
        raise InvalidParameter(
            "sample_rate_hz", rate, "the implemented model needs the controller's sample rate"
        )
    b = nonnegative("env_damping", b)
    rate = positive("sample_rate_hz", rate)
    check_implemented(
        "sample_rate_hz",
        rate,
        rate_hz=rate,
        delay_s=actuator.ti + actuator.to,
        what="alpha_max" if b > 0 else "check",  # B = 0: answered without bisection
    )
    r = alpha_max_sampled(
        actuator,
        gains,
        q,
        positive("sample_rate_hz", rate),
        b,
        d_filter_hz=d_filter_hz,
        precision=precision,
    )
    cert = Certificate(
        "bisection in alpha with the implemented-loop certificate at both ends",
        (0.0, math.pi * rate),
        r.note,
        f"implemented: exported coefficients at {rate:g} Hz, ZOH plant, loop delays, "
        f"environment damping {b:g} N·m·s/rad",
        None if r.alpha_upper is None else r.alpha_upper - r.alpha,
        {"env_damping": b, "no_alpha_passive": r.none_passive, "precision": precision},
    )
    return AlphaMaxResult(r.alpha, r.alpha_upper, r.omega_critical, r.certified, cert, kp, kd)
