"""The time-series fits of :func:`.fit.identify_actuator`: open loop, with friction, closed loop.

* :func:`time_series_fit` — the ZOH plant with a fractional delay, u → τ_k (and θ_m);
* :func:`friction_fit` — the same with Coulomb friction and an offset (stick–slip simulated);
* :func:`closed_loop_series_fit` — a record τ_d → τ_k taken with the exported controller:
  its command recomputed from the record, then the one-step prediction error
  (``"sensor"`` noise) or the output error of the closed loop (``"output"``);
  :func:`closed_loop_notes` says what the fit assumed.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import InvalidData, NotIdentifiable
from .predict import ClosedLoopModel, controller_command
from .problem import STATE_PARAMETERS, ParameterSpace, TimeSeriesResidual, bounds, solve
from .records import TimeSeriesRecord
from .start import best_start, delay_grid, multistart, steiglitz_mcbride

__all__ = ["time_series_fit", "friction_fit", "closed_loop_series_fit", "closed_loop_notes"]

#: A recorded u farther than this (re its peak) from the controller's command is noted.
_COMMAND_MISMATCH_NOTE = 1e-3


def _require_excitation(x: np.ndarray, name: str, verb: str) -> None:
    """NotIdentifiable when the driving signal ``x`` is constant."""
    if float(np.ptp(x)) <= 1e-12 * max(1.0, float(np.max(np.abs(x)))):
        raise NotIdentifiable(
            f"{name} is constant (no excitation): jm, bm, k and delay are not identifiable; "
            f"{verb} steps, a chirp or a multisine",
            ("jm", "bm", "k", "delay"),
        )


def time_series_fit(
    record: TimeSeriesRecord,
    space: ParameterSpace,
    max_delay_s: float,
    friction: bool,
    prior_ratios: tuple[float, float] | None = None,
):
    """The open-loop fit u -> tau_k [and theta_m]; ``prior_ratios`` (j_m/k, b_m/k): a second
    start (a closed loop's design model), taken where it starts with the lower cost."""
    u, y = record.u, record.tau_k
    assert u is not None
    _require_excitation(u, "u", "excite with")
    if float(np.ptp(y)) == 0.0:
        raise NotIdentifiable(
            "tau_k is constant: the record shows no response (is the sensor read?)",
            ("jm", "bm", "k", "delay"),
        )
    rate = record.rate_hz
    n0 = math.ceil(max_delay_s * rate) + 3
    if record.n_samples < n0 + 20:
        raise InvalidData(
            f"{record.source or 'record'}: {record.n_samples} samples, fewer than the "
            f"{n0 + 20} needed with a max delay of {1e3 * max_delay_s:g} ms"
        )
    if "k" in space.fixed:
        k0 = space.fixed["k"]
    else:
        th = record.theta_m - record.theta_m.mean()  # type: ignore[union-attr]
        k0 = float(th @ (y - y.mean())) / float(th @ th) if float(th @ th) > 0 else math.nan
        if not k0 > 0:
            raise NotIdentifiable(
                f"k from theta_m: tau_k/theta_m = {k0:.3g} is not positive (theta_m constant "
                "or of the opposite sign to tau_k; check the sign convention)",
                ("k",),
            )
    chans = [y] + ([record.theta_m] if record.theta_m is not None else [])
    fun = TimeSeriesResidual(
        record, space, n0, [1.0 / max(float(np.std(c)), 1e-300) for c in chans]
    )
    ratios = steiglitz_mcbride(u, y, rate, n0)
    grid = delay_grid(rate, max_delay_s)
    z0, cost0 = best_start(space, fun, ratios, k0, {}, grid)
    if prior_ratios is not None:
        z1, cost1 = best_start(space, fun, prior_ratios, k0, {}, grid)
        if cost1 < cost0:
            z0 = z1
    if z0 is None:
        z0 = multistart(space, fun, k0, {}, max_delay_s)
    lo, hi = bounds(space, z0, max_delay_s)
    res = solve(fun, z0, lo, hi)
    if len(chans) > 1:  # weight the channels by their estimated noise and refit
        fun.weights = [1.0 / max(float(np.sqrt(np.mean(p**2))), 1e-300) for p in fun.parts(res.x)]
        res = solve(fun, res.x, lo, hi)
    if friction:
        return friction_fit(record, space, fun, res, max_delay_s)
    return fun, res, lo, hi


def friction_fit(
    record: TimeSeriesRecord,
    linear_space: ParameterSpace,
    linear: TimeSeriesResidual,
    linear_res: Any,
    max_delay_s: float,
):
    """The Coulomb-friction fit, started from the linear fit and a few trial τ_c."""
    rate = record.rate_hz
    n0 = linear.n0
    assert record.u is not None
    u_rms = max(float(np.std(record.u)), 1e-12)
    y_std = max(float(np.std(record.tau_k)), 1e-12)
    names = linear_space.names + ("tau_c",) + STATE_PARAMETERS
    space = ParameterSpace(
        names,
        tuple(n for n in names if n not in linear_space.fixed),
        linear_space.fixed,
        rate,
        {"tau_c": u_rms, "tau_k0": y_std, "tau_k0_rate": y_std * rate / 10.0},
    )
    fun = TimeSeriesResidual(record, space, n0, list(linear.weights), friction=True)
    v_lin = linear_space.values(linear_res.x)
    # the linear fit's state at the first fitted sample (its free response, no offsets)
    preds, cols, beta = linear.solve_linear(linear_res.x)
    y_lin = preds[0] + beta[1, 0] * cols[1] + beta[2, 0] * cols[2]
    x0 = {"tau_k0": float(y_lin[0]), "tau_k0_rate": float(y_lin[1] - y_lin[0]) * rate}
    best, best_cost = None, math.inf
    for tc in (0.0, 0.003, 0.01, 0.03, 0.1):
        z = space.coords({**v_lin, **x0, "tau_c": tc * u_rms})
        c = float(np.sum(fun(z) ** 2))
        if c < best_cost:
            best, best_cost = z, c
    assert best is not None
    lo, hi = bounds(space, best, max_delay_s)
    res = solve(fun, best, lo, hi)
    if len(fun.channels) > 1:
        fun.weights = [1.0 / max(float(np.sqrt(np.mean(p**2))), 1e-300) for p in fun.parts(res.x)]
        res = solve(fun, res.x, lo, hi)
    fun.calls += linear.calls
    return fun, res, lo, hi


def closed_loop_series_fit(
    record: TimeSeriesRecord,
    space: ParameterSpace,
    controller: Any,
    max_delay_s: float,
    noise: str,
):
    """A closed-loop time series: the prediction-error fit, then (``"output"``) the output error.

    Returns the fit as :func:`_time_series_fit` does, plus a dict of what the
    controller's command showed (saturated samples, its difference from a recorded u).
    """
    td = record.tau_d
    assert td is not None
    _require_excitation(td, "tau_d", "demand")
    u = controller_command(controller, td, record.tau_k)
    tau_max = controller.tau_max
    info: dict[str, Any] = {
        "command_saturated_samples": 0
        if tau_max is None
        else int(np.count_nonzero(np.abs(u) >= tau_max * (1.0 - 1e-12)))
    }
    if record.u is not None:
        peak = max(float(np.max(np.abs(record.u))), 1e-300)
        info["command_mismatch"] = float(np.max(np.abs(u - record.u))) / peak
    # the plant u -> tau_k with the command the controller computed: the one-step predictor
    predictor = replace(record, u=u)
    # the design's model as a second start (ARX on closed-loop data may fail)
    design_ratios = (controller.jm / controller.k, controller.bm / controller.k)
    fun, res, lo, hi = time_series_fit(predictor, space, max_delay_s, False, design_ratios)
    if noise == "output":
        oe = TimeSeriesResidual(
            record, fun.space, fun.n0, list(fun.weights), closed=ClosedLoopModel(controller)
        )
        res = solve(oe, res.x, lo, hi)
        if len(oe.channels) > 1:
            oe.weights = [1.0 / max(float(np.sqrt(np.mean(p**2))), 1e-300) for p in oe.parts(res.x)]
            res = solve(oe, res.x, lo, hi)
        oe.calls += fun.calls
        fun = oe
        # the linear loop must hold: the command it predicts (not the one computed from
        # the noisy log, whose noise the controller did not see) stays below the limit
        v = fun.space.values(res.x)
        assert oe.closed is not None
        sim = oe.closed.time_response(v["jm"], v["bm"], v["k"], v["delay"], td)
        peak = math.inf if sim is None else float(np.max(np.abs(sim[2])))
        info["command_saturated_samples"] = (
            0
            if tau_max is None or sim is None
            else int(np.count_nonzero(np.abs(sim[2]) >= tau_max * (1.0 - 1e-12)))
        )
        if tau_max is not None and peak >= tau_max:
            raise InvalidData(
                f"{record.source or 'record'}: the command of the fitted closed loop reaches "
                f"the controller's limit tau_max = {tau_max:g} N·m (peak {peak:.4g} N·m): "
                "the loop is not linear there, so it cannot be simulated from tau_d "
                "(loop_noise='output', --loop-noise output); fit it with the default "
                "loop_noise='sensor' (the command as clipped) or lower the demand"
            )
    return fun, res, lo, hi, info


def closed_loop_notes(controller: Any, noise: Any, info: dict[str, Any]) -> list[str]:
    out = [
        f"closed loop with the controller of design.json ({controller.rate_hz:g} Hz, "
        f"alpha = {controller.alpha:.6g}), its command computed from tau_d and tau_k from its "
        "reset state; "
        + (
            "residual: the one-step prediction error tau_k - P(z) u (loop_noise='sensor': the "
            "measurement noise is fed back)"
            if noise == "sensor"
            else "residual: the output error of the closed loop simulated from tau_d "
            "(loop_noise='output': the noise is not fed back)"
        )
    ]
    if getattr(controller, "passivity_layer", None) is not None:
        out.append(
            "design.json has a passivity layer: the prediction assumes it stayed inactive "
            "(the command of PREFIX_step, not of PREFIX_step_pc)"
        )
    if info.get("command_saturated_samples"):
        out.append(
            f"the command is at the torque limit in {info['command_saturated_samples']} "
            "samples (the clipped command is what the prediction uses)"
        )
    if info.get("command_mismatch", 0.0) > _COMMAND_MISMATCH_NOTE:
        out.append(
            f"the recorded u differs from the command of design.json's controller by "
            f"{100 * info['command_mismatch']:.3g} % of its peak: is design.json the "
            "controller that ran, started from reset with the record?"
        )
    return out
