"""The paper's PD tunings: eqs. (9)–(11) (naive) and (10), (11), (13), (14) (corrected).

The bandwidth formulas are the generated ones (``sea_design._generated``),
derived by ``python -m derivations``; this module only solves them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.optimize import brentq

from .._generated import formulas as gen
from .._units import TWO_PI
from .._validate import instance, physical
from ..errors import InfeasibleDesign, InvalidParameter
from ..model.actuator import Actuator
from ..model.transfer import measured_bandwidth
from .problem import solve_gains_nlp
from .robust_result import RobustTuning

__all__ = [
    "PDDesign",
    "Method",
    "Solver",
    "tune_paper",
    "gains_from_omega_c",
    "measured_bandwidth",
    "lowest_bandwidth",
    "TWO_PI",
]

Method = Literal["corrected", "naive", "implemented"]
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
        Measured, independently of the tuning equations, on the model tuned
        for: ``corrected``/``naive``: the −3 dB crossing of ``|H_c(jω)|`` (eq. 4,
        T = 0) located on H_c itself; ``implemented``: the first −3 dB
        crossing of ``|τ_k/τ_d(e^{jωT})|`` of the discretized design on the ZOH
        plant with the delays (:class:`~sea_design.model.sampled.SampledLoop`), Hz.
    damping : float
        Demanded damping ratio ζ_d.
    delta_zeta : float
        Damping generalization factor of eq. (14) (nan for ``implemented``).
    method, solver : str
        How the gains were found.
    actuator : Actuator
        The actuator tuned for.
    d_filter_tau : float
        D-filter time constant, s (0: none recorded; ``implemented``: the one
        tuned for, which :func:`~sea_design.discrete.discretize` then uses).

    The remaining fields are set by ``method="implemented"`` only (None otherwise):
    ``rate_hz`` (Hz), ``ti``/``to`` (delays tuned for, s), ``d_filter_hz``
    (Hz), ``alpha`` (the DOB gain tuned for), ``alpha_source``, ``alpha_max``
    (certified delay-free α_max of the gains), ``q_cutoff_hz``/``q_damping``,
    ``peak_db`` (target, dB), ``peak_db_achieved`` (measured like the
    bandwidth, dB), ``peak_hz``, ``stability``
    (:class:`~sea_design.tuning.stability.LoopStability`), ``iterations``
    (of the last solve: Newton steps, or IPOPT iterations) and ``alpha_iterations``
    (fixed point).

    robust : RobustTuning, optional
        Set by a robust implemented tuning (``uncertainty``/``delay_s``): how the
        gains were verified over the box (:class:`~sea_design.tuning.robust.RobustTuning`);
        the ``*_achieved`` fields stay those of the nominal plant.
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
    rate_hz: float | None = None
    ti: float | None = None
    to: float | None = None
    d_filter_hz: float | None = None
    alpha: float | None = None
    alpha_source: str | None = None
    alpha_max: float | None = None
    q_cutoff_hz: float | None = None
    q_damping: float | None = None
    peak_db: float | None = None
    peak_db_achieved: float | None = None
    peak_hz: float | None = None
    stability: Any = None
    iterations: int = 0
    alpha_iterations: int = 0
    robust: RobustTuning | None = None

    @property
    def omega_d(self) -> float:
        """Demanded bandwidth, rad/s."""
        return TWO_PI * self.bandwidth_hz

    def to_dict(self) -> dict[str, object]:
        d: dict[str, object] = {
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
        if self.method == "implemented":
            d.update(
                bandwidth_model="implemented loop (SampledLoop: ZOH plant, delays, exported "
                "controller)",
                rate_hz=self.rate_hz,
                ti=self.ti,
                to=self.to,
                d_filter_hz=self.d_filter_hz,
                alpha=self.alpha,
                alpha_source=self.alpha_source,
                alpha_max=self.alpha_max,
                q_cutoff_hz=self.q_cutoff_hz,
                q_damping=self.q_damping,
                peak_db=self.peak_db,
                peak_db_achieved=self.peak_db_achieved,
                peak_hz=self.peak_hz,
                stability=None if self.stability is None else self.stability.to_dict(),
                iterations=self.iterations,
                alpha_iterations=self.alpha_iterations,
            )
        if self.robust is not None:
            d["robust"] = self.robust.to_dict()
        return d


def gains_from_omega_c(act: Actuator, omega_c: float | np.ndarray, zeta_d: float | np.ndarray):
    """Eqs. (10) and (11): K_P = ω_c² j_m/k − 1, K_D = (2 ζ_d ω_c j_m − b_m)/k."""
    kp = omega_c * omega_c * act.jm / act.k - 1.0
    kd = (2.0 * zeta_d * omega_c * act.jm - act.bm) / act.k
    return kp, kd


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
        raise InfeasibleDesign(
            "no admissible omega_c: the demand is below the floor", constraint="kd >= 0"
        )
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


def tune_paper(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    method: Method = "corrected",
    solver: Solver = "root",
    *,
    d_filter_tau: float = 0.0,
) -> PDDesign:
    """The paper's tunings, ``method`` "corrected" or "naive".

    See :func:`sea_design.tuning.pd.tune_pd` for the parameters.
    """
    instance("actuator", actuator, Actuator, "an Actuator")
    bandwidth_hz = physical("bandwidth_hz", bandwidth_hz, "frequency")
    damping = physical("damping", damping, "damping_ratio")
    if method not in ("corrected", "naive"):
        raise InvalidParameter("method", method, "must be 'corrected' or 'naive' here")
    if solver not in ("root", "casadi"):
        raise InvalidParameter("solver", solver, "must be 'root' or 'casadi'")
    omega_d = TWO_PI * bandwidth_hz
    _check_demand(actuator, bandwidth_hz, damping, method)
    if solver == "root":
        omega_c = _omega_c_root(actuator, omega_d, damping, method)
        kp, kd = gains_from_omega_c(actuator, omega_c, damping)
    else:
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
