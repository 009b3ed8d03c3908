"""Tustin (bilinear) discretization with one prewarped constant, and the rate rules."""

from __future__ import annotations

import functools
import math

import numpy as np

from .._types import RealSequence
from .._units import TWO_PI
from ..errors import InvalidParameter

__all__ = [
    "trim_leading_zeros",
    "trimmed_polynomial",
    "tustin",
    "tustin_delta",
    "tustin_constant",
    "default_d_filter_hz",
    "check_rate_rule",
    "MIN_RATE_FACTOR",
    "D_FILTER_BANDWIDTH_FACTOR",
    "D_FILTER_RATE_FRACTION",
    "D_FILTER_RATE_CAP",
]

#: The sample rate must be at least this multiple of the bandwidth (rate >= 10 f_bw).
MIN_RATE_FACTOR = 10.0
#: Default D-filter cutoff: at least this multiple of the bandwidth ...
D_FILTER_BANDWIDTH_FACTOR = 5.0
#: ... raised to this fraction of the sample rate (half the Nyquist frequency) ...
D_FILTER_RATE_FRACTION = 0.25
#: ... and never above this fraction of the sample rate.
D_FILTER_RATE_CAP = 0.4


def trim_leading_zeros(coeffs: RealSequence) -> np.ndarray:
    """``np.trim_zeros(coeffs, "f")`` as float64 (highest power first): the same slice, at a
    twentieth of its cost on these few coefficients (a map discretizes thousands of times)."""
    a = np.asarray(coeffs, dtype=float)
    i, n = 0, a.size
    while i < n and a[i] == 0:
        i += 1
    return a[i:]


def trimmed_polynomial(coeffs: RealSequence) -> np.ndarray:
    """:func:`trim_leading_zeros`, or the zero polynomial ``[0.0]`` when every coefficient is 0."""
    t = trim_leading_zeros(coeffs)
    return t if t.size else np.zeros(1)


def _proper(num: RealSequence, den: RealSequence) -> tuple[np.ndarray, np.ndarray, int]:
    """(num, den, n): den trimmed to degree n, num padded to n + 1 coefficients (highest first).

    Raises InvalidParameter unless the transfer function is proper with a nonzero denominator.
    """
    den_p = trim_leading_zeros(den)
    num_p = trim_leading_zeros(num)
    n = len(den_p) - 1
    if n < 0 or len(num_p) - 1 > n:
        raise InvalidParameter(
            "num/den",
            (list(num), list(den)),
            "the transfer function must be proper with a nonzero denominator",
        )
    return np.concatenate([np.zeros(n + 1 - len(num_p)), num_p]), den_p, n


def _integer_poly(factors: list[list[float]], pad: int) -> np.ndarray:
    """The product of ``factors`` (highest power first), ``pad`` zeros appended; small
    integer coefficients, exact in float64 (read-only: shared by every call)."""
    term = np.ones(1)
    for f in factors:
        term = np.convolve(term, f)
    out = np.concatenate([term, np.zeros(pad)])
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=16)
def _tustin_basis(n: int) -> tuple[np.ndarray, ...]:
    """(z - 1)^k (z + 1)^(n - k) for k = 0..n (what s^k becomes in :func:`tustin`)."""
    return tuple(_integer_poly([[1.0, -1.0]] * k + [[1.0, 1.0]] * (n - k), 0) for k in range(n + 1))


@functools.lru_cache(maxsize=16)
def _delta_basis(n: int) -> tuple[np.ndarray, ...]:
    """(2 + d)^(n - k) d^k for k = 0..n (what s^k becomes in :func:`tustin_delta`)."""
    return tuple(_integer_poly([[1.0, 2.0]] * (n - k), k) for k in range(n + 1))


def tustin(num: RealSequence, den: RealSequence, c: float) -> tuple[np.ndarray, np.ndarray]:
    """Tustin transform of a proper continuous transfer function.

    Parameters
    ----------
    num, den : sequence of float
        Polynomials in s, highest power first (deg num <= deg den).
    c : float
        Tustin constant in s = c (z - 1)/(z + 1), 1/s (2/T without prewarping).

    Returns
    -------
    b, a : ndarray
        Coefficients in powers of z^-1, same length n + 1 (n = deg den), a[0] = 1.

    Raises
    ------
    InvalidParameter
        The transfer function is improper or its denominator is zero.
    """
    num_p, den_p, n = _proper(num, den)
    basis = _tustin_basis(n)

    def subst(p: np.ndarray) -> np.ndarray:
        # multiply by (z + 1)^n: s^k -> c^k (z - 1)^k (z + 1)^(n - k), degree n in z
        out = np.zeros(n + 1)
        for i, coef in enumerate(p):
            k = n - i  # power of s
            out += coef * c**k * basis[k]
        return out

    b, a = subst(num_p), subst(den_p)
    return b / a[0], a / a[0]


def tustin_delta(num: RealSequence, den: RealSequence, c: float) -> tuple[np.ndarray, np.ndarray]:
    """The Tustin transform of a proper transfer function in the increment operator d = z - 1.

    With z = 1 + d, Tustin's s = c (z - 1)/(z + 1) is s = c d/(2 + d); multiplying
    numerator and denominator by (2 + d)^n gives polynomials in d whose
    coefficients are sums of the continuous coefficients times positive
    binomial terms (no cancellation for a Hurwitz denominator). Poles near
    z = 1 (slow filters at a high rate) sit near d = 0, where the coefficients
    keep their relative precision; in powers of z^-1 they would be the
    differences of numbers close to the binomial pattern (1, -2, 1, ...), which
    single precision cannot resolve.

    Parameters
    ----------
    num, den : sequence of float
        Polynomials in s, highest power first (deg num <= deg den).
    c : float
        Tustin constant, 1/s.

    Returns
    -------
    beta, alpha : ndarray
        Coefficients in powers of d^-1, equal length n + 1, alpha[0] = 1: the
        transfer function is sum(beta_i d^-i) / sum(alpha_i d^-i). The first
        coefficient beta[0] is the direct feedthrough (the b[0] of :func:`tustin`).

    Raises
    ------
    InvalidParameter
        The transfer function is improper or its denominator is zero.
    """
    num_p, den_p, n = _proper(num, den)
    basis = _delta_basis(n)

    def subst(p: np.ndarray) -> np.ndarray:
        # s^k -> (c d)^k (2 + d)^(n - k): coefficients in powers of d, highest first
        out = np.zeros(n + 1)
        for i, coef in enumerate(p):
            k = n - i
            out += coef * (basis[k] * c**k)
        return out

    beta, alpha = subst(num_p), subst(den_p)
    return beta / alpha[0], alpha / alpha[0]


def tustin_constant(prewarp_hz: float, rate_hz: float) -> float:
    """c = w_p / tan(w_p T / 2) with w_p = 2 pi ``prewarp_hz``: exact response at that frequency."""
    w_p = TWO_PI * prewarp_hz
    return w_p / math.tan(w_p / (2.0 * rate_hz))


def default_d_filter_hz(bandwidth_hz: float, rate_hz: float) -> float:
    """The default D-filter cutoff min(max(5 f_bw, rate/4), 0.4 rate), Hz.

    The filter is not in the tuning model (eq. 4), and its lag *raises* the
    closed-loop bandwidth (about +20 % at 5 f_bw, +5 % at 30 f_bw for the
    Symbitron at 30 Hz), so it is put as high as the sampling allows: half the
    Nyquist frequency, where Tustin warps it by < 15 %, but never below 5 f_bw
    and never above 0.4 rate (it must stay below Nyquist).
    """
    fd = max(D_FILTER_BANDWIDTH_FACTOR * bandwidth_hz, D_FILTER_RATE_FRACTION * rate_hz)
    return min(fd, D_FILTER_RATE_CAP * rate_hz)


def check_rate_rule(rate_hz: float, bandwidth_hz: float) -> None:
    """Refuse ``rate_hz`` below :data:`MIN_RATE_FACTOR` times ``bandwidth_hz`` (Hz)."""
    # tolerance: a tuned design reaches its demand only to ~1e-15 relative
    if rate_hz < MIN_RATE_FACTOR * bandwidth_hz * (1.0 - 1e-9):
        raise InvalidParameter(
            "rate_hz",
            rate_hz,
            f"must be >= {MIN_RATE_FACTOR:g} x the "
            f"bandwidth {bandwidth_hz:.6g} Hz, i.e. >= "
            f"{MIN_RATE_FACTOR * bandwidth_hz:.6g} Hz",
        )
