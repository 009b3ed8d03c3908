"""PD gains and DOB filter parameters: the small value types every module shares."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from .._validate import finite, nonnegative, physical

__all__ = ["Gains", "PDGains", "DobFilter", "BUTTERWORTH_DAMPING"]

#: Damping ratio of the second-order Butterworth DOB filter of eq. (15).
BUTTERWORTH_DAMPING = 1.0 / math.sqrt(2.0)


class Gains(Protocol):
    """PD gains: ``kp`` (–), ``kd`` (s), the D-filter time constant ``d_filter_tau`` (s; 0: none).

    :class:`PDGains`, :class:`~sea_design.tuning.PDDesign` and
    :class:`~sea_design.discrete.DiscreteControllerDesign` all are.
    """

    @property
    def kp(self) -> float: ...

    @property
    def kd(self) -> float: ...

    @property
    def d_filter_tau(self) -> float: ...


@dataclass(frozen=True)
class PDGains:
    """Inner-loop PD gains C(s) = K_P + K_D s on the spring-torque error.

    Parameters
    ----------
    kp : float
        Proportional gain K_P, dimensionless (N·m per N·m of torque error).
    kd : float
        Derivative gain K_D, s.
    d_filter_tau : float
        Time constant of an optional first-order filter on the D term,
        K_D s / (τ_f s + 1), s. 0 means no filter (the paper's model).
    """

    kp: float
    kd: float
    d_filter_tau: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", finite("kp", self.kp))
        object.__setattr__(self, "kd", finite("kd", self.kd))
        object.__setattr__(self, "d_filter_tau", nonnegative("d_filter_tau", self.d_filter_tau))


@dataclass(frozen=True)
class DobFilter:
    """The DOB filter Q(s) = ω_q² / (s² + 2 ζ_q ω_q s + ω_q²), eq. (15) with general damping.

    Parameters
    ----------
    cutoff_hz : float
        ω_q / 2π, Hz.
    damping : float
        ζ_q (1/√2: Butterworth).

    Examples
    --------
    >>> from sea_design import DobFilter
    >>> q = DobFilter(10.0)  # Butterworth, ζ_q = 1/√2
    >>> round(q.damping, 4)
    0.7071
    """

    cutoff_hz: float = 10.0
    damping: float = BUTTERWORTH_DAMPING

    def __post_init__(self) -> None:
        object.__setattr__(self, "cutoff_hz", physical("q_cutoff_hz", self.cutoff_hz, "frequency"))
        object.__setattr__(self, "damping", physical("q_damping", self.damping, "damping_ratio"))

    @property
    def omega_q(self) -> float:
        """Cutoff ω_q, rad/s."""
        return 2.0 * math.pi * self.cutoff_hz

    @property
    def q0(self) -> float:
        """ω_q², rad²/s²."""
        return self.omega_q**2

    @property
    def q1(self) -> float:
        """2 ζ_q ω_q, rad/s."""
        return 2.0 * self.damping * self.omega_q
