"""Boundary validation helpers shared by constructors, public functions and the CLI.

Numbers are real numbers (``int``, ``float``, numpy scalars): strings, ``None``,
``bool`` and complex values are refused with :class:`~sea_design.errors.InvalidType`
(a ``TypeError``) naming the parameter, never converted. :data:`PHYSICAL_RANGES`
is the one table of the ranges a physical input may take (documented in
``docs/input_ranges.md``); :func:`physical` checks a value against it, and the
CLI's ``quantity(kind)`` argument type uses the same table.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from .errors import InvalidParameter, InvalidType

__all__ = [
    "finite",
    "positive",
    "nonnegative",
    "in_range",
    "integer",
    "instance",
    "physical",
    "Range",
    "PHYSICAL_RANGES",
]


def _real(field: str, value: object) -> float:
    """``value`` as a float if it is a real number; :class:`InvalidType` otherwise."""
    if isinstance(value, bool) or value is None or isinstance(value, (str, bytes, complex)):
        raise InvalidType(field, value, "must be a real number (int or float)")
    if isinstance(value, numbers.Real):
        return float(value)
    if hasattr(value, "__float__") and getattr(value, "ndim", 0) == 0:  # 0-d arrays, mpmath, flint
        try:
            return float(value)
        except (TypeError, ValueError):
            pass
    raise InvalidType(field, value, "must be a real number (int or float)")


def finite(field: str, value: object) -> float:
    """Return ``value`` as a finite float or raise :class:`InvalidParameter`."""
    x = _real(field, value)
    if not math.isfinite(x):
        raise InvalidParameter(field, value, "must be finite")
    return x


def positive(field: str, value: object) -> float:
    x = finite(field, value)
    if x <= 0.0:
        raise InvalidParameter(field, value, "must be > 0")
    return x


def nonnegative(field: str, value: object) -> float:
    x = finite(field, value)
    if x < 0.0:
        raise InvalidParameter(field, value, "must be >= 0")
    return x


def in_range(
    field: str, value: object, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False
) -> float:
    x = finite(field, value)
    bad_lo = x <= lo if lo_open else x < lo
    bad_hi = x >= hi if hi_open else x > hi
    if bad_lo or bad_hi:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise InvalidParameter(field, value, f"must lie in {lb}{lo:g}, {hi:g}{rb}")
    return x


def integer(field: str, value: object, lo: int | None = None, hi: int | None = None) -> int:
    """An ``int`` (numpy integers too; not ``bool``, not a float) in ``[lo, hi]``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidType(field, value, "must be an integer")
    n = int(value)
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        lo_s = "-inf" if lo is None else str(lo)
        hi_s = "inf" if hi is None else str(hi)
        raise InvalidParameter(field, value, f"must be an integer in [{lo_s}, {hi_s}]")
    return n


def instance(field: str, value: object, types: type | tuple[type, ...], what: str) -> object:
    """``value`` if it is an instance of ``types``, else :class:`InvalidType` naming ``what``."""
    if not isinstance(value, types):
        raise InvalidType(field, value, f"must be {what}, not {type(value).__name__}")
    return value


@dataclass(frozen=True)
class Range:
    """The physical range of a kind of input: ``[lo, hi]`` (``(lo, hi]`` if ``lo_open``)."""

    lo: float
    hi: float
    unit: str
    what: str
    lo_open: bool = False

    def text(self) -> str:
        lb = "(" if self.lo_open else "["
        unit = f" {self.unit}" if self.unit else ""
        return f"{lb}{self.lo:g}, {self.hi:g}]{unit}"

    def contains(self, x: float) -> bool:
        above = x > self.lo if self.lo_open else x >= self.lo
        return above and x <= self.hi


#: The accepted range of every kind of physical input (see docs/input_ranges.md):
#: wide enough for any series elastic actuator from a finger joint to a
#: crane, narrow enough that no intermediate quantity overflows.
PHYSICAL_RANGES: dict[str, Range] = {
    "inertia": Range(1e-9, 1e6, "kg*m^2", "reflected motor inertia"),
    "motor_damping": Range(0.0, 1e7, "N*m*s/rad", "reflected motor damping"),
    "stiffness": Range(1e-3, 1e10, "N*m/rad", "spring stiffness"),
    "delay": Range(0.0, 1.0, "s", "loop delay"),
    "torque_limit": Range(1e-6, 1e7, "N*m", "motor torque limit"),
    "torque": Range(-1e7, 1e7, "N*m", "torque"),
    "step_amplitude": Range(1e-6, 1e7, "N*m", "step amplitude"),
    "periods": Range(2.25, 1e4, "", "number of periods per identification sine"),
    "frequency": Range(1e-4, 1e6, "Hz", "frequency (bandwidth, filter cutoff)"),
    "rate": Range(1e-3, 1e9, "Hz", "sample rate"),
    "damping_ratio": Range(1e-9, 1e3, "", "damping ratio"),
    "time_constant": Range(1e-9, 1e9, "s", "time constant j_m/b_m"),
    "angular_frequency": Range(1e-4, 1e10, "rad/s", "angular frequency"),
    "duration": Range(1e-6, 1e5, "s", "simulated duration"),
    "fraction": Range(0.0, 1.0, "", "fraction"),
    "environment_damping": Range(0.0, 1e7, "N*m*s/rad", "environment damping"),
    "confidence": Range(0.0, 0.999999, "", "confidence level", lo_open=True),
    "energy": Range(0.0, 1e9, "J", "energy", lo_open=True),
    "attenuation": Range(0.0, 1.0, "", "attenuation factor", lo_open=True),
    "velocity": Range(0.0, 1e6, "rad/s", "velocity", lo_open=True),
}


def physical(field: str, value: object, kind: str) -> float:
    """``value`` as a float inside ``PHYSICAL_RANGES[kind]``, else :class:`InvalidParameter`."""
    r = PHYSICAL_RANGES[kind]
    x = finite(field, value)
    if not r.contains(x):
        raise InvalidParameter(field, value, f"outside the physical range {r.text()} of a {r.what}")
    return x
