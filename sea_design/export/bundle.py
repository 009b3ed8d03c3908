"""Design an exportable controller: tune, choose and certify alpha (or synthesize Q), discretize.

Three steps, kept apart:

1. :func:`design_export` — tune the PD, certify alpha (Butterworth Q of
   eq. 15) or synthesize and certify Q, discretize (every refusal happens
   here, before anything is written);
2. :func:`render_export` — the text of every file (C via
   :mod:`sea_design.export.render`, plus ``design.json``);
3. :func:`~sea_design.export.files.write_export` — put the texts into a folder.

Refusal rules (each a :class:`~sea_design.errors.SeaDesignError`, exit code 2
in the CLI):

* rate: ``rate_hz < 10 x bandwidth_hz`` (:data:`~sea_design.discrete.MIN_RATE_FACTOR`);
* infeasible demand: :class:`~sea_design.errors.InfeasibleDesign` from tuning;
* non-passive alpha: the certified verdict on the *delay-free* model
  (``actuator.without_delays()``, ideal PD, continuous time) is "not
  passive", unless ``allow_nonpassive``;
* single precision that cannot represent the controller (:func:`render_export`,
  :func:`sea_design.discrete.float_precision_report`).

``passivity_layer`` adds the runtime passivity layer (``PREFIX_step_pc``,
docs/passivity_layer.md); ``design.json`` then records its parameters and
what it does and does not guarantee (:func:`passivity_layer_record`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._aliases import renamed_keywords
from .._json import to_jsonable
from .._types import RealSequence
from .._validate import physical
from ..discrete.bilinear import MIN_RATE_FACTOR
from ..discrete.design import DiscreteControllerDesign, discretize
from ..discrete.precision import float_precision_report
from ..errors import InvalidParameter, SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter, PDGains
from ..passivity.certify import alpha_max, check_passivity
from ..synthesis.basis import certify_q
from ..synthesis.implemented import deployed_gains
from ..synthesis.synthesize import synthesize_q
from ..tuning.pd import Method, Solver, tune_pd
from .files import with_provenance
from .records import (
    discretization_record,
    input_guard_record,
    passivity_layer_record,
    runtime_records,
    tool_record,
)
from .render import Precision, render_all, validate_prefix

__all__ = [
    "ExportBundle",
    "NonPassiveAlpha",
    "RateTooLow",
    "check_rate",
    "design_export",
    "design_export_sos",
    "render_export",
    "render_export_sos",
    "CERTIFIED_MODEL",
    "SYNTH_CERTIFIED_MODEL",
    "SYNTHESIZE",
    "passivity_layer_record",
    "input_guard_record",
]

#: The model whose passivity verdict is used (and recorded in design.json).
CERTIFIED_MODEL = (
    "eq. (28) delay-free: actuator.without_delays(), ideal PD (no D filter), continuous time"
)
#: The model whose passivity the certificate of a synthesized Q is about.
SYNTH_CERTIFIED_MODEL = (
    "Z = Z_c (1 - alpha Q), Z_c of eq. (5) delay-free: "
    "actuator.without_delays(), ideal PD (no D filter), continuous time"
)
#: The model a synthesized Q is certified on (``design_export(q_model=...)``).
QModel = Literal["continuous", "implemented"]
#: ``q=SYNTHESIZE``: synthesize Q (:func:`sea_design.synthesis.synthesize_q`) instead of eq. (15).
SYNTHESIZE: Literal["synthesize"] = "synthesize"


class NonPassiveAlpha(SeaDesignError, ValueError):
    """The chosen DOB gain is certified non-passive (override: ``allow_nonpassive``)."""


class RateTooLow(SeaDesignError, ValueError):
    """The sample rate is below 10 x the demanded bandwidth."""


@dataclass(frozen=True)
class ExportBundle:
    """Everything an export consists of, before rendering.

    Attributes
    ----------
    design : DiscreteControllerDesign
        The discrete controller.
    provenance : dict
        The content of design.json except the file list (JSON-ready).
    pd : PDDesign
        The tuned PD loop.
    alpha_max : AlphaMaxResult or None
        Certified alpha_max of the delay-free model (Butterworth Q).
    verdict : object
        The certified passivity verdict of the chosen alpha (a
        :class:`~sea_design.passivity.PassivityResult` or, for a synthesized
        Q, a :class:`~sea_design.synthesis.QCertificate`).
    synthesis : QSynthesis or None
        The synthesized Q, when ``q="synthesize"``.
    """

    design: DiscreteControllerDesign
    provenance: dict[str, Any] = field(default_factory=dict)
    pd: Any = None
    alpha_max: Any = None
    verdict: Any = None
    synthesis: Any = None


def check_rate(rate_hz: float, bandwidth_hz: float) -> None:
    """Refuse a rate outside its physical range or below 10 x the bandwidth (RateTooLow)."""
    physical("rate_hz", rate_hz, "rate")
    if not (rate_hz >= MIN_RATE_FACTOR * bandwidth_hz):
        raise RateTooLow(
            f"--rate {rate_hz:g} Hz is too low for the demanded bandwidth "
            f"{bandwidth_hz:g} Hz: the rule is rate >= {MIN_RATE_FACTOR:g} x wd = "
            f"{MIN_RATE_FACTOR * bandwidth_hz:g} Hz"
        )


def _q_filter(q: Any, zq: float) -> DobFilter | Literal["synthesize"]:
    if isinstance(q, DobFilter):
        return q
    if q == SYNTHESIZE:
        return SYNTHESIZE
    if q is None:
        raise InvalidParameter(
            "q", q, "give the DOB filter (a DobFilter, its cutoff in Hz, or 'synthesize')"
        )
    return DobFilter(q, zq)  # the 0.1 call design_export(act, wd, zd, wq_hz, zq)


@renamed_keywords(wd_hz="bandwidth_hz", zd="damping", wq_hz="q")
def design_export(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    q: DobFilter | float | Literal["synthesize"] | None = None,
    zq: float = BUTTERWORTH_DAMPING,
    *,
    rate_hz: float,
    alpha: float | None = None,
    d_filter_hz: float | None = None,
    method: Method = "corrected",
    solver: Solver = "root",
    allow_nonpassive: bool = False,
    band_hz: RealSequence = (0.1, 10.0),
    robustness: float = 0.5,
    peak_db: float | None = None,
    passivity_layer: Any = None,
    input_limit: float | None = None,
    fault_hold_samples: int | None = None,
    q_model: QModel = "continuous",
    env_damping: float | None = None,
    robust: Mapping[str, Any] | None = None,
) -> ExportBundle:
    """Tune, certify and discretize; raise on any refusal.

    Parameters
    ----------
    actuator : Actuator
        The actuator (its delays are recorded; passivity uses the delay-free
        model; with ``q="synthesize"`` they define the robustness constraint).
    bandwidth_hz, damping : float
        Demanded bandwidth (Hz) and damping ratio (0.1 names: ``wd_hz``, ``zd``).
    q : DobFilter, float or "synthesize"
        The DOB filter of eq. (15), its cutoff in Hz (with damping ``zq``;
        0.1 name ``wq_hz``), or ``"synthesize"`` for a synthesized Q exported
        as second-order sections.
    zq : float
        Damping of Q when ``q`` is a cutoff.
    rate_hz : float
        Controller sample rate, Hz (>= 10 bandwidth_hz).
    alpha : float, optional
        DOB gain; default the certified alpha_max (Butterworth Q), or 1 for a
        synthesized Q (Q(0) = 1 is designed; any alpha in [0, 1] keeps Z
        passive, Z_c (1 - alpha Q) being a convex combination of two positive
        real functions, and it is re-certified exactly).
    d_filter_hz : float, optional
        D-filter cutoff, Hz; default :func:`~sea_design.discrete.default_d_filter_hz`.
    method, solver : str
        Passed to :func:`~sea_design.tuning.tune_pd`. ``"implemented"``: the
        gains are tuned on the implemented loop at ``rate_hz`` with the
        actuator's delays, for ``alpha`` (default: the certified fixed point
        α = α_max(gains), which is then the α exported) and ``d_filter_hz``
        (a cutoff, None for the default rule, or ``"free"``).
    peak_db : float, optional
        ``"implemented"`` only: the resonant peak to reach, dB (default: that of
        the paper's delay-free design at the same demand).
    allow_nonpassive : bool
        Export even if alpha (alpha Q) is certified non-passive (not robust).
    band_hz, robustness : see :func:`sea_design.synthesis.synthesize_q` (``q="synthesize"``).
    passivity_layer : bool, PassivityLayer or dict, optional
        Add the runtime passivity layer (``PREFIX_step_pc``) with these parameters.
    input_limit, fault_hold_samples : optional
        The input guard of the step (:func:`sea_design.discrete.discretize`).
    q_model : {"continuous", "implemented"}
        With ``q="synthesize"``: the model Q is synthesized and certified on.
        ``"implemented"`` (needs ``method="implemented"``, no ``alpha``): the loop that
        runs, for the gains of the deployed Butterworth design (tuned on that loop,
        α at its fixed point, 10 Hz Butterworth), certified by the sampled-data
        certificate with the environment damping ``env_damping`` (default: that
        design's b*), :func:`sea_design.synthesis.synthesize_q` with
        ``model="implemented"``.
    env_damping : float, optional
        B, N·m·s/rad, for ``q_model="implemented"``.
    robust : mapping, optional
        ``method="implemented"`` only: the keywords of the robust implemented
        tuning (``uncertainty``, ``delay_s``, ``bandwidth_band``, ...; see
        :mod:`sea_design.tuning.robust`), passed to :func:`~sea_design.tuning.tune_pd`:
        the gains hold the demand for every plant of the box.

    Returns
    -------
    ExportBundle

    Raises
    ------
    RateTooLow, InfeasibleDesign, NonPassiveAlpha, InvalidParameter

    Examples
    --------
    >>> import sea_design as sd
    >>> b = sd.design_export(sd.Actuator.symbitron(), 30.0, 1.0, 10.0, rate_hz=1000.0)
    >>> round(b.design.alpha, 4)  # the certified alpha_max (delay-free)
    0.6485
    >>> sd.design_export(sd.Actuator.symbitron(), 30.0, 1.0, 10.0, rate_hz=200.0)
    Traceback (most recent call last):
    ...
    sea_design.export.bundle.RateTooLow: --rate 200 Hz is too low for the demanded bandwidth ...
    """
    q_f = _q_filter(q, zq)
    check_rate(rate_hz, bandwidth_hz)
    if q_model not in ("continuous", "implemented"):
        raise InvalidParameter("q_model", q_model, "must be 'continuous' or 'implemented'")
    runtime: dict[str, Any] = {
        "passivity_layer": None if passivity_layer is False else passivity_layer,
        "input_limit": input_limit,
        "fault_hold_samples": fault_hold_samples,
    }
    if q_model == "implemented":
        if q_f != SYNTHESIZE:
            raise InvalidParameter("q_model", q_model, "needs q='synthesize'")
        if method != "implemented":
            raise InvalidParameter(
                "method", method, "q_model='implemented' synthesizes Q for the gains tuned on "
                "the loop that runs: pass method='implemented'"
            )  # fmt: skip
        return _synthesized_on_loop(
            actuator, bandwidth_hz, damping, rate_hz, alpha, d_filter_hz, peak_db,
            env_damping, allow_nonpassive, runtime,
        )  # fmt: skip
    if env_damping is not None:
        raise InvalidParameter(
            "env_damping", env_damping, "only with q='synthesize', q_model='implemented'"
        )
    if robust and method != "implemented":
        raise InvalidParameter(
            "robust", sorted(robust), "a robust tuning needs method='implemented'"
        )
    if method == "implemented":
        if q_f == SYNTHESIZE:
            raise InvalidParameter(
                "method", method, "not available with a synthesized Q (the gain problem "
                "models the Q of eq. 15); use --method corrected"
            )  # fmt: skip
        assert isinstance(q_f, DobFilter)
        # tuned on the loop that runs, for the DOB gain it will run with
        pd = tune_pd(
            actuator,
            bandwidth_hz,
            damping,
            method="implemented",
            rate_hz=rate_hz,
            alpha="max" if alpha is None else alpha,
            q=q_f,
            d_filter_hz=d_filter_hz,
            peak_db=peak_db,
            **dict(robust or {}),
        )
    else:
        pd = tune_pd(
            actuator,
            bandwidth_hz,
            damping,
            method=method,
            solver=solver,
        )
    demands: dict[str, Any] = {
        "wd_hz": bandwidth_hz,
        "zd": damping,
        "rate_hz": rate_hz,
        "alpha": alpha,
        "d_filter_hz": d_filter_hz,
        "method": method,
        "solver": solver,
        "allow_nonpassive": allow_nonpassive,
    }
    if method == "implemented":
        demands["peak_db"] = peak_db
    if robust:
        demands["robust"] = {
            k: (v.to_dict() if hasattr(v, "to_dict") else v) for k, v in robust.items()
        }
    if q_f == SYNTHESIZE:
        return _synthesized(
            actuator,
            pd,
            demands,
            rate_hz,
            alpha,
            d_filter_hz,
            allow_nonpassive,
            band_hz,
            robustness,
            runtime,
        )
    assert isinstance(q_f, DobFilter)

    # the delay-free model has an exact, all-frequency certificate
    certified_on = actuator.without_delays()
    gains = PDGains(pd.kp, pd.kd)
    amax = alpha_max(certified_on, gains, q_f.cutoff_hz, q_f.damping)
    alpha_source = "alpha_max (certified)" if alpha is None else "user (--alpha)"
    if alpha is None and amax.alpha is None:
        raise NonPassiveAlpha(
            f"no DOB gain alpha in [0, 1] is passive ({amax.status}, certified on the "
            "delay-free model); pass --alpha (with --allow-nonpassive)"
        )
    chosen = amax.alpha if alpha is None else float(alpha)
    if method == "implemented" and alpha is None:
        # the alpha the gains were tuned for: the fixed point, at or below their alpha_max
        alpha_source = "alpha the gains were tuned for (fixed point, <= certified alpha_max)"
        chosen = pd.alpha if pd.alpha is not None else chosen
    assert chosen is not None
    verdict = check_passivity(certified_on, gains, chosen, q_f.cutoff_hz, q_f.damping)
    if not verdict.passive and not allow_nonpassive:
        am_txt = f"{amax.alpha:.6g}" if amax.alpha is not None else f"none ({amax.status})"
        raise NonPassiveAlpha(
            f"alpha = {chosen:g} is not passive (certified on the delay-free model: "
            f"alpha_max = {am_txt}); lower --alpha or pass --allow-nonpassive"
        )
    # "free": the cutoff the implemented tuning chose (recorded in pd.d_filter_tau)
    design = discretize(
        actuator,
        pd,
        chosen,
        q_f,
        rate_hz,
        None if d_filter_hz == "free" else d_filter_hz,
        **runtime,
    )
    prov: dict[str, Any] = {
        "tool": tool_record(),
        "actuator": actuator.to_dict(),
        "demands": {**demands, "wq_hz": q_f.cutoff_hz, "zq": q_f.damping},
        "gains": pd.to_dict(),
        "alpha": {
            "value": chosen,
            "source": alpha_source,
            "passive": verdict.passive,
            "alpha_max": amax.to_dict(),
        },
        "passivity": {
            "certified_model": CERTIFIED_MODEL,
            "actuator_certified": certified_on.to_dict(),
            "actuator_has_delays": actuator.has_delays,
            "not_covered": "delays ti/to, the D filter, sampling and saturation",
            "verdict": verdict.to_dict(),
            "certificate": verdict.certificate.to_dict(),
        },
        "discretization": discretization_record(design, "Tustin, one constant c for all blocks"),
        **runtime_records(design),
    }
    return ExportBundle(design, to_jsonable(prov), pd, amax, verdict, None)


def _synthesized(
    actuator: Actuator,
    pd: Any,
    demands: dict[str, Any],
    rate_hz: float,
    alpha: float | None,
    d_filter_hz: float | None,
    allow_nonpassive: bool,
    band_hz: RealSequence,
    robustness: float,
    runtime: dict[str, Any],
) -> ExportBundle:
    """:func:`design_export` with a synthesized Q (see there)."""
    gains = PDGains(pd.kp, pd.kd)
    # designed for the sampled loop at this rate (a checked margin, not a proof;
    # the proof is the exact delay-free certificate below)
    syn = synthesize_q(
        actuator, gains, band_hz, robustness, sample_rate_hz=rate_hz, d_filter_hz=d_filter_hz
    )
    chosen = 1.0 if alpha is None else float(alpha)
    if not 0.0 <= chosen <= 1.0:
        raise NonPassiveAlpha(f"alpha = {chosen:g} must lie in [0, 1] for a synthesized Q")
    nd = actuator.without_delays()
    num = np.asarray(syn.num) * chosen
    cert = certify_q(nd, gains, num, syn.den) if chosen != 1.0 else syn.certificate
    robust_ok = bool(syn.robust.ok)
    if not (cert.passive and robust_ok) and not allow_nonpassive:
        raise NonPassiveAlpha(
            f"synthesized Q with alpha = {chosen:g} is not certified ({cert.statement}; "
            f"robustness |Q dH| <= {syn.robustness:g}: {robust_ok}); pass --allow-nonpassive"
        )
    design = discretize(actuator, pd, chosen, syn.q_sos(), rate_hz, d_filter_hz, **runtime)
    prov: dict[str, Any] = {
        "tool": tool_record(),
        "actuator": actuator.to_dict(),
        "demands": {**demands, "q_synth": True, "band_hz": list(band_hz), "robustness": robustness},
        "gains": pd.to_dict(),
        "alpha": {
            "value": chosen,
            "source": "1 (default: Q(0) = 1 is designed)" if alpha is None else "user (--alpha)",
            "q_dc": syn.q_dc,
            "effective_dc_gain": chosen * syn.q_dc,
            "passive": bool(cert.passive),
        },
        "q_synthesis": syn.to_dict(),
        "passivity": {
            "certified_model": SYNTH_CERTIFIED_MODEL,
            "actuator_certified": nd.to_dict(),
            "actuator_has_delays": actuator.has_delays,
            "not_covered": "delays ti/to (with them even PD alone is not passive, "
            "see docs/passivity_delays.md), the D filter, sampling "
            "and saturation",
            "robustness_ok": robust_ok,
            "certificate": cert.to_dict(),
            "notes": list(syn.notes),
        },
        "discretization": discretization_record(
            design, "Tustin per second-order section, one constant c"
        ),
        **runtime_records(design),
    }
    return ExportBundle(design, to_jsonable(prov), pd, None, cert, syn)


def _synthesized_on_loop(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    rate_hz: float,
    alpha: float | None,
    d_filter_hz: float | None,
    peak_db: float | None,
    env_damping: float | None,
    allow_nonpassive: bool,
    runtime: dict[str, Any],
) -> ExportBundle:
    """:func:`design_export` with ``q="synthesize", q_model="implemented"`` (see there)."""
    if alpha is not None:
        raise InvalidParameter(
            "alpha", alpha, "not used with a Q synthesized on the loop that runs (Q(0) = 1 "
            "is designed, alpha = 1)"
        )  # fmt: skip
    # the deployed Butterworth design's gains: tuned on the loop that runs at the fixed point
    pd = deployed_gains(
        actuator, bandwidth_hz, damping, rate_hz=rate_hz, d_filter_hz=d_filter_hz, peak_db=peak_db
    )
    syn = synthesize_q(
        actuator, pd, model="implemented", rate_hz=rate_hz, env_damping=env_damping,
        d_filter_hz=d_filter_hz,
    )  # fmt: skip
    chk = syn.implemented
    assert chk is not None  # model="implemented" always checks on the loop that runs
    if not syn.certified and not allow_nonpassive:
        raise NonPassiveAlpha(
            f"the Q synthesized on the loop that runs is not certified with B = "
            f"{chk.env_damping:.6g} N*m*s/rad ({chk.statement}); pass --allow-nonpassive"
        )
    design = discretize(actuator, pd, 1.0, syn.q_sos(), rate_hz, d_filter_hz, **runtime)
    prov: dict[str, Any] = {
        "tool": tool_record(),
        "actuator": actuator.to_dict(),
        "demands": {
            "wd_hz": bandwidth_hz, "zd": damping, "rate_hz": rate_hz, "d_filter_hz": d_filter_hz,
            "method": "implemented", "q_synth": True, "model": "implemented",
            "env_damping": env_damping, "allow_nonpassive": allow_nonpassive,
        },
        "gains": pd.to_dict(),
        "alpha": {
            "value": 1.0, "source": "1 (Q(0) = 1 is designed)", "q_dc": syn.q_dc,
            "effective_dc_gain": syn.q_dc, "passive": syn.certified,
        },
        "q_synthesis": syn.to_dict(),
        "passivity": {
            "certified_model": chk.model,
            "method": chk.method,
            "env_damping": chk.env_damping,
            "certified": syn.certified,
            "statement": chk.statement,
            "witness": chk.witness,
            "not_covered": "saturation, the runtime passivity layer's step_pc, float "
            "coefficients (the certificate is about the double coefficients of PREFIX_step)",
            "notes": list(syn.notes),
        },
        "discretization": discretization_record(
            design, "Tustin per second-order section, one constant c"
        ),
        **runtime_records(design),
    }  # fmt: skip
    return ExportBundle(design, to_jsonable(prov), pd, None, chk, syn)


def design_export_sos(
    actuator: Actuator,
    wd_hz: float,
    zd: float,
    *,
    rate_hz: float,
    alpha: float | None = None,
    d_filter_hz: float | None = None,
    method: Method = "corrected",
    solver: Solver = "root",
    band_hz: RealSequence = (0.1, 10.0),
    robustness: float = 0.5,
    allow_nonpassive: bool = False,
    passivity_layer: Any = None,
    input_limit: float | None = None,
    fault_hold_samples: int | None = None,
) -> ExportBundle:
    """:func:`design_export` with ``q="synthesize"`` (the 0.1 name)."""
    return design_export(
        actuator,
        wd_hz,
        zd,
        SYNTHESIZE,
        rate_hz=rate_hz,
        alpha=alpha,
        d_filter_hz=d_filter_hz,
        method=method,
        solver=solver,
        allow_nonpassive=allow_nonpassive,
        band_hz=band_hz,
        robustness=robustness,
        passivity_layer=passivity_layer,
        input_limit=input_limit,
        fault_hold_samples=fault_hold_samples,
    )


def render_export(
    bundle: ExportBundle, prefix: str = "sea_controller", precision: Precision = "double"
) -> dict[str, str]:
    """Text of every file of the export, including ``design.json`` (with, for ``float``,
    the precision report of :func:`sea_design.discrete.float_precision_report`).

    Examples
    --------
    >>> import sea_design as sd
    >>> b = sd.design_export(sd.Actuator.symbitron(), 30.0, 1.0, 10.0, rate_hz=1000.0)
    >>> sorted(sd.render_export(b, prefix="knee"))  # doctest: +NORMALIZE_WHITESPACE
    ['Makefile', 'design.json', 'example_main.c', 'knee.c', 'knee.h',
     'knee_design.c', 'knee_design.h']
    """
    prefix = validate_prefix(prefix)
    # refuses an unfit float (and numbers the C type cannot hold) first
    files = render_all(bundle.design, prefix, precision, bundle.provenance.get("gains"))
    prov = dict(bundle.provenance)
    if precision == "float":
        prov["float_precision"] = to_jsonable(float_precision_report(bundle.design))
    return with_provenance(prov, files, prefix, precision)


#: The 0.1 name of :func:`render_export` for a synthesized Q (the renderer is one).
render_export_sos = render_export
