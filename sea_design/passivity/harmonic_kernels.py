"""Enclosures of the special functions of the harmonic sums (balls and Taylor models).

* :func:`sinc_half` — sin(θT/2)/(θT/2) and its derivative from monotonicity;
* :func:`e_kernel` — E_φ(y) = Σ_{k≠0} e^{2πikφ}/(y + 2πk) = j e^{−jyφ}/(1 − e^{−jy}) − 1/y,
  the sum over the aliases of one pole with its k = 0 term removed; near y = 0
  by its Bernoulli-polynomial series Σ_{n≥1} B_n(φ)(−j)ⁿ yⁿ⁻¹/n! with a
  rigorous remainder (|B_n(φ)| ≤ 2ζ(n) n!/(2π)ⁿ);
* :func:`d2_kernel` — Σ_{k≠0} 1/(y + 2πk)² = −E_0'(y).
"""

from __future__ import annotations

import math

import flint
import numpy as np

from ..numerics.balls import CBall, CJet, exp_i, from_acb, from_interval, polyval_ball
from .harmonic_poly import PREC

__all__ = [
    "SINC_MAX",
    "E_TERMS",
    "E_RADIUS",
    "select",
    "sinc_half",
    "e_coefficients",
    "e_kernel",
    "d2_kernel",
    "stack_rows",
    "prefill_e_kernels",
]


def select(mask: np.ndarray, a, b):
    """Elementwise choice between two balls or Taylor models of the same structure."""
    if isinstance(a, CJet) or isinstance(b, CJet):
        if not isinstance(a, CJet):
            a = b._co(a)
        if not isinstance(b, CJet):
            b = a._co(b)
        return CJet(
            select(mask, a.v, b.v),
            tuple(select(mask, x, y) for x, y in zip(a.ds, b.ds)),
            a.r,
        )
    m = np.broadcast_to(mask, np.broadcast(a.mid, b.mid).shape)
    return CBall(np.where(m, a.mid, b.mid), np.where(m, a.rad, b.rad).astype(float))


def _dsinc(x: np.ndarray) -> np.ndarray:
    """d/dx sin(x)/x (float; error < 1e-13 on [0, 2])."""
    x = np.asarray(x, dtype=float)
    small = x < 1e-3
    xs = np.where(small, 1.0, x)
    big = (xs * np.cos(xs) - np.sin(xs)) / (xs * xs)
    return np.where(small, -x / 3.0 + x**3 / 30.0, big)


#: sinc and sinc' both decrease on [0, SINC_MAX] (sinc' has its minimum at ≈ 2.08).
SINC_MAX = 2.0


def _sinc_range(om: CBall, t: float) -> tuple[CBall, CBall]:
    """sinc(ωT/2) and its ω-derivative over ω-balls with ωT/2 ∈ [0, SINC_MAX]
    (both decrease there, so their ranges are the endpoint values)."""
    lo, hi = np.maximum(om.real_lo, 0.0), om.real_hi
    if np.any(hi * (0.5 * t) > SINC_MAX) or np.any(om.mid.imag != 0) or np.any(om.real_lo < -1e-12):
        raise ValueError("sinc_half needs real frequencies in [0, 2 SINC_MAX/T]")
    x_lo, x_hi = lo * (0.5 * t), hi * (0.5 * t)
    s_lo = np.sinc(x_hi / np.pi) * (1 - 2.0**-48) - 2.0**-52
    s_hi = np.minimum(np.sinc(x_lo / np.pi) * (1 + 2.0**-48) + 2.0**-52, 1.0)
    d_lo, d_hi = _dsinc(x_hi) - 1e-12, _dsinc(x_lo) + 1e-12
    return from_interval(s_lo, s_hi), from_interval(d_lo, d_hi) * (0.5 * t)


def sinc_half(theta, t: float):
    """sin(θT/2)/(θT/2) for θ ∈ [0, π/T] (a ball, or a Taylor model in θ)."""
    if isinstance(theta, CJet):
        s_c = _sinc_range(theta.v, t)[0]
        ds = _sinc_range(theta.range(), t)[1]
        return CJet(s_c, tuple(ds * d for d in theta.ds), theta.r)
    return _sinc_range(theta, t)[0]


#: Degree of the series of E_φ and D2, used where |y| ≤ E_RADIUS (remainder bounded).
E_TERMS = 14
E_RADIUS = 1.0


_ECOEF: dict = {}


def e_coefficients(phi: flint.fmpq, terms: int = E_TERMS) -> CBall:
    """a_n = B_n(φ)(−j)ⁿ/n!, n = 1…terms (E_φ(y) = Σ a_n y^{n−1}), as balls (cached per
    exact φ: a delay's phase is the same for every damping B)."""
    key = (int(phi.p), int(phi.q), terms)
    hit = _ECOEF.get(key)
    if hit is None:
        if len(_ECOEF) > 256:
            _ECOEF.clear()
        hit = _ECOEF[key] = _e_coefficients(phi, terms)
    return hit


def _e_coefficients(phi: flint.fmpq, terms: int) -> CBall:
    old = flint.ctx.prec
    flint.ctx.prec = PREC
    try:
        out = []
        fact = flint.fmpq(1)
        for n in range(1, terms + 1):
            fact *= n
            bn = flint.fmpq_poly.bernoulli_poly(n)(phi)
            c = bn / fact
            unit = [(1, 0), (0, -1), (-1, 0), (0, 1)][n % 4]  # (−j)^n
            out.append(flint.acb(flint.arb(c * unit[0]), flint.arb(c * unit[1])))
        return from_acb(out)
    finally:
        flint.ctx.prec = old


def _series_remainder(rho: float, terms: int) -> tuple[float, float]:
    """Bounds of |Σ_{n>N} a_n y^{n−1}| and of its y-derivative for |y| ≤ ρ < 2π.

    |B_n(φ)| ≤ 2ζ(n) n!/(2π)ⁿ for n ≥ 2, φ ∈ [0, 1] (Fourier series of B_n),
    and ζ(n) ≤ ζ(2) < 1.65.
    """
    q = rho / (2 * math.pi)
    c = 2 * 1.65 / (2 * math.pi)
    e0 = c * q**terms / (1 - q)
    e1 = c / (2 * math.pi) * (terms + 1) * q ** (terms - 1) / (1 - q) ** 2
    return e0 * (1 + 1e-9), e1 * (1 + 1e-9)


def _with_remainder(val, y, e0: float, e1: float):
    if isinstance(val, CJet):
        ds = tuple(
            CBall(d.mid, d.rad + e1 * dy.abs_hi() * (1 + 2.0**-50)) for d, dy in zip(val.ds, y.ds)
        )
        return CJet(CBall(val.v.mid, val.v.rad + e0), ds, val.r)
    return CBall(val.mid, val.rad + e0)


def _take(x, idx: np.ndarray):
    """Flattened elements ``idx`` of a ball or Taylor model."""
    if isinstance(x, CJet):
        shape = x.v.mid.shape
        rr = tuple(np.broadcast_to(r, shape).reshape(-1)[idx] for r in x.r)
        return CJet(
            CBall(x.v.mid.reshape(-1)[idx], x.v.rad.reshape(-1)[idx]),
            tuple(CBall(d.mid.reshape(-1)[idx], d.rad.reshape(-1)[idx]) for d in x.ds),
            rr,
        )
    return CBall(x.mid.reshape(-1)[idx], x.rad.reshape(-1)[idx])


def _put(parts: list, shape: tuple, like):
    """Reassemble flattened pieces [(idx, value), ...] into ``shape``."""
    n = int(np.prod(shape))

    def ball_of(get) -> CBall:
        mid = np.zeros(n, dtype=complex)
        rad = np.zeros(n)
        for idx, v in parts:
            b = get(v)
            mid[idx], rad[idx] = b.mid, b.rad
        return CBall(mid.reshape(shape), rad.reshape(shape))

    if isinstance(like, CJet):
        v = ball_of(lambda x: x.v)
        ds = tuple(ball_of(lambda x, i=i: x.ds[i]) for i in range(len(like.ds)))
        return CJet(v, ds, tuple(np.broadcast_to(r, shape) for r in like.r))
    return ball_of(lambda x: x)


def _piecewise(y, near: np.ndarray, f_near, f_far):
    shape = np.shape(y.v.mid if isinstance(y, CJet) else y.mid)
    flat = np.broadcast_to(near, shape).reshape(-1)
    parts = []
    for sel, f in ((flat, f_near), (~flat, f_far)):
        idx = np.flatnonzero(sel)
        if idx.size:
            parts.append((idx, f(_take(y, idx))))
    if len(parts) == 1 and parts[0][0].size == flat.size:
        out = parts[0][1]
        return out.reshape(*shape) if hasattr(out, "reshape") else out
    return _put(parts, shape, y)


def e_kernel(y, coef: CBall, phi: CBall | None):
    """E_φ(y) = j e^{−jyφ}/(1 − e^{−jy}) − 1/y = Σ_{k≠0} e^{2πikφ}/(y + 2πk) (balls/models).

    Series (Bernoulli polynomials) where the whole ball of y lies in
    |y| ≤ E_RADIUS, the closed form (in its stable orientation) elsewhere.
    """
    rng = y.range() if isinstance(y, CJet) else y
    near = rng.abs_hi() <= E_RADIUS
    ph = phi if phi is not None else 0.0

    def series(yy):
        e0, e1 = _series_remainder(E_RADIUS, coef.mid.size)
        return _with_remainder(polyval_ball(coef, yy), yy, e0, e1)

    def closed(yy):
        lower = (yy.v.mid if isinstance(yy, CJet) else yy.mid).imag <= 0  # |e^{-jy}| <= 1
        if np.all(lower):
            return (1.0 - exp_i(yy * (-1.0))).inv() * exp_i(yy * ph * (-1.0)) * 1j - yy.inv()
        if not np.any(lower):
            return (1.0 - exp_i(yy)).inv() * exp_i(yy * (1.0 - ph)) * (-1j) - yy.inv()
        return _piecewise(
            yy,
            lower,
            lambda u: (1.0 - exp_i(u * (-1.0))).inv() * exp_i(u * ph * (-1.0)) * 1j - u.inv(),
            lambda u: (1.0 - exp_i(u)).inv() * exp_i(u * (1.0 - ph)) * (-1j) - u.inv(),
        )

    return _piecewise(y, near, series, closed)


_D2_COEF: dict[str, CBall] = {}


def d2_kernel(y):
    """Σ_{k≠0} 1/(y + 2πk)² for real y ∈ [0, π] (series near 0, closed form beyond)."""
    rng = y.range() if isinstance(y, CJet) else y
    near = rng.abs_hi() <= E_RADIUS
    # −E_0'(y) = −Σ_{n≥2} a_n (n−1) y^{n−2}, a_n = B_n(0)(−j)^n/n!
    coef = _D2_COEF.get("c")
    if coef is None:
        c0 = e_coefficients(flint.fmpq(0))
        n = np.arange(2, c0.mid.size + 1)
        coef = _D2_COEF["c"] = CBall(-c0.mid[1:] * (n - 1), c0.rad[1:] * (n - 1) * (1 + 2.0**-50))
    q = E_RADIUS / (2 * math.pi)
    nt = coef.mid.size + 1
    e0 = 2 * 1.65 / (2 * math.pi) ** 2 * (nt + 1) * q ** (nt - 1) / (1 - q) ** 2
    e1 = 2 * 1.65 / (2 * math.pi) ** 3 * (nt + 2) ** 2 * q ** (nt - 2) / (1 - q) ** 3

    def series(yy):
        return _with_remainder(polyval_ball(coef, yy), yy, e0, e1)

    def closed(yy):
        return (1.0 - exp_i(yy * (-1.0))).abs2().inv() - (yy * yy).inv()

    return _piecewise(y, near, series, closed)


def stack_rows(parts: list):
    """Balls or Taylor models of shapes (n_i, N) stacked along the first axis."""
    if isinstance(parts[0], CJet):
        shape = [p.v.mid.shape for p in parts]
        v = CBall(
            np.concatenate([p.v.mid for p in parts]), np.concatenate([p.v.rad for p in parts])
        )
        ds = tuple(
            CBall(
                np.concatenate([np.broadcast_to(p.ds[i].mid, s) for p, s in zip(parts, shape)]),
                np.concatenate([np.broadcast_to(p.ds[i].rad, s) for p, s in zip(parts, shape)]),
            )
            for i in range(len(parts[0].ds))
        )
        r = tuple(
            np.concatenate([np.broadcast_to(p.r[i], s) for p, s in zip(parts, shape)])
            for i in range(len(parts[0].r))
        )
        return CJet(v, ds, r)
    return CBall(np.concatenate([p.mid for p in parts]), np.concatenate([p.rad for p in parts]))


def prefill_e_kernels(sums, theta, t: float, cache: dict) -> None:
    """The kernels E_φ that ``HarmonicSum.rest`` of each of ``sums`` needs at the θ-balls,
    computed with one :func:`e_kernel` call per phase φ (rows of all pole groups and the
    pole at 0 stacked; E_φ is elementwise, so each row is what its own call gives) and
    stored in ``cache`` under the keys ``rest`` looks up."""
    by_phi: dict = {}
    for hs in sums:
        if hs is None or hs.ecoef is None or hs.direct is None:
            continue
        pkey = float(hs.phi.mid.real) if hs.phi is not None else 0.0
        coef, phi, rows = by_phi.setdefault(pkey, (hs.ecoef, hs.phi, {}))
        for g, _ in hs.groups:
            key = ("E", id(g), pkey)
            if key not in cache and key not in rows:
                rows[key] = (theta.reshape(1, -1) - g.poles) * t
        if hs.order0 >= 1 and ("E0", pkey) not in cache:
            rows.setdefault(("E0", pkey), (theta * t).reshape(1, -1))
    for coef, phi, rows in by_phi.values():
        if len(rows) < 2:
            continue  # nothing to share: rest() computes it
        keys = list(rows)
        ker = e_kernel(stack_rows([rows[k] for k in keys]), coef, phi)
        i = 0
        for k in keys:
            n = rows[k].mid.shape[0]
            cache[k] = ker[i] if k[0] == "E0" else ker[i : i + n]
            i += n
