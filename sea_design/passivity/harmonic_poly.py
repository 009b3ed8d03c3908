"""Exact Gaussian-rational polynomials in ω and the partial fractions of the harmonic sums.

A polynomial p(s) with real rational coefficients evaluated at s = ±jω is a
polynomial in ω with Gaussian-rational coefficients, kept as two exact
python-flint polynomials (re, im). :func:`partial_fractions` splits
N(ω)/Π factors into simple poles (Arb balls, from exact root isolation) and a
pole of order ≤ 2 at ω = 0; see :mod:`.harmonic`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import flint

from ..errors import CertificationError

__all__ = [
    "PREC",
    "GPoly",
    "Factor",
    "at_jw",
    "gmul",
    "gadd",
    "gconj",
    "gabs2",
    "acb_poly_of",
    "PartialFractions",
    "partial_fractions",
    "by_identity",
]

#: Arb working precision (bits) of the pole and residue computations.
PREC = 200
Poly = flint.fmpq_poly
#: p(ω) = re(ω) + j im(ω), exact Gaussian-rational coefficients.
GPoly = tuple[Poly, Poly]
#: A denominator factor: ("w", p) is p(ω); ("s", p, σ) is p(σ j ω), p real in s.
Factor = tuple


def at_jw(p: Poly, sign: int = 1) -> GPoly:
    """p(σ j ω) as a Gaussian polynomial in ω (σ = ±1)."""
    re, im = [], []
    for i, c in enumerate(p.coeffs()):
        unit = [(1, 0), (0, 1), (-1, 0), (0, -1)][(i * (1 if sign > 0 else 3)) % 4]
        re.append(c * unit[0])
        im.append(c * unit[1])
    return Poly(re), Poly(im)


def gmul(a: GPoly, b: GPoly) -> GPoly:
    return a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]


def gadd(a: GPoly, b: GPoly) -> GPoly:
    return a[0] + b[0], a[1] + b[1]


def gconj(a: GPoly) -> GPoly:
    """The polynomial whose values on real ω are the conjugates."""
    return a[0], -a[1]


def gabs2(a: GPoly) -> Poly:
    """|a(ω)|² on real ω: re² + im² (real)."""
    return a[0] * a[0] + a[1] * a[1]


def acb_poly_of(g: GPoly) -> flint.acb_poly:
    n = max(g[0].degree(), g[1].degree()) + 1
    re, im = g[0].coeffs(), g[1].coeffs()
    return flint.acb_poly(
        [
            flint.acb(
                flint.arb(re[i]) if i < len(re) else 0, flint.arb(im[i]) if i < len(im) else 0
            )
            for i in range(max(n, 1))
        ]
    )


def _gdeg(g: GPoly) -> int:
    return max(g[0].degree(), g[1].degree())


def _strip_zero(g: GPoly) -> tuple[GPoly, int]:
    """(g/ω^m, m): remove the zero roots of a Gaussian polynomial."""
    m = 0
    re, im = list(g[0].coeffs()), list(g[1].coeffs())
    while (re or im) and (not re or re[0] == 0) and (not im or im[0] == 0):
        re, im = re[1:], im[1:]
        m += 1
        if not re and not im:
            raise CertificationError("zero polynomial in a harmonic sum")
    return (Poly(re), Poly(im)), m


def _factor_gpoly(f: Factor) -> GPoly:
    if f[0] == "w":
        return f[1], Poly([])
    return at_jw(f[1], f[2])


def _factor_roots(f: Factor) -> list[flint.acb]:
    """Roots in ω of a factor with nonzero constant term (simple roots required)."""
    p: Poly = f[1]
    if p.degree() <= 0:
        return []
    roots = []
    pairs: Any = p.complex_roots()  # [(acb, multiplicity), ...]
    for r, mult in pairs:
        if mult != 1:
            raise CertificationError("a multiple pole in a harmonic sum")
        roots.append(r if f[0] == "w" else flint.acb(0, -f[2]) * r)  # σ j ω = s -> ω = −jσ s
    return roots


def by_identity(cache: dict, obj: Any, make: Any, *extra: Any) -> Any:
    """``make(obj)``, kept in ``cache`` per object (and ``extra``, e.g. the Arb precision the
    value was made at); the object is held, so its id is not reused while cached. For
    exact inputs converted again and again: the Gram sums' B-independent numerators and
    factors (the same objects at every damping B), the float coefficients of the
    estimates' polynomials."""
    key = (id(obj), *extra)
    hit = cache.get(key)
    if hit is not None and hit[0] is obj:
        return hit[1]
    value = make(obj)
    if len(cache) > 512:
        cache.clear()
    cache[key] = (obj, value)
    return value


_FACTORS: dict = {}
_NUMERATORS: dict = {}


class _Prepared:
    """A factor prepared for :func:`partial_fractions`: without its zero roots (``reduced``,
    their count ``zeros``, (σ j)^m or None: ``unit``), its Gaussian polynomial, its
    :func:`_fkey` and, on first use, its roots."""

    __slots__ = ("_roots", "gpoly", "key", "reduced", "unit", "zeros")

    def __init__(self, f: Factor) -> None:
        cs = list(f[1].coeffs())
        m = 0
        while cs and cs[0] == 0:
            cs, m = cs[1:], m + 1
        self.zeros = m
        self.unit = flint.acb(0, f[2]) ** m if f[0] == "s" and m else None  # (σ j)^m
        g = ("w", Poly(cs)) if f[0] == "w" else ("s", Poly(cs), f[2])
        self.reduced, self.gpoly, self.key = g, _factor_gpoly(g), _fkey(g)
        self._roots: list | None = None

    def roots(self) -> list[flint.acb]:
        if self._roots is None:
            self._roots = _factor_roots(self.reduced)
        return self._roots


def _prepare_numerator(num: GPoly) -> tuple:
    """(N without its zero roots, their count, N as an Arb polynomial)."""
    n_red, mn = _strip_zero(num)
    return n_red, mn, acb_poly_of(n_red)


def _times_w(g: GPoly, k: int) -> GPoly:
    """g(ω)·ω^k."""
    sh = Poly([0] * k + [1])
    return g[0] * sh, g[1] * sh


@dataclass(frozen=True)
class PartialFractions:
    """F(ω) = Σ_i r_i/(ω − p_i) + c1/ω + c2/ω² (Arb balls; simple poles p_i ≠ 0).

    ``blocks``: per denominator factor, (factor key, poles, residues).
    """

    blocks: list
    c1: flint.acb
    c2: flint.acb
    order0: int
    num: GPoly | None = None
    den: GPoly | None = None
    const: flint.acb | None = None

    @property
    def poles(self) -> list:
        return [p for _, ps, _ in self.blocks for p in ps]

    @property
    def residues(self) -> list:
        return [r for _, _, rs in self.blocks for r in rs]


def _fkey(f: Factor):
    return (f[0], f[2] if f[0] == "s" else 0, tuple((c.p, c.q) for c in f[1].coeffs()))


def partial_fractions(num: GPoly, factors: Sequence[Factor]) -> PartialFractions:
    """Partial fractions of N(ω)/Π factors (call with ``flint.ctx.prec`` set high).

    Raises
    ------
    CertificationError
        Multiple or coincident poles, a pole of order > 2 at 0, or a decay
        slower than ω⁻².
    """
    gfac: GPoly = (Poly([1]), Poly([]))
    order0 = 0
    reduced: list[_Prepared] = []
    const = flint.acb(1)
    for f in factors:
        fac = by_identity(_FACTORS, f, _Prepared, flint.ctx.prec)
        order0 += fac.zeros
        if fac.unit is not None:
            const *= fac.unit
        reduced.append(fac)
        gfac = gmul(gfac, fac.gpoly)
    n_red, mn, nn = by_identity(_NUMERATORS, num, _prepare_numerator, flint.ctx.prec)
    order0 -= mn
    if order0 < 0:
        n_red, order0 = _times_w(n_red, -order0), 0
        nn = acb_poly_of(n_red)
    if order0 > 2:
        raise CertificationError("a pole of order > 2 at omega = 0 in a harmonic sum")
    if _gdeg(gfac) + order0 < _gdeg(n_red) + 2:
        raise CertificationError("harmonic sum does not decay like omega^-2")
    den = acb_poly_of(gfac) * const
    dden = den.derivative()
    blocks = []
    allp: list = []
    for fac in reduced:
        ps = fac.roots()
        rs = [nn(r) / (dden(r) * r**order0) for r in ps]
        blocks.append((fac.key, ps, rs))
        allp.extend(ps)
    for i in range(len(allp)):
        for j in range(i):
            if allp[i].overlaps(allp[j]):
                raise CertificationError("coincident poles in a harmonic sum")
    zero = flint.acb(0)
    c1 = c2 = zero
    if order0 >= 1:
        g0 = nn(zero) / den(zero)
        if order0 == 1:
            c1 = g0
        else:
            c2 = g0
            c1 = (nn.derivative()(zero) * den(zero) - nn(zero) * dden(zero)) / den(zero) ** 2
    return PartialFractions(blocks, c1, c2, order0, n_red, gfac, const)
