"""The float estimator of α_max shared by the sweep kernel and the exact path.

Newton on the concave φ(α) = min_x R(x; α), started from an upper bound of α_max
(A/G on a log grid), with R = A − α G the numerator of Re Z in x = ω²
(:mod:`sea_design.passivity.vectorized` explains the method and why no minimum
can be missed). An estimate only: :mod:`.vectorized` and :mod:`.rational`
certify around it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["estimate", "estimate_one", "cubic_min"]

_GRID = np.geomspace(10**-2.5, 10**1.5, 12) ** 2  # x/(ω_c ω_q), log-spaced in ω
_GRID_FLOATS = tuple(float(r) for r in _GRID)
_MAX_NEWTON = 60


def cubic_min(r3, r2, r1, disc=None):
    """The local minimizer x_m > 0 of r3 x³ + r2 x² + r1 x + r0 (r3 ≥ 0) and whether it exists.

    x_m is the larger root of 3 r3 x² + 2 r2 x + r1 (r2 x² + r1 x when r3 = 0),
    computed without cancellation (``disc`` = r2² − 3 r3 r1 if known more accurately).
    """
    with np.errstate(all="ignore"):
        if disc is None:
            disc = r2 * r2 - 3.0 * r3 * r1
        sq = np.sqrt(np.maximum(disc, 0.0))
        big = np.where(r2 < 0, (sq - r2) / (3.0 * r3), -r1 / (r2 + sq))
        lin = -r1 / (2.0 * r2)
        x = np.where(r3 > 0, big, lin)
        has = np.where(r3 > 0, disc > 0, (r3 == 0) & (r2 > 0)) & (x > 0) & np.isfinite(x)
    return np.where(has, x, 0.0), has


def estimate(a, g, scale):
    """(x̂, α̂): Newton on the concave φ(α) = min_x R(x; α) from above (module docstring).

    α̂ = 1 with x̂ = 0 when φ(1) ≥ 0 in floating point (the design looks capped).
    """
    a3, a2, a1, a0 = a
    _, g2, g1, g0 = g
    alpha = np.ones(scale.shape)
    with np.errstate(all="ignore"):
        for r in _GRID:  # an upper bound of α_max: A/G at points with G > 0
            xs = scale * r
            A = ((a3 * xs + a2) * xs + a1) * xs + a0
            G = (g2 * xs + g1) * xs + g0
            alpha = np.where((G > 0) & (A < alpha * G), A / G, alpha)
        x = np.zeros(scale.shape)
        act = np.flatnonzero(np.isfinite(alpha))
        for _ in range(_MAX_NEWTON):
            if not act.size:
                break
            al = alpha[act]
            r3 = a3[act]
            r2, r1, r0 = a2[act] - al * g2[act], a1[act] - al * g1[act], a0[act] - al * g0[act]
            xm, has = cubic_min(r3, r2, r1)
            R = ((r3 * xm + r2) * xm + r1) * xm + r0
            Gm = (g2[act] * xm + g1[act]) * xm + g0[act]
            new = al + R / Gm
            down = has & (R < 0) & (Gm > 0) & (new < al)  # φ(al) < 0: al is above α_max
            alpha[act] = np.where(down, new, al)
            x[act] = np.where(has, xm, x[act])
            act = act[down & (al - new > 2.0**-60 * al)]
    return x, alpha


def _cubic_min_one(r3: float, r2: float, r1: float) -> tuple[float, bool]:
    """:func:`cubic_min` of one cubic, in Python floats (the same IEEE operations)."""
    if r3 > 0:
        disc = r2 * r2 - 3.0 * r3 * r1
        if not disc > 0:
            return 0.0, False
        sq = math.sqrt(disc)
        if r2 < 0:
            x = (sq - r2) / (3.0 * r3)
        else:
            den = r2 + sq
            if den == 0.0:
                return 0.0, False
            x = -r1 / den
    elif r3 == 0 and r2 > 0:
        x = -r1 / (2.0 * r2)
    else:
        return 0.0, False
    return (x, True) if x > 0 and math.isfinite(x) else (0.0, False)


def estimate_one(a: tuple, g: tuple, scale: float) -> tuple[float, float]:
    """:func:`estimate` of one design (coefficients and scale as floats), bit for bit,
    without NumPy's per-call cost on arrays of one element (the exact path's estimate)."""
    a3, a2, a1, a0 = (float(v) for v in a)
    g2, g1, g0 = (float(v) for v in g[1:])
    alpha = 1.0
    for r in _GRID_FLOATS:
        xs = scale * r
        A = ((a3 * xs + a2) * xs + a1) * xs + a0
        G = (g2 * xs + g1) * xs + g0
        if G > 0 and A < alpha * G:
            alpha = A / G
    x = 0.0
    if not math.isfinite(alpha):
        return x, alpha
    for _ in range(_MAX_NEWTON):
        al = alpha
        r2, r1, r0 = a2 - al * g2, a1 - al * g1, a0 - al * g0
        xm, has = _cubic_min_one(a3, r2, r1)
        R = ((a3 * xm + r2) * xm + r1) * xm + r0
        Gm = (g2 * xm + g1) * xm + g0
        down = has and R < 0 and Gm > 0
        new = al + R / Gm if down else al
        down = down and new < al
        if down:
            alpha = new
        if has:
            x = xm
        if not (down and al - new > 2.0**-60 * al):
            break
    return x, alpha
