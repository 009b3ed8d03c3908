"""The implemented torque loop as one formula, evaluated in NumPy or as CasADi expressions.

The gain problem of ``method="implemented"`` needs |τ_k/τ_d(e^{jωT})| as a
function of K_P, K_D (and the D-filter cutoff): :class:`LoopModel` writes it
once, generic over the namespace (``numpy`` for scans and sweeps, ``casadi``
for the NLP), with complex numbers as (re, im) pairs for CasADi (:class:`Cplx`:
CasADi has no complex type) and as NumPy's own complex arrays for NumPy (about a quarter
faster on a scan's grid than the pairs).

The loop is that of :mod:`sea_design.model.sampled`: the exact ZOH plant with
the delays as whole samples plus a fractional remainder (the modified
z-transform of :func:`~sea_design.model.sampled.zoh_plant`, used here as
numbers or as parameters), and the controller exactly as
:func:`~sea_design.discrete.discretize` builds it:

* every block is the Tustin image of its continuous transfer function with
  the one constant c = ω_bw / tan(ω_bw T/2), so on the unit circle each block
  equals its continuous response at s = j c tan(ωT/2) (the bilinear map takes
  z = e^{jωT} to that point of the imaginary axis) — evaluated there instead
  of through expanded z-polynomials;
* ω_bw, the prewarp frequency, is the −3 dB bandwidth of H_n (eq. 4, T = 0,
  ideal PD) *for the gains themselves*: |H_n(jω)|² = ½ is a quadratic in ω²
  whose positive root is written in closed form (:func:`hn_bandwidth`), so
  the NLP's controller is the one ``discretize`` produces for its solution,
  not a fixed-point approximation of it;
* the D filter K_D s/(τ_f s + 1) at the cutoff given, or at the rule of
  :func:`~sea_design.discrete.default_d_filter_hz` (which also depends on
  ω_bw) written with min/max;
* C_ff = 1 and the DOB: K_r = (1 + C)/(1 − αQ), K_y = C + α K_r Q H_n⁻¹,
  T = P_i K_r / (1 + P_y K_y) (P_i: input delay T_i, P_y: T_i + T_o).

The measurement of a tuned design does *not* use this module: it discretizes
the gains and reads the realization off the controller's step
(:class:`~sea_design.model.sampled.SampledLoop`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from .._units import TWO_PI
from ..discrete.bilinear import (
    D_FILTER_BANDWIDTH_FACTOR,
    D_FILTER_RATE_CAP,
    D_FILTER_RATE_FRACTION,
)
from ..model.actuator import Actuator
from ..model.gains import DobFilter
from ..model.sampled import ZTransfer, zoh_plant

__all__ = [
    "Cplx",
    "PlantPolynomial",
    "LoopModel",
    "hn_bandwidth",
    "default_d_filter",
    "delay_free_peak_db",
]


class Cplx:
    """A complex number as (re, im) of floats, NumPy arrays or CasADi expressions."""

    __slots__ = ("im", "re")
    __array_ufunc__ = None  # NumPy defers to our reflected operators

    def __init__(self, re: Any, im: Any = 0.0) -> None:
        self.re, self.im = re, im

    @staticmethod
    def _of(o: Any) -> Cplx:
        return o if isinstance(o, Cplx) else Cplx(o, 0.0)

    def __add__(self, o: Any) -> Cplx:
        o = Cplx._of(o)
        return Cplx(self.re + o.re, self.im + o.im)

    __radd__ = __add__

    def __sub__(self, o: Any) -> Cplx:
        o = Cplx._of(o)
        return Cplx(self.re - o.re, self.im - o.im)

    def __rsub__(self, o: Any) -> Cplx:
        return Cplx._of(o) - self

    def __neg__(self) -> Cplx:
        return Cplx(-self.re, -self.im)

    def __mul__(self, o: Any) -> Cplx:
        if not isinstance(o, Cplx):
            return Cplx(self.re * o, self.im * o)
        return Cplx(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)

    __rmul__ = __mul__

    def __truediv__(self, o: Any) -> Cplx:
        if not isinstance(o, Cplx):
            return Cplx(self.re / o, self.im / o)
        d = o.re * o.re + o.im * o.im
        return Cplx((self.re * o.re + self.im * o.im) / d, (self.im * o.re - self.re * o.im) / d)

    def __rtruediv__(self, o: Any) -> Cplx:
        return Cplx._of(o) / self

    def abs2(self) -> Any:
        """|z|²."""
        return self.re * self.re + self.im * self.im

    def value(self) -> np.ndarray:
        """As a NumPy complex array (numeric values only)."""
        return np.asarray(self.re, dtype=float) + 1j * np.asarray(self.im, dtype=float)


@dataclass(frozen=True)
class PlantPolynomial:
    """A sampled plant num(z⁻¹)/den(z⁻¹) with its structural leading zeros split off.

    num(z⁻¹) = z^{-lag} Σ_i core[i] z^{-i}; the entries may be floats or
    CasADi parameters (``lag`` and the lengths are the NLP's structure).
    """

    lag: int
    core: tuple[Any, ...]
    den: tuple[Any, ...]
    # NumPy responses by frequency grid: a tuning evaluates one plant on the same grids
    # at every gain and DOB gain it tries (the plant depends on neither)
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @classmethod
    def of(cls, p: ZTransfer) -> PlantPolynomial:
        num = list(p.num)
        lag = 0
        while lag < len(num) - 1 and num[lag] == 0.0:
            lag += 1
        return cls(lag, tuple(num[lag:]), tuple(p.den))

    @property
    def structure(self) -> tuple[int, int, int]:
        return (self.lag, len(self.core), len(self.den))

    def response(self, omega: Any, period: Any, ns: Any) -> Any:
        """num/den at z = e^{jωT} (ω in rad/s, T = ``period``): a :class:`Cplx`, or with NumPy
        a complex array, kept per grid (the same values: they are computed the same way
        once)."""
        if ns is not np:
            return self._response(omega, period, ns)
        if not isinstance(omega, (np.ndarray, float)):
            return self._response(omega, period, ns).value()
        w = np.asarray(omega)
        key = (w.shape, w.dtype.str, w.tobytes(), period)
        hit = self._memo.get(key)
        if hit is None:
            if len(self._memo) >= 16:
                self._memo.clear()  # (atomic: a map's threads may share the plant)
            hit = self._memo[key] = np.asarray(self._response(omega, period, ns).value())
            hit.flags.writeable = False  # shared by every caller: read-only
        return hit

    def _response(self, omega: Any, period: Any, ns: Any) -> Cplx:
        def poly(c: Sequence[Any], offset: int) -> Cplx:
            re: Any = 0.0
            im: Any = 0.0
            for i, ci in enumerate(c):
                ph = (i + offset) * omega * period
                re = re + ci * ns.cos(ph)
                im = im - ci * ns.sin(ph)
            return Cplx(re, im)

        return poly(self.core, self.lag) / poly(self.den, 0)


@lru_cache(maxsize=16)
def _plants(actuator: Actuator, rate_hz: float) -> tuple[PlantPolynomial, PlantPolynomial]:
    return (
        PlantPolynomial.of(zoh_plant(actuator, rate_hz, actuator.ti)),
        PlantPolynomial.of(zoh_plant(actuator, rate_hz, actuator.ti + actuator.to)),
    )


def hn_bandwidth(jm: Any, bm: Any, k: Any, kp: Any, kd: Any, ns: Any = np) -> Any:
    """−3 dB bandwidth of H_n (eq. 4 with T = 0, ideal PD), rad/s, in closed form.

    With a = k(1 + K_P), b = k K_D, c = b_m + k K_D, |H_n(jω)|² = ½ reads
    j_m² x² + B x − a² = 0 (x = ω², B = c² − 2 a j_m − 2 b²), whose positive
    root is x = 2a² / (B + sqrt(B² + 4 j_m² a²)) (no cancellation for either
    sign of B).
    """
    a = k * (1.0 + kp)
    b = k * kd
    c = bm + k * kd
    big_b = c * c - 2.0 * a * jm - 2.0 * b * b
    return ns.sqrt(2.0 * a * a / (big_b + ns.sqrt(big_b * big_b + 4.0 * jm * jm * a * a)))


def default_d_filter(bandwidth_hz: Any, rate_hz: Any, ns: Any = np) -> Any:
    """:func:`~sea_design.discrete.default_d_filter_hz` generic over the namespace, Hz."""
    return ns.fmin(
        ns.fmax(D_FILTER_BANDWIDTH_FACTOR * bandwidth_hz, D_FILTER_RATE_FRACTION * rate_hz),
        D_FILTER_RATE_CAP * rate_hz,
    )


def delay_free_peak_db(actuator: Actuator, kp: float, kd: float) -> float:
    """max_ω 20 log10 |H_c(jω)/H_c(0)| of eq. (4) with T = 0 and the ideal PD, dB (closed form).

    |H_c|² = (a² + b² x)/((a − j_m x)² + c² x) (x = ω²) is stationary where
    b² j_m² x² + 2 a² j_m² x + a² (E − b²) = 0, E = c² − 2 a j_m; a peak
    above DC exists iff E < b² (else the maximum is 0 dB at DC).
    """
    jm, bm, k = actuator.jm, actuator.bm, actuator.k
    a, b, c = k * (1.0 + kp), k * kd, bm + k * kd
    e = c * c - 2.0 * a * jm
    cc = a * a * (e - b * b)
    if cc >= 0.0:
        return 0.0
    bq = 2.0 * a * a * jm * jm
    x = -2.0 * cc / (bq + math.sqrt(bq * bq - 4.0 * b * b * jm * jm * cc))
    num = a * a + b * b * x
    den = (a - jm * x) ** 2 + c * c * x
    return 10.0 * math.log10(num / den)


@dataclass(frozen=True)
class LoopModel:
    """The implemented loop's parameters (numbers, or CasADi parameters for the NLP).

    Attributes
    ----------
    jm, bm, k : float or expression
        Actuator (kg m², N m s/rad, N m/rad).
    period_s : float or expression
        Sample period T = 1/rate, s.
    alpha : float or expression
        DOB gain (``dob=False``: no DOB terms at all, α = 0).
    q0, q1 : float or expression
        Q(s) = q0 / (s² + q1 s + q0) of eq. (15) (rad²/s², rad/s).
    d_filter_hz : float, expression or None
        D-filter cutoff, Hz; None: the default rule (depends on the gains).
    plant_input, plant_measured : PlantPolynomial
        u → τ_k at the samples (T_i) and u → y (T_i + T_o).
    dob : bool
        Whether the DOB terms are present (structure, not a value).
    """

    jm: Any
    bm: Any
    k: Any
    period_s: Any
    alpha: Any
    q0: Any
    q1: Any
    d_filter_hz: Any
    plant_input: PlantPolynomial
    plant_measured: PlantPolynomial
    dob: bool = True

    @classmethod
    def of(
        cls,
        actuator: Actuator,
        rate_hz: float,
        alpha: float,
        q: DobFilter,
        d_filter_hz: float | None = None,
        plants: tuple[PlantPolynomial, PlantPolynomial] | None = None,
    ) -> LoopModel:
        """The numeric model of ``actuator`` (with its T_i, T_o) at ``rate_hz``
        (``plants``: its :meth:`plants_of`, when already built)."""
        p_i, p_y = plants if plants is not None else cls.plants_of(actuator, rate_hz)
        return cls(
            actuator.jm,
            actuator.bm,
            actuator.k,
            1.0 / rate_hz,
            float(alpha),
            q.q0,
            q.q1,
            d_filter_hz,
            p_i,
            p_y,
            dob=float(alpha) != 0.0,
        )

    @staticmethod
    def plants_of(actuator: Actuator, rate_hz: float) -> tuple[PlantPolynomial, PlantPolynomial]:
        """(u → τ_k with T_i, u → y with T_i + T_o) of ``actuator`` at ``rate_hz`` (the same
        objects for equal arguments: the demands of a map on one actuator share their
        responses on the frequency grids they have in common)."""
        return _plants(actuator, float(rate_hz))

    def prewarp(self, kp: Any, kd: Any, ns: Any = np) -> Any:
        """Tustin prewarp frequency ω_bw of the gains (bandwidth of H_n), rad/s."""
        return hn_bandwidth(self.jm, self.bm, self.k, kp, kd, ns)

    def d_filter(
        self, kp: Any, kd: Any, ns: Any = np, d_filter_hz: Any = None, *, prewarp: Any = None
    ) -> Any:
        """The D-filter cutoff the controller uses for these gains, Hz (``prewarp``: their
        :meth:`prewarp`, when already computed)."""
        fd = self.d_filter_hz if d_filter_hz is None else d_filter_hz
        if fd is not None:
            return fd
        w_bw = self.prewarp(kp, kd, ns) if prewarp is None else prewarp
        return default_d_filter(w_bw / TWO_PI, 1.0 / self.period_s, ns)

    def response(self, kp: Any, kd: Any, omega: Any, ns: Any = np, d_filter_hz: Any = None) -> Cplx:
        """τ_k/τ_d(e^{jωT}) (ω in rad/s); arguments broadcast (NumPy) or are expressions."""
        h = self._transfer(kp, kd, omega, ns, d_filter_hz)
        return Cplx(h.real, h.imag) if ns is np else h

    def _transfer(self, kp: Any, kd: Any, omega: Any, ns: Any, d_filter_hz: Any) -> Any:
        """:meth:`response` in NumPy's complex numbers (``ns`` NumPy: one complex operation
        instead of the pairs' four to six real ones) or as :class:`Cplx` (expressions)."""
        jm, bm, k, t = self.jm, self.bm, self.k, self.period_s
        w_bw = self.prewarp(kp, kd, ns)
        c = w_bw / ns.tan(0.5 * w_bw * t)
        tau_f = 1.0 / (TWO_PI * self.d_filter(kp, kd, ns, d_filter_hz, prewarp=w_bw))
        im = c * ns.tan(0.5 * omega * t)
        # s = c (z - 1)/(z + 1) on |z| = 1
        s: Any = im * 1j if ns is np else Cplx(0.0 * omega, im)
        pd = kp + kd * s / (tau_f * s + 1.0)
        if self.dob:
            q = self.q0 / (s * s + self.q1 * s + self.q0)
            hn_inv = (jm * s * s + (bm + k * kd) * s + k * (1.0 + kp)) / (
                k * kd * s + k * (1.0 + kp)
            )
            k_r = (1.0 + pd) / (1.0 - self.alpha * q)
            k_y = pd + self.alpha * k_r * q * hn_inv
        else:
            k_r, k_y = 1.0 + pd, pd
        p_i = self.plant_input.response(omega, t, ns)
        p_y = self.plant_measured.response(omega, t, ns)
        return p_i * k_r / (1.0 + p_y * k_y)

    def magnitude_db(self, kp: Any, kd: Any, omega: Any, d_filter_hz: Any = None) -> np.ndarray:
        """20 log10 |τ_k/τ_d| (NumPy), dB."""
        h = self._transfer(kp, kd, omega, np, d_filter_hz)
        return np.asarray(10.0 * np.log10(h.real * h.real + h.imag * h.imag))
