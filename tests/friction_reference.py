"""An independent simulator of the locked SEA with Coulomb friction and a torque offset.

Written apart from the fitter (it imports nothing of ``sea_design``): the
fitter propagates the state with closed-form matrix exponentials and finds
velocity reversals in closed form (``sea_design.estimation.friction``); this
reference integrates

    j_m θ̈ + b_m θ̇ + τ_c sign(θ̇) + τ_0 = u(t − T_i) − k θ,   θ_load = 0,

numerically with classical RK4 (fixed sub-steps between the instants where the
held, delayed command changes), locates a reversal of θ̇ inside a sub-step by
bisection on the length of the RK4 step, and applies the stick condition
|u − τ_0 − k θ| ≤ τ_c there and whenever the motor is at rest. The input
delay T_i (fractional) and an output delay T_o of whole samples are kept
apart (the fitter only knows their sum): τ_k[n] = k θ(nT − T_o).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

__all__ = ["simulate_friction"]


def _rk4(th, om, h, force, jm, bm, k, fr):
    def acc(t_, o_):
        return (force - k * t_ - bm * o_ - fr) / jm

    k1t, k1o = om, acc(th, om)
    k2t, k2o = om + 0.5 * h * k1o, acc(th + 0.5 * h * k1t, om + 0.5 * h * k1o)
    k3t, k3o = om + 0.5 * h * k2o, acc(th + 0.5 * h * k2t, om + 0.5 * h * k2o)
    k4t, k4o = om + h * k3o, acc(th + h * k3t, om + h * k3o)
    return (
        th + h / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t),
        om + h / 6.0 * (k1o + 2 * k2o + 2 * k3o + k4o),
    )


def _segment(th, om, length, force, jm, bm, k, tau_c, substeps):
    """Integrate over ``length`` s with the constant net input ``force`` (u − τ_0)."""
    h = length / substeps
    left = length
    while left > 1e-15 * length:
        step = min(h, left)
        if om == 0.0:
            net = force - k * th
            if abs(net) <= tau_c:
                return th, 0.0  # stuck until the input changes
            s = math.copysign(1.0, net)
        else:
            s = math.copysign(1.0, om)
        t1, o1 = _rk4(th, om, step, force, jm, bm, k, tau_c * s)
        if o1 * s > 0.0:
            th, om = t1, o1
            left -= step
            continue
        # the velocity reaches 0 inside the step: bisect on the RK4 step length
        lo, hi = 0.0, step
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if _rk4(th, om, mid, force, jm, bm, k, tau_c * s)[1] * s > 0.0:
                lo = mid
            else:
                hi = mid
        th = _rk4(th, om, hi, force, jm, bm, k, tau_c * s)[0]
        om = 0.0
        left -= hi
    return th, om


def simulate_friction(
    jm: float,
    bm: float,
    k: float,
    tau_c: float,
    tau_0: float,
    t_in: float,
    n_out: int,
    u: np.ndarray,
    rate_hz: float,
    substeps: int = 4,
) -> tuple[np.ndarray, np.ndarray]:
    """τ_k[n] = k θ(nT − T_o) and θ(nT − T_o) from rest at θ = 0, for the held command ``u``.

    Parameters
    ----------
    jm, bm, k : float
        kg·m², N·m·s/rad, N·m/rad.
    tau_c, tau_0 : float
        Coulomb friction (≥ 0) and a constant torque on the motor, N·m.
    t_in : float
        Input delay T_i, s: u[m] acts on [mT + T_i, (m + 1)T + T_i).
    n_out : int
        Output delay T_o in whole samples.
    u : ndarray
        Commands (0 before the record).
    rate_hz : float
    substeps : int
        RK4 steps per stretch of constant input.

    Returns
    -------
    tau_k, theta : ndarray
    """
    period = 1.0 / rate_hz
    n = u.size
    # the instants where the applied input changes, and the sample instants
    edges = sorted(set([i * period for i in range(n + 1)] + [m * period + t_in for m in range(n)]))
    theta_at = np.zeros(n)
    th, om = 0.0, 0.0
    sample = 0
    for a, b in itertools.pairwise(edges):
        while sample < n and sample * period <= a + 1e-15:
            theta_at[sample] = th
            sample += 1
        if b - a <= 1e-15:
            continue
        m = math.floor((0.5 * (a + b) - t_in) / period)  # the command acting on (a, b)
        ua = float(u[m]) if 0 <= m < n else 0.0
        th, om = _segment(th, om, b - a, ua - tau_0, jm, bm, k, tau_c, substeps)
    while sample < n:
        theta_at[sample] = th
        sample += 1
    theta = np.concatenate([np.zeros(n_out), theta_at[: n - n_out]])
    return k * theta, theta
