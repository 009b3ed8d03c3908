"""Can single precision run this controller? Coefficient and arithmetic error of the realization.

The step runs every cascade (Q, Q H_n^-1, the PD) in the transposed direct
form II of the increment operator d = z - 1 (:func:`~.bilinear.tustin_delta`):
y = b0 x + s0, then s_i <- s_i + (b_{i+1} x - a_{i+1} y + s_{i+1}). Two
things limit a ``float`` build:

* **coefficients** (:func:`float_coefficient_error`): the relative change of
  each cascade's response on the unit circle, DC included, when its
  coefficients are rounded to single precision;
* **arithmetic** (:func:`float_roundoff_error`): every state update rounds
  to a relative 2^-24 of the new state. The steady-state (DC) output error
  of a cascade if every rounding had the same sign is estimated from the
  realization, sum_i |x_i| |G_i| (x_i the DC state per unit input, G_i the DC
  gain from an error injected in state i to the stage output), relative to
  the stage's largest gain, summed over the stages. In powers of z^-1 it grows
  like (rate / f_pole)^2, in the increment form like rate / f_pole. It is a
  worst case: the closed-loop torque errors measured with the float build are
  10 to 200 times smaller (docs/c_export.md), because rounding errors are not
  all of one sign and the feedback removes most of a cascade's DC error.

:data:`FLOAT_MAX_ERROR` bounds the coefficient error, :data:`FLOAT_MAX_ROUNDOFF` the
arithmetic estimate; :func:`float_precision_report` gives the numbers and the reason of a refusal
(``sea_design.export.render.check_precision``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

__all__ = [
    "FLOAT_MAX_ERROR",
    "FLOAT_MAX_ROUNDOFF",
    "FLOAT_UNIT_ROUNDOFF",
    "float_coefficient_error",
    "float_roundoff_error",
    "float_precision_report",
    "C_NUMBER_RANGES",
    "c_literal_problem",
]

#: Largest relative response change of a cascade from rounding its
#: coefficients to single precision accepted for a ``float`` realization.
FLOAT_MAX_ERROR = 1e-3
#: Largest estimated relative DC error of a cascade from float arithmetic
#: (:func:`float_roundoff_error`, a same-sign worst case: the measured
#: closed-loop torque errors are 10 to 200 times smaller, docs/c_export.md).
FLOAT_MAX_ROUNDOFF = 1e-2
#: Unit roundoff of IEEE single precision, 2^-24.
FLOAT_UNIT_ROUNDOFF = 2.0**-24

Form = Literal["delta", "z"]

#: (smallest normal, largest finite) magnitude of each C scalar type of the export: a
#: nonzero number written into the C must lie in this range (:func:`c_literal_problem`).
C_NUMBER_RANGES: dict[str, tuple[float, float]] = {
    "double": (2.0**-1022, float(np.finfo(np.float64).max)),
    "float": (2.0**-126, float(np.finfo(np.float32).max)),
}


def c_literal_problem(value: float, precision: str) -> str | None:
    """Why ``value`` cannot be a C literal of ``precision`` ("double"/"float"), or None.

    A literal must be finite and either exactly 0 or of a magnitude in the
    normal range of the type (:data:`C_NUMBER_RANGES`): a larger one is
    infinite (``-Werror=overflow``), a smaller one a subnormal or 0, which
    silently changes what the number means (a torque limit of 0, a
    tolerance whose reciprocal is infinite).

    Examples
    --------
    >>> c_literal_problem(1e-300, "float")
    'below the smallest normal float 1.17549e-38 (it would become 0 or a subnormal)'
    >>> c_literal_problem(1e-300, "double") is None
    True
    """
    lo, hi = C_NUMBER_RANGES[precision]
    x = float(value)
    if not math.isfinite(x):
        return f"not a finite {precision}"
    if abs(x) > hi:
        return f"above the largest {precision} {hi:.6g} (it would be infinite)"
    if x != 0.0 and abs(x) < lo:
        return f"below the smallest normal {precision} {lo:.6g} (it would become 0 or a subnormal)"
    return None


def _cascades(design: Any, form: Form) -> list[tuple[str, list[tuple[np.ndarray, np.ndarray]]]]:
    def coeffs(st: Any) -> tuple[np.ndarray, np.ndarray]:
        if form == "delta":
            return np.asarray(st.delta_b, float), np.asarray(st.delta_a, float)
        return np.asarray(st.b, float), np.asarray(st.a, float)

    pd = (
        (np.asarray(design.pd_delta_b, float), np.asarray(design.pd_delta_a, float))
        if form == "delta"
        else (np.asarray(design.pd_b, float), np.asarray(design.pd_a, float))
    )
    return [
        ("Q", [coeffs(s) for s in design.q_stages]),
        ("Q H_n^-1", [coeffs(s) for s in design.qhinv_stages]),
        ("PD", [pd]),
    ]


def _response(
    stages: Sequence[tuple[np.ndarray, np.ndarray]], z: np.ndarray, form: Form, single: bool
) -> np.ndarray:
    var = z - 1.0 if form == "delta" else z
    h = np.ones_like(z)
    for b, a in stages:
        n = a.size
        while n > 1 and a[n - 1] == 0.0 and b[n - 1] == 0.0:  # padding of a lower-order stage
            n -= 1
        b, a = b[:n], a[:n]
        if single:
            b = b.astype(np.float32).astype(float)
            a = a.astype(np.float32).astype(float)
        # sum c_i v^-i = v^-n sum c_i v^(n-i): evaluate in positive powers (v = 0 allowed)
        h = h * np.polyval(b, var) / np.polyval(a, var)
    return h


def float_coefficient_error(design: Any, form: Form = "delta") -> float:
    """Largest relative response change of a cascade when its coefficients are rounded to float.

    max over z = e^{jωT} (ω from 0, i.e. DC, up to 0.45 × the rate) of
    |H_float − H_double| / max |H_double|, over Q, Q H_n^-1 and the PD (–).

    Parameters
    ----------
    design : DiscreteControllerDesign
    form : {"delta", "z"}
        The realization the step runs (increment form) or the z^-1 polynomials.
    """
    f = np.concatenate([[0.0], np.geomspace(1e-3, 0.45 * design.rate_hz, 2000)])
    z = np.exp(2j * np.pi * f / design.rate_hz)
    err = 0.0
    for _, stages in _cascades(design, form):
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            h64 = _response(stages, z, form, False)
            h32 = _response(stages, z, form, True)
            e = float(np.max(np.abs(h32 - h64)) / np.max(np.abs(h64)))
        err = max(err, e) if math.isfinite(e) else math.inf  # a pole rounded onto z = 1
    return err


def _stage_roundoff(b: np.ndarray, a: np.ndarray, form: Form, peak: float) -> float:
    """DC output error per unit input of one stage from rounding its state updates (-)."""
    n = a.size - 1
    while n > 0 and a[n] == 0.0 and b[n] == 0.0:  # padding of a lower-order stage
        n -= 1
    b, a = b[: n + 1], a[: n + 1]
    if n == 0:
        return FLOAT_UNIT_ROUNDOFF
    # state space of y = b0 x + s0; next s_i = [s_i +] b_{i+1} x - a_{i+1} y + s_{i+1}
    a_mat = np.zeros((n, n))
    a_mat[:, 0] = -a[1:]
    a_mat[np.arange(n - 1), np.arange(1, n)] = 1.0
    bvec = b[1:] - a[1:] * b[0]
    # DC: (I - A) x = B with A = I + a_mat (increment form) or A = a_mat (z form)
    lhs = -a_mat if form == "delta" else np.eye(n) - a_mat
    try:
        x = np.linalg.solve(lhs, bvec)
        g = np.linalg.solve(lhs.T, np.eye(n)[0])  # row C (I - A)^-1
    except np.linalg.LinAlgError:
        return math.inf
    y = b[0] + x[0]
    if form == "delta":
        mags = np.abs(x)  # rounding of s_i + increment: relative to the new state
    else:  # rounding of the three-term sum b x - a y + s_{i+1}
        nxt = np.append(np.abs(x[1:]), 0.0)
        mags = np.abs(b[1:]) + np.abs(a[1:] * y) + nxt
    return FLOAT_UNIT_ROUNDOFF * (1.0 + float(np.sum(mags * np.abs(g))) / peak)


def float_roundoff_error(design: Any, form: Form = "delta") -> float:
    """Estimated relative DC output error of the cascades from single-precision arithmetic (–).

    For each cascade the stages' errors add (each relative to the cascade's
    largest gain on the unit circle); the largest cascade is returned. See the
    module docstring for the model.
    """
    f = np.concatenate([[0.0], np.geomspace(1e-3, 0.45 * design.rate_hz, 400)])
    z = np.exp(2j * np.pi * f / design.rate_hz)
    worst = 0.0
    for _, stages in _cascades(design, form):
        total = 0.0
        for b, a in stages:
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                peak = float(np.max(np.abs(_response([(b, a)], z, form, False))))
            if not (math.isfinite(peak) and peak > 0):
                return math.inf
            total += _stage_roundoff(b, a, form, peak)
        worst = max(worst, total)
    return worst


def float_precision_report(design: Any) -> dict[str, Any]:
    """The float error figures of the realization (and of the z^-1 form, for comparison).

    Returns
    -------
    dict
        ``coefficient_error`` and ``roundoff_error`` (all cascades, the
        increment form the step runs), ``z_form_coefficient_error``,
        ``z_form_roundoff_error`` (the z^-1 polynomials, for comparison),
        ``limit`` (:data:`FLOAT_MAX_ERROR`), ``roundoff_limit``
        (:data:`FLOAT_MAX_ROUNDOFF`), ``ok`` and ``reason`` (None when ok).
    """
    coef, arith = float_coefficient_error(design), float_roundoff_error(design)
    ok = coef <= FLOAT_MAX_ERROR and arith <= FLOAT_MAX_ROUNDOFF
    reason = None
    if not ok:
        which = (
            "rounding the coefficients to float changes a cascade by up to "
            f"{coef:.3g} (relative, limit {FLOAT_MAX_ERROR:g})"
            if not coef <= FLOAT_MAX_ERROR
            else "float arithmetic gives an estimated (worst-case) DC error of up to "
            f"{arith:.3g} (relative, limit {FLOAT_MAX_ROUNDOFF:g})"
        )
        reason = (
            f"single precision cannot represent this controller at {design.rate_hz:g} Hz: {which}"
        )
    return {
        "coefficient_error": coef,
        "roundoff_error": arith,
        "z_form_coefficient_error": float_coefficient_error(design, "z"),
        "z_form_roundoff_error": float_roundoff_error(design, "z"),
        "limit": FLOAT_MAX_ERROR,
        "roundoff_limit": FLOAT_MAX_ROUNDOFF,
        "ok": ok,
        "reason": reason,
    }
