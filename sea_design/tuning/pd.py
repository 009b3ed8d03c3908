"""Inner-loop PD tuning: eqs. (9)–(11) (naive) and (10), (11), (13), (14) (corrected).

The bandwidth formulas are the generated ones (``sea_design._generated``),
derived by ``python -m derivations``; this module only solves them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import brentq

from .._generated import formulas as gen
from .._units import TWO_PI
from .._validate import positive
from ..errors import InfeasibleDesign
from ..model.actuator import Actuator

__all__ = [
    "PDDesign",
    "Method",
    "Solver",
    "tune_pd",
    "gains_from_omega_c",
    "measured_bandwidth",
    "lowest_bandwidth",
    "TWO_PI",
]

Method = Literal["corrected", "naive"]
Solver = Literal["root", "casadi"]


@dataclass(frozen=True)
class PDDesign:
    """A tuned inner PD loop.

    Attributes
    ----------
    kp, kd : float
        Gains K_P (–) and K_D (s).
    omega_c : float
        Natural frequency of the controlled plant, sqrt(k(1+K_P)/j_m), rad/s.
    bandwidth_hz : float
        The demanded bandwidth ω_d/2π, Hz.
    bandwidth_hz_achieved : float
        The −3 dB crossing of ``|H_c(jω)|`` (eq. 4, T = 0) located numerically on
        H_c itself, Hz — an independent check of the tuning.
    damping : float
        Demanded damping ratio ζ_d.
    delta_zeta : float
        Damping generalization factor of eq. (14).
    method, solver : str
        How the gains were found.
    actuator : Actuator
        The actuator tuned for.
    """

    kp: float
    kd: float
    omega_c: float
    bandwidth_hz: float
    bandwidth_hz_achieved: float
    damping: float
    delta_zeta: float
    method: str
    solver: str
    actuator: Actuator
    d_filter_tau: float = 0.0

    @property
    def omega_d(self) -> float:
        """Demanded bandwidth, rad/s."""
        return TWO_PI * self.bandwidth_hz

    def to_dict(self) -> dict[str, object]:
        return {
            "kp": self.kp,
            "kd": self.kd,
            "omega_c": self.omega_c,
            "bandwidth_hz": self.bandwidth_hz,
            "bandwidth_hz_achieved": self.bandwidth_hz_achieved,
            "damping": self.damping,
            "delta_zeta": self.delta_zeta,
            "method": self.method,
            "solver": self.solver,
        }


def gains_from_omega_c(act: Actuator, omega_c: float | np.ndarray, zeta_d: float | np.ndarray):
    """Eqs. (10) and (11): K_P = ω_c² j_m/k − 1, K_D = (2 ζ_d ω_c j_m − b_m)/k."""
    kp = omega_c * omega_c * act.jm / act.k - 1.0
    kd = (2.0 * zeta_d * omega_c * act.jm - act.bm) / act.k
    return kp, kd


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


def _omega_c_floor(act: Actuator, zeta_d: float) -> tuple[float, str]:
    """Smallest admissible ω_c and the constraint that sets it.

    K_D ≥ 0 ⇔ ω_c ≥ σ_n/ζ_d; K_P > 0 ⇔ ω_c > ω_n.
    """
    w_kd = act.sigma_n / zeta_d
    return (w_kd, "kd >= 0") if w_kd >= act.omega_n else (act.omega_n, "kp > 0")


def _bandwidth_at(omega_c: float, zeta_d: float, act: Actuator, method: Method) -> float:
    if method == "naive":
        return float(gen.bandwidth_naive(omega_c, zeta_d))
    return float(
        gen.bandwidth_corrected(omega_c, zeta_d, gen.delta_zeta(omega_c, zeta_d, act.sigma_n))
    )


def lowest_bandwidth(act: Actuator, damping: float, method: Method = "corrected") -> float:
    """Lowest bandwidth (rad/s) reachable at damping ζ_d with K_P ≥ 0 and K_D ≥ 0.

    The bandwidth grows strictly with ω_c on the admissible set (ω_c times an
    increasing function of δ_ζ), so it is the bandwidth at the floor of ω_c.

    Examples
    --------
    >>> import math
    >>> import sea_design as sd
    >>> round(sd.lowest_bandwidth(sd.Actuator.symbitron(), 1.5) / (2 * math.pi), 2)  # Hz
    20.34
    """
    w_floor, _ = _omega_c_floor(act, damping)
    return _bandwidth_at(w_floor, damping, act, method)


def _raise_infeasible(act: Actuator, bandwidth_hz: float, damping: float, method: Method) -> None:
    w_floor, constraint = _omega_c_floor(act, damping)
    low_hz = _bandwidth_at(w_floor, damping, act, method) / TWO_PI
    if constraint == "kd >= 0":
        why = (
            f"needs K_D < 0 (violates kd >= 0): at damping {damping:g} the lowest "
            f"bandwidth with K_D >= 0 is {low_hz:.4g} Hz; demand at least that, "
            f"or lower the damping"
        )
    else:
        why = (
            f"needs K_P <= 0 (violates kp > 0): at damping {damping:g} the lowest "
            f"bandwidth with K_P > 0 is {low_hz:.4g} Hz; demand more than that, "
            f"or lower the damping"
        )
    raise InfeasibleDesign(
        f"{bandwidth_hz:g} Hz at damping {damping:g} {why}",
        constraint=constraint,
        lowest_bandwidth_hz=low_hz,
    )


def _omega_c_root(act: Actuator, omega_d: float, zeta_d: float, method: Method) -> float:
    if method == "naive":
        # eq. (9) is explicit in ω_c: ω_d = ω_c g(ζ_d)
        return omega_d / float(gen.bandwidth_naive(1.0, zeta_d))
    sig = act.sigma_n

    def r(w: float) -> float:
        return float(gen.bandwidth_residual(w, omega_d, zeta_d, sig))

    lo = max(sig / zeta_d, 0.0)
    hi = max(2.0 * omega_d, 2.0 * lo, 1e-300)
    while r(hi) <= 0.0:
        hi *= 2.0
    if r(lo) > 0.0:
        raise AssertionError("caller checks feasibility first")
    return brentq(r, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)


def _check_demand(act: Actuator, bandwidth_hz: float, damping: float, method: Method) -> None:
    w_floor, constraint = _omega_c_floor(act, damping)
    bw_floor = _bandwidth_at(w_floor, damping, act, method)
    # K_P > 0 is strict, K_D >= 0 is not
    infeasible = (
        TWO_PI * bandwidth_hz <= bw_floor
        if constraint == "kp > 0"
        else TWO_PI * bandwidth_hz < bw_floor
    )
    if infeasible:
        _raise_infeasible(act, bandwidth_hz, damping, method)


def tune_pd(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    method: Method = "corrected",
    solver: Solver = "root",
    *,
    d_filter_tau: float = 0.0,
) -> PDDesign:
    """Tune K_P, K_D for a demanded bandwidth and damping ratio.

    Parameters
    ----------
    actuator : Actuator
    bandwidth_hz : float
        Demanded −3 dB bandwidth ω_d/2π of H_c (T = 0), Hz.
    damping : float
        Demanded damping ratio ζ_d (> 0).
    method : {"corrected", "naive"}
        ``"corrected"``: eqs. (10), (11), (13), (14); ``"naive"``: eqs. (9)–(11).
    solver : {"root", "casadi"}
        ``"root"``: bracketed 1-D root in ω_c; ``"casadi"``: the gain problem
        as a constrained NLP solved by IPOPT (see :mod:`sea_design.tuning.nlp`).
    d_filter_tau : float
        Time constant of a first-order D filter recorded with the gains, s
        (it is not part of the tuning model, eq. (4) has none).

    Returns
    -------
    PDDesign

    Raises
    ------
    InfeasibleDesign
        When the demand needs K_P ≤ 0 or K_D < 0; the message gives the
        lowest reachable bandwidth at that damping.

    Examples
    --------
    Table I of the paper at 30 Hz and ζ_d = 1:

    >>> import sea_design as sd
    >>> d = sd.tune_pd(sd.Actuator.symbitron(), 30.0, 1.0)
    >>> round(d.kp, 4), round(d.kd, 5)
    (2.8272, 0.09787)
    >>> round(d.bandwidth_hz_achieved, 9)
    30.0

    A demand below the lowest bandwidth of a damping ratio is infeasible:

    >>> sd.tune_pd(sd.Actuator.symbitron(), 20.0, 1.5)
    Traceback (most recent call last):
    ...
    sea_design.errors.InfeasibleDesign: 20 Hz at damping 1.5 needs K_P <= 0 ...
    """
    bandwidth_hz = positive("bandwidth_hz", bandwidth_hz)
    damping = positive("damping", damping)
    if method not in ("corrected", "naive"):
        raise ValueError(f"method={method!r}: must be 'corrected' or 'naive'")
    if solver not in ("root", "casadi"):
        raise ValueError(f"solver={solver!r}: must be 'root' or 'casadi'")
    omega_d = TWO_PI * bandwidth_hz
    _check_demand(actuator, bandwidth_hz, damping, method)
    if solver == "root":
        omega_c = _omega_c_root(actuator, omega_d, damping, method)
        kp, kd = gains_from_omega_c(actuator, omega_c, damping)
    else:
        from .nlp import solve_gains_nlp

        kp, kd = solve_gains_nlp(actuator, omega_d, damping, method)
        omega_c = math.sqrt(actuator.k * (1.0 + kp) / actuator.jm)
    achieved = measured_bandwidth(actuator, kp, kd) / TWO_PI
    return PDDesign(
        kp=float(kp),
        kd=float(kd),
        omega_c=float(omega_c),
        bandwidth_hz=bandwidth_hz,
        bandwidth_hz_achieved=achieved,
        damping=damping,
        delta_zeta=float(gen.delta_zeta(omega_c, damping, actuator.sigma_n)),
        method=method,
        solver=solver,
        actuator=actuator,
        d_filter_tau=float(d_filter_tau),
    )
