"""Grey-box estimation of j_m, b_m, k and the total delay T_d from measured bench data.

:mod:`sea_design.bench.identify` *measures* frequency responses on the
virtual bench (it runs simulations); this module *estimates the parameters*
of eq. (1) from data measured anywhere (a CSV of the real bench, or a
simulation), by weighted least squares with ``scipy.optimize.least_squares``
on the hardware's sampled model (:mod:`sea_design.estimation.predict`: the
1 kHz zero-order hold and the delay, whole samples plus a fraction).

What the data determine
-----------------------
With the output locked, τ_k/u = k/(j_m s² + b_m s + k) = 1/((j_m/k) s² +
(b_m/k) s + 1): from the torque alone only the ratios j_m/k, b_m/k and T_d
are identifiable. The scale comes from a second channel, the motor angle
re the locked output θ_m (= the deflection, τ_k = k θ_m), or from a known
k (a static calibration). PD tuning (eqs. 9–14) and α_max (eq. 7/28) depend
on the ratios only, so a wrong known k scales j_m, b_m without changing the
design. Closed-loop frequency responses with the known controller add the
D-filter cutoff as an optional parameter.

Closed-loop time series
-----------------------
A record t, τ_d, τ_k of the known controller (the exported one, read from its
design.json) is fitted through that controller: the command that drove the
plant is what the controller computed from τ_d and the measured τ_k, u =
K(τ_d, τ_k) (:func:`~sea_design.estimation.predict.controller_command`, the step
of the C from reset, clip included), and the prediction of τ_k is the closed
loop of the controller and the ZOH plant. With ``loop_noise="sensor"`` (default:
the noise is in the reading the controller used, so it is fed back) the
residual is the closed loop's one-step prediction error τ_k − P(z) u, white
for white sensor noise — the closed-loop output error (τ_k − T(z) τ_d) is that
noise filtered by the loop's sensitivity 1/(1 + P K_y), coloured; with
``loop_noise="output"`` (the noise is only in the log, not fed back) it is the
output error of the closed loop simulated from τ_d
(:meth:`~sea_design.estimation.predict.ClosedLoopModel.time_response`), started
from the prediction-error fit. Both use the fit, covariance and box below.

Fit
---
Internal coordinates are ln j_m, ln b_m, ln k, ln f_d and T_d in samples
(bounded to [0, ``max_delay_s``]). A time series is fitted as an output-error
model: residual τ_k[n] − τ̂_k[n] (and θ_m[n] − τ̂_k[n]/k), where the free
response of an unknown initial state and a constant offset per channel are
projected out linearly (variable projection); the first samples up to the
largest admissible delay are not fitted (they may still see the command
before the record started). Two channels are weighted by their noise level,
estimated from a first fit. A frequency response is fitted on
log(H_model/H_measured) (relative magnitude and phase error). Start values:
Steiglitz–McBride iterations of a linear ARX fit (time series) or Levy's
linear fit (frequency response) on a grid of delays; if those fail, several
starts over the natural frequency. The covariance is σ̂² (JᵀJ)⁻¹ with J by
central differences at the optimum, or the Newey–West sandwich when the τ_k
residual is not white (:mod:`sea_design.estimation.covariance`,
:mod:`sea_design.estimation.result`).

Friction and offset
-------------------
``friction="coulomb"`` adds τ_c sign(θ̇) on the motor: the nonlinear model is
simulated in the prediction (:mod:`sea_design.estimation.friction`, why not
the velocity of the record: see there), started from the linear fit, with the
initial state fitted too. ``offset=True`` reports the τ_k channel's constant as
a torque offset on the motor (exactly equivalent to a shift of the spring's
zero, so it is a reading of the same constant, not an extra degree of freedom).

Too little excitation is reported as :class:`~sea_design.errors.NotIdentifiable`
naming the parameter: a (near) rank-deficient Jacobian, or a relative
standard error above ``max_relative_se`` (T_d: a standard error above half a
sample).
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from .._validate import in_range, positive
from ..errors import InvalidParameter, NotIdentifiable
from .covariance import WHITENESS_LAGS, WHITENESS_THRESHOLD, covariance, ljung_box
from .predict import ClosedLoopModel
from .problem import (
    STATE_PARAMETERS,
    FrequencyResidual,
    ParameterSpace,
    TimeSeriesResidual,
    bounds,
    solve,
)
from .records import JITTER_MAX, FrequencyRecord, TimeSeriesRecord
from .result import Identification
from .series_fit import closed_loop_notes, closed_loop_series_fit, time_series_fit
from .start import best_start, delay_grid, levy, multistart

__all__ = [
    "identify_actuator",
    "DEFAULT_MAX_DELAY_S",
    "DEFAULT_MAX_RELATIVE_SE",
    "Friction",
    "CovarianceMethod",
    "FRICTION_MODELS",
    "COVARIANCE_METHODS",
    "NOISE_MODELS",
    "CLOSED_LOOP_RATE_TOLERANCE",
]

#: Largest total delay the fit admits by default, s.
DEFAULT_MAX_DELAY_S = 0.02
#: A relative standard error above this makes a parameter "not identifiable".
DEFAULT_MAX_RELATIVE_SE = 0.25
#: Condition number of the column-normalized Jacobian above which the fit is rank deficient.
_COND_MAX = 1e8
#: Parameters whose value may be 0 (no relative standard-error test).
_NO_RELATIVE_TEST = ("tau_c", *STATE_PARAMETERS)

#: Friction models of a time-series fit (``friction=``).
Friction = Literal["none", "coulomb"]
#: Covariance of the estimate (``covariance=``): ``"auto"`` is Gauss–Newton when the
#: τ_k residual passes the Ljung–Box test, Newey–West (HAC) when it does not.
CovarianceMethod = Literal["auto", "gauss-newton", "newey-west"]
FRICTION_MODELS = ("none", "coulomb")
COVARIANCE_METHODS = ("auto", "gauss-newton", "newey-west")
#: Where the noise of a closed-loop time series is (``loop_noise=``): ``"sensor"``, in the
#: reading the controller used (fed back: prediction error); ``"output"``, in the log
#: only (output error of the closed loop driven by τ_d).
Noise = Literal["sensor", "output"]
NOISE_MODELS = ("sensor", "output")
#: Largest relative difference between a closed-loop record's rate and its controller's.
CLOSED_LOOP_RATE_TOLERANCE = 1e-3


def _hint(name: str, v: dict[str, float]) -> str:
    fn = math.sqrt(v["k"] / v["jm"]) / (2.0 * math.pi)
    return {
        "jm": f"excite at several frequencies around and above the resonance f_n = {fn:.3g} Hz",
        "bm": f"excite at several frequencies across the resonance f_n = {fn:.3g} Hz "
        "(a chirp or multisine), where the damping shows",
        "k": "add a theta_m column (deflection) or give the known stiffness k",
        "delay": "excite at several frequencies up to well above the resonance (the delay "
        "shows as a phase lag 360 f T_d degrees growing with f)",
        "d_filter_hz": "measure the closed loop near and above the D-filter cutoff",
        "tau_c": "excite with slow reversals of the motor velocity (steps, a slow chirp), "
        "where the friction shows",
        "tau_k0": "fit a record that starts at rest or excite more (initial state)",
        "tau_k0_rate": "fit a record that starts at rest or excite more (initial state)",
    }[name]


def _check_identifiable(
    jac: np.ndarray, space: ParameterSpace, v: dict, se: dict, max_rel: float
) -> None:
    """Raise NotIdentifiable for a (near) rank-deficient Jacobian or too large errors."""
    norms = np.linalg.norm(jac, axis=0)
    if np.any(norms == 0):
        bad = tuple(n for n, c in zip(space.free, norms) if c == 0)
        raise NotIdentifiable(
            f"not identifiable from these data: {', '.join(bad)} has no effect on the fit; "
            + "; ".join(_hint(n, v) for n in bad),
            bad,
        )
    sv, vt = np.linalg.svd(jac / norms, full_matrices=False)[1:]
    if sv[-1] <= sv[0] / _COND_MAX:
        weak = vt[-1] / np.max(np.abs(vt[-1]))
        bad = tuple(n for n, c in zip(space.free, weak) if abs(c) > 0.3)
        raise NotIdentifiable(
            f"not identifiable from these data: {', '.join(bad)} (only a combination is "
            f"determined, Jacobian condition {sv[0] / sv[-1]:.2g}); "
            + "; ".join(_hint(n, v) for n in bad),
            bad,
        )
    # τ_c and the initial state may be 0: no relative test for them
    bad_l = [
        n
        for n in space.free
        if n not in _NO_RELATIVE_TEST
        and not se[n] <= (0.5 / space.rate if n == "delay" else max_rel * abs(v[n]))
    ]
    if bad_l:
        what = ", ".join(
            f"delay (standard error {1e3 * se[n]:.3g} ms)"
            if n == "delay"
            else f"{n} (standard error {100 * se[n] / abs(v[n]):.3g} %)"
            for n in bad_l
        )
        raise NotIdentifiable(
            f"too little excitation: {what} not identifiable; "
            + "; ".join(_hint(n, v) for n in bad_l),
            tuple(bad_l),
        )


def _intervals(v: dict, se: dict, q: float) -> dict[str, tuple[float, float]]:
    return {
        n: (
            max(x - q * se[n], 0.0) if n in ("delay", "tau_c") else x - q * se[n],
            x + q * se[n],
        )
        for n, x in v.items()
    }


def _record_rate(
    record: TimeSeriesRecord | FrequencyRecord, rate_hz: Any, controller: Any
) -> float:
    ctl_rate = None if controller is None else float(controller.rate_hz)
    given = None if rate_hz is None else positive("rate_hz", rate_hz)
    if isinstance(record, TimeSeriesRecord):
        rate = record.rate_hz
        if given is not None and abs(given - rate) > JITTER_MAX * rate:
            raise InvalidParameter("rate_hz", given, f"the record is sampled at {rate:.6g} Hz")
        if ctl_rate is not None and abs(ctl_rate - rate) > CLOSED_LOOP_RATE_TOLERANCE * ctl_rate:
            raise InvalidParameter(
                "controller",
                f"{ctl_rate:g} Hz",
                f"the controller runs at {ctl_rate:g} Hz but the record is sampled at "
                f"{rate:.6g} Hz (t): a closed-loop record must be logged at the control rate",
            )
        return rate
    if ctl_rate is not None:
        if given is not None and abs(given - ctl_rate) > 1e-9 * ctl_rate:
            raise InvalidParameter("rate_hz", given, f"the controller runs at {ctl_rate:g} Hz")
        return ctl_rate
    if given is None:
        raise InvalidParameter("rate_hz", None, "a frequency response needs the control rate")
    return given


def _frequency_fit(
    record: FrequencyRecord,
    space: ParameterSpace,
    closed: ClosedLoopModel | None,
    extra: dict[str, float],
    max_delay_s: float,
):
    rate = space.rate
    record.check_below_nyquist(rate)
    fun = FrequencyResidual(record, space, closed)
    k0 = space.fixed["k"]
    w = record.omega
    h = record.response if closed is None else closed.plant_from(record.response, w)
    best, best_cost = None, math.inf
    for d in delay_grid(rate, max_delay_s, 0.25):
        ratios = levy(h * np.exp(1j * w * (d + 0.5 / rate)), w)
        z, c = best_start(space, fun, ratios, k0, extra, np.array([d]))
        if c < best_cost:
            best, best_cost = z, c
    if best is None:
        best = multistart(space, fun, k0, extra, max_delay_s)
    lo, hi = bounds(space, best, max_delay_s)
    return fun, solve(fun, best, lo, hi), lo, hi


def identify_actuator(
    record: TimeSeriesRecord | FrequencyRecord,
    *,
    k: float | None = None,
    controller: Any = None,
    fit_d_filter: bool = False,
    rate_hz: float | None = None,
    confidence: float = 0.95,
    max_delay_s: float = DEFAULT_MAX_DELAY_S,
    max_relative_se: float = DEFAULT_MAX_RELATIVE_SE,
    friction: Friction = "none",
    offset: bool = False,
    covariance_method: CovarianceMethod = "auto",
    loop_noise: Noise | None = None,
) -> Identification:
    """Estimate j_m, b_m, k and T_d (and the D-filter cutoff, friction) with their covariance.

    Parameters
    ----------
    record : TimeSeriesRecord or FrequencyRecord
        Format A (u → τ_k [and θ_m], any excitation, output locked; or τ_d → τ_k
        in closed loop with ``controller``) or B (τ_k/u open loop; τ_k/τ_d closed
        loop with ``controller``).
    k : float, optional
        Known spring stiffness, N·m/rad, held fixed. Required unless the
        record has a ``theta_m`` channel (see the module docstring).
    controller : DiscreteControllerDesign, optional
        The controller that closed the loop of a frequency response or of a
        time series with a ``tau_d`` column
        (:func:`~sea_design.estimation.predict.load_controller_design`); its rate
        must be the record's. A time series with u and without a controller is
        fitted open loop (u → τ_k) whatever closed the loop.
    fit_d_filter : bool
        Also estimate the D-filter cutoff (closed-loop response only), Hz.
    rate_hz : float, optional
        Control (hold) rate, Hz: required for an open-loop frequency response;
        checked against the time series / the controller otherwise.
    confidence : float
        Level of the intervals and the box, in (0, 1).
    max_delay_s : float
        Largest admissible T_d, s.
    max_relative_se : float
        Relative standard error above which a parameter is reported as not
        identifiable.
    friction : {"none", "coulomb"}
        ``"coulomb"`` adds a Coulomb friction torque τ_c sign(θ̇) on the motor
        (parameter ``tau_c``, N·m, ≥ 0), the nonlinear model simulated in the
        prediction, stick–slip included
        (:func:`~sea_design.estimation.friction.coulomb_torque_prediction`);
        time series only. The default ``"none"`` is the linear model of
        eq. (1); with friction in the data its residual fails the whiteness
        test and the box is refused (see :meth:`Identification.uncertainty`).
    offset : bool
        Report a constant torque offset on the motor (parameter ``offset``,
        N·m: a drive bias, gravity; time series only). With a linear spring it
        is exactly a shift of the spring's zero, indistinguishable from a
        τ_k sensor offset — the fit always removes a constant per channel —
        so ``offset=True`` reads the τ_k channel's constant as τ_0 = −constant,
        which is right when the torque sensor is zeroed (reads 0 at zero
        deflection). The other estimates do not depend on this choice.
    covariance_method : {"auto", "gauss-newton", "newey-west"}
        ``"gauss-newton"``: σ̂² (JᵀJ)⁻¹, for white residuals;
        ``"newey-west"``: the HAC sandwich (time series only,
        :mod:`sea_design.estimation.covariance`); ``"auto"`` (default): Gauss–Newton
        when the τ_k residual passes the Ljung–Box test (p ≥ 0.01), Newey–West
        when it does not (and Gauss–Newton for a frequency response).
    loop_noise : {"sensor", "output"}, optional
        Closed-loop time series only (default ``"sensor"``): where the
        measurement noise is. ``"sensor"``: in the torque reading the controller
        used (fed back), the residual is the closed loop's one-step prediction
        error τ_k − P(z) u with u the controller's command; ``"output"``: in the
        log only, the residual is the output error of the closed loop simulated
        from τ_d (the linear loop: refused if the command saturates).

    Returns
    -------
    Identification

    Raises
    ------
    NotIdentifiable
        Naming the parameter(s): constant input, no scale (no θ_m and no k),
        too little excitation.
    InvalidParameter
        Bad options (rate mismatch, ``fit_d_filter`` without a closed loop,
        friction, offset or Newey–West for a frequency response, an unknown
        option name, ...).
    """
    confidence = in_range("confidence", confidence, 0.0, 1.0, lo_open=True, hi_open=True)
    max_delay_s = positive("max_delay_s", max_delay_s)
    max_rel = positive("max_relative_se", max_relative_se)
    if friction not in FRICTION_MODELS:
        raise InvalidParameter("friction", friction, f"must be one of {FRICTION_MODELS}")
    if covariance_method not in COVARIANCE_METHODS:
        raise InvalidParameter(
            "covariance_method", covariance_method, f"must be one of {COVARIANCE_METHODS}"
        )
    if not isinstance(offset, bool):
        raise InvalidParameter("offset", offset, "must be True or False")
    series = isinstance(record, TimeSeriesRecord)
    if not series:
        for name, value, bad in (
            ("friction", friction, friction != "none"),
            ("offset", offset, offset),
            ("covariance_method", covariance_method, covariance_method == "newey-west"),
        ):
            if bad:
                raise InvalidParameter(
                    name, value, "applies to a time series only (a frequency response is linear)"
                )
    closed_series = series and controller is not None
    if closed_series and not record.closed_loop:  # type: ignore[union-attr]
        raise InvalidParameter(
            "controller",
            "given",
            "a time series with a controller needs the torque demand it ran on (a tau_d "
            "column: t,tau_d,tau_k); t,u,tau_k is fitted open loop (u -> tau_k) without one",
        )
    if series and controller is None and record.u is None:  # type: ignore[union-attr]
        raise InvalidParameter(
            "controller",
            None,
            "a closed-loop record t,tau_d,tau_k is fitted through the controller that ran: "
            "give it (controller=load_controller_design(...), sea-design identify "
            "--controller design.json)",
        )
    if loop_noise is not None and loop_noise not in NOISE_MODELS:
        raise InvalidParameter("loop_noise", loop_noise, f"must be one of {NOISE_MODELS}")
    if loop_noise is not None and not closed_series:
        raise InvalidParameter(
            "loop_noise",
            loop_noise,
            "applies to a closed-loop time series (t,tau_d,tau_k with a controller)",
        )
    if closed_series:
        for name, value, bad in (
            ("friction", friction, friction != "none"),
            ("offset", offset, offset),
        ):
            if bad:
                raise InvalidParameter(
                    name,
                    value,
                    "applies to an open-loop time series (t,u,tau_k), not to a closed-loop one",
                )
    if fit_d_filter and (controller is None or series):
        raise InvalidParameter(
            "fit_d_filter", True, "needs a closed-loop frequency response and its controller"
        )
    rate = _record_rate(record, rate_hz, controller)
    if k is None and not (series and record.theta_m is not None):  # type: ignore[union-attr]
        src = "t,u,tau_k" if series else "a frequency response"
        raise NotIdentifiable(
            f"k is not identifiable from {src} alone: tau_k/u = k/(jm s^2 + bm s + k) "
            "depends on jm/k and bm/k only; add a theta_m column (motor angle re the "
            "locked output, rad) or give the known stiffness (k=..., sea-design identify --k)",
            ("k",),
        )
    names = ("jm", "bm", "k", "delay") + (("d_filter_hz",) if fit_d_filter else ())
    fixed = {} if k is None else {"k": positive("k", k)}
    space = ParameterSpace(names, tuple(n for n in names if n not in fixed), fixed, rate)
    fun: TimeSeriesResidual | FrequencyResidual
    closed_info: dict[str, Any] = {}
    if isinstance(record, TimeSeriesRecord) and closed_series:
        kind = "closed-loop time series"
        loop_noise = "sensor" if loop_noise is None else loop_noise
        fun, res, lo, hi, closed_info = closed_loop_series_fit(
            record, space, controller, max_delay_s, loop_noise
        )
        space = fun.space
    elif isinstance(record, TimeSeriesRecord):
        kind = "time series"
        fun, res, lo, hi = time_series_fit(record, space, max_delay_s, friction == "coulomb")
        space = fun.space
    else:
        closed = None if controller is None else ClosedLoopModel(controller)
        extra = {"d_filter_hz": float(controller.d_filter_hz)} if fit_d_filter else {}
        kind = "frequency response" if closed is None else "closed-loop frequency response"
        fun, res, lo, hi = _frequency_fit(record, space, closed, extra, max_delay_s)
    r_all = fun(res.x)
    white = None
    if isinstance(fun, TimeSeriesResidual):
        parts = fun.parts(res.x)
        per = len(space.free) / len(parts) + fun.columns_per_channel
        rms = {ch: float(np.sqrt(np.mean(p**2))) for ch, p in zip(fun.channels, parts)}
        noise = {
            ch: float(np.sqrt(float(p @ p) / max(p.size - per, 1.0)))
            for ch, p in zip(fun.channels, parts)
        }
        white = ljung_box(parts[0])
    else:
        rms = {"log_response": float(np.sqrt(np.mean(r_all**2)))}
    coloured = white is not None and white < WHITENESS_THRESHOLD
    method = covariance_method
    if method == "auto":
        method = "newey-west" if coloured else "gauss-newton"

    def check(jac: np.ndarray, sp: ParameterSpace, v: dict, se: dict) -> None:
        _check_identifiable(jac, sp, v, se, max_rel)

    c = covariance(fun, res.x, space, confidence, lo, hi, method=method, offset=offset, check=check)
    if not isinstance(fun, TimeSeriesResidual):
        noise = {"log_response": float(np.sqrt(float(r_all @ r_all) / c.dof))}
    notes = []
    if c.at_bound:
        notes.append(
            f"{', '.join(c.at_bound)} at the bound of its range (delay in [0, max_delay], "
            "tau_c >= 0): the interval is one-sided and the covariance approximate"
        )
    if coloured:
        hint = (
            "try friction='coulomb' (sea-design identify --friction coulomb)"
            if friction == "none"
            else "the friction model does not explain it either"
        )
        notes.append(
            f"the tau_k residual is not white (Ljung-Box, {WHITENESS_LAGS} lags, p = "
            f"{white:.2g} < {WHITENESS_THRESHOLD:g}): unmodelled dynamics (friction, "
            f"backlash, output not locked) or coloured noise; {hint}. The intervals use the "
            f"{method} covariance, and the box is not handed to the robust certificate "
            "(uncertainty()) unless accepted explicitly (accept_coloured=True or widen=...)"
        )
    if offset:
        notes.append(
            "offset: the tau_k channel's constant read as a torque offset on the motor "
            "(offset = -constant); right if the torque sensor reads 0 at zero deflection"
        )
    if "k" in fixed:
        notes.append(
            f"k = {fixed['k']:g} N·m/rad held fixed (given): jm and bm scale with it; "
            "the PD tuning and alpha_max depend on jm/k and bm/k only"
        )
    if closed_series:
        notes.extend(closed_loop_notes(controller, loop_noise, closed_info))
    notes.append("only the total delay T_d = T_i + T_o is observable (actuator(): T_i = T_d)")
    v = c.values
    return Identification(
        kind=kind,
        parameters=c.names,
        estimate=v,
        std_error=c.std_error,
        fixed=tuple(fixed),
        covariance=c.covariance,
        confidence=confidence,
        intervals=_intervals(v, c.std_error, c.q_marginal),
        box=_intervals(v, c.std_error, c.q_box),
        rate_hz=rate,
        n_data=int(r_all.size),
        dof=c.dof,
        noise_std=noise,
        residual_rms=rms,
        whiteness_p=white,
        notes=tuple(notes),
        details={
            "cost": float(res.cost),
            "nfev": int(res.nfev),
            "model_evaluations": int(fun.calls),
            "status": int(res.status),
            "message": str(res.message),
            "jacobian_condition": c.condition,
            "quantile_marginal": c.q_marginal,
            "quantile_box": c.q_box,
            "solver": "scipy.optimize.least_squares (trf)",
            **({"newey_west_lag": c.lag} if c.lag is not None else {}),
            **({"loop_noise": loop_noise, **closed_info} if closed_series else {}),
            **(
                {"initial_state": {n: float(space.values(res.x)[n]) for n in STATE_PARAMETERS}}
                if friction == "coulomb"
                else {}
            ),
        },
        friction=friction,
        offset=offset,
        covariance_method=method,
        whiteness_threshold=WHITENESS_THRESHOLD,
    )
