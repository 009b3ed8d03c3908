"""Hand-off of the discrete controller to python-control.

:func:`controller_transfers` (the body of
:meth:`~sea_design.discrete.DiscreteControllerDesign.to_control`) writes the
unsaturated controller as ``control.TransferFunction`` s in z with ``dt``,
from the Tustin polynomials in z^-1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .stage import FilterStage

__all__ = ["ControllerTransfers", "controller_transfers"]


@dataclass(frozen=True)
class ControllerTransfers:
    """The unsaturated discrete controller as python-control transfer functions.

    Returned by :meth:`DiscreteControllerDesign.to_control`; every entry is a
    ``control.TransferFunction`` in z with ``dt`` = 1/rate_hz, built from the
    Tustin coefficients in z^-1 (``pd_b/pd_a`` and the stage ``b/a``), not from
    the increment-form ones the step runs.

    Attributes
    ----------
    dt : float
        Sample period, s.
    reference : control.TransferFunction
        u/tau_d = K_r = (1 + C) / (1 - alpha Q).
    measured : control.TransferFunction
        u/tau_meas = -K_y = -(C + alpha (1 + C) Q H_n^-1 / (1 - alpha Q)).
    controller : control.TransferFunction
        Both inputs at once: 1 output (u, N m), 2 inputs (tau_d, tau_meas, N m),
        so that u = reference tau_d + measured tau_meas.
    pd, q, qhinv : control.TransferFunction
        The blocks: C(z) = K_P + K_D s/(tau_f s + 1), Q(z) (the cascade of
        :attr:`~DiscreteControllerDesign.q_stages`) and Q H_n^-1(z).
    dhat : control.TransferFunction
        The disturbance estimate, inputs (tau_d, tau_meas):
        dhat = (Q H_n^-1 tau_meas - Q tau_d) / (1 - alpha Q).
    """

    dt: float
    reference: Any
    measured: Any
    controller: Any
    pd: Any
    q: Any
    qhinv: Any
    dhat: Any


def controller_transfers(design: Any) -> ControllerTransfers:
    """The controller of ``design`` (below the torque limit) as ``control.TransferFunction`` s.

    Linear algebra on the Tustin polynomials in z^-1: with C = p_b/p_a,
    Q = q_n/q_d (the product of the Q stages) and Q H_n^-1 = f_n/f_d,
    K_r = (p_a + p_b) q_d / (p_a (q_d - alpha q_n)) and
    K_y = (p_b h_d l + alpha (p_a + p_b) f_n) / (p_a h_d l), l = q_d - alpha q_n and
    h_d = f_d/q_d (the poles of Q divided out of those of Q H_n^-1).
    The saturation, anti-windup, input guards and the passivity layer are
    not part of it (they act only at the limit or on invalid inputs).

    Expanded polynomials lose accuracy where their roots cluster near z = 1:
    ~1e-10 relative for the Butterworth Q of eq. (15) at 1-2 kHz, ~1e-8 for a
    fourth-order Q in two sections; a synthesized Q of high degree is worse
    (its sections stay available as ``q_stages``).

    Parameters
    ----------
    design : DiscreteControllerDesign
        (Not imported here: :mod:`.design` imports this module.)

    Returns
    -------
    ControllerTransfers
        ``dt`` = 1/rate_hz; ``controller`` maps (tau_d, tau_meas) to u.
    """
    import control

    dt = design.period_s

    def prod(stages: Sequence[FilterStage], which: str) -> np.ndarray:
        out = np.ones(1)
        for st in stages:
            out = np.convolve(out, getattr(st, which))
        return out

    def tf(num: np.ndarray, den: np.ndarray) -> Any:
        # powers of z^-1, padded to one length: the same arrays in descending powers of z
        # (trailing zeros of padded stages dropped first: no pole-zero pairs at z = 0)
        num, den = np.trim_zeros(num, "b"), np.trim_zeros(den, "b")
        num = num if num.size else np.zeros(1)
        n = max(num.size, den.size)
        return control.tf(np.pad(num, (0, n - num.size)), np.pad(den, (0, n - den.size)), dt)

    def add(p: np.ndarray, r: np.ndarray) -> np.ndarray:
        n = max(p.size, r.size)
        return np.pad(p, (0, n - p.size)) + np.pad(r, (0, n - r.size))

    p_b, p_a = np.asarray(design.pd_b, dtype=float), np.asarray(design.pd_a, dtype=float)
    q_n, q_d = prod(design.q_stages, "b"), prod(design.q_stages, "a")
    f_n, f_d = prod(design.qhinv_stages, "b"), prod(design.qhinv_stages, "a")  # f_d: the blocks
    lead = add(q_d, -design.alpha * q_n)  # q_d (1 - alpha Q)
    one_c = add(p_a, p_b)  # p_a (1 + C)
    # Q H_n^-1 has every pole of Q: F/(1 - alpha Q) = f_n q_d/(f_d lead) = f_n/(h_d lead),
    # h_d = f_d/q_d (the pole of H_n^-1). Dividing it out keeps the polynomials short and
    # accurate near z = 1, where their roots cluster (otherwise ~1e-7 lost at DC)
    h_d, q_extra = _deflate(design.qhinv_stages, design.q_stages)
    k_r = tf(np.convolve(one_c, q_d), np.convolve(p_a, lead))
    ky_num = add(
        np.convolve(np.convolve(p_b, h_d), lead),
        design.alpha * np.convolve(np.convolve(one_c, q_extra), f_n),
    )
    ky_den = np.convolve(np.convolve(p_a, h_d), lead)
    k_m = tf(-ky_num, ky_den)
    dhat_y = tf(np.convolve(f_n, q_extra), np.convolve(h_d, lead))
    dhat_d = tf(-q_n, lead)
    ctl = control.tf(
        [[k_r.num[0][0], k_m.num[0][0]]],
        [[k_r.den[0][0], k_m.den[0][0]]],
        dt,
        inputs=["tau_d", "tau_meas"],
        outputs=["u"],
        name="controller",
    )
    dhat = control.tf(
        [[dhat_d.num[0][0], dhat_y.num[0][0]]],
        [[dhat_d.den[0][0], dhat_y.den[0][0]]],
        dt,
        inputs=["tau_d", "tau_meas"],
        outputs=["dhat"],
    )
    return ControllerTransfers(
        dt=dt,
        reference=k_r,
        measured=k_m,
        controller=ctl,
        pd=tf(p_b, p_a),
        q=tf(q_n, q_d),
        qhinv=tf(f_n, f_d),
        dhat=dhat,
    )


def _deflate(
    f_stages: Sequence[FilterStage], q_stages: Sequence[FilterStage]
) -> tuple[np.ndarray, np.ndarray]:
    """(h_d, r) with f_d/q_d = h_d/r, f_d and q_d the products of the stage denominators:
    the poles of Q divided out of those of Q H_n^-1 where they are a factor, else r = q_d.

    Sections carry Q's denominators as they are (the same Tustin arrays): they cancel
    stage by stage; a single stage (direct realization) is divided by polynomial
    division, kept when the remainder is below 1e-10 of the coefficients. Powers of
    z^-1, trailing zeros dropped.
    """

    def trim(a: Sequence[float]) -> np.ndarray:
        return np.trim_zeros(np.asarray(a, dtype=float), "b")

    left = [trim(st.a) for st in q_stages]
    kept: list[np.ndarray] = []
    for st in f_stages:
        a = trim(st.a)
        hit = next(
            (i for i, b in enumerate(left) if b.size == a.size and np.array_equal(a, b)), None
        )
        if hit is None:
            kept.append(a)
        else:
            left.pop(hit)
    f, q = np.ones(1), np.ones(1)
    for a in kept:
        f = np.convolve(f, a)
    for a in left:
        q = np.convolve(q, a)
    if q.size > 1 and f.size >= q.size:
        # as polynomials in z (descending powers): the same arrays, leading coefficient 1
        quot, rem = np.polydiv(f, q)
        if np.max(np.abs(rem), initial=0.0) <= 1e-10 * np.max(np.abs(f)):
            return np.asarray(quot, dtype=float), np.ones(1)
    return f, q
