"""Independent references for the identification tests (not the fitter's model code).

* :func:`simulate_locked` — eq. (1) with the output locked, integrated by
  ``scipy.integrate.solve_ivp`` (DOP853) sample interval by sample interval
  with the held command, many records stacked into one ODE; the delay is a
  shift of the held input in continuous time: y[n] = τ_k(nT − T_d), read off
  the dense output inside the interval. The fitter uses the modified
  z-transform (:func:`sea_design.model.sampled.zoh_plant`) instead.
* :func:`aliased_response` — the sampled transfer of the held, delayed plant
  by the aliasing (Poisson) sum over the continuous H(jω):
  P(e^{jωT}) = (1/T) Σ_m H(jω_m) e^{−jω_m T_d} (1 − e^{−jωT})/(jω_m),
  ω_m = ω + 2πm/T, truncated at |m| ≤ M (error O(1/M²)).
* :func:`excitation` — chirp, multisine, random steps, stepped sines.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["simulate_locked", "aliased_response", "excitation", "random_actuators", "EXCITATIONS"]

EXCITATIONS = ("chirp", "multisine", "steps", "stepped sine")


def simulate_locked(jm, bm, k, delay, u, rate_hz: float) -> np.ndarray:
    """Spring torque τ_k(nT − T_d) of each record, from rest, for the held commands ``u``.

    Parameters
    ----------
    jm, bm, k, delay : array_like, shape (r,)
        Per record (SI).
    u : ndarray, shape (r, n)
        Command u[n] applied over [nT, (n+1)T) before the delay.
    rate_hz : float

    Returns
    -------
    ndarray, shape (r, n)
    """
    jm, bm, k, delay = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (jm, bm, k, delay))
    u = np.atleast_2d(np.asarray(u, dtype=float))
    r, n = u.shape
    period = 1.0 / rate_hz
    whole = np.floor(delay * rate_hz + 1e-12).astype(int)
    frac = delay * rate_hz - whole
    # nT - T_d = (n - N - 1)T + (1 - f)T: inside interval m = n - N - 1 at offset (1 - f)T
    offset = np.where(frac > 1e-12, 1.0 - frac, 1.0) * period
    idx = np.arange(r)
    y = np.zeros((r, n))
    x = np.zeros(2 * r)  # (deflection φ, motor velocity ω_m) of each record

    def rhs(_t, s, um):
        phi, om = s[:r], s[r:]
        return np.concatenate([om, (um - bm * om - k * phi) / jm])

    for m in range(n):
        sol = solve_ivp(
            rhs,
            (0.0, period),
            x,
            method="DOP853",
            rtol=1e-11,
            atol=1e-14,
            dense_output=True,
            args=(u[:, m],),
            first_step=period,
        )
        target = m + whole + 1
        ok = target < n
        phi = sol.sol(offset)[idx, idx]  # record i at its own offset
        y[idx[ok], target[ok]] = k[ok] * phi[ok]
        x = sol.y[:, -1]
    return y


def aliased_response(
    jm: float, bm: float, k: float, delay: float, omega: np.ndarray, rate_hz: float, terms=3000
) -> np.ndarray:
    """u[n] → τ_k(nT − T_d) at e^{jωT} by the aliasing sum (see the module docstring)."""
    period = 1.0 / rate_hz
    w = np.asarray(omega, dtype=float)[:, None]
    m = np.arange(-terms, terms + 1)[None, :]
    wm = w + 2.0 * np.pi * rate_hz * m
    s = 1j * wm
    h = k / (jm * s * s + bm * s + k)
    terms_ = h * np.exp(-s * delay) / s
    hold = 1.0 - np.exp(-1j * w[:, 0] * period)
    return hold * terms_.sum(axis=1) / period


def excitation(kind: str, n: int, rate_hz: float, rng: np.random.Generator) -> np.ndarray:
    """A unit-scale excitation of ``n`` samples."""
    t = np.arange(n) / rate_hz
    if kind == "chirp":
        f1 = rng.uniform(30.0, 60.0)
        return np.sin(2 * np.pi * (0.5 * t + (f1 - 0.5) / (2 * t[-1]) * t**2))
    if kind == "multisine":
        f = np.geomspace(0.5, 50.0, 25)
        ph = rng.uniform(0, 2 * np.pi, f.size)
        return np.sum(np.sin(2 * np.pi * f[:, None] * t + ph[:, None]), axis=0) / 5.0
    if kind == "steps":
        u = np.zeros(n)
        i = 0
        while i < n:
            length = int(rng.integers(10, 80))
            u[i : i + length] = rng.choice([-1.0, 1.0])
            i += length
        return u
    if kind == "stepped sine":
        fs = np.geomspace(1.0, 40.0, 8)
        seg = n // 8
        parts = [np.sin(2 * np.pi * f * t[:seg]) for f in fs]
        return np.concatenate(parts + [np.zeros(n - 8 * seg)])
    raise ValueError(kind)


def random_actuators(count: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """j_m log-uniform in [0.2, 2], f_n in [3, 15] Hz, ζ_n in [0.01, 0.2], T_d in [0.5, 5] ms."""
    jm = 10 ** rng.uniform(-0.7, 0.3, count)
    fn = rng.uniform(3.0, 15.0, count)
    zeta = rng.uniform(0.01, 0.2, count)
    k = jm * (2 * np.pi * fn) ** 2
    return {
        "jm": jm,
        "bm": 2 * zeta * np.sqrt(jm * k),
        "k": k,
        "delay": rng.uniform(0.5e-3, 5e-3, count),
    }
