"""Exact rational arithmetic for certificates (python-flint).

Every float is a rational number; certificates are proofs about the rational
values of the float parameters actually used. Polynomial sign questions are
settled by Arb's rigorous real-root isolation (``fmpq_poly.complex_roots``:
isolating balls, exact multiplicities, real roots with an exactly zero
imaginary part), raising the working precision until every root is resolved.
For low degrees an exact Sturm sequence first counts the distinct positive
roots; when there are none the answer needs no root isolation (15x faster).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import flint

from ..errors import CertificationError

__all__ = [
    "q",
    "q_to_float",
    "q_str",
    "HalfLineSign",
    "halfline_sign",
    "hurwitz_stable",
    "schur_stable",
    "poly_eval",
    "positive_root_count",
    "nonnegative_on_halfline",
]

#: degrees up to which :func:`halfline_sign` tries the Sturm count first
_STURM_MAX_DEGREE = 4


def q(x: float | int | Fraction | flint.fmpq) -> flint.fmpq:
    """The exact rational value of a float (or int / Fraction)."""
    if isinstance(x, flint.fmpq):
        return x
    if isinstance(x, Fraction):
        return flint.fmpq(x.numerator, x.denominator)
    n, d = float(x).as_integer_ratio() if not isinstance(x, int) else (x, 1)
    return flint.fmpq(n, d)


def q_to_float(x: flint.fmpq) -> float:
    return (
        int(x.p) / int(x.q)
        if abs(int(x.p)).bit_length() < 1000
        else float(Fraction(int(x.p), int(x.q)))
    )


def q_str(x: flint.fmpq) -> str:
    return f"{int(x.p)}/{int(x.q)}" if x.q != 1 else str(int(x.p))


def poly_eval(coeffs_high_first: Sequence[flint.fmpq], x: flint.fmpq) -> flint.fmpq:
    acc = flint.fmpq(0)
    for c in coeffs_high_first:
        acc = acc * x + c
    return acc


@dataclass(frozen=True)
class HalfLineSign:
    """Outcome of the exact sign test of a polynomial on [0, ∞).

    ``nonnegative`` is a proof (exact root isolation); ``strictly_positive``
    additionally excludes zeros on [0, ∞). ``sign_change_roots`` are the
    positive real roots of odd multiplicity (floats of the isolating balls'
    midpoints) — where the polynomial changes sign; ``touch_roots`` the
    positive roots of even multiplicity. ``precision_bits`` is the Arb precision
    used (0 when an exact Sturm count settled it).
    """

    nonnegative: bool
    strictly_positive: bool
    sign_change_roots: tuple[float, ...]
    touch_roots: tuple[float, ...]
    degree: int
    precision_bits: int


def _sign_changes(values) -> int:
    signs = [v > 0 for v in values if v != 0]
    return sum(1 for u, w in itertools.pairwise(signs) if u != w)


def _sturm(p: flint.fmpq_poly) -> tuple[int, bool]:
    """(distinct real roots of p in (0, ∞), p square-free); p(0) ≠ 0 (Sturm's theorem).

    The Sturm sequence p, p', −rem(p, p'), … ends at gcd(p, p'), so multiple
    roots count once and p is square-free iff it ends in a constant.
    """
    if p.degree() <= 0:
        return 0, True
    seq = [p, p.derivative()]
    while seq[-1].degree() > 0:
        r = -(seq[-2] % seq[-1])
        if r == 0:
            break
        seq.append(r)
    at_zero = _sign_changes([s(0) for s in seq])
    at_inf = _sign_changes([s.leading_coefficient() for s in seq])
    return at_zero - at_inf, seq[-1].degree() == 0


def positive_root_count(p: flint.fmpq_poly) -> int:
    """Number of distinct real roots of ``p`` in (0, ∞), exactly (Sturm's theorem).

    ``p`` must not vanish at 0 (strip the factor x first).
    """
    return _sturm(p)[0]


def _trimmed(coeffs_high_first: Sequence[flint.fmpq]) -> tuple[list, flint.fmpq | None]:
    """Coefficients without leading zeros and without the factor x^m; and p(0) (None if p ≡ 0)."""
    coeffs = list(coeffs_high_first)
    while coeffs and coeffs[0] == 0:
        coeffs.pop(0)
    if not coeffs:
        return coeffs, None
    p0 = coeffs[-1]
    while coeffs[-1] == 0:
        coeffs.pop()
    return coeffs, p0


def nonnegative_on_halfline(coeffs_high_first: Sequence[flint.fmpq]) -> bool:
    """Exactly whether p(x) = Σ c_i x^i ≥ 0 for all x ≥ 0 (the verdict of :func:`halfline_sign`).

    For low degrees from the Sturm count alone: no positive root, or a square-free p
    with one (a simple root, where p changes sign); root isolation otherwise.
    """
    coeffs, p0 = _trimmed(coeffs_high_first)
    if p0 is None:
        return True
    if len(coeffs) - 1 <= _STURM_MAX_DEGREE:
        count, squarefree = _sturm(flint.fmpq_poly(list(reversed(coeffs))))
        if count == 0:
            return bool(coeffs[0] > 0)
        if squarefree:
            return False
    return halfline_sign(coeffs_high_first).nonnegative


def halfline_sign(coeffs_high_first: Sequence[flint.fmpq]) -> HalfLineSign:
    """Decide exactly whether p(x) = Σ c_i x^i ≥ 0 for all x ≥ 0.

    p ≥ 0 on [0, ∞) iff p ≡ 0, or its leading coefficient is positive and it
    has no real root of odd multiplicity in (0, ∞) (between such roots the sign
    is constant and equals the sign at +∞).
    """
    # x = 0 roots do not change the sign on (0, ∞): strip them
    coeffs, p0 = _trimmed(coeffs_high_first)
    if p0 is None:
        return HalfLineSign(True, False, (), (), -1, 0)
    lead_pos = coeffs[0] > 0
    p = flint.fmpq_poly(list(reversed(coeffs)))
    if p.degree() <= _STURM_MAX_DEGREE and positive_root_count(p) == 0:
        # no root in (0, ∞): the sign there is that of the leading coefficient
        return HalfLineSign(lead_pos, lead_pos and p0 != 0, (), (), p.degree(), 0)
    old = flint.ctx.prec
    try:
        prec = 64
        while True:
            flint.ctx.prec = prec
            roots: list[tuple[Any, int]] = (
                list(p.complex_roots()) if p.degree() > 0 else []  # type: ignore[arg-type]
            )
            odd: list[float] = []
            even: list[float] = []
            unresolved = False
            for r, mult in roots:
                if not r.imag.is_zero():
                    # real roots come with an exactly zero imaginary part; a
                    # non-real root's isolating ball must exclude the real axis
                    unresolved |= bool(r.imag.contains(0))
                    continue
                if r.real > 0:
                    (odd if mult % 2 else even).append(float(r.real.mid()))
                elif not r.real < 0:
                    unresolved = True  # ball straddles 0 (the root itself is nonzero)
            if not unresolved:
                break
            prec *= 2
            if prec > 1 << 16:
                raise CertificationError("root isolation did not resolve the real roots")
    finally:
        flint.ctx.prec = old
    nonneg = lead_pos and not odd
    strict = nonneg and not even and p0 != 0
    return HalfLineSign(nonneg, strict, tuple(sorted(odd)), tuple(sorted(even)), p.degree(), prec)


def hurwitz_stable(coeffs_high_first: Sequence[flint.fmpq]) -> bool:
    """Exact Routh–Hurwitz test: all roots strictly in the open left half plane.

    Uses the Routh array on rationals; a zero in the first column means not
    (strictly) stable.
    """
    c = [q(v) for v in coeffs_high_first]
    while c and c[0] == 0:
        c.pop(0)
    if not c:
        return False
    if c[0] < 0:
        c = [-v for v in c]
    n = len(c) - 1
    if n == 0:
        return True
    r0 = c[0::2]
    r1 = c[1::2]
    rows = [r0, r1 + [flint.fmpq(0)] * (len(r0) - len(r1))]
    for _ in range(n - 1):
        a, b = rows[-2], rows[-1]
        if b[0] == 0:
            return False
        new = [(b[0] * a[i + 1] - a[0] * b[i + 1]) / b[0] for i in range(len(a) - 1)]
        new.append(flint.fmpq(0))
        rows.append(new)
    return all(row[0] > 0 for row in rows[: n + 1])


def schur_stable(coeffs_high_first: Sequence[Any]) -> bool:
    """Exact Schur–Cohn–Jury test: all roots of p(z) = Σ c_i z^{n−i} strictly inside |z| < 1.

    The recursion p_{m−1}(z) = (a_0 p_m(z) − a_m p_m^*(z))/z, p^* the
    reversed polynomial (real coefficients): p is Schur stable iff every
    reflection coefficient a_m/a_0 has modulus < 1. Run on integers (the
    rationals over their common denominator), each step divided by its
    content, so there is no rounding and the sizes stay small. A zero leading
    coefficient is dropped; the zero polynomial is not stable.
    """
    c = [q(v) for v in coeffs_high_first]
    while c and c[0] == 0:
        c.pop(0)
    if not c:
        return False
    a = [flint.fmpz(int(v)) for v in reversed(flint.fmpq_poly(list(reversed(c))).numer().coeffs())]
    a += [flint.fmpz(0)] * (len(c) - len(a))  # numer() drops trailing zero terms: none here
    while len(a) > 1:
        a0, an = a[0], a[-1]
        if not abs(an) < abs(a0):
            return False
        m = len(a) - 1
        a = [a0 * a[i] - an * a[m - i] for i in range(m)]
        g = a[0]
        for v in a[1:]:
            g = g.gcd(v)
        a = [v // g for v in a]
    return True
