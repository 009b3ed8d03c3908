"""Floating-point values with rigorous absolute error bounds (running error analysis).

An :class:`ErrorBounded` holds a float (array) ``v`` and a bound ``e`` with
|v − v_exact| ≤ e, where v_exact is the value the same expression has in
exact arithmetic on exact inputs. Each operation adds the propagated error
plus the rounding of its own result (IEEE double, round to nearest):

* a sum or difference: u·|result| with u = 2⁻⁵³ (a sum that underflows is exact);
* a product (and :meth:`ErrorBounded.rounded`): u·|result| + η, η = 2⁻¹⁰⁶⁵. A
  result in the subnormal range (or flushed to 0) has an absolute rounding error up
  to 2⁻¹⁰⁷⁵, and each of the few products in the bound's own arithmetic may lose
  another 2⁻¹⁰⁷⁵ when it underflows; η covers both with room to spare.

Overflow needs no term: an infinite value has an infinite bound, so ``lo``/``hi``
become ±inf or NaN and every comparison a proof relies on is False. The bounds are
themselves computed in floating point; :meth:`ErrorBounded.bound` inflates them by
1 + 2⁻³⁰, which exceeds the relative rounding error of fewer than 10⁶ bound
operations.

Only +, −, × and non-negative integer powers are supported: exactly what the
operator-generic generated formulas use.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ErrorBounded", "DDErrorBounded", "U", "ETA", "two_sum", "two_prod"]

U = 2.0**-53
#: absolute rounding allowance of one product (underflow), see the module docstring
ETA = 2.0**-1065
_INFLATE = 1.0 + 2.0**-30


class ErrorBounded:
    """A value with an absolute error bound; numpy arrays broadcast."""

    __slots__ = ("e", "v")
    __array_priority__ = 100  # so ndarray * ErrorBounded defers to us

    def __init__(self, v, e=0.0):
        self.v = v
        self.e = e

    @classmethod
    def rounded(cls, v) -> ErrorBounded:
        """A value that is the rounded result of one exact operation."""
        return cls(v, U * np.abs(v) + ETA)

    @staticmethod
    def _lift(x) -> ErrorBounded:
        return x if isinstance(x, ErrorBounded) else ErrorBounded(x, 0.0)  # ints are exact

    def __add__(self, other):
        o = self._lift(other)
        v = self.v + o.v
        return ErrorBounded(v, self.e + o.e + U * np.abs(v))

    __radd__ = __add__

    def __sub__(self, other):
        o = self._lift(other)
        v = self.v - o.v
        return ErrorBounded(v, self.e + o.e + U * np.abs(v))

    def __rsub__(self, other):
        return self._lift(other).__sub__(self)

    def __neg__(self):
        return ErrorBounded(-self.v, self.e)

    def __mul__(self, other):
        if isinstance(other, int) and not isinstance(other, bool):
            v = self.v * other
            return ErrorBounded(v, abs(other) * self.e + U * np.abs(v) + ETA)
        o = self._lift(other)
        v = self.v * o.v
        return ErrorBounded(
            v,
            np.abs(self.v) * o.e + np.abs(o.v) * self.e + self.e * o.e + U * np.abs(v) + ETA,
        )

    __rmul__ = __mul__

    def __pow__(self, n: int):
        if not isinstance(n, int) or n < 0:
            raise TypeError("only non-negative integer powers are supported")
        if n == 0:
            return ErrorBounded(np.ones_like(self.v), 0.0)
        out = self
        for _ in range(n - 1):
            out = out * self
        return out

    def bound(self):
        """The error bound, inflated to cover the rounding of the bound arithmetic."""
        return self.e * _INFLATE

    @property
    def lo(self):
        """A rigorous lower bound (rounded outward)."""
        return np.nextafter(self.v - self.bound(), -np.inf)

    @property
    def hi(self):
        """A rigorous upper bound (rounded outward)."""
        return np.nextafter(self.v + self.bound(), np.inf)


# -- double-double values with rigorous error bounds ----------------------------------------

_SPLIT = 134217729.0  # 2^27 + 1 (Veltkamp)


def two_sum(a, b):
    """(s, t) with s = fl(a + b) and s + t = a + b exactly (Knuth)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def two_prod(a, b):
    """(p, t) with p = fl(a b) and p + t = a b exactly (Dekker, no FMA).

    Exact unless a product underflows (an absolute error below 2⁻¹⁰⁶⁸) or
    |a|, |b| > 2⁹⁹⁵ (the split overflows: NaN, never a wrong finite value).
    """
    p = a * b
    ca, cb = _SPLIT * a, _SPLIT * b
    ah = ca - (ca - a)
    bh = cb - (cb - b)
    al, bl = a - ah, b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


class DDErrorBounded:
    """A double-double value v + w (exactly that sum, |w| ≲ u|v|) with an error bound e.

    Each operation is an error-free transformation (:func:`two_sum`,
    :func:`two_prod`) of the high parts plus a few ordinary roundings of the
    low-order terms, whose errors (u times the rounded term, plus η per product
    for underflow) are added to the propagated bound; the low-low product of a
    multiplication is dropped and its magnitude added. The result is bounds
    about 2⁵³ times tighter than :class:`ErrorBounded` at about ten times the
    cost. Supports +, −, × (floats and ints are exact operands) and
    non-negative integer powers: what the generated formulas use. ``lo``/``hi``
    are rigorous bounds, as for :class:`ErrorBounded`.
    """

    __slots__ = ("e", "v", "w")
    __array_priority__ = 100

    def __init__(self, v, w=0.0, e=0.0):
        self.v = v
        self.w = w
        self.e = e

    @classmethod
    def product(cls, a, b) -> DDErrorBounded:
        """The exact product of two floats."""
        p, t = two_prod(a, b)
        return cls(p, t, 2 * ETA)

    @classmethod
    def reciprocal(cls, a) -> DDErrorBounded:
        """1/a for a float a ≠ 0 (relative error about 3u²)."""
        h = 1.0 / a
        p, t = two_prod(a, h)
        r = (1.0 - p) - t  # 1 − p is exact (Sterbenz: p ∈ [1/2, 2])
        lo = r / a
        return cls(h, lo, 3 * U * np.abs(lo) + 2 * ETA)

    @staticmethod
    def _lift(x) -> DDErrorBounded:
        if isinstance(x, DDErrorBounded):
            return x
        return DDErrorBounded(float(x) if np.isscalar(x) else x)  # type: ignore[arg-type]  # floats, ints: exact

    def value(self):
        """v + w rounded to a float (an estimate)."""
        return self.v + self.w

    def __add__(self, other):
        o = self._lift(other)
        s, t = two_sum(self.v, o.v)
        u1 = t + self.w
        u2 = u1 + o.w
        v, w = two_sum(s, u2)
        return DDErrorBounded(v, w, self.e + o.e + U * (np.abs(u1) + np.abs(u2)))

    __radd__ = __add__

    def __neg__(self):
        return DDErrorBounded(-self.v, -self.w, self.e)

    def __sub__(self, other):
        return self + (-self._lift(other))

    def __rsub__(self, other):
        return self._lift(other) + (-self)

    def __mul__(self, other):
        o = self._lift(other)
        p, t = two_prod(self.v, o.v)
        c1 = self.v * o.w
        c2 = self.w * o.v
        c3 = c1 + c2
        c4 = t + c3
        v, w = two_sum(p, c4)
        a_abs = np.abs(self.v) + np.abs(self.w)
        b_abs = np.abs(o.v) + np.abs(o.w)
        e = (
            a_abs * o.e
            + b_abs * self.e
            + self.e * o.e
            + U * (np.abs(c1) + np.abs(c2) + np.abs(c3) + np.abs(c4))
            + np.abs(self.w) * np.abs(o.w)  # the dropped low-low product
            + 4 * ETA
        )
        return DDErrorBounded(v, w, e)

    __rmul__ = __mul__

    def __pow__(self, n: int):
        if not isinstance(n, int) or n < 0:
            raise TypeError("only non-negative integer powers are supported")
        if n == 0:
            return DDErrorBounded(np.ones_like(self.v))
        out = self
        for _ in range(n - 1):
            out = out * self
        return out

    def bound(self):
        """The error bound, inflated to cover the rounding of the bound arithmetic."""
        return self.e * _INFLATE

    @property
    def lo(self):
        """A rigorous lower bound of the exact value (rounded outward twice)."""
        x = np.nextafter(self.w - self.bound(), -np.inf)
        return np.nextafter(self.v + x, -np.inf)

    @property
    def hi(self):
        """A rigorous upper bound of the exact value (rounded outward twice)."""
        x = np.nextafter(self.w + self.bound(), np.inf)
        return np.nextafter(self.v + x, np.inf)
