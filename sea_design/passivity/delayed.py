"""Certified passivity of Z_DOB with loop delays and a D filter, eq. (7), on a band [0, ω_max].

With s = jω, E = e^{−sT_d}, T_d = T_i + T_o, C = K_P + K_D s/(τ_f s + 1) = Cn/Cd:

    Z_DOB = N/D,  N = (Dq − α q0) k (j_m s + b_m) Cd h_n,
                  D = (Dq − α q0) Den_T h_n + α q0 E k (Cd + Cn) N_n,

Den_T = M Cd + k E Cn, M = j_m s² + b_m s + k, h_n = k(1 + K_P + K_D s),
N_n = j_m s² + (b_m + k K_D)s + k(1 + K_P), Dq = s² + q1 s + q0. Hence
D = A(s) + E·B(s) with real polynomials A, B (deg B < deg A: retarded type)
and, with exact rational polynomials u, c, s' in ω,

    Re(N·conj D)(jω) = u(ω) + c(ω) cos(ωT_d) + s'(ω) sin(ωT_d),

whose sign is that of Re Z_DOB. It is certified ≥ 0 on [0, ω_max] by adaptive
bisection with rigorous interval enclosures (:mod:`sea_design.numerics.interval`);
a centre with a negative upper bound is a proven counterexample. Stability
of D (all zeros in Re s < 0) is decided by the argument principle: the
continuous argument of D(jω) is tracked on [0, R0] with certified half-plane
enclosures, and beyond R0, |a_n| R^n > Σ_{i<n}(|a_i| + |b_i|) R^i (verified
in exact arithmetic) makes a_n s^n dominate on the closed right half-plane,
so #zeros(Re s ≥ 0) = n/2 − Δarg_{[0,∞)} D(jω)/π.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import flint
import numpy as np

from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..numerics.exact import q as qx
from ..numerics.interval import (
    Jet,
    certify_nonnegative,
    combo_enclosure,
    halfplane_boxes,
    imul,
    jet,
    quadratic_range_at_zero,
)
from .delayed_model import DelayModel, delay_model, stability, uniform_radius

if TYPE_CHECKING:
    from .results import AlphaStatus

__all__ = [
    "DelayCheck",
    "DelayAlphaMax",
    "check_delay",
    "alpha_max_delay",
    "DelayModel",
    "delay_model",
    "ALPHA_TOL",
]

#: Width of the certified α bracket [alpha, alpha_upper] returned by alpha_max_delay.
ALPHA_TOL = 1e-6
METHOD = (
    "adaptive interval grid (outward-rounded float64 intervals, rel 2^-50 + abs 2^-1070; "
    "2nd-order Taylor enclosures of Re(N conj D)); stability by the argument principle "
    "with certified enclosures and a dominant-term bound beyond R0"
)


# -- passivity at one alpha -----------------------------------------------------------------


def _golden(
    fun: Callable[[float], float], lo: float, hi: float, iters: int = 70
) -> tuple[float, float]:
    """Golden-section minimum (value, x) of a float function on [lo, hi] (estimates only)."""
    g = (math.sqrt(5) - 1) / 2
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = fun(x1), fun(x2)
    for _ in range(iters):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = fun(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = fun(x2)
    return min((float(f1), float(x1)), (float(f2), float(x2)))


def _float_min(
    model: DelayModel, alpha: float, w_max: float, n: int = 8193, extra: float | None = None
) -> tuple[float, float]:
    """Estimate (min Re Z, argmin ω) on [0, w_max]: dense float grid, then golden refinement."""
    w = np.linspace(0.0, w_max, n)
    if extra is not None:
        w = np.sort(np.append(w, extra))
    re = model.z(w, alpha).real
    i = int(np.argmin(re))
    ref = _golden(
        lambda x: float(model.z(np.array([x]), alpha).real[0]),
        w[max(i - 1, 0)],
        w[min(i + 1, w.size - 1)],
    )
    return min((float(re[i]), float(w[i])), ref)


def _worst_counterexample(
    model: DelayModel, f_jet: Jet, alpha: float, w_max: float, fallback: tuple[float, float]
) -> tuple[float, float, float, float]:
    """(min Re Z estimate, its ω, ω of a proven counterexample, upper bound of f there).

    The counterexample is moved to the worst point found when Re(N conj D) < 0 is proven there.
    """
    m, w = _float_min(model, alpha, w_max, extra=fallback[0])
    (_, hi), _ = combo_enclosure([f_jet], [(1.0, 1.0)], np.array([w]), np.array([w]))
    if hi[0] < 0:
        return m, w, w, float(hi[0])
    return m, w, fallback[0], fallback[1]


def _cert_shift(model: DelayModel, t: dict, d: float, w_max: float, budget: int):
    """Certify Re(N conj D) + d |D|² ≥ 0 on [0, w_max] (i.e. Re Z + d ≥ 0)."""
    g = t["f"] + t["dsq"].scale(qx(d)) if d else t["f"]
    return certify_nonnegative([jet(g, even=True)], None, 0.0, w_max, max_evaluated=budget)


@dataclass(frozen=True)
class DelayCheck:
    """Verdict on the passivity of Z_DOB of eq. (7) on [0, ω_max] at one α.

    Attributes
    ----------
    passive : bool
        Proven: Z_DOB stable and Re Z_DOB(jω) ≥ 0 for all ω ∈ [0, ω_max].
    certified : bool
        The verdict (passive or not) is a proof.
    min_re : float
        Worst Re Z found (float estimate), N·m·s/rad.
    omega_worst : float
        Where, rad/s.
    deficit : float
        0 if passive; else an upper bound of the least environment damping d
        (N·m·s/rad) with Re Z + d ≥ 0 on the band (inf when Z is unstable).
    deficit_certified : bool
    method, statement : str
    details : dict
    """

    passive: bool
    certified: bool
    min_re: float
    omega_worst: float
    deficit: float
    deficit_certified: bool
    method: str
    statement: str
    details: dict = field(default_factory=dict)


def check_delay(
    act: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    omega_max: float,
    *,
    budget: int = 400_000,
) -> DelayCheck:
    """Certified passivity verdict of Z_DOB (eq. 7) at DOB gain ``alpha`` on [0, ``omega_max``].

    Parameters
    ----------
    act : Actuator
        With delays T_i, T_o (s).
    gains : Gains
        K_P (–), K_D (s), optional ``d_filter_tau`` (s).
    alpha : float
        DOB gain in [0, 1].
    q : DobFilter
        DOB filter.
    omega_max : float
        Upper end of the certified band, rad/s.
    budget : int
        Maximum number of interval enclosures per certification run.

    Returns
    -------
    DelayCheck
    """
    model = delay_model(act, gains, q)
    w_max = float(omega_max)
    t = model.trig(qx(alpha))
    res = _cert_shift(model, t, 0.0, w_max, budget)
    w_cex, cex_hi = res.omega_cex, res.cex_upper
    if res.status == "counterexample":
        min_re, w_worst, w_cex, cex_hi = _worst_counterexample(
            model, jet(t["f"], even=True), alpha, w_max, (w_cex, cex_hi)
        )
    else:
        min_re, w_worst = _float_min(model, alpha, w_max)
    stab = stability(model, alpha)
    details = {
        "band_rad_s": (0.0, w_max),
        "delay_s": model.delay,
        "alpha": float(alpha),
        "intervals": res.intervals,
        "enclosures": res.evaluated,
        "narrowest_interval_rad_s": res.min_width,
        "re_status": res.status,
        "stability": stab.status,
        "stability_note": stab.note,
        "rhp_zeros": stab.rhp_zeros,
        "dominance_radius_rad_s": stab.r0,
        "stability_intervals": stab.intervals,
        "re_lower_bound": None,
        "counterexample_rad_s": w_cex,
    }
    band = f"[0, {w_max:.6g}] rad/s"
    if res.status == "counterexample":
        passive, certified = False, True
        statement = (
            f"proven not passive: Re Z_DOB(j{w_cex:.9g}) < 0 "
            f"(rigorous upper bound of Re(N conj D) there: {cex_hi:.3g})"
        )
    elif stab.status == "unstable":
        passive, certified = False, True
        statement = f"proven not passive: Z_DOB is unstable ({stab.note})"
    elif res.status == "nonnegative" and stab.status == "stable":
        passive, certified = True, True
        statement = (
            f"proven: Re Z_DOB(jw) >= 0 for all w in {band} ({res.intervals} "
            f"certified intervals) and Z_DOB stable ({stab.note}); nothing is claimed "
            f"above {w_max:.6g} rad/s"
        )
    else:
        passive, certified = False, False
        statement = "not certified: " + (
            "Re Z >= 0 proven on " + band + " but stability not certified (" + stab.note + ")"
            if res.status == "nonnegative"
            else "the interval budget was exhausted without proof or counterexample "
            "(Re Z touches or nearly touches 0)"
        )
    if passive:
        min_re = max(min_re, 0.0)
    deficit, deficit_cert = 0.0, True
    if stab.status == "unstable":
        deficit, deficit_cert = math.inf, True
    elif not passive and res.status == "counterexample":
        base, ok, d = max(-min_re, 0.0), False, math.inf
        for margin in (1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0):
            d = base * (1 + margin) + 1e-300
            r = _cert_shift(model, t, d, w_max, budget // 4)
            if r.status == "nonnegative":
                ok = True
                break
            if r.status == "counterexample":  # the float minimum was not the global one
                m2, w2 = _float_min(model, alpha, w_max, extra=r.omega_cex)
                if m2 < min_re:
                    min_re, w_worst = m2, w2
                base = max(base, -m2)
        deficit = d
        deficit_cert = ok and stab.status == "stable"
        details["re_lower_bound"] = -d if ok else None
        statement += (
            f"; Re Z_DOB + {d:.6g} >= 0 proven on {band}" if ok else "; deficit not certified"
        ) + ("" if stab.status == "stable" else f" (stability: {stab.status})")
    elif passive:
        lb = 0.0
        if min_re > 0:
            r = _cert_shift(model, t, -0.999 * min_re, w_max, budget)
            lb = 0.999 * min_re if r.status == "nonnegative" else 0.0
        details["re_lower_bound"] = lb
    return DelayCheck(
        passive,
        certified,
        float(min_re),
        float(w_worst),
        float(deficit),
        bool(deficit_cert),
        METHOD,
        statement,
        details,
    )


# -- alpha_max -------------------------------------------------------------------------------


@dataclass(frozen=True)
class DelayAlphaMax:
    """Certified α_max of eq. (7) on [0, ω_max].

    α_max is the supremum of the α ∈ [0, 1] such that Z_DOB is passive on the
    band for *every* α' ∈ [0, α] (the first loss of passivity).

    Attributes
    ----------
    alpha : float or None
        Proven: Z_DOB passive on the band for all α' ∈ [0, alpha]; hence
        alpha ≤ α_max. None when not even α = 0 is passive.
    alpha_upper : float or None
        Proven not passive at this α (counterexample frequency or proven
        instability), so α_max ≤ alpha_upper; None unless ``status`` is bracketed.
    omega_critical : float or None
        The counterexample frequency at alpha_upper (for "none-passive": at α = 0),
        rad/s.
    certified : bool
        The status is proven; for "bracketed" both claims above are proofs and
        alpha_upper − alpha ≤ ALPHA_TOL.
    method, statement : str
    details : dict
        ``no_alpha_passive`` (for "none-passive"/"unstable"): whether it is proven
        that no α ∈ [0, 1] at all is passive.
    status : str
        As :data:`~sea_design.passivity.certify.ALPHA_STATUSES`: "unstable" and
        "none-passive" mean Z_DOB is proven unstable, resp. Re Z_DOB < 0 somewhere,
        at α = 0, so no range [0, α] is passive.
    """

    alpha: float | None
    alpha_upper: float | None
    omega_critical: float | None
    certified: bool
    method: str
    statement: str
    details: dict = field(default_factory=dict)
    status: AlphaStatus = "bracketed"


def _verdict(
    model: DelayModel, alpha: float, w_max: float, budget: int, worst: bool = False
) -> tuple[str, float | None, str]:
    """("passive" | "not passive" | "undecided", counterexample ω or None, reason)."""
    t = model.trig(qx(alpha))
    fj = jet(t["f"], even=True)
    r = certify_nonnegative([fj], None, 0.0, w_max, max_evaluated=budget)
    if r.status == "counterexample":
        assert r.omega_cex is not None and r.cex_upper is not None  # set with the status
        w = r.omega_cex
        if worst:
            w = _worst_counterexample(model, fj, alpha, w_max, (w, r.cex_upper))[2]
        return "not passive", w, "Re Z < 0"
    if r.status == "budget":
        return "undecided", None, "interval budget exhausted"
    st = stability(model, alpha)
    if st.status == "stable":
        return "passive", None, "proven"
    return ("not passive" if st.status == "unstable" else "undecided"), None, st.note


def _quadratic_parts(model: DelayModel) -> tuple[list, list, list]:
    """Re(N conj D) = f0 + α f1 + α² f2; Re D, Im D = g0 + α g1 (exact TrigPolys)."""
    t0, tp, tm = (model.trig(flint.fmpq(v)) for v in (0, 1, -1))
    neg = flint.fmpq(-1)
    half = flint.fmpq(1, 2)
    f1 = (tp["f"] + tm["f"].scale(neg)).scale(half)
    f2 = (tp["f"] + tm["f"]).scale(half) + t0["f"].scale(neg)
    lin = {k: [t0[k], tp[k] + t0[k].scale(neg)] for k in ("re", "im")}
    return [t0["f"], f1, f2], lin["re"], lin["im"]


def _first_root(f0: float, f1: float, f2: float) -> float:
    """Smallest α > 0 with f0 + α f1 + α² f2 = 0 (inf if none)."""
    if f2 == 0.0:
        return -f0 / f1 if f1 < 0 else math.inf
    disc = f1 * f1 - 4.0 * f0 * f2
    if disc < 0:
        return math.inf
    qq = -0.5 * (f1 + math.copysign(math.sqrt(disc), f1))
    roots = [r for r in ((qq / f2), (f0 / qq if qq else math.inf)) if r > 0]
    return min(roots, default=math.inf)


def _alpha_estimate(fs: list, w_max: float, n: int = 20001) -> tuple[float, float | None]:
    """Float estimate of the first α ∈ (0, 1] where min_ω Re(N conj D) reaches 0, and its ω."""
    w = np.linspace(0.0, w_max, n)
    f0, f1, f2 = (g.float_eval(w) for g in fs)
    grid = np.linspace(0.0, 1.0, 65)[1:]
    neg = [bool(np.any(f0 + a * f1 + a * a * f2 < 0)) for a in grid]
    if not any(neg):
        return 1.0, None
    a = float(grid[neg.index(True)])
    i = int(np.argmin((f0 + a * f1 + a * a * f2) / (np.abs(f0) + 1e-300)))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, n - 1)]

    def root(x: float) -> float:
        return _first_root(*(float(g.float_eval(np.array([x]))[0]) for g in fs))

    best, wb = _golden(root, lo, hi, 80)
    return (float(best), float(wb)) if best <= 1.0 else (float(a), None)


def _range_passive(
    model: DelayModel, parts: tuple[list, list, list], a_hi: float, w_max: float, budget: int
) -> tuple[bool, str]:
    """Prove Re Z ≥ 0 on [0, w_max] × [0, a_hi] (boxes, monotone in α) and D ≠ 0 on jω."""
    fs, res, ims = parts
    J = [jet(g, even=True) for g in fs]
    c0 = [g.at_zero() for g in fs]
    a, b = np.linspace(0.0, w_max, 65)[:-1], np.linspace(0.0, w_max, 65)[1:]
    j0, j1 = np.zeros_like(a), np.full_like(a, a_hi)
    used, one = 0, (1.0, 1.0)
    while a.size:
        used += a.size
        (dl, dh), _ = combo_enclosure(J[1:], [one, (2 * j0, 2 * j1)], a, b)  # ∂f/∂α
        dec, inc = dh <= 0, dl >= 0
        al = np.where(dec, j1, j0)
        ah = np.where(inc, j0, j1)
        (el, _), gm = combo_enclosure(
            J,
            [one, (al, ah), imul((al, ah), (al, ah))],
            a,
            b,
            g0=quadratic_range_at_zero(c0, al, ah, a),
        )
        if np.any(gm[1] < 0):
            i = int(np.argmax(gm[1] < 0))
            return False, (
                f"Re Z < 0 at w = {0.5 * (a[i] + b[i]):.6g} rad/s for alpha in "
                f"[{al[i]:.9g}, {ah[i]:.9g}] below alpha = {a_hi:.9g}"
            )
        keep = el < 0
        mono = (dec | inc)[keep]
        a, b, j0, j1 = a[keep], b[keep], j0[keep], j1[keep]
        if a.size and (used + 4 * a.size > budget or np.any(b - a < 2.0**-40 * w_max)):
            return False, "alpha-range certification: budget exhausted"
        m, jm_ = 0.5 * (a + b), 0.5 * (j0 + j1)
        nm = ~mono
        a, b, j0, j1 = (
            np.concatenate([a, m, a[nm], m[nm]]),
            np.concatenate([m, b, m[nm], b[nm]]),
            np.concatenate([j0, j0, jm_[nm], jm_[nm]]),
            np.concatenate([np.where(nm, jm_, j1), np.where(nm, jm_, j1), j1[nm], j1[nm]]),
        )
    # stability for every alpha' in [0, a_hi]: D(jw; alpha') != 0 plus a uniform dominance radius
    r0 = uniform_radius(model, a_hi, uniform=True)[0]
    if r0 is None:
        return False, "no uniform dominance radius"
    JR, JI = [jet(g, even=True) for g in res], [jet(g, even=False) for g in ims]
    a, b = np.linspace(0.0, r0, 257)[:-1], np.linspace(0.0, r0, 257)[1:]
    j0, j1 = np.zeros_like(a), np.full_like(a, a_hi)
    used = 0
    while a.size:
        used += a.size
        ok = halfplane_boxes(JR, JI, [one, (j0, j1)], a, b)
        a, b, j0, j1 = a[~ok], b[~ok], j0[~ok], j1[~ok]
        if a.size and (used + 4 * a.size > budget or np.any(b - a < 2.0**-40 * r0)):
            return False, "alpha-range stability: D(jw) not separated from 0"
        m, jm_ = 0.5 * (a + b), 0.5 * (j0 + j1)
        a, b, j0, j1 = (
            np.concatenate([a, m, a, m]),
            np.concatenate([m, b, m, b]),
            np.concatenate([j0, j0, jm_, jm_]),
            np.concatenate([jm_, jm_, j1, j1]),
        )
    return True, (
        f"Re Z >= 0 proven on [0, {w_max:.6g}] x [0, {a_hi:.9g}] (w, alpha) boxes; "
        f"D(jw; alpha) != 0 on [0, {r0:.4g}] x [0, {a_hi:.9g}] with a uniform "
        f"dominance radius, so the zero count of D is constant in alpha"
    )


def _no_alpha_passive(model: DelayModel, fs: list, w_max: float, budget: int = 4000) -> bool:
    """Prove that no α ∈ [0, 1] is passive: cover [0, 1] by α-intervals, each with an ω
    where Re Z < 0 for the whole α-interval."""
    J = [jet(g, even=True) for g in fs]
    stack, used = [(0.0, 1.0)], 0
    while stack:
        lo, hi = stack.pop()
        used += 1
        if used > budget or hi - lo < 1e-9:
            return False
        w = np.array([_float_min(model, 0.5 * (lo + hi), w_max, n=2049)[1]])
        (_, eh), _ = combo_enclosure(
            J, [(1.0, 1.0), (lo, hi), (lo * lo * (1 - 1e-15), hi * hi * (1 + 1e-15))], w, w
        )
        if not eh[0] < 0:
            stack += [(lo, 0.5 * (lo + hi)), (0.5 * (lo + hi), hi)]
    return True


def alpha_max_delay(
    act: Actuator, gains: Gains, q: DobFilter, omega_max: float, *, budget: int = 400_000
) -> DelayAlphaMax:
    """Certified α_max of eq. (7) on [0, ``omega_max``] rad/s (see :class:`DelayAlphaMax`).

    Certified bisection to a bracket of width :data:`ALPHA_TOL` (1e-6), started
    around a float estimate; the lower end is then certified for the whole
    range [0, alpha] by (ω, α) boxes.

    Parameters
    ----------
    act, gains, q, omega_max
        As for :func:`check_delay`.
    budget : int
        Maximum interval enclosures per certification run.

    Returns
    -------
    DelayAlphaMax
    """
    model = delay_model(act, gains, q)
    w_max = float(omega_max)
    det = {"band_rad_s": (0.0, w_max), "delay_s": model.delay, "bracket_tol": ALPHA_TOL}
    v0, w0, why0 = _verdict(model, 0.0, w_max, budget, worst=True)
    parts = _quadratic_parts(model)
    if v0 != "passive":
        proven = v0 == "not passive"
        none = _no_alpha_passive(model, parts[0], w_max) if proven else False
        det.update(no_alpha_passive=none, reason_alpha0=why0)
        w_txt = f"Re Z_DOB(j{w0:.6g}) < 0" if w0 is not None else why0
        stmt = (
            f"not passive even at alpha = 0 on [0, {w_max:.6g}] rad/s ({w_txt}); "
            + (
                "moreover no alpha in [0, 1] is passive (each alpha-subinterval has a "
                "counterexample frequency)"
                if none
                else "larger alpha not claimed"
            )
            if proven
            else f"not certified at alpha = 0: {why0}"
        )
        status: AlphaStatus = (
            ("unstable" if w0 is None else "none-passive") if proven else "undecided"
        )
        return DelayAlphaMax(None, None, w0, proven, METHOD, stmt, det, status)
    lo, hi, upper, w_crit, steps = 0.0, 1.0, None, None, 1

    def probe(alpha: float) -> str:
        """Certified verdict at ``alpha``; moves the bracket and the proven upper bound."""
        nonlocal lo, hi, upper, w_crit, steps
        v, w, _ = _verdict(model, alpha, w_max, budget)
        steps += 1
        if v == "passive":
            lo = alpha
        else:
            hi = alpha
            if v == "not passive":
                upper, w_crit = alpha, w
        return v

    if probe(1.0) != "passive":
        est, _ = _alpha_estimate(parts[0], w_max)
        det["float_estimate"] = est
        for cand in (est - 1e-9, est + 1e-9, est - 0.45 * ALPHA_TOL, est + 0.45 * ALPHA_TOL):
            if hi - lo <= 2.1e-9:
                break
            if lo < cand < hi:
                probe(cand)
        while hi - lo > ALPHA_TOL:
            probe(0.5 * (lo + hi))
    lo, upper = float(lo), None if upper is None else float(upper)
    ok, why = _range_passive(model, parts, lo, w_max, budget)
    det.update(certified_steps=steps, range_certificate=why)
    certified = ok and (lo == 1.0 or (upper is not None and upper - lo <= ALPHA_TOL))
    band = f"[0, {w_max:.6g}] rad/s"
    if lo == 1.0:
        stmt = f"Z_DOB passive on {band} for every alpha in [0, 1] ({why}); alpha capped at 1"
    else:
        stmt = (
            f"proven: Z_DOB passive on {band} for every alpha' in [0, {lo!r}]"
            if ok
            else f"Z_DOB passive at alpha = {lo!r} (range not certified: {why})"
        )
        stmt += (
            f"; not passive at alpha = {upper!r}"
            + (f" (Re Z_DOB(j{w_crit:.9g}) < 0)" if w_crit is not None else " (unstable)")
            + f"; hence {lo!r} <= alpha_max <= "
            f"{upper!r}"
            if upper is not None
            else "; no upper bound proven"
        )
    final: AlphaStatus = (
        "capped" if lo == 1.0 else ("bracketed" if upper is not None else "undecided")
    )
    return DelayAlphaMax(
        lo,
        None if lo == 1.0 else upper,
        None if lo == 1.0 else w_crit,
        certified,
        METHOD,
        stmt,
        det,
        final,
    )
