"""Spring torque of the locked SEA with Coulomb friction: an exact event-driven simulation.

The plant of eq. (1) with the output locked and a Coulomb friction torque
on the motor,

    j_m θ̈ + b_m θ̇ + τ_c sign(θ̇) = u(t − T_d) − k θ,      τ_k = k θ,

with the command held for a sample and delayed by the total delay T_d. The
friction term is a *nonlinear* function of the motor velocity, a state of the
model, so it cannot enter the prediction as a known input:

* the velocity is not measured in a locked-output record (θ_m is the
  deflection; differentiating it, or τ_k, gives a noisy velocity whose sign
  flips at random near every reversal — an errors-in-variables input that
  biases τ_c and b_m towards zero), and
* ``sign(θ̇)`` with the velocity at 0 is not a torque: while the motor
  sticks, friction is whatever balances |u − k θ| ≤ τ_c, which no
  input-signal model reproduces.

So the prediction *simulates* the nonlinear model (a Filippov solution,
stick–slip included). Between the instants where the held, delayed command
changes (twice per sample with a fractional delay) and the velocity
reversals, the dynamics are linear with a constant input, so the state is
propagated exactly by the closed-form matrix exponential of the
2nd-order system; a reversal inside a sub-interval is located in closed form
(underdamped) or by bisection (over/critically damped); at a reversal, and
at every sub-interval start while at rest, the motor sticks when
|u − k θ| ≤ τ_c and otherwise moves towards the net torque. The velocity
cannot reverse twice within one sample when the damped natural frequency is
below the Nyquist frequency (half a period is longer than the sample).

A constant torque offset τ_0 on the motor (a drive bias, gravity) is not a
separate input here: with a linear spring it is exactly a shift of the spring's
zero (θ' = θ + τ_0/k), so it appears as a constant on τ_k (−τ_0) and θ_m
(−τ_0/k), which the fit solves linearly (see :mod:`sea_design.estimation.problem`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["coulomb_torque_prediction"]


def _phi(jm: float, bm: float, k: float, t: float) -> tuple[float, float, float, float]:
    """The state transition e^{A t} of (θ, θ̇), A = [[0, 1], [−k/j_m, −b_m/j_m]]."""
    sig = 0.5 * bm / jm
    wn2 = k / jm
    disc = wn2 - sig * sig
    if disc > 1e-12 * wn2:
        wd = math.sqrt(disc)
        c, s = math.cos(wd * t), math.sin(wd * t) / wd
    elif disc < -1e-12 * wn2:
        mu = math.sqrt(-disc)
        c, s = math.cosh(mu * t), math.sinh(mu * t) / mu
    else:
        c, s = 1.0, t
    e = math.exp(-sig * t)
    return e * (c + s * sig), e * s, -e * s * wn2, e * (c - s * sig)


def _reversal_time(jm: float, bm: float, k: float, e1: float, e2: float, h: float) -> float:
    """First t in (0, h] with θ̇(t) = 0 from the state (e1, e2) about the equilibrium."""
    sig = 0.5 * bm / jm
    wn2 = k / jm
    disc = wn2 - sig * sig
    if disc > 1e-12 * wn2:
        wd = math.sqrt(disc)
        # θ̇ ∝ e2 cos(wd t) - (wn2 e1 + sig e2)/wd sin(wd t) = R cos(wd t + psi)
        psi = math.atan2((wn2 * e1 + sig * e2) / wd, e2)
        phase = (0.5 * math.pi - psi) % math.pi
        if phase <= 0.0:
            phase += math.pi
        return min(phase / wd, h)
    lo, hi = 0.0, h
    sign0 = math.copysign(1.0, e2)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        p = _phi(jm, bm, k, mid)
        if (p[2] * e1 + p[3] * e2) * sign0 > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


def coulomb_torque_prediction(
    jm: float,
    bm: float,
    k: float,
    tau_c: float,
    delay: float,
    u: np.ndarray,
    rate_hz: float,
    tau0: float = 0.0,
    rate0: float = 0.0,
    start: int = 0,
) -> np.ndarray:
    """Spring torque k θ(nT) read at the samples, with Coulomb friction τ_c on the motor.

    Parameters
    ----------
    jm, bm, k : float
        kg·m², N·m·s/rad, N·m/rad.
    tau_c : float
        Coulomb friction torque, N·m (≥ 0).
    delay : float
        Total delay T_d from command to reading, s: u[m] acts on
        [mT + T_d, (m + 1)T + T_d); commands before the record are 0.
    u : ndarray
        Command u[n], N·m.
    rate_hz : float
        Control (hold) rate, Hz.
    tau0, rate0 : float
        State at t = start·T: spring torque k θ (N·m) and its rate k θ̇
        (N·m/s). (0, 0) is rest at the spring's zero.
    start : int
        First sample simulated (the commands before it act only through the
        given state, except those still in the delay line, which are applied).

    Returns
    -------
    ndarray
        τ̂_k[n] = k θ(nT) for n = start … len(u) − 1, N·m.
    """
    u = np.asarray(u, dtype=float)
    n = u.size
    period = 1.0 / rate_hz
    steps = delay * rate_hz
    whole = math.floor(steps + 1e-12)
    frac = steps - whole
    if frac < 1e-12:
        frac = 0.0
    # sub-intervals of a sample: [nT, nT + fT) sees u[n - whole - 1], the rest u[n - whole]
    h1, h2 = frac * period, (1.0 - frac) * period
    phi1 = _phi(jm, bm, k, h1)
    phi2 = _phi(jm, bm, k, h2)
    ul = [0.0] * (whole + 1) + u.tolist()  # ul[m + whole + 1] = u[m]
    out = [0.0] * (n - start)
    th, om = tau0 / k, rate0 / k
    tc = tau_c

    def advance(th: float, om: float, ua: float, h: float) -> tuple[float, float]:
        """The general case: from rest (stick or break away), or a reversal inside."""
        if om == 0.0:
            force = ua - k * th
            if abs(force) <= tc:
                return th, 0.0  # sticks: the force is constant over the sub-interval
            s = 1.0 if force > 0.0 else -1.0
        else:
            s = 1.0 if om > 0.0 else -1.0
        p = _phi(jm, bm, k, h)
        eq = (ua - tc * s) / k
        e1, e2 = th - eq, om
        n2 = p[2] * e1 + p[3] * e2
        if n2 * s > 0.0 or (om == 0.0 and n2 == 0.0):
            return eq + p[0] * e1 + p[1] * e2, n2
        # the velocity reverses inside: stop there, then stick or move the other way
        tr = _reversal_time(jm, bm, k, e1, e2, h)
        q = _phi(jm, bm, k, tr)
        th_r = eq + q[0] * e1 + q[1] * e2
        rest = h - tr
        if rest <= 0.0:
            return th_r, 0.0
        return advance(th_r, 0.0, ua, rest)

    a11, a12, a21, a22 = phi1
    b11, b12, b21, b22 = phi2
    for i in range(start, n):
        out[i - start] = k * th
        # the common case inline: moving, no reversal within the sub-interval
        if h1 > 0.0:
            ua = ul[i]
            if om > 0.0:
                eq = (ua - tc) / k
                e1 = th - eq
                w = a21 * e1 + a22 * om
                if w > 0.0:
                    th, om = eq + a11 * e1 + a12 * om, w
                else:
                    th, om = advance(th, om, ua, h1)
            elif om < 0.0:
                eq = (ua + tc) / k
                e1 = th - eq
                w = a21 * e1 + a22 * om
                if w < 0.0:
                    th, om = eq + a11 * e1 + a12 * om, w
                else:
                    th, om = advance(th, om, ua, h1)
            else:
                th, om = advance(th, om, ua, h1)
        ua = ul[i + 1]
        if om > 0.0:
            eq = (ua - tc) / k
            e1 = th - eq
            w = b21 * e1 + b22 * om
            if w > 0.0:
                th, om = eq + b11 * e1 + b12 * om, w
            else:
                th, om = advance(th, om, ua, h2)
        elif om < 0.0:
            eq = (ua + tc) / k
            e1 = th - eq
            w = b21 * e1 + b22 * om
            if w < 0.0:
                th, om = eq + b11 * e1 + b12 * om, w
            else:
                th, om = advance(th, om, ua, h2)
        else:
            th, om = advance(th, om, ua, h2)
    return np.array(out)
