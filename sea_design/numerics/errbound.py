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

__all__ = ["ErrorBounded", "U", "ETA"]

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
