"""Float64 closed forms of the harmonic sums (estimates for the searches, not enclosures).

:func:`harmonic_sum_float` builds the :class:`~.harmonic.HarmonicSum` of
:func:`~.harmonic.harmonic_sum` with float64 poles (``np.roots``) and residues;
only its :meth:`~.harmonic.HarmonicSum.values` are meaningful. Used where many
environment dampings are tried (the b* search).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import flint
import numpy as np

from ..numerics.balls import CBall
from .harmonic import GPoly, HarmonicSum, PoleGroup, Prefactor
from .harmonic_poly import Factor, by_identity

__all__ = ["harmonic_sum_float"]

Poly = flint.fmpq_poly


_FCOEF: dict = {}


def _float_coeffs(p: Poly) -> np.ndarray:
    """float64 coefficients (lowest first), converted once per polynomial object."""
    return by_identity(_FCOEF, p, lambda q: np.array([float(c) for c in q.coeffs()], dtype=float))


def _float_gpoly(g: GPoly) -> np.ndarray:
    re, im = _float_coeffs(g[0]), _float_coeffs(g[1])
    out = np.zeros(max(re.size, im.size, 1), dtype=complex)
    out.real[: re.size] = re
    out.imag[: im.size] = im
    return out


_FROOTS: dict = {}


def _froots(c: np.ndarray) -> np.ndarray:
    """np.roots of a real polynomial (lowest degree first), cached."""
    key = c.tobytes()
    r = _FROOTS.get(key)
    if r is None:
        if len(_FROOTS) > 256:
            _FROOTS.clear()
        r = _FROOTS[key] = np.roots(c[::-1]) if c.size > 1 else np.zeros(0)
    return r


def _at0(c: np.ndarray):
    """np.polyval(c, 0.0) (highest first): Horner at 0 leaves the constant coefficient."""
    return c[-1] + 0.0


def _factor(f: Factor, den: np.ndarray, order0: int, poles: list) -> tuple[np.ndarray, int]:
    """Multiply the float denominator by one factor, collecting its roots."""
    c = _float_coeffs(f[1])
    m = 0
    while c.size and c[0] == 0:
        c, m = c[1:], m + 1
    order0 += m
    if f[0] == "w":
        fac = c.astype(complex)
        roots = _froots(c)
    else:
        sig = f[2]
        fac = c * (sig * 1j) ** np.arange(c.size)
        if m:
            den = den * (sig * 1j) ** m
        roots = (-1j * sig) * _froots(c)
    # = np.polymul (no leading zeros: fmpq_poly coefficients end with a nonzero one)
    den = np.convolve(den[::-1], fac[::-1])[::-1]
    poles.extend(roots.tolist())
    return den, order0


_PREFIX: dict = {}


def _prefix(factors: tuple) -> tuple[np.ndarray, int, tuple]:
    """(denominator, order at 0, poles) of all factors but the last — the ones that do not
    depend on the damping B (cached by identity; the factors are kept, so ids stay unique);
    the same operations, in the same order, as without the cache."""
    key = tuple(id(f) for f in factors)
    hit = _PREFIX.get(key)
    if hit is None or any(a is not b for a, b in zip(hit[0], factors)):
        if len(_PREFIX) > 256:
            _PREFIX.clear()
        den, order0 = np.array([1.0 + 0j]), 0
        poles: list = []
        for f in factors:
            den, order0 = _factor(f, den, order0, poles)
        hit = _PREFIX[key] = (factors, den, order0, tuple(poles))
    return hit[1], hit[2], hit[3]


def harmonic_sum_float(
    num: GPoly,
    factors: Sequence[Factor],
    period: flint.fmpq,
    tau: flint.fmpq,
    pref: Prefactor = "none",
) -> HarmonicSum:
    """The closed form of :func:`harmonic_sum` with poles and residues in float64.

    For estimates only (``HarmonicSum.values``): the balls have radius 0 and
    are *not* enclosures. Used where many environment dampings are tried.
    """
    t = float(period)
    den, order0, fixed = _prefix(tuple(factors[:-1]))
    poles = list(fixed)
    den, order0 = _factor(factors[-1], den, order0, poles)
    nc = _float_gpoly(num)
    mn = 0
    while nc.size > 1 and nc[0] == 0:
        nc, mn = nc[1:], mn + 1
    order0 -= mn
    if order0 < 0:
        nc, order0 = np.concatenate([np.zeros(-order0), nc]), 0
    hi = den[::-1]
    dd = np.polyder(hi) if hi.size > 1 else np.zeros(1)
    p = np.array(poles, dtype=complex)
    nhi = nc[::-1]
    res = np.polyval(nhi, p) / (np.polyval(dd, p) * p**order0) if p.size else p
    den0, dden0 = _at0(hi), _at0(dd)  # = np.polyval(·, 0.0)
    g0 = _at0(nhi) / den0
    c1: Any = 0.0
    c2: Any = 0.0
    if order0 == 1:
        c1 = g0
    elif order0 == 2:
        c2 = g0
        dn0 = _at0(np.polyder(nhi)) if nhi.size > 1 else 0.0
        c1 = (dn0 * den0 - nc[0] * dden0) / den0**2
    x = tau / period
    m_shift = int(x.floor())
    phi = CBall.exact(np.array([float(x - m_shift)]))
    groups = []
    for upper in (True, False):
        sel = p.imag > 0 if upper else p.imag < 0
        if np.any(sel):
            g = PoleGroup(CBall.exact(p[sel].reshape(-1, 1)), upper, t)
            groups.append((g, CBall.exact(res[sel].reshape(-1, 1))))
    return HarmonicSum(
        t,
        tuple(groups),
        CBall.exact(np.array([c1])),
        CBall.exact(np.array([c2])),
        order0,
        m_shift,
        phi,
        pref,
    )
