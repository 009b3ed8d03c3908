"""Exception classes of sea-design.

All errors raised on purpose by the package derive from :class:`SeaDesignError`.
Bad input and infeasible demands are also :class:`ValueError` (callers may
catch either); a proof or a simulation that breaks down is a
:class:`RuntimeError` (:class:`CertificationError`, :class:`SimulationError`).
"""

from __future__ import annotations

__all__ = [
    "SeaDesignError",
    "InvalidParameter",
    "InvalidType",
    "TooLarge",
    "OutputRefused",
    "InfeasibleDesign",
    "CertificationError",
    "SimulationError",
    "InvalidData",
    "NotIdentifiable",
    "BoxRefused",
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


class InvalidType(InvalidParameter, TypeError):
    """A parameter has the wrong type (``None``, a string where a number is due, ...).

    Both a :class:`TypeError` and (as every :class:`InvalidParameter`) a
    :class:`ValueError`; strings are never converted to numbers.
    """


class TooLarge(InvalidParameter):
    """A problem whose estimated memory or run time exceeds the limit.

    The message gives the estimate and the limit; the limit is lifted inside
    ``with sea_design.allow_large():`` (CLI: ``--allow-large``).
    """


class OutputRefused(InvalidParameter):
    """An output path is refused before anything is computed or written.

    ``field`` names the option (``output``, ``plot``, ``checkpoint``, ...).
    """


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


class SimulationError(SeaDesignError, RuntimeError):
    """A virtual-bench run cannot deliver its result (e.g. the closed loop diverged)."""


class InvalidData(SeaDesignError, ValueError):
    """A data or parameter file is malformed; the message names the file, line and column or key.

    ``key`` is the offending key when there is one (``"jm"``, ``"uncertainty.k"``).
    """

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


class NotIdentifiable(SeaDesignError, ValueError):
    """The data do not determine a parameter (too little excitation, a missing channel).

    ``parameters`` names what is not identifiable; the message says what
    excitation or measurement would make it so.
    """

    def __init__(self, message: str, parameters: tuple[str, ...] = ()) -> None:
        self.parameters = tuple(parameters)
        super().__init__(message)


class BoxRefused(SeaDesignError, ValueError):
    """An identified uncertainty box is not handed to the robust certificate.

    The fit that produced it failed a test of its own assumptions (its residual
    is not white: the model leaves something out, and the box may miss the true
    plant). ``test`` names the test, ``p_value`` and ``threshold`` its figures;
    the message names the option that accepts the box explicitly.
    """

    def __init__(
        self,
        message: str,
        test: str = "",
        p_value: float = float("nan"),
        threshold: float = float("nan"),
    ) -> None:
        self.test = test
        self.p_value = p_value
        self.threshold = threshold
        super().__init__(message)
