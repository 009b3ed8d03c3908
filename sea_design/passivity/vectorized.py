"""Vectorized certified α_max of eq. (28) for many designs at once (the sweep kernel).

For each design, R(x; α) = A(x) − α G(x) (generated, x = ω²) with A cubic and
G quadratic; α_max = sup{α ∈ [0, 1]: R(·; α) ≥ 0 on [0, ∞)}. The kernel

0. rescales the frequencies by a power of two λ (exact: α_max is homogeneous of
   degree 0 in (b, c0, c1, q0, q1) ~ (λ, λ², λ, λ², λ), ``derivations/README.md``);
1. estimates α_max by Newton's method on φ(α) = min_{x ≥ 0} R(x; α). φ is concave
   (a minimum of functions linear in α), φ' = −G(x_m) at the minimizer x_m, and x_m
   is the larger critical point of the cubic R(·; α) (closed form). Started above
   α_max — at the least A/G on a coarse grid, which can only overestimate — the
   iterates decrease monotonically onto α_max: no minimum can be missed. The last
   x_m is the estimate x̂ of the critical x;
2. sets α̂ from the Newton limit, α_lo = α̂(1 − ε), α_hi = α̂(1 + ε);
3. proves R(·; α_lo) > 0 on [0, ∞) with rigorous floating-point error bounds
   (:mod:`sea_design.numerics.errbound`): Taylor coefficients t_i of R at x̂; for
   t = x − x̂ ≥ 0, R = t0 + t1 t + t2 t² + t3 t³ with t3 = a3 ≥ 0, positive by
   :func:`_positive_halfline`; for x ∈ [0, x̂], with s = x̂ − x,
   R ≥ t0 − t1 s + (t2 − t3 x̂) s² (because t3 s²(x̂ − s) ≥ 0), a quadratic shown
   positive on [0, x̂];
4. proves R(x̂; α_hi) < 0 (so the true α_max < α_hi).

The bracket is α_hi − α_lo ≈ 2ε α̂ = 2⁻³⁵ α̂ < :data:`REL_BRACKET_WIDTH` · α_hi
(2⁻³⁴, which covers the rounding of both ends). α = 1 is
certified with R(·; 1) = x (p3 x² + p2 x + p1) (A(0) = G(0) identically) by the
same argument. K_D < 0 is decided from the floats (rounding is monotone, so
fl(c1) < fl(b) proves c1 < b): then R → −∞ for every α and no α is passive.
Designs whose certificate does not close (ill-conditioned: the margin ε α̂ G(x̂) of
step 3 is below the rounding error bound, e.g. ζ_q ≲ 3e-3) are re-done by the exact
rational path (:mod:`sea_design.passivity.rational`).

Every operation is elementwise and converged points are frozen, so a point's
result does not depend on the other points of the call (bit for bit).
"""

from __future__ import annotations

import numpy as np

from .._generated import formulas as gen
from ..numerics.errbound import DDErrorBounded as DD
from ..numerics.errbound import ErrorBounded as EB
from ..numerics.errbound import U
from ..numerics.exact import q
from .estimate import cubic_min as _cubic_min
from .estimate import estimate as _estimate
from .rational import alpha_max_rational, normalized_model
from .results import ALPHA_STATUSES

__all__ = ["alpha_max_arrays", "EPS_BRACKET", "REL_BRACKET_WIDTH", "NOT_COMPUTED"]

#: relative half-width of the certified bracket [α̂(1−ε), α̂(1+ε)]
EPS_BRACKET = 2.0**-36
#: documented bound of (alpha_upper − alpha)/alpha_upper for float-certified points
#: (2ε/(1 + ε) = 2⁻³⁵ before the two roundings of the ends)
REL_BRACKET_WIDTH = 2.0**-34
#: ``status`` code of a point that was not computed (NaN ω_c)
NOT_COMPUTED = -1
_CODE = {name: i for i, name in enumerate(ALPHA_STATUSES)}


def _mul_hi(x, y):
    """An upper bound of x·y for x, y ≥ 0."""
    return np.nextafter(x * y, np.inf)


def _abs_hi(t):
    return np.maximum(np.abs(t.lo), np.abs(t.hi))


def _positive_halfline(t0, t1, t2, t3):
    """Proof that t0 + t1 t + t2 t² + t3 t³ > 0 for all t ≥ 0 (EB coefficients, vectorized).

    With t0 > 0 and t3 ≥ 0 (the caller checks t3; pass an exact 0 for a quadratic),
    any of these suffices:

    * t1 ≥ 0 and t2 ≥ 0 (every term is non-negative);
    * t2 > 0 and t1² < 4 t0 t2 (the quadratic part is positive, t3 t³ ≥ 0);
    * t1 ≥ 0, t2 < 0 and t2² ≤ 4 t1 t3: t1 t + t3 t³ ≥ 2√(t1 t3) t² ≥ |t2| t².

    t0 > 0 and t1 ≥ 0 alone prove nothing when t2 < 0 (1 − 3t² + t³ < 0 at t = 2).
    """
    pos0 = t0.lo > 0
    mono = (t1.lo >= 0) & (t2.lo >= 0)
    t1h = _abs_hi(t1)
    quad = (t2.lo > 0) & (_mul_hi(t1h, t1h) * (1 + 4 * U) < 4.0 * t0.lo * t2.lo * (1 - 4 * U))
    t2h = _abs_hi(t2)
    amgm = (
        (t1.lo >= 0)
        & (t3.lo >= 0)
        & (_mul_hi(t2h, t2h) * (1 + 4 * U) <= 4.0 * t1.lo * t3.lo * (1 - 4 * U))
    )
    return pos0 & (mono | quad | amgm)


def _positive_left(t0, t1, c, xh):
    """Proof that t0 − t1 s + c s² > 0 for s ∈ [0, x̂] (c: lower-bound EB of the s² term)."""
    t0l, t1h, cl = t0.lo, t1.hi, c.lo
    with np.errstate(all="ignore"):
        # endpoint s = x̂, the sum rounded: subtract a bound of its rounding error
        terms = (np.abs(t0l), np.abs(t1h * xh), np.abs(cl * xh * xh))
        end = t0l - t1h * xh + cl * xh * xh
        end_ok = end - 8 * U * (terms[0] + terms[1] + terms[2]) > 0
        # interior vertex of a convex lower bound
        s_star = t1h / (2.0 * cl)
        interior = (cl > 0) & (s_star > 0) & (s_star < xh)
        vertex_ok = _mul_hi(np.abs(t1h), np.abs(t1h)) * (1 + 4 * U) < 4.0 * t0l * cl * (1 - 4 * U)
    return (t0l > 0) & end_ok & (~interior | vertex_ok)


def _coeffs_eb(b, c0, c1, q0, q1):
    ins = [EB.rounded(v) for v in (b, c0, c1, q0, q1)]
    return gen.re_z_numerator_split(*ins)


def _coeffs_dd(tau, wc, zd, wq, zq):
    """A_i, G_i in double-double from the exact parameters (only 1/τ is inexact, ~u²)."""
    two = DD(2.0)
    ins = (
        DD.reciprocal(tau),
        DD.product(wc, wc),
        two * DD.product(zd, wc),
        DD.product(wq, wq),
        two * DD.product(zq, wq),
    )
    return gen.re_z_numerator_split(*ins)


def _power_of_two_scale(tau, wc, wq):
    """Exponents k with τ 2^k, ω_c 2^-k, ω_q 2^-k exact and ω_c ω_q 2^-2k ∈ [1/4, 4)."""
    k = (np.frexp(wc)[1] + np.frexp(wq)[1]) // 2
    with np.errstate(all="ignore"):
        ts, cs, qs = np.ldexp(tau, k), np.ldexp(wc, -k), np.ldexp(wq, -k)
    tiny = np.finfo(float).tiny
    ok = np.ones(k.shape, dtype=bool)
    for v in (ts, cs, qs):
        ok &= np.isfinite(v) & (np.abs(v) >= tiny)
    k = np.where(ok, k, 0)
    return k, np.where(ok, ts, tau), np.where(ok, cs, wc), np.where(ok, qs, wq)


def _certificate(num, A, G, ah, xh, kd_ok):
    """Steps 3-4 (module docstring) for EB or DD coefficients: (one_ok, good, α_lo, α_hi)."""
    n = ah.size
    # -- α = 1 -------------------------------------------------------------
    p = [A[i] - G[i] for i in range(3)]  # x³, x², x coefficients of R(·; 1)
    zero = num(np.zeros(n))
    one_ok = kd_ok & (ah >= 1.0) & (p[0].lo >= 0) & _positive_halfline(p[2], p[1], p[0], zero)
    # -- α < 1 -------------------------------------------------------------
    inner = (ah < 1.0) & (ah > 0)
    alo = np.where(inner, ah * (1.0 - EPS_BRACKET), 0.0)
    ahi = np.where(inner, ah * (1.0 + EPS_BRACKET), 0.0)
    P = [A[i] - G[i] * alo for i in range(4)]
    X = num(xh)
    t0 = ((P[0] * X + P[1]) * X + P[2]) * X + P[3]
    t1 = (P[0] * 3 * X + P[1] * 2) * X + P[2]
    t2 = P[0] * 3 * X + P[1]
    t3 = P[0]
    c = t2 - t3 * X
    lo_ok = (
        kd_ok
        & inner
        & (t3.lo >= 0)
        & _positive_halfline(t0, t1, t2, t3)
        & _positive_left(t0, t1, c, xh)
    )
    Ph = [A[i] - G[i] * ahi for i in range(4)]
    hi_ok = (((Ph[0] * X + Ph[1]) * X + Ph[2]) * X + Ph[3]).hi < 0
    return one_ok, lo_ok & hi_ok & ~one_ok, alo, ahi


def _refine_dd(A, G, alpha, xh, steps: int = 3):
    """Newton steps on φ(α) = min_x R(x; α) with double-double coefficients (estimates).

    The float estimate carries the rounding of the coefficients (≈ u/ζ_q² relative
    for a lightly damped Q); here R(·; α) and its critical-point discriminant are
    formed in double-double, so each step is accurate to ≈ u and, φ being concave,
    converges from either side (quadratically).
    """
    al, x = alpha.copy(), xh.copy()
    for _ in range(steps):
        r = [A[i] - G[i] * al for i in range(4)]
        r3, r2, r1 = (v.value() for v in r[:3])
        disc = (r[1] * r[1] - r[0] * r[2] * 3).value()
        xm, has = _cubic_min(r3, r2, r1, disc)
        rm = (((r[0] * xm + r[1]) * xm + r[2]) * xm + r[3]).value()
        gm = ((G[1] * xm + G[2]) * xm + G[3]).value()
        new = al + rm / gm
        ok = has & (gm > 0) & np.isfinite(new) & (new > 0)
        al, x = np.where(ok, new, al), np.where(ok, xm, x)
    return al, x


def _certify_float(tau, wc, zd, wq, zq):
    """Float and double-double stages on 1-D arrays.

    Returns (alpha, upper, x̂ (scaled by 2^-2k), α̂, done, status code, k).
    """
    n = tau.size
    k, tau, wc, wq = _power_of_two_scale(tau, wc, wq)
    with np.errstate(all="ignore"):
        b = 1.0 / tau
        c0 = wc * wc
        c1 = 2.0 * (zd * wc)
        q0 = wq * wq
        q1 = 2.0 * (zq * wq)
        fl = gen.re_z_numerator_split(b, c0, c1, q0, q1)
        a = tuple(np.broadcast_to(v, (n,)).astype(float) for v in fl[:4])
        g = tuple(np.broadcast_to(v, (n,)).astype(float) for v in fl[4:])
        xh, ah = _estimate(a, g, wc * wq)
        eb = _coeffs_eb(b, c0, c1, q0, q1)
        positive = (zd > 0) & (zq > 0) & (wq > 0) & (wc > 0) & np.isfinite(b)
        # fl is monotone: fl(c1) < fl(b) proves c1 < b (K_D < 0): R → −∞ for every α
        none = positive & (c1 < b)
        kd_ok = positive & (c1 > b)
        one_ok, good, alo, ahi = _certificate(EB, eb[:4], eb[4:], ah, xh, kd_ok)
        # -- double-double stage for what the float bounds could not close ----------
        hard = np.flatnonzero(kd_ok & ~one_ok & ~good & np.isfinite(ah) & (ah > 0))
        if hard.size:
            dd = _coeffs_dd(*(v[hard] for v in (tau, wc, zd, wq, zq)))
            A2, G2 = dd[:4], dd[4:]
            ah2, xh2 = _refine_dd(A2, G2, ah[hard], xh[hard])
            ah2 = np.where(ah[hard] >= 1.0, 1.0, ah2)
            one2, good2, alo2, ahi2 = _certificate(DD, A2, G2, ah2, xh2, kd_ok[hard])
            one_ok[hard], good[hard] = one2, good2
            alo[hard], ahi[hard], ah[hard], xh[hard] = alo2, ahi2, ah2, xh2
    alpha = np.where(one_ok, 1.0, np.where(good, alo, np.nan))
    upper = np.where(good, ahi, np.nan)
    status = np.select(
        [one_ok, good, none],
        [_CODE["capped"], _CODE["bracketed"], _CODE["none-passive"]],
        _CODE["undecided"],
    )
    stage = np.zeros(n, dtype=np.int8)
    if hard.size:
        stage[hard] = 1
    return alpha, upper, xh, ah, one_ok | good | none, status, k, stage


def alpha_max_arrays(jm_bm, omega_c, zeta_d, omega_q, zeta_q, *, exact_fallback: bool = True):
    """Certified α_max for broadcast arrays of designs (delay-free, eq. 28).

    Parameters
    ----------
    jm_bm : array
        j_m/b_m, s.
    omega_c : array
        Controlled natural frequency, rad/s (NaN: skipped, result NaN).
    zeta_d, zeta_q : array
        Damping ratios of the design and of Q.
    omega_q : array
        Q cutoff, rad/s.
    exact_fallback : bool
        Settle the points the float certificate cannot close exactly
        (otherwise they stay uncertified, status ``"undecided"``).

    Returns
    -------
    dict of arrays
        ``alpha`` (certified, never above the true α_max; NaN unless the status is
        bracketed or capped), ``alpha_upper`` (proven upper bound; NaN unless
        bracketed), ``omega_critical`` (rad/s, where the bound is attained; NaN
        unless bracketed), ``certified`` (bool: the status is proven), ``status``
        (int8: index into :data:`~sea_design.passivity.certify.ALPHA_STATUSES`,
        :data:`NOT_COMPUTED` = −1 where ω_c is NaN), ``exact`` (bool: settled by the
        exact rational fallback), ``stage`` (int8: where the point was settled or
        given up: 0 float, 1 double-double, 2 exact, −1 not computed).
    """
    arrs = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (jm_bm, omega_c, zeta_d, omega_q, zeta_q))
    )
    shape = arrs[0].shape
    tau, wc, zd, wq, zq = (np.ascontiguousarray(a).ravel() for a in arrs)
    n = tau.size
    out_alpha = np.full(n, np.nan)
    out_upper = np.full(n, np.nan)
    out_wcrit = np.full(n, np.nan)
    certified = np.zeros(n, dtype=bool)
    status = np.full(n, NOT_COMPUTED, dtype=np.int8)
    used_exact = np.zeros(n, dtype=bool)
    stage = np.full(n, -1, dtype=np.int8)
    idx = np.flatnonzero(np.isfinite(wc) & (wc > 0))
    if idx.size:
        alpha, upper, xh, alpha_hat, done, code, k, stg = _certify_float(
            tau[idx], wc[idx], zd[idx], wq[idx], zq[idx]
        )
        out_alpha[idx], out_upper[idx], status[idx], certified[idx] = alpha, upper, code, done
        stage[idx] = stg
        br = code == _CODE["bracketed"]
        out_wcrit[idx[br]] = np.ldexp(np.sqrt(xh[br]), k[br])
        todo = idx[~done]
        if exact_fallback and todo.size:
            sub = np.flatnonzero(~done)
            for i, j in zip(todo, sub):
                pt = (float(v[i]) for v in (tau, wc, zd, wq, zq))
                hint = None  # the float estimate, x̂ back in unscaled units (exact)
                if np.isfinite(xh[j]) and xh[j] > 0 and np.isfinite(alpha_hat[j]):
                    hint = (float(alpha_hat[j]), q(float(xh[j])) * q(2.0) ** (2 * int(k[j])))
                r = alpha_max_rational(normalized_model(*pt), estimate=hint)
                out_alpha[i] = np.nan if r.alpha is None else r.alpha
                out_upper[i] = np.nan if r.alpha_upper is None else r.alpha_upper
                out_wcrit[i] = np.nan if r.omega_critical is None else r.omega_critical
                certified[i] = r.certified
                status[i] = _CODE[r.status]
                used_exact[i] = True
                stage[i] = 2
    return {
        "alpha": out_alpha.reshape(shape),
        "alpha_upper": out_upper.reshape(shape),
        "omega_critical": out_wcrit.reshape(shape),
        "certified": certified.reshape(shape),
        "status": status.reshape(shape),
        "exact": used_exact.reshape(shape),
        "stage": stage.reshape(shape),
    }
