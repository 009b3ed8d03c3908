"""Vectorized corrected tuning: many designs at once (for sweeps).

ω_c solves the quartic residual r of eq. (13) (generated), by Newton's method
started to the right of the root: r is convex in ω_c > 0, so the iterates
decrease monotonically onto the largest root, which is the admissible one.
Each point iterates until its own step stops making progress and is then
frozen, so its result does not depend on the other points of the call.

K_D ≥ 0 ⇔ ω_c ≥ σ_n/ζ_d (the floor). The largest root lies at or above the
floor iff r(floor) ≤ 0: when r(floor) > 0 the floor is right of the minimum of
the convex r (left of it, ζ⁴ r(floor) = s⁴ + (2ζ² − 4ζ⁴)s² − ζ⁴ < 0 with
s = σ_n/ω_d, because then s² < 2ζ⁴ − ζ² and this convex function of s² is
negative at both ends of [0, 2ζ⁴ − ζ²]), so every root is below it. The sign
of r(floor) is decided with rigorous error bounds and, where they cannot
decide, in exact rational arithmetic; a feasible ω_c is then raised to the
floor if Newton ended an ulp below it (so ζ_d ω_c ≥ σ_n holds exactly).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._generated import formulas as gen
from ..numerics.errbound import ErrorBounded as EB
from ..numerics.exact import q

__all__ = ["PDDesignArrays", "corrected_omega_c", "tune_pd_arrays"]


@dataclass(frozen=True)
class PDDesignArrays:
    """Broadcast arrays of designs.

    Attributes
    ----------
    omega_c : ndarray
        rad/s; NaN where the demand needs K_D < 0.
    kp, kd : ndarray
        Gains (NaN where ``omega_c`` is NaN).
    feasible_kd : ndarray of bool
        K_D ≥ 0 reachable.
    feasible : ndarray of bool
        K_D ≥ 0 and K_P > 0.
    """

    omega_c: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    feasible_kd: np.ndarray
    feasible: np.ndarray


def _floor_feasible(wd, zd, sg, floor, e2, e1, e0) -> np.ndarray:
    """r(σ_n/ζ_d) ≤ 0, decided exactly.

    P = ω_d⁴ r(floor) = f⁴ + e2 f² + e1 f + e0 in floats first: its rounding error
    is below 40 u M, M = f⁴ + |e2| f² + |e1| f + |e0| + ω_d⁴ + 8 ω_d² σ_n² (each of the
    < 20 roundings on the way to a monomial, floor and coefficients included, adds
    at most u relative to that monomial's magnitude), so |P| > 2⁻⁴⁰ M decides the
    sign. The rest: rigorous error bounds, then exact rationals.
    """
    f2 = floor * floor
    val = ((f2 + e2) * floor + e1) * floor + e0
    mag = f2 * f2 + np.abs(e2) * f2 + np.abs(e1) * floor + np.abs(e0) + wd**4 + 8 * (wd * sg) ** 2
    clear = np.isfinite(val) & np.isfinite(mag) & (mag > 2.0**-900) & (np.abs(val) > 2.0**-40 * mag)
    feasible = clear & (val < 0)
    idx = np.flatnonzero(~clear & np.isfinite(floor) & (floor > 0))
    if not idx.size:
        return feasible
    coeffs = gen.bandwidth_quartic_coeffs_omega_c(EB(wd[idx]), EB(zd[idx]), EB(sg[idx]))
    x = EB.rounded(floor[idx])  # the exact quotient σ_n/ζ_d
    p = EB(np.zeros(idx.size))
    for c in coeffs:
        p = p * x + c
    feasible[idx] = p.hi < 0
    for i in idx[~(p.hi < 0) & ~(p.lo > 0)]:
        W, Z, S = q(float(wd[i])), q(float(zd[i])), q(float(sg[i]))
        exact = gen.bandwidth_quartic_coeffs_omega_c(W, Z, S)
        f = S / Z
        feasible[i] = sum(c * f ** (4 - j) for j, c in enumerate(exact)) <= 0
    return feasible


def _raise_to_floor(w, zd, sg) -> np.ndarray:
    """w, raised where ζ_d·w < σ_n exactly to the least float with ζ_d·w ≥ σ_n."""
    with np.errstate(all="ignore"):
        # elsewhere ζ_d·w ≥ σ_n holds exactly (a margin of 2^-50 covers the roundings)
        near = np.isfinite(w) & ((zd * w <= sg * (1 + 2.0**-50)) | (sg < 2.0**-1000))
    for i in np.flatnonzero(near):
        z, s = q(float(zd[i])), q(float(sg[i]))
        wi = float(s / z)  # the quotient, rounded: at most one ulp from the least float
        for _ in range(4):
            if z * q(wi) >= s:
                break
            wi = float(np.nextafter(wi, np.inf))
        w[i] = max(w[i], wi)
    return w


def corrected_omega_c(
    omega_d, zeta_d, sigma_n, *, max_iter: int = 100
) -> tuple[np.ndarray, np.ndarray]:
    """ω_c of the corrected tuning for arrays of ω_d (rad/s), ζ_d, σ_n = b_m/(2 j_m) (1/s).

    Returns ``(omega_c, feasible_kd)``: ``feasible_kd`` is exact for the rational
    values of the floats (see the module docstring); where it holds,
    ζ_d ω_c ≥ σ_n exactly (K_D ≥ 0); ω_c is NaN where the demand needs K_D < 0.
    """
    arrs = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (omega_d, zeta_d, sigma_n)))
    shape = arrs[0].shape
    wd, zd, sg = (np.ascontiguousarray(a).ravel() for a in arrs)
    with np.errstate(all="ignore"):
        floor = sg / zd  # K_D = 0
        _, _, e2, e1, e0 = (
            np.broadcast_to(v, wd.shape) for v in gen.bandwidth_quartic_coeffs_omega_c(wd, zd, sg)
        )
        feasible_kd = _floor_feasible(wd, zd, sg, floor, e2, e1, e0)
        # Start right of the largest root: the naive ω_c (eq. 9) when the residual
        # is positive and increasing there (δ_ζ ≥ 0 only raises the bandwidth),
        # else the bound u <= max(2^(1/4), (32 ζ s)^(1/3)) that every root
        # u = ω_c/ω_d obeys.
        naive = wd / gen.bandwidth_naive(1.0, zd)
        n2 = naive * naive
        right = ((((n2 + e2) * naive + e1) * naive + e0) > 0) & (
            ((4.0 * n2 + 2.0 * e2) * naive + e1) > 0
        )
        u = 1.01 * np.maximum(2.0**0.25, np.cbrt(32.0 * zd * (sg / wd))) + 1e-12
        w = np.where(feasible_kd, np.where(right, naive, u * wd), np.nan)
        # Newton on the division-free quartic ω_d⁴ r = ω_c⁴ + e2 ω_c² + e1 ω_c + e0; each
        # point stops when its step no longer decreases it (whole arrays while most
        # points iterate, then only the active ones: the same arithmetic per point)
        act, it = feasible_kd.copy(), 0
        while it < max_iter and 2 * np.count_nonzero(act) > act.size:
            w2 = w * w
            step = (((w2 + e2) * w + e1) * w + e0) / ((4.0 * w2 + 2.0 * e2) * w + e1)
            new = w - step
            down = act & (new < w)  # from the right the exact iterates decrease
            np.copyto(w, new, where=down)
            act = down & (step > 4e-16 * new)
            it += 1
        idx = np.flatnonzero(act)
        for _ in range(max_iter - it):
            if not idx.size:
                break
            wa, c2, c1 = w[idx], e2[idx], e1[idx]
            w2 = wa * wa
            step = (((w2 + c2) * wa + c1) * wa + e0[idx]) / ((4.0 * w2 + 2.0 * c2) * wa + c1)
            new = wa - step
            down = new < wa
            w[idx] = np.where(down, new, wa)
            idx = idx[down & (step > 4e-16 * new)]
    w = _raise_to_floor(w, zd, sg)
    return w.reshape(shape), feasible_kd.reshape(shape)


def tune_pd_arrays(jm, bm, k, bandwidth_hz, damping) -> PDDesignArrays:
    """Corrected gains for broadcast arrays of actuators and demands (SI, Hz).

    Examples
    --------
    >>> import numpy as np
    >>> import sea_design as sd
    >>> a = sd.tune_pd_arrays(0.9851, 1.9702, 1534.0, np.array([20.0, 30.0]), np.array([0.7, 1.0]))
    >>> np.round(a.kp, 4)
    array([1.5156, 2.8272])
    """
    jm, bm, k, fd, zd = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (jm, bm, k, bandwidth_hz, damping))
    )
    wc, fkd = corrected_omega_c(2.0 * np.pi * fd, zd, bm / (2.0 * jm))
    kp = wc * wc * jm / k - 1.0
    kd = (2.0 * zd * wc * jm - bm) / k
    return PDDesignArrays(omega_c=wc, kp=kp, kd=kd, feasible_kd=fkd, feasible=fkd & (kp > 0.0))
