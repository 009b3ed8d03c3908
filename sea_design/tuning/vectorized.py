"""Vectorized corrected tuning: many designs at once (for sweeps).

ω_c solves the quartic residual of eq. (13) (generated), by Newton's method
started to the right of the root: the residual is convex and increasing in ω_c
on ω_c > 0 beyond its minimum, so the iterates decrease monotonically onto the
largest root, which is the admissible one (K_D ≥ 0) whenever the demand is
feasible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._generated import formulas as gen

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


def corrected_omega_c(
    omega_d, zeta_d, sigma_n, *, max_iter: int = 100
) -> tuple[np.ndarray, np.ndarray]:
    """ω_c of the corrected tuning for arrays of ω_d (rad/s), ζ_d, σ_n = b_m/(2 j_m) (1/s).

    Returns ``(omega_c, feasible_kd)``; ω_c is NaN where the demand needs K_D < 0.
    """
    wd, zd, sg = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (omega_d, zeta_d, sigma_n))
    )
    floor = sg / zd  # K_D = 0
    feasible_kd = gen.bandwidth_residual(floor, wd, zd, sg) <= 0.0
    s = sg / wd
    # Start right of the root: the naive ω_c (eq. 9) when the residual is
    # positive there (δ_ζ ≥ 0 only raises the bandwidth), else the bound
    # u <= max(2^(1/4), (32 ζ s)^(1/3)) that every root u = ω_c/ω_d obeys.
    naive = wd / gen.bandwidth_naive(1.0, zd)
    u = 1.01 * np.maximum(2.0**0.25, np.cbrt(32.0 * zd * s)) + 1e-12
    w = np.where(gen.bandwidth_residual(naive, wd, zd, sg) > 0, naive, u * wd)
    w = np.where(feasible_kd, w, np.nan)
    for _ in range(max_iter):
        step = gen.bandwidth_residual(w, wd, zd, sg) / gen.bandwidth_residual_domega_c(
            w, wd, zd, sg
        )
        w_new = w - step
        done = ~(np.abs(step) > 4e-16 * np.abs(w))
        w = w_new
        if np.all(done | ~feasible_kd):
            break
    return w, feasible_kd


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
