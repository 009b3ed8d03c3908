"""The series elastic actuator model of eqs. (1)–(3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import physical

__all__ = ["Actuator"]


@dataclass(frozen=True)
class Actuator:
    """A series elastic actuator, eq. (1), reflected to the joint side.

    Parameters
    ----------
    jm : float
        Reflected motor inertia j_m, kg·m².
    bm : float
        Reflected motor damping b_m, N·m·s/rad.
    k : float
        Series spring stiffness, N·m/rad.
    ti : float
        Delay from controller to motor T_i, s.
    to : float
        Delay from torque sensor to controller T_o, s.
    tau_max : float or None
        Motor torque limit, N·m (None: unlimited).
    name : str
        Free-form label.

    Raises
    ------
    sea_design.InvalidParameter
        (a ``ValueError``) naming the field and value, for values outside
        their physical range (:data:`sea_design._validate.PHYSICAL_RANGES`,
        ``docs/input_ranges.md``: e.g. ``jm <= 0``, negative delays, non-finite
        values); ``InvalidType`` (also a ``TypeError``) for non-numbers.

    Examples
    --------
    >>> import sea_design as sd
    >>> act = sd.Actuator(jm=0.9851, bm=1.9702, k=1534.0, ti=1e-3, to=2e-3, tau_max=225.0)
    >>> act.total_delay, act.has_delays
    (0.003, True)
    >>> round(act.omega_n, 2)  # sqrt(k / j_m), rad/s
    39.46
    >>> sd.Actuator(jm=-1.0, bm=1.0, k=1.0)
    Traceback (most recent call last):
    ...
    sea_design.errors.InvalidParameter: jm=-1.0: outside the physical range ...
    """

    jm: float
    bm: float
    k: float
    ti: float = 0.0
    to: float = 0.0
    tau_max: float | None = None
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "jm", physical("jm", self.jm, "inertia"))
        object.__setattr__(self, "bm", physical("bm", self.bm, "motor_damping"))
        object.__setattr__(self, "k", physical("k", self.k, "stiffness"))
        object.__setattr__(self, "ti", physical("ti", self.ti, "delay"))
        object.__setattr__(self, "to", physical("to", self.to, "delay"))
        if self.tau_max is not None:
            object.__setattr__(self, "tau_max", physical("tau_max", self.tau_max, "torque_limit"))

    # -- the paper's actuator ------------------------------------------------
    @classmethod
    def symbitron(cls, *, delays: bool = True) -> Actuator:
        """The Symbitron SEA of Table I.

        j_m = 0.9851 kg·m², b_m = 1.9702 N·m·s/rad, k = 1534 N·m/rad, the
        maximum motor torque 225 N·m as limit, and the measured delays
        T_i = 1 ms, T_o = 2 ms (Section III-A) unless ``delays=False``.

        Examples
        --------
        >>> from sea_design import Actuator
        >>> Actuator.symbitron().to
        0.002
        >>> Actuator.symbitron(delays=False).has_delays
        False
        """
        return cls(
            jm=0.9851,
            bm=1.9702,
            k=1534.0,
            ti=1e-3 if delays else 0.0,
            to=2e-3 if delays else 0.0,
            tau_max=225.0,
            name="Symbitron (Table I)",
        )

    def without_delays(self) -> Actuator:
        """The same actuator with T_i = T_o = 0."""
        return Actuator(self.jm, self.bm, self.k, 0.0, 0.0, self.tau_max, self.name)

    # -- derived quantities --------------------------------------------------
    @property
    def omega_n(self) -> float:
        """Undamped natural frequency sqrt(k/j_m) of the locked plant, rad/s."""
        return math.sqrt(self.k / self.jm)

    @property
    def zeta_n(self) -> float:
        """Natural damping ratio b_m / (2 sqrt(j_m k)) of the locked plant."""
        return self.bm / (2.0 * math.sqrt(self.jm * self.k))

    @property
    def sigma_n(self) -> float:
        """ζ_n ω_n = b_m / (2 j_m), 1/s."""
        return self.bm / (2.0 * self.jm)

    @property
    def jm_bm(self) -> float:
        """Mechanical time constant j_m / b_m, s (inf when b_m = 0)."""
        return self.jm / self.bm if self.bm > 0 else math.inf

    @property
    def total_delay(self) -> float:
        """T_d = T_i + T_o, s."""
        return self.ti + self.to

    @property
    def has_delays(self) -> bool:
        return self.total_delay > 0.0

    # -- eqs. (2), (3) --------------------------------------------------------
    def H(self, omega: np.ndarray | float) -> np.ndarray:
        """Locked-output torque transfer H(jω) = k/(j_m s² + b_m s + k), eq. (2)."""
        s = 1j * np.asarray(omega, dtype=float)
        return self.k / (self.jm * s * s + self.bm * s + self.k)

    def Z(self, omega: np.ndarray | float) -> np.ndarray:
        """Intrinsic impedance Z(jω) = k (j_m s + b_m)/(j_m s² + b_m s + k), eq. (3), N·m·s/rad."""
        s = 1j * np.asarray(omega, dtype=float)
        return self.k * (self.jm * s + self.bm) / (self.jm * s * s + self.bm * s + self.k)

    def to_dict(self) -> dict[str, float | str | None]:
        return {
            "jm": self.jm,
            "bm": self.bm,
            "k": self.k,
            "ti": self.ti,
            "to": self.to,
            "tau_max": self.tau_max,
            "name": self.name,
        }
