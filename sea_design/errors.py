"""Exception classes of sea-design.

All errors raised on purpose by the package derive from :class:`SeaDesignError`
and from :class:`ValueError`, so callers may catch either.
"""

from __future__ import annotations

__all__ = [
    "SeaDesignError",
    "InvalidParameter",
    "InfeasibleDesign",
    "CertificationError",
    "InvalidData",
    "NotIdentifiable",
]


class SeaDesignError(Exception):
    """Base class of every error that sea-design raises on purpose."""


class InvalidParameter(SeaDesignError, ValueError):
    """A parameter is out of its domain; the message names the field and value."""

    def __init__(self, field: str, value: object, requirement: str) -> None:
        self.field = field
        self.value = value
        self.requirement = requirement
        super().__init__(f"{field}={value!r}: {requirement}")


class InfeasibleDesign(SeaDesignError, ValueError):
    """A demand that no admissible controller meets.

    ``constraint`` names what fails (``"kp > 0"``, ``"kd >= 0"``, ...) and the
    message says what would fix it.
    """

    def __init__(self, message: str, constraint: str = "", **details: float) -> None:
        self.constraint = constraint
        self.details = dict(details)
        super().__init__(message)


class CertificationError(SeaDesignError, RuntimeError):
    """A certificate could not be established (e.g. numerical breakdown)."""


class InvalidData(SeaDesignError, ValueError):
    """A data or parameter file is malformed; the message names the file, line and column or key."""


class NotIdentifiable(SeaDesignError, ValueError):
    """The data do not determine a parameter (too little excitation, a missing channel).

    ``parameters`` names what is not identifiable; the message says what
    excitation or measurement would make it so.
    """

    def __init__(self, message: str, parameters: tuple[str, ...] = ()) -> None:
        self.parameters = tuple(parameters)
        super().__init__(message)
