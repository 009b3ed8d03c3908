"""One stage of a filter cascade: its Tustin coefficients and the continuous filter."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._units import TWO_PI
from ..errors import InvalidParameter
from .bilinear import trim_leading_zeros

__all__ = ["FilterStage"]


@dataclass(frozen=True)
class FilterStage:
    """One stage of a cascade: Tustin (b, a) and the continuous (num, den) it came from.

    Attributes
    ----------
    b, a : tuple of float
        Discrete coefficients in powers of z^-1, equal length n + 1, a[0] = 1
        (the transfer function, for analysis).
    num_s, den_s : tuple of float
        Continuous numerator and denominator, highest power of s first (rad/s).
    delta_b, delta_a : tuple of float
        The same transfer function in the increment operator d = z - 1, powers
        of d^-1 (:func:`~.bilinear.tustin_delta`), delta_a[0] = 1,
        delta_b[0] = b[0]: the coefficients the controller runs.
    """

    b: tuple[float, ...]
    a: tuple[float, ...]
    num_s: tuple[float, ...]
    den_s: tuple[float, ...]
    delta_b: tuple[float, ...] = ()
    delta_a: tuple[float, ...] = ()

    @property
    def order(self) -> int:
        """Number of states n."""
        return len(self.a) - 1

    @property
    def pole_hz(self) -> float:
        """Natural frequency of the continuous denominator, Hz (a section's pole)."""
        den = trim_leading_zeros(self.den_s)
        if den.size < 2:
            return 0.0
        roots = np.roots(den)
        return float(np.max(np.abs(roots))) / TWO_PI

    def padded(self, order: int) -> FilterStage:
        """The same filter with trailing zero coefficients up to ``order`` states."""
        pad = order - self.order
        if pad < 0:
            raise InvalidParameter("order", order, f"below the stage order {self.order}")
        z = (0.0,) * pad
        return FilterStage(
            self.b + z, self.a + z, self.num_s, self.den_s, self.delta_b + z, self.delta_a + z
        )

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FilterStage:
        """The inverse of :meth:`to_dict`."""
        return cls(
            *(
                tuple(float(x) for x in d.get(k, ()))
                for k in ("b", "a", "num_s", "den_s", "delta_b", "delta_a")
            )
        )

    def to_dict(self) -> dict[str, list[float]]:
        return {
            "b": list(self.b),
            "a": list(self.a),
            "num_s": list(self.num_s),
            "den_s": list(self.den_s),
            "delta_b": list(self.delta_b),
            "delta_a": list(self.delta_a),
        }
