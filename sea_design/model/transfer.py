"""Frequency responses of eqs. (2)–(7), with delays and an optional D filter.

All functions take angular frequencies ω in rad/s (arrays broadcast) and
return complex responses at s = jω. Delay-free models are also available as
``control.TransferFunction`` and ``scipy.signal.TransferFunction`` objects.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from scipy.optimize import brentq

from ..errors import InvalidParameter
from .actuator import Actuator
from .gains import DobFilter, Gains

__all__ = [
    "pd_response",
    "controlled_plant",
    "controlled_impedance",
    "nominal_plant",
    "dob_filter_response",
    "dob_impedance",
    "dob_torque_transfer",
    "model_error",
    "normalized_parameters",
    "as_control",
    "as_scipy",
    "measured_bandwidth",
]

Which = Literal["H", "Z", "H_c", "Z_c", "Z_dob", "H_n", "Q"]


def _s(omega: np.ndarray | float) -> np.ndarray:
    return 1j * np.asarray(omega, dtype=float)


def pd_response(gains: Gains, omega: np.ndarray | float) -> np.ndarray:
    """C(jω) = K_P + K_D s / (τ_f s + 1) (τ_f = 0: the ideal PD)."""
    s = _s(omega)
    tau_f = float(gains.d_filter_tau)
    return gains.kp + gains.kd * s / (tau_f * s + 1.0)


def _closed_loop_denominator(
    act: Actuator, gains: Gains, s: np.ndarray, delays: bool
) -> np.ndarray:
    c = pd_response(gains, s.imag)
    delay = np.exp(-s * act.total_delay) if delays else 1.0
    return act.jm * s * s + act.bm * s + act.k * (1.0 + delay * c)


def controlled_plant(
    act: Actuator, gains: Gains, omega: np.ndarray | float, *, delays: bool = True
) -> np.ndarray:
    """H_c(jω) = τ_k/τ_r of eq. (4) with C_ff = 1.

    Examples
    --------
    At the demanded bandwidth the tuned loop is 3 dB down:

    >>> import math
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron(delays=False)
    >>> d = sd.tune_pd(act, 30.0, 1.0)
    >>> round(float(abs(sd.controlled_plant(act, d, 2 * math.pi * 30.0))), 4)
    0.7071
    """
    s = _s(omega)
    c = pd_response(gains, omega)
    lead = np.exp(-s * act.ti) if delays else 1.0
    return act.k * lead * (1.0 + c) / _closed_loop_denominator(act, gains, s, delays)


def controlled_impedance(
    act: Actuator, gains: Gains, omega: np.ndarray | float, *, delays: bool = True
) -> np.ndarray:
    """Z_c(jω) = τ_k/(−ω_l) of eq. (5), N·m·s/rad."""
    s = _s(omega)
    return act.k * (act.jm * s + act.bm) / _closed_loop_denominator(act, gains, s, delays)


def nominal_plant(act: Actuator, gains: Gains, omega: np.ndarray | float) -> np.ndarray:
    """H_n(jω): H_c with delays set to zero and no D filter (the DOB's model)."""
    s = _s(omega)
    num = act.k * (1.0 + gains.kp + gains.kd * s)
    return num / (act.jm * s * s + (act.bm + act.k * gains.kd) * s + act.k * (1.0 + gains.kp))


def dob_filter_response(q: DobFilter, omega: np.ndarray | float) -> np.ndarray:
    """Q(jω) of eq. (15) with damping ζ_q."""
    s = _s(omega)
    return q.q0 / (s * s + q.q1 * s + q.q0)


def model_error(
    act: Actuator, gains: Gains, omega: np.ndarray | float, *, delays: bool = True
) -> np.ndarray:
    """Δ_H(jω) with e^{−sT_o} H_c = H_n (1 + Δ_H): the DOB sees the delayed measurement."""
    s = _s(omega)
    seen = controlled_plant(act, gains, omega, delays=delays)
    if delays:
        seen = seen * np.exp(-s * act.to)
    return seen / nominal_plant(act, gains, omega) - 1.0


def dob_impedance(
    act: Actuator,
    gains: Gains,
    omega: np.ndarray | float,
    alpha: float,
    q: DobFilter,
    *,
    delays: bool = True,
) -> np.ndarray:
    """Apparent impedance with DOB, eq. (7): (1 − αQ) Z_c / (1 + α Q Δ_H), N·m·s/rad.

    With ``delays=False`` and no D filter this is eq. (28).

    Examples
    --------
    >>> import math
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron(delays=False)
    >>> d = sd.tune_pd(act, 30.0, 1.0)
    >>> z = sd.dob_impedance(act, d, 2 * math.pi * 10.0, 0.6, sd.DobFilter(10.0))
    >>> bool(z.real > 0)  # passive at alpha = 0.6 < alpha_max
    True
    """
    qr = dob_filter_response(q, omega)
    zc = controlled_impedance(act, gains, omega, delays=delays)
    dh = model_error(act, gains, omega, delays=delays)
    return (1.0 - alpha * qr) * zc / (1.0 + alpha * qr * dh)


def dob_torque_transfer(
    act: Actuator,
    gains: Gains,
    omega: np.ndarray | float,
    alpha: float,
    q: DobFilter,
    *,
    delays: bool = True,
) -> np.ndarray:
    """τ_k/τ_d with DOB, eq. (6): H_c / (1 + α Q Δ_H)."""
    qr = dob_filter_response(q, omega)
    hc = controlled_plant(act, gains, omega, delays=delays)
    dh = model_error(act, gains, omega, delays=delays)
    return hc / (1.0 + alpha * qr * dh)


def normalized_parameters(act: Actuator, gains: Gains) -> dict[str, float]:
    """The parameters of the generated formulas: b, c0, c1 (see ``sea_design._generated``).

    Z_c = k (s + b)/(s² + c1 s + c0) with b = b_m/j_m, c0 = k(1+K_P)/j_m,
    c1 = (b_m + k K_D)/j_m.
    """
    return {
        "b": act.bm / act.jm,
        "c0": act.k * (1.0 + gains.kp) / act.jm,
        "c1": (act.bm + act.k * gains.kd) / act.jm,
    }


def _polynomials(
    act: Actuator, gains: Gains | None, which: Which, alpha: float, q: DobFilter | None
) -> tuple[np.ndarray, np.ndarray]:
    jm, bm, k = act.jm, act.bm, act.k
    if which == "H":
        return np.array([k]), np.array([jm, bm, k])
    if which == "Z":
        return np.array([k * jm, k * bm]), np.array([jm, bm, k])
    if gains is None:
        raise InvalidParameter("gains", gains, f"are required for {which!r}")
    if gains.d_filter_tau:
        raise InvalidParameter(
            "gains.d_filter_tau",
            gains.d_filter_tau,
            "the D filter makes the model differ from eq. (4); use the frequency-response "
            "functions instead",
        )
    den_c = np.array([jm, bm + k * gains.kd, k * (1.0 + gains.kp)])
    if which in ("H_c", "H_n"):
        return np.array([k * gains.kd, k * (1.0 + gains.kp)]), den_c
    if which == "Z_c":
        return np.array([k * jm, k * bm]), den_c
    q = q or DobFilter()
    den_q = np.array([1.0, q.q1, q.q0])
    if which == "Q":
        return np.array([q.q0]), den_q
    if which == "Z_dob":
        num = np.polymul([1.0, q.q1, (1.0 - alpha) * q.q0], [k * jm, k * bm])
        return num, np.polymul(den_q, den_c)
    raise InvalidParameter("which", which, "unknown transfer function")


def _delayed_polynomials(
    act: Actuator,
    gains: Gains | None,
    which: Which,
    alpha: float,
    q: DobFilter | None,
    pade_order: int,
) -> tuple[np.ndarray, np.ndarray]:
    """The rational model with each delay e^{−sT} replaced by ``control.pade(T, n)``.

    The loop delay is T = T_i + T_o as one approximant (it appears only as a
    whole, as in eqs. 4–7), the lead of H_c is T_i. With e^{−sT} = N/D,
    C_p = K_P + K_D s and den_d = (j_m s² + b_m s + k) D + k N C_p:
    H_c = k N_i D (1 + C_p) / (D_i den_d), Z_c = k (j_m s + b_m) D / den_d and
    Z_dob = (d_q − α q0) k (j_m s + b_m) D / ((d_q − α q0) den_d + α q0 N den_c)
    (den_c the delay-free denominator of H_c): eq. (7) multiplied out, with
    Δ_H = e^{−sT} den_c / den_d' − 1, den_d' = j_m s² + b_m s + k (1 + e^{−sT} C_p).
    T = 0 gives eq. (28).
    """
    import control

    if which in ("H", "Z", "H_n", "Q"):  # eqs. (2), (3), the nominal model and Q have no delay
        return _polynomials(act, gains, which, alpha, q)
    if gains is None:
        raise InvalidParameter("gains", gains, f"are required for {which!r}")
    if gains.d_filter_tau:
        raise InvalidParameter(
            "gains.d_filter_tau",
            gains.d_filter_tau,
            "the D filter makes the model differ from eq. (4); use the frequency-response "
            "functions instead",
        )

    def pade(t: float) -> tuple[np.ndarray, np.ndarray]:
        if t <= 0.0:
            return np.array([1.0]), np.array([1.0])
        num, den = control.pade(t, pade_order)
        return np.asarray(num, dtype=float), np.asarray(den, dtype=float)

    jm, bm, k = act.jm, act.bm, act.k
    n_t, d_t = pade(act.total_delay)
    cp = np.array([gains.kd, gains.kp])
    den_d = np.polyadd(np.polymul([jm, bm, k], d_t), k * np.polymul(n_t, cp))
    if which == "H_c":
        n_i, d_i = pade(act.ti)
        num = k * np.polymul(np.polymul(n_i, d_t), [gains.kd, 1.0 + gains.kp])
        return num, np.polymul(d_i, den_d)
    if which == "Z_c":
        return k * np.polymul([jm, bm], d_t), den_d
    if which == "Z_dob":
        q = q or DobFilter()
        den_c = np.array([jm, bm + k * gains.kd, k * (1.0 + gains.kp)])
        lead = np.array([1.0, q.q1, (1.0 - alpha) * q.q0])  # d_q − α q0
        num = np.polymul(lead, k * np.polymul([jm, bm], d_t))
        den = np.polyadd(np.polymul(lead, den_d), alpha * q.q0 * np.polymul(n_t, den_c))
        return num, den
    raise InvalidParameter("which", which, "unknown transfer function")


def as_control(
    act: Actuator,
    gains: Gains | None = None,
    which: Which = "H_c",
    *,
    alpha: float = 0.0,
    q: DobFilter | None = None,
    pade_order: int | None = None,
):
    """The transfer function as a ``control.TransferFunction`` (continuous time).

    Parameters
    ----------
    act : Actuator
    gains : Gains, optional
        Required for every ``which`` except ``"H"`` and ``"Z"``; no D filter.
    which : {"H", "Z", "H_c", "Z_c", "Z_dob", "H_n", "Q"}
        Eq. (2), (3), (4), (5), (7)/(28), the nominal model, Q of eq. (15).
    alpha, q : float, DobFilter
        DOB gain and filter (``"Z_dob"``, ``"Q"``).
    pade_order : int, optional
        With an actuator with delays (T_i or T_o > 0): approximate each delay
        e^{−sT} by ``control.pade(T, pade_order)`` (the loop delay T_i + T_o as
        one approximant, the lead of H_c by T_i). The approximation is good
        well below ω ≈ 2 n / T and wrong above; compare with the exact
        :func:`controlled_plant`, :func:`dob_impedance` etc. Ignored without delays.

    Raises
    ------
    InvalidParameter (a ``ValueError``)
        The actuator has delays and no ``pade_order`` is given: a delay is not
        rational (use :func:`controlled_plant` etc. on frequency arrays, give
        ``pade_order``, or ``act.without_delays()`` to drop them knowingly).

    Examples
    --------
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron()          # T_i = 1 ms, T_o = 2 ms
    >>> d = sd.tune_pd(act, 30.0, 1.0)
    >>> sys = sd.as_control(act, d, "H_c", pade_order=3)
    >>> sys.ninputs, len(sys.poles())
    (1, 8)
    """
    import control

    if act.has_delays and pade_order is None:
        raise InvalidParameter(
            "pade_order",
            pade_order,
            f"the actuator {act.name or act.to_dict()} has delays (ti/to > 0): a delay is "
            "not rational; give pade_order=n to approximate each by control.pade, "
            "or call act.without_delays() to drop them",
        )
    if pade_order is not None:
        if (
            isinstance(pade_order, bool)
            or not isinstance(pade_order, (int, np.integer))
            or pade_order < 1
        ):
            raise InvalidParameter("pade_order", pade_order, "must be an integer >= 1")
    if act.has_delays and pade_order is not None:
        num, den = _delayed_polynomials(act, gains, which, alpha, q, int(pade_order))
    else:
        num, den = _polynomials(act, gains, which, alpha, q)
    return control.tf(num, den)


def as_scipy(
    act: Actuator,
    gains: Gains | None = None,
    which: Which = "H_c",
    *,
    alpha: float = 0.0,
    q: DobFilter | None = None,
):
    """The delay-free transfer function as a ``scipy.signal.TransferFunction``."""
    from scipy import signal

    if act.has_delays:
        raise InvalidParameter(
            "actuator",
            act.name or act.to_dict(),
            "has delays (ti/to > 0): a delay is not rational; "
            "call act.without_delays() to drop them",
        )
    num, den = _polynomials(act, gains, which, alpha, q)
    return signal.TransferFunction(num, den)


def measured_bandwidth(act: Actuator, kp: float, kd: float) -> float:
    """The −3 dB frequency of ``|H_c(jω)|``/``|H_c(0)|`` with T = 0, rad/s, by a direct search.

    Uses complex evaluation of eq. (4), not eq. (13): ``|H_c|² − ½|H_c(0)|²`` has a
    single sign change on (0, ∞) (a quadratic in ω² with negative leading
    coefficient), so a bracketed root on log ω finds it.

    Examples
    --------
    >>> import math
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron()
    >>> d = sd.tune_pd(act, 30.0, 1.0)
    >>> round(sd.measured_bandwidth(act, d.kp, d.kd) / (2 * math.pi), 6)  # Hz
    30.0
    """

    def h(w: float) -> complex:
        s = 1j * w
        return (
            act.k
            * (1 + kp + kd * s)
            / (act.jm * s * s + (act.bm + act.k * kd) * s + act.k * (1 + kp))
        )

    h0 = abs(h(0.0)) ** 2
    f = lambda logw: abs(h(math.exp(logw))) ** 2 - 0.5 * h0
    lo, hi = math.log(1e-9), math.log(1e9)
    while f(lo) < 0:
        lo -= 10.0
    while f(hi) > 0:
        hi += 10.0
    return math.exp(brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500))
