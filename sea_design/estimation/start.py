"""Start values of a fit: linear estimates of j_m/k and b_m/k, then a grid over the delay.

The output-error cost of a lightly damped resonance has narrow valleys in
the natural frequency, so the local solver needs a start close to it:

* time series: an ARX model (2 poles, a long numerator that covers any
  admissible delay) refined by Steiglitz–McBride iterations (the data
  prefiltered by the current denominator, which removes the noise bias of
  plain ARX), converted to continuous poles through z = e^{sT};
* frequency response: Levy's linear fit H (a s² + b s + 1) ≈ 1 after
  removing a trial delay (plus half a sample for the hold), on a grid of
  trial delays;
* then the delay on a grid of whole samples with the exact cost, refined to
  a tenth of a sample; if no linear estimate exists (unstable or real
  negative poles), local fits from ten natural frequencies across the band.

All linear solves are ordinary least squares (numpy); the nonlinear fits
are :func:`sea_design.estimation.problem.solve`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.signal import lfilter

from .problem import ParameterSpace, bounds, solve

__all__ = [
    "ratios_from_poles",
    "steiglitz_mcbride",
    "levy",
    "delay_grid",
    "best_start",
    "multistart",
]


def ratios_from_poles(a: np.ndarray, rate: float) -> tuple[float, float] | None:
    """(j_m/k, b_m/k) of the 2nd-order system whose ZOH poles are the roots of ``a``.

    None unless both poles are stable and map to a continuous pair with
    positive ω_n² and damping.
    """
    lam = np.roots(a)
    if lam.size != 2 or np.any(np.abs(lam) >= 1.0) or np.any(np.abs(lam) == 0.0):
        return None
    if np.all(np.abs(lam.imag) < 1e-12) and np.any(lam.real <= 0.0):
        return None
    p = np.log(lam.astype(complex)) * rate
    prod, s = float(np.real(p[0] * p[1])), float(np.real(p[0] + p[1]))
    if not (prod > 0 and s < 0):
        return None
    return 1.0 / prod, -s / prod


def steiglitz_mcbride(
    u: np.ndarray, y: np.ndarray, rate: float, lags: int, iterations: int = 10
) -> tuple[float, float] | None:
    """(j_m/k, b_m/k) from ARX + Steiglitz–McBride prefiltering, or None.

    Parameters
    ----------
    u, y : ndarray
        Command and spring torque (means removed here).
    rate : float
        Hz.
    lags : int
        Numerator taps u[n−1] … u[n−lags] (longer than the largest delay).
    """
    u = u - u.mean()
    y = y - y.mean()
    a = np.array([1.0])
    best = None
    for _ in range(iterations):
        yf, uf = lfilter([1.0], a, y), lfilter([1.0], a, u)
        n = yf.size
        cols = [-yf[lags - 1 : n - 1], -yf[lags - 2 : n - 2]]
        cols += [uf[lags - j : n - j] for j in range(1, lags + 1)]
        x = np.column_stack(cols)
        th = np.linalg.lstsq(x.T @ x, x.T @ yf[lags:], rcond=None)[0]
        a_new = np.array([1.0, th[0], th[1]])
        ratios = ratios_from_poles(a_new, rate)
        if ratios is None:
            break
        best, a = ratios, a_new
    return best


def levy(h: np.ndarray, omega: np.ndarray) -> tuple[float, float] | None:
    """(a, b) = (j_m/k, b_m/k) with h (a s² + b s + 1) ≈ 1 (Levy's linear fit), or None."""
    s = 1j * omega
    m = np.column_stack([h * s * s, h * s])
    rhs = 1.0 - h
    x = np.linalg.lstsq(
        np.vstack([m.real, m.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None
    )[0]
    a, b = float(x[0]), float(x[1])
    return (a, b) if a > 0 and b > 0 else None


def delay_grid(rate: float, max_delay_s: float, step: float = 1.0) -> np.ndarray:
    """Trial delays 0, step, 2 step, … samples up to ``max_delay_s``, s."""
    return np.arange(0.0, max_delay_s * rate + 1e-9, step) / rate


def best_start(
    space: ParameterSpace,
    fun: Any,
    ratios: tuple[float, float] | None,
    k0: float,
    extra: dict[str, float],
    grid: np.ndarray,
) -> tuple[np.ndarray | None, float]:
    """The coordinates with the least cost over the delay grid, refined ±1 step by 0.2 steps.

    Returns (z, cost); (None, inf) when ``ratios`` is None.
    """
    if ratios is None:
        return None, math.inf

    def best_of(delays: np.ndarray) -> tuple[Any, float, float]:
        best, best_cost, best_d = None, math.inf, 0.0
        for d in delays:
            v = {"jm": ratios[0] * k0, "bm": ratios[1] * k0, "k": k0, "delay": float(d)}
            z = space.coords({**v, **extra, **space.fixed})
            c = float(np.sum(fun(z) ** 2))
            if c < best_cost:
                best, best_cost, best_d = z, c, float(d)
        return best, best_cost, best_d

    z, cost, d = best_of(grid)
    if grid.size > 1:
        step = float(grid[1] - grid[0])
        fine = np.clip(d + step * np.linspace(-1.0, 1.0, 11), grid[0], grid[-1])
        z2, cost2, _ = best_of(fine)
        if cost2 < cost:
            z, cost = z2, cost2
    return z, cost


def multistart(
    space: ParameterSpace, fun: Any, k0: float, extra: dict[str, float], max_delay_s: float
) -> np.ndarray:
    """The best of local fits from ten natural frequencies 0.5 Hz … rate/20 (ζ = 0.3)."""
    best, best_cost = None, math.inf
    for fn in np.geomspace(0.5, space.rate / 20.0, 10):
        wn = 2.0 * math.pi * fn
        grid = delay_grid(space.rate, max_delay_s)
        z0 = best_start(space, fun, (1.0 / wn**2, 0.6 / wn), k0, extra, grid)[0]
        assert z0 is not None
        lo, hi = bounds(space, z0, max_delay_s)
        res = solve(fun, z0, lo, hi)
        if res.cost < best_cost:
            best, best_cost = res.x, res.cost
    assert best is not None
    return best
