"""Independent reference models for the tests, written from the paper's equations.

They use plain complex arithmetic and share no code with the package, so the
tests that compare against them can fail.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "zc_nominal",
    "delta_h",
    "q_of",
    "butterworth",
    "simulate_locked_rk4",
    "impulse_metrics",
]


def zc_nominal(act, g, w):
    """Eq. (5) with T = 0, N·m·s/rad."""
    s = 1j * np.asarray(w, float)
    return (
        act.k
        * (act.jm * s + act.bm)
        / (act.jm * s * s + (act.bm + act.k * g.kd) * s + act.k * (1.0 + g.kp))
    )


def delta_h(act, g, w):
    """Δ_H with e^{-sT_o} H_c = H_n (1 + Δ_H), H_c of eq. (4) with the delays."""
    s = 1j * np.asarray(w, float)
    pd = g.kp + g.kd * s
    hc = (
        act.k
        * np.exp(-s * act.ti)
        * (1.0 + pd)
        / (act.jm * s * s + act.bm * s + act.k * (1.0 + np.exp(-s * (act.ti + act.to)) * pd))
    )
    hn = act.k * (1.0 + pd) / (act.jm * s * s + (act.bm + act.k * g.kd) * s + act.k * (1.0 + g.kp))
    return np.exp(-s * act.to) * hc / hn - 1.0


def q_of(num, den, w):
    """A rational Q(jω) from coefficient arrays (highest power first, s in rad/s)."""
    s = 1j * np.asarray(w, float)
    return np.polyval(num, s) / np.polyval(den, s)


def butterworth(w, wq_hz=10.0):
    """Eq. (15): the Butterworth Q at cutoff ``wq_hz``."""
    s = 1j * np.asarray(w, float)
    wq = 2.0 * math.pi * wq_hz
    return wq * wq / (s * s + math.sqrt(2.0) * wq * s + wq * wq)


# ---------------------------------------------------------------------------
# The implemented loop, simulated independently: RK4 on eq. (1) with the output
# locked, the zero-order hold and the delays as switch instants on a fine grid
# ---------------------------------------------------------------------------
def simulate_locked_rk4(act, controller, tau_desired, rate_hz, substeps=20):
    """Closed loop of ``controller`` (``step(tau_d, y) -> u``) and the locked SEA.

    The motor obeys j_m θ̈ = u(t − T_i) − b_m θ̇ − k θ (τ_k = k θ), integrated by
    classical RK4 with ``substeps`` steps per sample; the command u[n] is held
    over [nT + T_i, (n + 1)T + T_i) and the controller reads y[n] = τ_k(nT − T_o).
    T_i and T_o must be whole multiples of T/substeps (fractional delays included).
    Returns (τ_k at t = nT, the commands u[n]).
    """
    tau_d = np.asarray(tau_desired, dtype=float)
    n = tau_d.size
    m = int(substeps)
    h = 1.0 / (rate_hz * m)
    mi = round(act.ti * rate_hz * m)
    mo = round(act.to * rate_hz * m)
    if abs(mi * h - act.ti) > 1e-12 or abs(mo * h - act.to) > 1e-12:
        raise ValueError("delays must be multiples of the substep")
    jm, bm, k = act.jm, act.bm, act.k
    total = n * m + 1
    th = np.zeros(total)  # motor angle on the fine grid (θ_l = 0)
    x0, x1 = 0.0, 0.0
    u_fine = np.zeros(total + mi + m)  # motor torque over fine step i (held)
    cmds = np.zeros(n)
    controller.reset()

    def f(a, b, u):
        return b, (u - bm * b - k * a) / jm

    for s in range(n):
        i0 = s * m
        j = i0 - mo
        y = k * th[j] if j >= 0 else 0.0
        u = float(controller.step(tau_d[s], y))
        cmds[s] = u
        u_fine[i0 + mi : i0 + mi + m] = u
        for i in range(i0, i0 + m):
            uu = u_fine[i]
            k1 = f(x0, x1, uu)
            k2 = f(x0 + 0.5 * h * k1[0], x1 + 0.5 * h * k1[1], uu)
            k3 = f(x0 + 0.5 * h * k2[0], x1 + 0.5 * h * k2[1], uu)
            k4 = f(x0 + h * k3[0], x1 + h * k3[1], uu)
            x0 += h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            x1 += h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            th[i + 1] = x0
    return k * th[: n * m : m], cmds


def impulse_metrics(h, rate_hz):
    """Bandwidth (Hz) and peak (dB re DC) of the DTFT of an impulse response ``h``.

    H(e^{jωT}) = Σ h[n] e^{−jωnT}: on a zero-padded FFT grid (resolution
    rate/2^18) to bracket the first −3 dB crossing and the maximum, then by
    direct sums: bisection for the crossing, golden-section search for the peak.
    """
    h = np.asarray(h, dtype=float)
    n = np.arange(h.size)

    def mag(f):
        return abs(np.dot(np.exp(-2j * np.pi * f * n / rate_hz), h))

    dc = abs(float(np.sum(h)))
    nfft = 1 << 18
    m = np.abs(np.fft.rfft(h, nfft)) / dc
    f = np.fft.rfftfreq(nfft, 1.0 / rate_hz)
    level = 1.0 / math.sqrt(2.0)
    i = int(np.argmax(m < level))
    lo, hi = f[i - 1], f[i]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mag(mid) / dc >= level else (lo, mid)
    bw = 0.5 * (lo + hi)
    j = int(np.argmax(m))
    a, b = f[max(j - 1, 0)], f[min(j + 1, f.size - 1)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        c, d = b - g * (b - a), a + g * (b - a)
        if mag(c) > mag(d):
            b = d
        else:
            a = c
    peak = max(float(m[j]), mag(0.5 * (a + b)) / dc)
    return bw, 20.0 * math.log10(peak)
