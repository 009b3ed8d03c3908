"""Covariance of a fit: Gauss–Newton for white residuals, Newey–West (HAC) when they are not.

* **Gauss–Newton** σ̂² (JᵀJ)⁻¹, J the Jacobian of the (variable-projection)
  residual at the optimum: right when the residuals are white.
* **Newey–West** (heteroscedasticity and autocorrelation consistent, a
  sandwich) (JᵀJ)⁻¹ Ŝ (JᵀJ)⁻¹, Ŝ = Σ_{|l|≤L} (1 − |l|/(L+1)) Σ_t s_t s_{t−l}ᵀ
  with the per-sample scores s_t = Σ_channels J_tᵀ r_t (Bartlett kernel), on
  the Jacobian of the model in *all* parameters, the linear nuisance
  (offsets, initial-state modes) included, so that the marginal covariance
  of the physical parameters accounts for the correlation of the residuals
  with the nuisance too. The lag L is Andrews' (1991) AR(1) plug-in
  bandwidth 1.1447 (α̂ N)^{1/3} on the scores (at most N/4), with the
  small-sample factor N/(N − P).

The HAC covariance is honest about *coloured noise*; it is not a cure for a
wrong model (a misfit's bias is not in any covariance), which is why the box is
not handed to the robust certificate while the residual fails its whiteness
test (:meth:`sea_design.estimation.result.Identification.uncertainty`).

:func:`ljung_box` is the whiteness test (the τ_k residual, 20 lags).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import NotIdentifiable
from .problem import STATE_PARAMETERS, ParameterSpace, TimeSeriesResidual, central_jacobian

__all__ = [
    "WHITENESS_LAGS",
    "WHITENESS_THRESHOLD",
    "ljung_box",
    "andrews_lag",
    "newey_west",
    "Covariance",
    "covariance",
]

#: Autocorrelation lags of the Ljung–Box test.
WHITENESS_LAGS = 20
#: p-value below which a residual is "not white" (the fit's test level).
WHITENESS_THRESHOLD = 0.01


def ljung_box(r: np.ndarray, lags: int = WHITENESS_LAGS) -> float:
    """p-value of the Ljung–Box test that ``r`` is white (``lags`` autocorrelations)."""
    from scipy.stats import chi2

    r = r - r.mean()
    n = r.size
    c0 = float(r @ r)
    if c0 == 0 or n <= lags + 1:
        return 1.0
    rho = np.array([float(r[: n - j] @ r[j:]) / c0 for j in range(1, lags + 1)])
    q = n * (n + 2) * float(np.sum(rho**2 / (n - np.arange(1, lags + 1))))
    return float(chi2.sf(q, lags))


def andrews_lag(scores: np.ndarray) -> int:
    """Andrews' AR(1) plug-in Bartlett lag for the (N, P) scores, in [1, N/4]."""
    n = scores.shape[0]
    num = den = 0.0
    for a in scores.T:
        prev, cur = a[:-1], a[1:]
        pp = float(prev @ prev)
        if pp == 0.0:
            continue
        rho = min(max(float(prev @ cur) / pp, -0.99), 0.99)
        s2 = float(np.mean((cur - rho * prev) ** 2))
        num += 4.0 * rho**2 * s2**2 / ((1.0 - rho) ** 6 * (1.0 + rho) ** 2)
        den += s2**2 / (1.0 - rho) ** 4
    alpha = num / den if den > 0 else 0.0
    lag = math.ceil(1.1447 * (alpha * n) ** (1.0 / 3.0))
    return int(min(max(lag, 1), max(n // 4, 1)))


def newey_west(
    jac: np.ndarray, residuals: np.ndarray, lag: int | None = None
) -> tuple[np.ndarray, int]:
    """Newey–West covariance of a least-squares estimate and the lag used.

    Parameters
    ----------
    jac : ndarray, shape (C, N, P)
        Jacobian of the weighted residual, per channel and sample.
    residuals : ndarray, shape (C, N)
        Weighted residuals, per channel and sample.
    lag : int, optional
        Bartlett lag; default :func:`andrews_lag`.

    Returns
    -------
    cov : ndarray, shape (P, P)
    lag : int
    """
    scores = np.einsum("cnp,cn->np", jac, residuals)
    n, p = scores.shape
    lag = andrews_lag(scores) if lag is None else int(lag)
    meat = scores.T @ scores
    for j in range(1, lag + 1):
        g = scores[j:].T @ scores[:-j]
        meat += (1.0 - j / (lag + 1.0)) * (g + g.T)
    flat = jac.reshape(-1, p)
    bread = np.linalg.pinv(flat.T @ flat)
    return bread @ meat @ bread * (n / max(n - p, 1)), lag


@dataclass(frozen=True)
class Covariance:
    """Covariance of the fitted parameters in value units and what went into it.

    ``names`` are the reported parameters (the fitted ones of the space
    without the internal initial state, plus ``offset`` when asked for);
    ``covariance`` is over ``names``.
    """

    values: dict[str, float]
    std_error: dict[str, float]
    names: tuple[str, ...]
    covariance: np.ndarray
    dof: int
    q_marginal: float
    q_box: float
    condition: float
    at_bound: tuple[str, ...]
    method: str
    lag: int | None


def covariance(
    fun: Any,
    z: np.ndarray,
    space: ParameterSpace,
    confidence: float,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    method: str,
    offset: bool,
    check: Any,
) -> Covariance:
    """Covariance of the reported parameters, the t quantiles, and the identifiability check.

    Parameters
    ----------
    fun : TimeSeriesResidual or FrequencyResidual
    z : ndarray
        The optimum (coordinates of ``space.free``).
    method : {"gauss-newton", "newey-west"}
    offset : bool
        Report the τ_k channel's constant as a torque offset τ_0 = −constant (N·m).
    check : callable
        ``check(jac, space, values, std_errors)`` raises NotIdentifiable (on the
        Gauss–Newton standard errors: an excitation test, whatever the method).
    """
    from scipy.stats import t as student

    v = space.values(z)
    r = fun(z)
    m = r.size
    reported = tuple(n for n in space.free if n not in STATE_PARAMETERS)
    p = len(reported) + (1 if offset else 0)
    dof = m - len(space.free) - fun.nuisance
    if dof < 1:
        raise NotIdentifiable(
            f"{m} residuals for {len(space.free) + fun.nuisance} unknowns: too few data",
            space.free,
        )
    s2 = float(r @ r) / dof
    jac = central_jacobian(fun, z, space, lo)
    d = space.dvalue_dz(v)
    cov_gn = s2 * np.linalg.pinv(jac.T @ jac) * np.outer(d, d)
    se_gn = {n: 0.0 for n in space.names}
    for i, n in enumerate(space.free):
        se_gn[n] = math.sqrt(max(float(cov_gn[i, i]), 0.0))
    check(jac, space, v, se_gn)
    nz = len(space.free)
    lag = None
    if isinstance(fun, TimeSeriesResidual) and (offset or method == "newey-west"):
        # the model in all parameters, the nuisance coefficients held at their optimum
        beta = fun.solve_linear(z)[2]
        jz = central_jacobian(lambda zz: fun.model(zz, beta), z, space, lo)
        full = np.hstack([jz, fun.nuisance_jacobian(z)])
        dv = np.concatenate([d, np.ones(full.shape[1] - nz)])
        if method == "newey-west":
            nch = len(fun.channels)
            cov_all, lag = newey_west(full.reshape(nch, -1, full.shape[1]), r.reshape(nch, -1))
        else:
            cov_all = s2 * np.linalg.pinv(full.T @ full)
        cov_all = cov_all * np.outer(dv, dv)
        if not offset:
            cov_all = cov_all[:nz, :nz]
        else:
            # τ_0 = −β of the τ_k channel's constant (column nz): the sign flips its
            # covariances with the others; keep the z-block and that column
            keep = list(range(nz)) + [nz]
            cov_all = cov_all[np.ix_(keep, keep)]
            cov_all[-1, :-1] *= -1.0
            cov_all[:-1, -1] *= -1.0
            v["offset"] = -float(beta[0, 0])
        cov_free = cov_all
    else:
        cov_free = cov_gn
    fitted = list(space.free) + (["offset"] if offset else [])
    se = {n: 0.0 for n in space.names if n not in STATE_PARAMETERS}
    if offset:
        se["offset"] = 0.0
    for i, n in enumerate(fitted):
        if n not in STATE_PARAMETERS:
            se[n] = math.sqrt(max(float(cov_free[i, i]), 0.0))
    names = tuple(n for n in space.names if n not in STATE_PARAMETERS) + (
        ("offset",) if offset else ()
    )
    cov = np.zeros((len(names), len(names)))
    src = [i for i, n in enumerate(fitted) if n not in STATE_PARAMETERS]
    dst = [names.index(fitted[i]) for i in src]
    cov[np.ix_(dst, dst)] = cov_free[np.ix_(src, src)]
    tol = 1e-6 * (hi - lo)
    at_bound = tuple(
        n
        for i, n in enumerate(space.free)
        if n not in STATE_PARAMETERS and not lo[i] + tol[i] < z[i] < hi[i] - tol[i]
    )
    values = {n: float(v[n]) for n in names}
    return Covariance(
        values,
        se,
        names,
        cov,
        dof,
        float(student.ppf(0.5 + 0.5 * confidence, dof)),
        float(student.ppf(1.0 - (1.0 - confidence) / (2.0 * p), dof)),
        float(np.linalg.cond(jac / np.linalg.norm(jac, axis=0))),
        at_bound,
        method,
        lag,
    )
