"""The implemented (sampled, delayed) loop: verdict, damping, delay margin and α_max.

The public entry points are :func:`~sea_design.passivity.certify.check_passivity`
and :func:`~sea_design.passivity.certify.alpha_max` with ``model="implemented"``
(the exported coefficients at a rate) and :func:`check_design` for any
:class:`~sea_design.discrete.DiscreteControllerDesign` (e.g. a synthesized Q).
The proofs are those of :mod:`.sampled` (necessary and sufficient criterion).

* **b*** (``env_damping_needed``): the bracket of :func:`.sampled.env_damping_bracket`.
* **delay margin** (``delay_margin_s``): the largest total loop delay T_d for
  which the loop with the given environment damping B stays passive. A float
  scan over T_d (grid of T/2, then bisection) proposes where the first loss
  is; the bracket is bisected on rigorous verdicts — passive proven at
  ``lower``, not passive proven at ``upper``, at every rate — but passivity
  at the delays *between* 0 and ``lower`` is only checked on the T/2 grid
  (stated in the note). With B = 0 there is none: no delay makes the sampled
  loop passive (aliasing).
* **α_max(B)**: float bisection in α of the same criterion, then proven ends
  (passive at ``alpha``, not passive at ``alpha_upper``); the α below
  ``alpha`` are checked on a float grid only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import nonnegative, positive
from ..discrete.design import discretize
from ..errors import CertificationError, InvalidParameter
from ..model.actuator import Actuator
from .sampled import (
    CRITERION,
    METHOD,
    DampingBracket,
    SampledCheck,
    check_sampled,
    env_damping_bracket,
    theta_grid,
)
from .sampled_operator import SampledOperator
from .sampled_port import Precision, SampledPort, actuator_port

__all__ = [
    "DelayMargin",
    "ImplementedVerdict",
    "check_design",
    "delay_margin_sampled",
    "alpha_max_sampled",
    "SampledAlphaMax",
    "describe",
]


@dataclass(frozen=True)
class DelayMargin:
    """The largest total loop delay with a passive loop (with environment damping B).

    Attributes
    ----------
    lower : float or None
        s: passive proven at this total delay (None: not passive even at the
        smallest delay tried, or B = 0 for a sampled loop).
    upper : float or None
        s: not passive proven at this delay (None: passive up to ``t_max``).
    certified : bool
        Both ends proven (passivity between 0 and ``lower`` is grid-checked only).
    env_damping : float
        B, N·m·s/rad.
    t_max : float
        s, the largest delay examined.
    note : str
    """

    lower: float | None
    upper: float | None
    certified: bool
    env_damping: float
    t_max: float
    note: str = ""

    def to_dict(self) -> dict:
        return {
            "delay_margin_s": self.lower,
            "delay_margin_upper_s": self.upper,
            "certified": self.certified,
            "env_damping": self.env_damping,
            "t_max_s": self.t_max,
            "note": self.note,
        }


@dataclass(frozen=True)
class ImplementedVerdict:
    """Everything the implemented-loop certificate reports (see the module docstring)."""

    check: SampledCheck
    bracket: DampingBracket | None
    margin: DelayMargin | None
    port: SampledPort
    details: dict = field(default_factory=dict)


def _passive_float(op: SampledOperator, b: float) -> bool:
    """Float estimate: stable and min over a θ grid of f(θ; B) ≥ 0 (B > 0).

    Only orders the work of the proofs (:func:`delay_margin_sampled`,
    :func:`alpha_max_sampled`). Stability is the Schur–Cohn verdict (the float
    spectral radius is unreliable just above whole-sample delays, where a
    coefficient of χ nearly vanishes); undecided falls back on the estimate.
    """
    st = op.stability()
    stable = st.stable if st.stable is not None else bool(st.spectral_radius < 1.0)
    if not stable:
        return False
    th = theta_grid(op, 500)
    kap = op.kappa_float(th)
    try:
        f = op.criterion_float(th, b, kap)
    except (CertificationError, ZeroDivisionError, np.linalg.LinAlgError):
        return False
    return bool(np.all(np.isfinite(f)) and np.min(f) >= 0.0)


def _proven(port: SampledPort, b: float, td: float) -> bool | None:
    """The rigorous verdict at total delay T_d: True passive, False not passive (both
    proofs of :func:`.sampled.check_sampled`), None undecided."""
    c = check_sampled(port.with_delay(td), b)
    return c.passive if c.certified else None


def delay_margin_sampled(
    port: SampledPort, env_damping: float, *, t_max: float | None = None, rel: float = 2e-3
) -> DelayMargin:
    """Largest total delay T_d with the sampled loop passive with damping B (see the module).

    A float scan of the criterion (grid T/2, then float bisection) proposes a
    bracket of the first loss of passivity; the bracket itself is found by
    bisection on rigorous verdicts (:func:`.sampled.check_sampled`): ``lower``
    is proven passive, ``upper`` proven not passive, ``upper − lower ≤ rel·upper``.
    A wrong proposal only costs more proofs (the bracket moves down or up by
    proofs on the T/2 grid), never a wrong end. Passivity at the delays between
    0 and ``lower`` is checked at every point of the T/2 grid (float criterion,
    or proven where the float scan and the proofs disagreed), not proven on
    the whole interval.

    Parameters
    ----------
    port : SampledPort
        Its own delay is replaced by T_d (only the total matters).
    env_damping : float
        B > 0, N·m·s/rad (B = 0: never passive, no margin).
    t_max : float, optional
        Largest delay examined, s (default 20 samples).
    rel : float
        Relative width of the proven bracket.
    """
    b = nonnegative("env_damping", env_damping)
    ts = 1.0 / port.rate_hz
    t_max = 20.0 * ts if t_max is None else positive("t_max", t_max)
    if b == 0.0:
        return DelayMargin(
            None,
            0.0,
            True,
            b,
            t_max,
            "no environment damping: the sampled loop is not passive for any delay (aliasing)",
        )
    step = 0.5 * ts
    grid = np.arange(0.0, t_max + 0.25 * ts, step)
    grid = grid[grid <= t_max * (1 + 1e-12)]
    proofs = {"n": 0}

    def ok(td: float) -> bool:
        return _passive_float(SampledOperator(port.with_delay(td)), b)

    def proven(td: float) -> bool | None:
        proofs["n"] += 1
        return _proven(port, b, td)

    tail = f"(B = {b:g} N·m·s/rad; bisection on proofs)"
    interior = (
        "delays between 0 and the lower end checked on the T/2 grid only (float criterion, "
        "proofs where they disagreed), not proven on the whole interval"
    )
    # -- the float scan proposes where the first loss is ------------------------------
    f_hi: float | None = None
    f_lo = 0.0
    for td in grid[1:]:
        if ok(float(td)):
            f_lo = float(td)
        else:
            f_hi = float(td)
            break
    if f_hi is not None:
        for _ in range(60):
            if f_hi - f_lo <= 0.25 * rel * f_hi:
                break
            mid = 0.5 * (f_lo + f_hi)
            f_lo, f_hi = (mid, f_hi) if ok(mid) else (f_lo, mid)
    # -- proven ends: lower passive, upper not passive ---------------------------------
    lo: float | None = None  # largest delay proven passive (below hi)
    hi: float | None = None  # smallest delay proven not passive
    undecided: list[float] = []
    cand = f_lo * (1 - 0.375 * rel) if f_hi is not None else f_lo
    while lo is None:  # walk down the T/2 grid until a delay is proven passive
        v = proven(cand)
        if v is True:
            lo = cand
        else:
            if v is False:
                hi = cand
            else:
                undecided.append(cand)
            if cand == 0.0:
                break
            cand = max(0.0, (math.ceil(cand / step - 1e-9) - 1) * step)  # grid point below
    if lo is None:
        if hi == 0.0:
            return DelayMargin(
                None, 0.0, True, b, t_max, f"not passive with B = {b:g} at T_d = 0 (proven)"
            )
        return DelayMargin(
            None, hi, False, b, t_max, f"passivity at T_d = 0 undecided with B = {b:g}"
        )
    if hi is None:  # walk up from the proposal until a delay is proven not passive
        cand = f_hi * (1 + 0.375 * rel) if f_hi is not None else t_max
        while True:
            cand = min(max(cand, lo), t_max)
            v = proven(cand)
            if v is False:
                hi = cand
                break
            if v is True:
                lo = cand
            else:
                undecided.append(cand)
            if cand >= t_max:
                break
            cand = (math.floor(cand / step + 1e-9) + 1) * step
    if hi is None:
        return DelayMargin(
            lo,
            None,
            lo >= t_max,
            b,
            t_max,
            f"passive proven at {lo:.6g} s, no loss of passivity found up to {t_max:g} s "
            f"{tail}; {interior}",
        )
    # -- bisection on proofs -------------------------------------------------------------
    while hi - lo > rel * hi:
        mid = 0.5 * (lo + hi)
        v = proven(mid)
        if v is None:  # try off-centre once before giving up on the width
            undecided.append(mid)
            mid = lo + 0.3 * (hi - lo)
            v = proven(mid)
            if v is None:
                undecided.append(mid)
                break
        lo, hi = (mid, hi) if v else (lo, mid)
    tight = hi - lo <= rel * hi
    note = (
        f"passive proven at {lo:.6g} s, not passive proven at {hi:.6g} s {tail}, "
        f"{proofs['n']} proofs"
        + ("" if tight else f"; bracket wider than rel = {rel:g} (undecided proofs)")
        + f"; {interior}"
    )
    return DelayMargin(lo, hi, True, b, t_max, note)


def check_design(
    design,
    actuator: Actuator,
    env_damping: float = 0.0,
    *,
    precision: Precision = "double",
    bracket: bool = True,
    margin: bool = True,
) -> ImplementedVerdict:
    """The implemented-loop certificate of a discrete design on an actuator.

    Parameters
    ----------
    design : DiscreteControllerDesign
        The exported controller (its rate is the sample rate).
    actuator : Actuator
        The true plant with its delays T_i, T_o.
    env_damping : float
        B ≥ 0, N·m·s/rad: environment damping in parallel with the port.
    precision : {"double", "float"}
        The coefficients as the C holds them.
    bracket, margin : bool
        Also compute b* and the delay margin (at B).
    """
    b = nonnegative("env_damping", env_damping)
    port = actuator_port(design, actuator, precision)
    op = SampledOperator(port)
    chk = check_sampled(port, b, operator=op)
    br = env_damping_bracket(port, operator=op) if bracket else None
    mg = delay_margin_sampled(port, b) if margin else None
    details = {
        "criterion": CRITERION,
        "method": METHOD,
        "precision": precision,
        "rate_hz": design.rate_hz,
        "total_delay_s": actuator.total_delay,
    }
    return ImplementedVerdict(chk, br, mg, port, details)


@dataclass(frozen=True)
class SampledAlphaMax:
    """α_max of the implemented loop with environment damping B (see the module docstring).

    Attributes
    ----------
    alpha : float
        Passive proven at this α (0 when no α was found passive: see ``none_passive``).
    alpha_upper : float or None
        Not passive proven at this α (None when ``alpha`` = 1 is passive).
    omega_critical : float or None
        Where the loss of passivity at ``alpha_upper`` is witnessed, rad/s.
    certified : bool
        Both ends proven.
    none_passive : bool
        No α ∈ [0, 1] is passive on the float scan (always so with B = 0).
    note : str
    """

    alpha: float
    alpha_upper: float | None
    omega_critical: float | None
    certified: bool
    none_passive: bool
    env_damping: float
    note: str = ""


def alpha_max_sampled(
    actuator: Actuator,
    gains,
    q,
    rate_hz: float,
    env_damping: float,
    *,
    d_filter_hz: float | None = None,
    precision: Precision = "double",
    tol: float = 1e-3,
) -> SampledAlphaMax:
    """Largest DOB gain α for which the deployed controller with damping B is passive.

    Parameters
    ----------
    actuator : Actuator
        With its delays.
    gains : Gains
        K_P, K_D.
    q : DobFilter
    rate_hz : float
        Sample rate of the exported controller, Hz.
    env_damping : float
        B, N·m·s/rad (B = 0: no α is passive, the sampled loop aliases).
    d_filter_hz : float, optional
        D-filter cutoff of the discretization, Hz.
    precision : {"double", "float"}
    tol : float
        Width of the proven α bracket.
    """
    b = nonnegative("env_damping", env_damping)
    if b == 0.0:
        return SampledAlphaMax(
            0.0,
            0.0,
            None,
            True,
            True,
            b,
            "no environment damping: no sampled controller is passive (aliasing), for any alpha",
        )

    def port_at(a: float) -> SampledPort | None:
        try:
            d = discretize(actuator, gains, a, q, rate_hz, d_filter_hz)
        except InvalidParameter:
            return None
        return actuator_port(d, actuator, precision)

    def ok(a: float) -> bool:
        p = port_at(a)
        return p is not None and _passive_float(SampledOperator(p), b)

    if ok(1.0):
        c = check_sampled(port_at(1.0), b)  # type: ignore[arg-type]
        return SampledAlphaMax(1.0, None, None, c.passive, False, b, "passive at alpha = 1")
    if not ok(0.0):
        c = check_sampled(port_at(0.0), b)  # type: ignore[arg-type]
        return SampledAlphaMax(
            0.0,
            0.0,
            c.witness.omega if c.witness else None,
            (not c.passive) and c.certified,
            True,
            b,
            f"not passive at alpha = 0 with B = {b:g} N·m·s/rad",
        )
    lo, hi = 0.0, 1.0
    scan = np.linspace(0.0, 1.0, 21)
    for a in scan[1:]:
        if not ok(float(a)):
            hi = float(a)
            break
        lo = float(a)
    while hi - lo > 0.25 * tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    a_lo, a_hi = max(0.0, lo - 0.375 * tol), min(1.0, hi + 0.375 * tol)
    c_lo = check_sampled(port_at(a_lo), b)  # type: ignore[arg-type]
    c_hi = check_sampled(port_at(a_hi), b)  # type: ignore[arg-type]
    cert = c_lo.passive and c_lo.certified and (not c_hi.passive) and c_hi.certified
    w = c_hi.witness.omega if c_hi.witness else None
    note = (
        f"passive proven at alpha = {a_lo:.6g}, not passive proven at {a_hi:.6g} "
        f"(B = {b:g} N·m·s/rad); smaller alphas checked on a float grid, not proven"
    )
    return SampledAlphaMax(a_lo if c_lo.passive else 0.0, a_hi, w, cert, False, b, note)


def describe(v: ImplementedVerdict) -> str:
    """One line for tables and logs."""
    c = v.check
    parts = ["passive" if c.passive else "not passive"]
    if v.bracket is not None and math.isfinite(v.bracket.upper):
        parts.append(f"b* <= {v.bracket.upper:.4g} N·m·s/rad")
    if v.margin is not None and v.margin.lower is not None:
        parts.append(f"delay margin {v.margin.lower * 1e3:.3g} ms")
    return ", ".join(parts)
