"""Exact rational arithmetic for certificates (python-flint).

Every float is a rational number; certificates are proofs about the rational
values of the float parameters actually used. Polynomial sign questions are
settled by Arb's rigorous real-root isolation (``fmpq_poly.complex_roots``:
isolating balls, exact multiplicities, real roots with an exactly zero
imaginary part), raising the working precision until every root is resolved.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import flint

__all__ = [
    "q",
    "q_to_float",
    "q_str",
    "HalfLineSign",
    "halfline_sign",
    "hurwitz_stable",
    "schur_stable",
    "poly_eval",
]


def q(x: float | int | Fraction) -> flint.fmpq:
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
    positive roots of even multiplicity.
    """

    nonnegative: bool
    strictly_positive: bool
    sign_change_roots: tuple[float, ...]
    touch_roots: tuple[float, ...]
    degree: int
    precision_bits: int


def halfline_sign(coeffs_high_first: Sequence[flint.fmpq]) -> HalfLineSign:
    """Decide exactly whether p(x) = Σ c_i x^i ≥ 0 for all x ≥ 0.

    p ≥ 0 on [0, ∞) iff p ≡ 0, or its leading coefficient is positive and it
    has no real root of odd multiplicity in (0, ∞) (between such roots the sign
    is constant and equals the sign at +∞).
    """
    coeffs = list(coeffs_high_first)
    while coeffs and coeffs[0] == 0:
        coeffs.pop(0)
    if not coeffs:
        return HalfLineSign(True, False, (), (), -1, 0)
    lead_pos = coeffs[0] > 0
    p0 = coeffs[-1]
    # x = 0 roots do not change the sign on (0, ∞): strip them
    while coeffs[-1] == 0:
        coeffs.pop()
    p = flint.fmpq_poly(list(reversed(coeffs)))
    old = flint.ctx.prec
    try:
        prec = 64
        while True:
            flint.ctx.prec = prec
            roots = p.complex_roots() if p.degree() > 0 else []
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
                raise ArithmeticError("root isolation did not resolve the real roots")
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
