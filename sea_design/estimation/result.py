"""The result of a grey-box fit: estimates, covariance, intervals and the uncertainty box.

Intervals are Wald intervals from the Gauss–Newton covariance
σ̂² (JᵀJ)⁻¹ of the (weighted) least-squares fit, with Student-t quantiles
on the residual degrees of freedom:

* ``intervals``: marginal, each covers its parameter with probability
  ``confidence``;
* ``box``: simultaneous (Bonferroni over the fitted parameters), the whole
  box covers the true (j_m, b_m, k, T_d) with probability ≥ ``confidence``.
  This is the set to design against: :meth:`Identification.uncertainty` gives
  it as the absolute intervals that the robust α_max's ``uncertainty=`` takes.

Both are asymptotic (first order in the noise) and assume the model structure
is right; the covariance is Gauss–Newton for white residuals and Newey–West
(HAC) for coloured ones (``covariance_method``). A fit whose τ_k residual fails
its whiteness test (Ljung–Box, p < ``whiteness_threshold``) leaves something out
of the model — friction, backlash — and its box may miss the true plant by far
more than its width, whatever the covariance: :meth:`Identification.uncertainty`,
the box the robust certificate takes, refuses it (:class:`~sea_design.errors.BoxRefused`)
unless it is accepted explicitly (``accept_coloured=True``, or ``widen=``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import positive
from ..errors import BoxRefused, InvalidParameter
from ..model.actuator import Actuator

__all__ = ["PARAMETERS", "PLANT_PARAMETERS", "UNITS", "Identification"]

#: Every parameter a fit may estimate, in this order (``tau_c``: Coulomb friction,
#: ``offset``: a constant torque on the motor).
PARAMETERS = ("jm", "bm", "k", "delay", "d_filter_hz", "tau_c", "offset")
#: The plant parameters of eq. (1) plus the total delay: the uncertainty box.
PLANT_PARAMETERS = ("jm", "bm", "k", "delay")
#: Units of :data:`PARAMETERS`.
UNITS = {
    "jm": "kg*m^2",
    "bm": "N*m*s/rad",
    "k": "N*m/rad",
    "delay": "s",
    "d_filter_hz": "Hz",
    "tau_c": "N*m",
    "offset": "N*m",
}


@dataclass(frozen=True)
class Identification:
    """Estimated actuator parameters with their uncertainty.

    Attributes
    ----------
    kind : str
        ``"time series"``, ``"closed-loop time series"``, ``"frequency response"`` or
        ``"closed-loop frequency response"``.
    parameters : tuple of str
        Names, a subset of :data:`PARAMETERS` in that order.
    estimate : dict
        name → value (units :data:`UNITS`; ``delay`` is T_d = T_i + T_o).
    std_error : dict
        name → standard error (0 for a parameter held fixed).
    fixed : tuple of str
        Parameters held at a given value (e.g. ``k`` known), not fitted.
    covariance : ndarray
        Covariance of ``parameters`` in their units (rows/columns of fixed
        parameters are zero).
    confidence : float
        Level of ``intervals`` and ``box``.
    intervals, box : dict
        name → (lo, hi): marginal and simultaneous intervals (see module docstring).
    rate_hz : float
        Control (hold) rate the model used, Hz.
    n_data : int
        Residuals fitted (samples × channels, or 2 × frequencies).
    dof : int
        Residual degrees of freedom (n_data − fitted parameters − nuisance).
    noise_std : dict
        Estimated white-noise standard deviation per channel (units of the channel).
    residual_rms : dict
        RMS of the residual per channel.
    whiteness_p : float or None
        Ljung–Box p-value of the τ_k residual (20 lags; time series only).
    notes : tuple of str
        Warnings and what was assumed.
    details : dict
        Optimizer figures (cost, evaluations, status), condition number.
    friction : str
        Friction model of the fit: ``"none"`` or ``"coulomb"`` (parameter ``tau_c``).
    offset : bool
        Whether the τ_k channel's constant is reported as a torque offset (``offset``).
    covariance_method : str
        ``"gauss-newton"`` or ``"newey-west"``: what the standard errors,
        intervals and box rest on.
    whiteness_threshold : float
        p-value below which the residual counts as not white (the box is refused).
    """

    kind: str
    parameters: tuple[str, ...]
    estimate: dict[str, float]
    std_error: dict[str, float]
    fixed: tuple[str, ...]
    covariance: np.ndarray
    confidence: float
    intervals: dict[str, tuple[float, float]]
    box: dict[str, tuple[float, float]]
    rate_hz: float
    n_data: int
    dof: int
    noise_std: dict[str, float]
    residual_rms: dict[str, float]
    whiteness_p: float | None
    notes: tuple[str, ...] = ()
    details: dict = field(default_factory=dict)
    friction: str = "none"
    offset: bool = False
    covariance_method: str = "gauss-newton"
    whiteness_threshold: float = 0.01

    @property
    def white(self) -> bool:
        """Whether the fit passed its whiteness test (True when there is none: a response)."""
        return self.whiteness_p is None or self.whiteness_p >= self.whiteness_threshold

    @property
    def box_refusal(self) -> str | None:
        """Why :meth:`uncertainty` refuses the box unless accepted explicitly (or None)."""
        if self.white:
            return None
        hint = (
            "model the friction (friction='coulomb', --friction coulomb), "
            if self.friction == "none"
            else ""
        )
        return (
            f"the {100 * self.confidence:g} % box is not handed to the robust certificate: "
            f"the tau_k residual fails the Ljung-Box whiteness test (20 lags, p = "
            f"{self.whiteness_p:.3g} < {self.whiteness_threshold:g}), so the model leaves "
            f"something out and the box may miss the true plant; {hint}or accept the "
            f"{self.covariance_method} box explicitly (accept_coloured=True, "
            "--accept-coloured) or widen it (widen=FACTOR, --widen FACTOR)"
        )

    @property
    def relative_std_error(self) -> dict[str, float]:
        """name → std_error / ``|estimate|`` (–)."""
        return {
            n: (self.std_error[n] / abs(v) if v != 0 else math.inf)
            for n, v in self.estimate.items()
        }

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of ``parameters`` (0 rows/columns for fixed ones)."""
        s = np.sqrt(np.diag(self.covariance))
        with np.errstate(divide="ignore", invalid="ignore"):
            c = self.covariance / np.outer(s, s)
        return np.where(np.isfinite(c), c, 0.0)

    def uncertainty(
        self, *, accept_coloured: bool = False, widen: float | None = None
    ) -> dict[str, tuple[float, float]]:
        """The simultaneous box of the plant: {"jm", "bm", "k", "delay"} → absolute (lo, hi).

        The form the robust α_max's ``uncertainty=`` accepts; a fixed
        parameter is a point interval.

        Parameters
        ----------
        accept_coloured : bool
            Hand over the box although the residual failed its whiteness test.
        widen : float, optional
            Multiply every half-width about the estimate by this factor (≥ 1);
            an explicit acceptance too. The lower ends stay > 0 (the delay ≥ 0).

        Raises
        ------
        BoxRefused
            The fit failed its whiteness test and neither option was given
            (the message names the test, the p-value and the options).
        InvalidParameter
            ``widen`` below 1, or so large that j_m, b_m or k would reach 0.
        """
        if widen is not None:
            widen = positive("widen", widen)
            if widen < 1.0:
                raise InvalidParameter("widen", widen, "must be >= 1 (it widens the box)")
        elif not accept_coloured and not self.white:
            raise BoxRefused(
                str(self.box_refusal),
                "Ljung-Box",
                float(self.whiteness_p),  # type: ignore[arg-type]
                self.whiteness_threshold,
            )
        out = {}
        for n in PLANT_PARAMETERS:
            lo, hi = self.box[n]
            if widen is not None and widen != 1.0:
                x = self.estimate[n]
                lo, hi = x - widen * (x - lo), x + widen * (hi - x)
                if n == "delay":
                    lo = max(lo, 0.0)
                elif lo <= 0.0:
                    raise InvalidParameter(
                        "widen", widen, f"the widened {n} interval reaches {lo:.3g} <= 0"
                    )
            out[n] = (lo, hi)
        return out

    def actuator(self, *, name: str = "", tau_max: float | None = None) -> Actuator:
        """The estimated actuator; the total delay is put at the input (T_i = T_d, T_o = 0).

        Only T_d is observable from u → τ_k data; passivity (eq. 7) and the
        measured loop depend on T_d alone.
        """
        e = self.estimate
        return Actuator(e["jm"], e["bm"], e["k"], e["delay"], 0.0, tau_max, name)

    @property
    def d_filter_tau(self) -> float | None:
        """Fitted D-filter time constant τ_f = 1/(2π f_d), s (None unless fitted)."""
        f = self.estimate.get("d_filter_hz")
        return None if f is None else 1.0 / (2.0 * math.pi * f)

    def to_dict(self) -> dict:
        """JSON-ready (units in :data:`UNITS`)."""
        return {
            **({"d_filter_tau_s": self.d_filter_tau} if self.d_filter_tau is not None else {}),
            "kind": self.kind,
            "parameters": list(self.parameters),
            "units": {n: UNITS[n] for n in self.parameters},
            "estimate": dict(self.estimate),
            "std_error": dict(self.std_error),
            "relative_std_error": self.relative_std_error,
            "fixed": list(self.fixed),
            "confidence": self.confidence,
            "intervals": {n: list(v) for n, v in self.intervals.items()},
            "box": {n: list(v) for n, v in self.box.items()},
            # the box the robust certificate may take: None while it is refused
            "uncertainty": (
                {n: list(v) for n, v in self.uncertainty().items()} if self.white else None
            ),
            "box_refused": self.box_refusal,
            "whiteness_threshold": self.whiteness_threshold,
            "friction": self.friction,
            "offset_model": self.offset,
            "covariance_method": self.covariance_method,
            "covariance": self.covariance.tolist(),
            "correlation": self.correlation.tolist(),
            "rate_hz": self.rate_hz,
            "n_data": self.n_data,
            "dof": self.dof,
            "noise_std": dict(self.noise_std),
            "residual_rms": dict(self.residual_rms),
            "whiteness_p": self.whiteness_p,
            "notes": list(self.notes),
            "details": dict(self.details),
        }
