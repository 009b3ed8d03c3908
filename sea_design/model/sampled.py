"""The loop that runs: the exported discrete controller on the zero-order-hold plant with delays.

The continuous plant of eq. (2), H(s) = k/(j_m s² + b_m s + k) from motor
torque to spring torque (locked output), is driven through a zero-order hold
by the controller's command, seen after the input delay T_i; the controller
reads the spring torque T_o later. With the delays T = (N + f)·T_s (N whole
samples, f ∈ [0, 1) the fractional remainder), the exact discrete transfer
from u[n] to τ_k(nT_s − T_o) is the modified z-transform of the step
response g(t) = 1 + Σ_i r_i e^{p_i t} (p_i the poles of H, r_i the residues
of H(s)/s):

    P(z) = (1 − z⁻¹) z^{−N} Σ_{n≥0} g((n − f) T_s) z^{−n}
         = (1 − z⁻¹) z^{−N−[f>0]} [1/(1 − z⁻¹) + Σ_i r_i e^{p_i (1−f) T_s}/(1 − e^{p_i T_s} z⁻¹)]

(f = 0: the ordinary z-transform, the factor e^{p_i T_s} drops). The
controller (unsaturated) is linear, u = K_r(z) τ_d − K_y(z) y
(K_r = (1 + C)/(1 − αQ), K_y = C + α (1 + C) F/(1 − αQ), C the Tustin PD,
Q and F = Q H_n⁻¹ the stage cascades); its state-space matrices are read
off the reference step itself (:func:`controller_state_space`), so they are
the realization the C runs, not a re-derivation. The implemented torque
transfer (true spring torque at the sample instants over the demand) is

    T(z) = P_i(z) K_r(z) / (1 + P_y(z) K_y(z)),

P_i with the input delay only, P_y with T_i + T_o; it is evaluated pointwise
(multiplying out the polynomials would place clustered roots near z = 1
badly). Closed-loop stability is decided on the eigenvalues of the
closed-loop state matrix (plant with the total delay, controller). Plant
polynomials are in powers of z⁻¹ (``[c0, c1, ...]`` means c0 + c1 z⁻¹ + ...).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from .._types import RealSequence
from .._units import TWO_PI
from .._validate import nonnegative, positive
from ..discrete.controller import DiscreteController
from ..errors import InvalidParameter
from .actuator import Actuator
from .hessenberg import MIN_FREQUENCIES, HessenbergForm

__all__ = [
    "ZTransfer",
    "StateSpace",
    "zoh_plant",
    "split_delay",
    "controller_state_space",
    "SampledLoop",
    "sampled_loop",
]


def _trim_back(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=complex if np.iscomplexobj(p) else float)
    nz = np.flatnonzero(p)  # (np.trim_zeros costs ~10x more; this is on the fit's hot path)
    return p[: nz[-1] + 1] if nz.size else np.zeros(1)


@dataclass(frozen=True)
class ZTransfer:
    """A discrete transfer function num(z⁻¹)/den(z⁻¹), coefficients in powers of z⁻¹.

    Attributes
    ----------
    num, den : tuple of float
        ``num[i]`` multiplies z^{-i}; ``den[0]`` need not be 1.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]

    @classmethod
    def of(cls, num: Sequence[float] | np.ndarray, den: Sequence[float] | np.ndarray) -> ZTransfer:
        return cls(
            tuple(float(x) for x in _trim_back(np.asarray(num, dtype=float))),
            tuple(float(x) for x in _trim_back(np.asarray(den, dtype=float))),
        )

    def __mul__(self, other: ZTransfer) -> ZTransfer:
        return ZTransfer.of(np.convolve(self.num, other.num), np.convolve(self.den, other.den))

    def __add__(self, other: ZTransfer) -> ZTransfer:
        a = np.convolve(self.num, other.den)
        b = np.convolve(other.num, self.den)
        n = max(a.size, b.size)
        return ZTransfer.of(
            np.pad(a, (0, n - a.size)) + np.pad(b, (0, n - b.size)),
            np.convolve(self.den, other.den),
        )

    def scale(self, c: float) -> ZTransfer:
        return ZTransfer.of(np.asarray(self.num) * c, self.den)

    def response(self, omega: np.ndarray | float, rate_hz: float) -> np.ndarray:
        """Value at z = e^{jωT_s} (ω in rad/s)."""
        zinv = np.exp(-1j * np.asarray(omega, dtype=float) / rate_hz)
        return _polyval_zinv(self.num, zinv) / _polyval_zinv(self.den, zinv)

    def poles(self) -> np.ndarray:
        """Poles in the z plane (roots of z^n den(z⁻¹))."""
        d = np.asarray(self.den, dtype=float)
        return np.roots(d) if d.size > 1 else np.zeros(0)


def _polyval_zinv(c: RealSequence, zinv: np.ndarray) -> np.ndarray:
    return np.polyval(np.asarray(c)[::-1], zinv)


def split_delay(delay_s: float, rate_hz: float) -> tuple[int, float]:
    """(N, f) with delay = (N + f)/rate, N whole, f ∈ [0, 1) (f below 1e-9 is 0)."""
    x = nonnegative("delay_s", delay_s) * positive("rate_hz", rate_hz)
    n = math.floor(x + 1e-9)
    f = x - n
    return n, (0.0 if f < 1e-9 else f)


def _quadratic_roots(a: float, b: float, c: float) -> np.ndarray:
    """Roots of a s² + b s + c (a, c > 0, b ≥ 0), the numerically stable closed form."""
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        re, im = -b / (2.0 * a), math.sqrt(-disc) / (2.0 * a)
        return np.array([complex(re, im), complex(re, -im)])
    q = -0.5 * (b + math.sqrt(disc))  # no cancellation: b >= 0
    return np.array([q / a, c / q])


def zoh_plant(actuator: Actuator, rate_hz: float, delay_s: float = 0.0) -> ZTransfer:
    """Exact ZOH discretization of eq. (2) with a loop delay, from u[n] to τ_k(nT_s − ...).

    Parameters
    ----------
    actuator : Actuator
        j_m, b_m, k (its own delays are not used: pass them in ``delay_s``).
    rate_hz : float
        Sample (and hold) rate, Hz.
    delay_s : float
        Total delay between the command and the sample that sees it, s
        (whole samples plus a fractional remainder, modified z-transform).

    Returns
    -------
    ZTransfer
        Real coefficients in powers of z⁻¹.
    """
    ts = 1.0 / positive("rate_hz", rate_hz)
    n_whole, frac = split_delay(delay_s, rate_hz)
    return _zoh_plant(float(actuator.jm), float(actuator.bm), float(actuator.k), ts, n_whole, frac)


@lru_cache(maxsize=64)
def _zoh_plant(jm: float, bm: float, k: float, ts: float, n_whole: int, frac: float) -> ZTransfer:
    """:func:`zoh_plant` of validated numbers (kept: a tuning and its checks ask for the same
    plant many times; a ZTransfer is immutable)."""
    poles = _quadratic_roots(jm, bm, k)
    # H(s)/s = k/(jm s (s - p1)(s - p2)): residues at p_i (the one at 0 is 1, DC gain)
    res = [k / (jm * p * (p - poles[1 - i])) for i, p in enumerate(poles)]
    shift = 1.0 - frac if frac > 0 else 0.0
    # sum over modes of r_i e^{p_i shift Ts} / (1 - e^{p_i Ts} z^-1), combined on the
    # common denominator (1 - z^-1) prod_i (1 - e^{p_i Ts} z^-1); the (1 - z^-1) of the
    # hold cancels the step's pole at z = 1
    e = np.exp(poles * ts)
    den_modes = np.convolve([1.0, -e[0]], [1.0, -e[1]])
    num = np.convolve([1.0, -e[0]], [1.0, -e[1]]).astype(complex)  # the step term: 1 * prod
    for i in range(2):
        term = res[i] * np.exp(poles[i] * shift * ts) * np.convolve([1.0, -1.0], [1.0, -e[1 - i]])
        num = num + term
    num_r = np.real(num)  # conjugate modes: the imaginary parts cancel
    if frac == 0.0:
        num_r[0] = 0.0  # = g(0) = 0 exactly (H is strictly proper)
    lag = n_whole + (1 if frac > 0 else 0)
    num_full = np.concatenate([np.zeros(lag), num_r])
    return ZTransfer.of(num_full, np.real(den_modes))


@dataclass(frozen=True)
class StateSpace:
    """x[n+1] = A x[n] + B v[n], out[n] = C x[n] + D v[n] (discrete, real)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray

    def response(self, omega: np.ndarray | float, rate_hz: float) -> np.ndarray:
        """Frequency response at z = e^{jωT_s}: shape (len(ω), outputs, inputs).

        At :data:`~.hessenberg.MIN_FREQUENCIES` or more frequencies through A's Hessenberg
        form (:class:`~.hessenberg.HessenbergForm`, computed once), else (and for matrices
        with a non-finite entry) one solve of zI − A per frequency (the same result to
        rounding)."""
        z = np.exp(1j * np.atleast_1d(np.asarray(omega, dtype=float)) / rate_hz)
        if z.size >= MIN_FREQUENCIES and self._hessenberg is not None:
            return self._hessenberg.response(z)
        eye = np.eye(self.a.shape[0])
        x = np.linalg.solve(z[:, None, None] * eye - self.a, self.b)
        return np.asarray(self.c @ x + self.d)

    @cached_property
    def _hessenberg(self) -> HessenbergForm | None:
        """None for matrices with a non-finite entry: the solve then gives NaN where they
        reach, as it always did (a reduction would raise)."""
        if not all(np.all(np.isfinite(m)) for m in (self.a, self.b, self.c, self.d)):
            return None
        return HessenbergForm.of(self.a, self.b, self.c, self.d)


def controller_state_space(design) -> StateSpace:
    """The unsaturated controller's matrices, inputs (τ_d, y), output u, read off its step.

    The step is linear in (state, τ_d, y) away from the torque limit, so
    stepping :class:`~sea_design.discrete.DiscreteController` from unit
    states and unit inputs gives the columns of [A B; C D] exactly (to
    rounding): the realization of the generated C.

    Parameters
    ----------
    design : DiscreteControllerDesign
    """
    from dataclasses import replace

    ctl = DiscreteController(replace(design, tau_max=None))  # linear: no clip
    n = ctl.state_vector().size
    a, b = np.zeros((n, n)), np.zeros((n, 2))
    c, d = np.zeros((1, n)), np.zeros((1, 2))
    for j in range(n + 2):
        x0 = np.zeros(n)
        v = [0.0, 0.0]
        if j < n:
            x0[j] = 1.0
        else:
            v[j - n] = 1.0
        ctl.set_state_vector(list(x0))
        u = ctl.step(v[0], v[1])
        x1 = ctl.state_vector()
        if j < n:
            a[:, j], c[0, j] = x1, u
        else:
            b[:, j - n], d[0, j - n] = x1, u
    return StateSpace(a, b, c, d)


def _plant_state_space(p: ZTransfer) -> StateSpace:
    """The transposed-direct-form-II realization of ``p`` (observable canonical form)."""
    n = max(len(p.num), len(p.den))
    num = np.pad(np.asarray(p.num, dtype=float), (0, n - len(p.num))) / p.den[0]
    den = np.pad(np.asarray(p.den, dtype=float), (0, n - len(p.den))) / p.den[0]
    m = n - 1
    a = np.zeros((m, m))
    a[:, 0] = -den[1:]
    a[np.arange(m - 1), np.arange(1, m)] = 1.0
    b = (num[1:] - den[1:] * num[0]).reshape(m, 1)
    c = np.zeros((1, m))
    c[0, 0] = 1.0
    return StateSpace(a, b, c, np.array([[num[0]]]))


@dataclass(frozen=True)
class SampledLoop:
    """The implemented loop: plant (ZOH, delays) with the discrete controller.

    Attributes
    ----------
    rate_hz : float
    plant_input, plant_measured : ZTransfer
        u → τ_k(nT_s) (input delay T_i) and u → y (T_i + T_o).
    controller : StateSpace
        Inputs (τ_d, y), output u (unsaturated).
    """

    rate_hz: float
    plant_input: ZTransfer
    plant_measured: ZTransfer
    controller: StateSpace

    def controller_response(self, omega: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(K_r, K_y) at e^{jωT_s}: u = K_r τ_d − K_y y."""
        h = self.controller.response(omega, self.rate_hz)
        return h[:, 0, 0], -h[:, 0, 1]

    def torque_response(self, omega: np.ndarray | float) -> np.ndarray:
        """τ_k/τ_d(e^{jωT_s}) = P_i K_r / (1 + P_y K_y) (ω in rad/s)."""
        kr, ky = self.controller_response(omega)
        p_i = self.plant_input.response(omega, self.rate_hz)
        p_y = self.plant_measured.response(omega, self.rate_hz)
        return p_i * kr / (1.0 + p_y * ky)

    def closed_loop_matrix(self) -> np.ndarray:
        """State matrix of plant (total delay) and controller in feedback (τ_d = 0)."""
        p = _plant_state_space(self.plant_measured)
        k = self.controller
        # plant: xp+ = Ap xp + Bp u, y = Cp xp (+ Dp u, zero: strictly proper with a hold)
        # controller: xc+ = Ak xc + Bk[:, 1] y, u = Ck xc + Dk[:, 1] y
        bk, dk = k.b[:, 1:2], k.d[:, 1:2]
        if np.any(p.d != 0.0):
            raise InvalidParameter("plant_measured", p.d.tolist(), "must be strictly proper")
        top = np.hstack([p.a + p.b @ dk @ p.c, p.b @ k.c])
        bottom = np.hstack([bk @ p.c, k.a])
        return np.vstack([top, bottom])

    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of :meth:`closed_loop_matrix` (< 1: stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop_matrix()))))

    def _grid(self) -> np.ndarray:
        return np.geomspace(1e-3, 0.5 * self.rate_hz * (1 - 1e-9), 1501)

    @cached_property
    def _on_grid(self) -> tuple[np.ndarray, float, np.ndarray]:
        """(f, |T(1)|, |T(e^{j2πf/rate})|) on the search grid (computed once)."""
        f = self._grid()
        ref = abs(complex(self.torque_response(0.0)[0]))
        return f, ref, np.abs(self.torque_response(TWO_PI * f))

    def _magnitude(self, f_hz: float) -> float:
        return abs(complex(self.torque_response(TWO_PI * f_hz)[0]))

    def bandwidth_hz(self) -> float:
        """First −3 dB crossing of |τ_k/τ_d| re its DC value, Hz (dense log grid of 1501
        points, then Brent's root on the bracketing interval); inf when it stays above
        −3 dB up to Nyquist."""
        from scipy.optimize import brentq

        f, ref, h = self._on_grid
        level = ref / math.sqrt(2.0)
        below = np.flatnonzero(h < level)
        if below.size == 0:
            return math.inf
        i = int(below[0])
        lo, hi = (f[i - 1], f[i]) if i > 0 else (0.0, f[0])
        return float(brentq(lambda x: self._magnitude(x) - level, lo, hi, xtol=1e-13, rtol=1e-14))

    def peak_hz(self) -> float:
        """Frequency of the largest |τ_k/τ_d| on (0, Nyquist), Hz (grid, then Brent's
        bounded search between the neighbours of the largest sample)."""
        from scipy.optimize import minimize_scalar

        f, _, h = self._on_grid
        i = int(np.argmax(h))
        if i == 0 or i == f.size - 1:
            return float(f[i])
        r = minimize_scalar(
            lambda x: -self._magnitude(x),
            bounds=(f[i - 1], f[i + 1]),
            method="bounded",
            options={"xatol": 1e-9 * f[i]},
        )
        return float(r.x) if -r.fun >= h[i] else float(f[i])

    def peak_db(self) -> float:
        """max over (0, Nyquist) of 20 log10 |τ_k/τ_d| re its DC value, dB (see :meth:`peak_hz`)."""
        _, ref, h = self._on_grid
        top = max(float(h.max()), self._magnitude(self.peak_hz()))
        return float(20.0 * np.log10(top / ref))


def sampled_loop(design, actuator: Actuator) -> SampledLoop:
    """The implemented torque loop of ``design`` on ``actuator`` (its T_i, T_o), at design.rate_hz.

    Parameters
    ----------
    design : DiscreteControllerDesign
    actuator : Actuator
        The true plant (j_m, b_m, k and the delays T_i, T_o).
    """
    rate = design.rate_hz
    return SampledLoop(
        rate,
        zoh_plant(actuator, rate, actuator.ti),
        zoh_plant(actuator, rate, actuator.ti + actuator.to),
        controller_state_space(design),
    )
