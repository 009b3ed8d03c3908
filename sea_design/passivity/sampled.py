"""Certified passivity of the implemented (sampled-data) loop and the damping it needs.

The model is the deployed controller (its exact coefficients) on the plant
through a zero-order hold and an ideal sampler with the loop delays
(:mod:`.sampled_port`), analysed at its *continuous* port with the
frequency-response operator of :mod:`.sampled_operator`. The criterion
f(θ) ≥ 0 on [0, π/T] (with closed-loop stability) is necessary and
sufficient for passivity of the port with an environment damper B in
parallel; there is no conservatism beyond the rigour of the enclosures.

* :func:`check_sampled` decides passivity at a damping B (proof over the
  whole band [0, π/T], which covers every frequency: the aliases of θ are
  inside the operator). A "not passive" verdict comes with a witness: a
  single sinusoid (Re Ĝ_00(θ) + B < 0 proven: a load motion at θ extracts
  energy), a two-tone motion at θ and θ + K ω_s (a 2 × 2 principal minor of
  M(θ) proven negative: the aliasing argument, always available at B = 0
  for the SEA), a frequency where f < 0 is proven, or proven instability.
* :func:`env_damping_bracket` brackets b*, the least environment damping
  with which actuator + environment is passive: passive at ``upper`` (proof
  over the band) and not passive at ``lower`` (witness), typically
  upper/lower − 1 ≈ 0.4 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import nonnegative
from ..errors import CertificationError
from ..numerics.balls import adaptive_lower_bound, ball, quiet
from .sampled_operator import SampledOperator
from .sampled_port import SampledPort

__all__ = [
    "METHOD",
    "CRITERION",
    "SampledWitness",
    "SampledCheck",
    "DampingBracket",
    "check_sampled",
    "env_damping_bracket",
    "first_harmonic_min",
    "band_edges",
    "theta_grid",
]

METHOD = (
    "sampled-data frequency-response operator (lifting) at the continuous port; "
    "2x2 reduction of Re G + B >= 0 over all aliases; closed-form harmonic sums "
    "(Arb poles/residues, 200 bits) in outward-rounded float ball arithmetic on an "
    "adaptive partition of [0, pi/T]; closed-loop stability by the Schur-Cohn test "
    "in Arb"
)
CRITERION = (
    "necessary and sufficient (Fardad & Bamieh 2009 frequency-response operators; "
    "exact 2x2 reduction): no conservatism"
)


@dataclass(frozen=True)
class SampledWitness:
    """A proof that the port is not passive (at the damping of the check).

    Attributes
    ----------
    kind : str
        ``"sinusoid"``: Re Ĝ_00(ω) + B < 0 — a load motion sin(ωt) extracts
        energy on average; ``"two-tone"``: the 2 × 2 principal minor of
        M(ω) = Ĝ + Ĝ* + 2B on the harmonics {0, K} is negative — a motion at ω
        plus one at ω + K ω_s extracts energy; ``"aliased"``: f(ω) < 0 (the
        extracting motion has all aliases); ``"unstable"``: the closed loop is.
    omega : float
        Baseband frequency ω, rad/s.
    harmonic : int
        K of the second tone (0 for a sinusoid).
    bound : float
        A rigorous upper bound (< 0) of the quantity that proves it
        (Re Ĝ_00 + B, the minor, or f).
    vector : tuple of complex
        For ``"two-tone"``: the input phasors (V_0, V_K) of the extracting motion.
    """

    kind: str
    omega: float
    harmonic: int = 0
    bound: float = math.nan
    vector: tuple[complex, ...] = ()

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "omega": self.omega,
            "harmonic": self.harmonic,
            "bound": self.bound,
            "vector": [[v.real, v.imag] for v in self.vector],
        }


@dataclass(frozen=True)
class SampledCheck:
    """Verdict on the passivity of the implemented loop with environment damping B.

    Attributes
    ----------
    passive : bool
        Proven: closed loop stable and M(θ) ⪰ 0 for every θ ∈ [0, π/T].
    certified : bool
        The verdict (passive or not) is a proof.
    env_damping : float
        B, N·m·s/rad (the environment damper in parallel with the port).
    stable : bool or None
        Closed-loop stability (port locked), proven (None: undecided).
    spectral_radius : float
        Largest |closed-loop pole| (estimate).
    min_re, omega_worst : float
        Lowest first-harmonic Re Ĝ_00(θ) of the actuator alone (what a single
        sinusoid or a stepped-sine identification sees), N·m·s/rad, and where,
        rad/s (estimate from a dense grid, the value proven to ±1e-9 relative).
    witness : SampledWitness or None
        The proof of "not passive".
    band : tuple of float
        (0, π/T), rad/s.
    statement : str
    details : dict
    """

    passive: bool
    certified: bool
    env_damping: float
    stable: bool | None
    spectral_radius: float
    min_re: float
    omega_worst: float
    witness: SampledWitness | None
    band: tuple[float, float]
    statement: str
    details: dict = field(default_factory=dict)


@dataclass(frozen=True)
class DampingBracket:
    """b*, the least environment damping for a passive port: lower < b* ≤ upper.

    Attributes
    ----------
    lower, upper : float
        N·m·s/rad. ``upper``: passivity proven with B = upper on the whole band;
        ``lower``: not passive, proven by a witness at ``omega``.
    omega : float
        rad/s, where the lower bound is witnessed (the critical frequency).
    certified : bool
        Both ends proven.
    first_harmonic : float
        max(0, −min Re Ĝ_00): the damping a single sinusoid needs (≤ b*).
    evaluated : int
        Ball enclosures of the upper-bound proof.
    note : str
    """

    lower: float
    upper: float
    omega: float
    certified: bool
    first_harmonic: float
    evaluated: int = 0
    note: str = ""

    @property
    def tight(self) -> bool:
        """upper ≤ 1.01 · lower (or both 0)."""
        return self.upper <= 1.01 * self.lower or self.upper == 0.0

    def to_dict(self) -> dict:
        return {
            "lower": self.lower,
            "upper": self.upper,
            "omega": self.omega,
            "certified": self.certified,
            "tight": self.tight,
            "first_harmonic": self.first_harmonic,
            "evaluated": self.evaluated,
            "note": self.note,
        }


def band_edges(op: SampledOperator, n: int = 256) -> np.ndarray:
    """Initial partition of the band (``op.band``): its start, then geometric (rad/s)."""
    lo, top = op.band
    first = max(1e-3 * top, lo)
    e = (
        np.concatenate([[lo], np.geomspace(first, top, n)])
        if lo < first
        else np.geomspace(lo, top, n + 1)
    )
    e[0], e[-1] = lo, top
    return np.unique(e)


def theta_grid(op: SampledOperator, n: int = 1200) -> np.ndarray:
    """A dense estimation grid of the band: geometric plus uniform, rad/s."""
    lo, top = op.band
    g = np.concatenate([np.geomspace(max(1e-4 * top, lo), top, n), np.linspace(lo, top, n // 4)])
    g = np.unique(g[g >= lo])
    g[-1] = top
    return g


def first_harmonic_min(op: SampledOperator) -> tuple[float, float, float]:
    """(min Re Ĝ_00, ω, rigorous upper bound of Re Ĝ_00(ω)) over [0, π/T].

    A dense float grid, two rounds of local refinement (41 points each), then
    one ball evaluation at the minimizer (the proof of the witness).
    """
    g = theta_grid(op, 600)
    re = op.first_harmonic_float(g).real
    i = int(np.argmin(re))
    lo, hi = g[max(i - 1, 0)], g[min(i + 1, g.size - 1)]
    x, v = float(g[i]), float(re[i])
    for _ in range(2):
        loc = np.linspace(lo, hi, 41)
        rl = op.first_harmonic_float(loc).real
        j = int(np.argmin(rl))
        if rl[j] < v:
            x, v = float(loc[j]), float(rl[j])
        lo, hi = loc[max(j - 1, 0)], loc[min(j + 1, loc.size - 1)]
    up = float(op.first_harmonic(ball(np.array([x]), 0.0), product=False).real_hi[0])
    return v, x, up


def _first_harmonic(op: SampledOperator) -> tuple[float, float, float]:
    """:func:`first_harmonic_min` of an operator, computed once (it does not depend on B)."""
    hit = op.__dict__.get("_first_harmonic")
    if hit is None:
        hit = op.__dict__["_first_harmonic"] = first_harmonic_min(op)
    return hit


def _alias_witness(op: SampledOperator, damping: float, thetas) -> SampledWitness | None:
    """A two-tone witness: the minor of M(θ) on {0, K} proven negative, K = 1, 2, 4, …"""
    for th in thetas:
        for e in range(0, 14):
            k = 2**e
            m00, mkk, det = op.minor(float(th), k, damping)
            if m00 < 0:
                return SampledWitness("sinusoid", float(th), 0, m00)
            if mkk < 0:
                return SampledWitness("sinusoid", float(th + 2 * math.pi / op.t * k), 0, mkk)
            if det < 0:
                return SampledWitness("two-tone", float(th), k, det, _two_tone(op, th, k, damping))
    return None


def _two_tone(op: SampledOperator, th: float, k: int, damping: float) -> tuple[complex, ...]:
    """Unit input phasors (V_0, V_K) of the most negative direction of the 2 × 2 minor."""
    t = ball(np.array([th]), 0.0)
    kap = complex(op.kappa(t).mid[0])
    a0, b0 = (complex(x.mid[0]) for x in op.ab(t, 0))
    ak, bk = (complex(x.mid[0]) for x in op.ab(t, k))
    zp0 = complex(op.port_values(t)[0].mid[0])
    om = ball(np.array([th + 2 * math.pi / op.t * k]), 0.0)
    zpk = complex(op.port_values(om)[0].mid[0])
    g = np.array([[zp0 - kap * a0 * b0, -kap * a0 * bk], [-kap * ak * b0, zpk - kap * ak * bk]])
    m = g + g.conj().T + 2 * damping * np.eye(2)
    _, v = np.linalg.eigh(m)
    vec = v[:, 0]
    return (complex(vec[0]), complex(vec[1]))


def _gram_converges(op: SampledOperator, damping: float) -> bool:
    if damping > 0:
        return True
    try:
        op.gram_float(0.0)
        op.gram(0.0)
    except (CertificationError, ZeroDivisionError, np.linalg.LinAlgError):
        return False
    return True


def focus_edges(
    op: SampledOperator, critical: float | None = None, switch: float | None = None
) -> np.ndarray:
    """Extra edges where the band proof needs short intervals (a float heuristic: any
    partition is sound; it saves the proof's second round). Around each lightly damped
    resonance of the port's plant (ζ < 0.3: Z_p varies fast there) bands of halving width
    from ±15 %; over 0.7–1.45 × ``critical`` (where f is smallest, e.g. b*'s critical
    frequency); below ``switch`` (the split form's conditioning degrades toward it);
    geometric ones down to 10⁻⁶ π/T."""
    lo, top = op.band
    d = np.array([float(c) for c in op.port.d.coeffs()])[::-1]
    parts = [np.geomspace(max(1e-6 * top, lo, 1e-300), 1e-3 * top, 20)]
    for p in np.roots(d) if d.size > 2 else ():
        wn = abs(p)
        if p.imag > 0 and wn > 0 and -p.real < 0.3 * wn:
            for j in range(8):
                h = 0.15 * 2.0**-j
                parts.append(wn * (1.0 + np.linspace(h / 2, h, 9)))
                parts.append(wn * (1.0 - np.linspace(h / 2, h, 9)))
    if critical is not None and math.isfinite(critical) and critical > 0:
        parts.append(np.geomspace(0.7 * critical, 1.45 * critical, 161))
    if switch is not None and math.isfinite(switch):
        parts.append(np.linspace(0.85 * switch, 0.97 * switch, 41))
        parts.append(np.linspace(0.97 * switch, switch, 33))
    e = np.concatenate(parts)
    return e[(e > lo) & (e < top)]


def _prove(op: SampledOperator, damping: float, budget: int, extra: np.ndarray | None = None):
    def enclose(a: np.ndarray, b: np.ndarray):
        return op.criterion_box(a, b, damping)

    lo, top = op.band
    edges = band_edges(op)
    sw = op.switch_frequency(damping)
    add: list[np.ndarray] = [edges]
    if lo < sw < top:  # an edge at the switch of forms: no interval needs both
        add.append(np.array([sw]))
    if extra is not None:
        add.append(extra)
    if len(add) > 1:
        edges = np.unique(np.concatenate(add))
    return adaptive_lower_bound(enclose, lo, top, edges=edges, max_evaluated=budget)


def check_sampled(
    port: SampledPort,
    env_damping: float = 0.0,
    *,
    operator: SampledOperator | None = None,
    budget: int = 200_000,
) -> SampledCheck:
    """Certified passivity verdict of the implemented loop with environment damping B.

    Parameters
    ----------
    port : SampledPort
        E.g. :func:`~.sampled_port.actuator_port` of an exported design.
    env_damping : float
        B ≥ 0, N·m·s/rad: a damper in parallel with the port (the least damping
        the environment is known to have).
    operator : SampledOperator, optional
        Reuse a prepared operator of ``port``.
    budget : int
        Maximum number of ball enclosures in the band proof.

    Returns
    -------
    SampledCheck
    """
    b = nonnegative("env_damping", env_damping)
    with quiet():
        return _check_sampled(port, b, operator, budget)


def _check_sampled(
    port: SampledPort, b: float, operator: SampledOperator | None, budget: int
) -> SampledCheck:
    op = operator or SampledOperator(port)
    band = op.band
    st = op.stability()
    min_re, w_worst, up = _first_harmonic(op)
    details: dict = {
        "criterion": CRITERION,
        "method": METHOD,
        "rate_hz": port.rate_hz,
        "total_delay_s": port.total_delay,
        "stability_degree": st.degree,
    }

    def done(passive, certified, witness, statement, **extra) -> SampledCheck:
        return SampledCheck(
            passive,
            certified,
            b,
            st.stable,
            st.spectral_radius,
            min_re,
            w_worst,
            witness,
            band,
            statement,
            {**details, **extra},
        )

    if st.stable is False:
        w = SampledWitness("unstable", math.nan, 0, st.spectral_radius - 1.0)
        return done(False, True, w, "closed loop proven unstable (Schur-Cohn): not passive")
    if up + b < 0:
        w = SampledWitness("sinusoid", w_worst, 0, up + b)
        txt = (
            f"not passive: Re G00 + B <= {up + b:.4g} N*m*s/rad at {w_worst:.6g} rad/s "
            f"(proven): a load motion at this frequency extracts energy"
        )
        return done(False, st.stable is True, w, txt)
    if not _gram_converges(op, b):
        wa = _alias_witness(op, b, [w_worst, 0.25 * band[1], 0.5 * band[1], 0.05 * band[1]])
        if wa is not None:
            txt = (
                f"not passive for any controller with kappa != 0 without environment damping "
                f"(B = 0): the port's loss Re Z_p decays faster than the sampled response, so a "
                f"load motion at {wa.omega:.6g} rad/s plus one at the alias "
                f"{wa.omega:.6g} + {wa.harmonic} x {2 * math.pi / op.t:.6g} rad/s extracts energy "
                f"(2x2 minor <= {wa.bound:.3g}, proven)"
            )
            return done(False, st.stable is True, wa, txt)
        return done(False, False, None, "B = 0: aliasing witness not found (undecided)")
    if st.stable is None:
        return done(False, False, None, "closed-loop stability undecided")
    res = _prove(op, b, budget)
    if res.status == "proven":
        txt = (
            f"passive with environment damping B = {b:.6g} N*m*s/rad: M(theta) >= 0 proven on "
            f"[{band[0]:.6g}, {band[1]:.6g}] rad/s ({res.evaluated} ball enclosures), "
            f"closed loop stable"
        )
        return done(True, True, None, txt, evaluated=res.evaluated)
    if res.status == "counterexample":
        assert res.x_cex is not None
        w = SampledWitness("aliased", res.x_cex, 0, float(res.value_cex or math.nan))
        txt = (
            f"not passive with B = {b:.6g} N*m*s/rad: f < 0 proven at {res.x_cex:.6g} rad/s "
            f"(an input with components at every alias extracts energy)"
        )
        return done(False, True, w, txt, evaluated=res.evaluated)
    return done(False, False, None, "band proof ran out of budget (undecided)")


# -- b*: the environment damping needed ------------------------------------------------


def _fgrid(op: SampledOperator, theta: np.ndarray, kap: np.ndarray, b: float) -> np.ndarray:
    return op.criterion_float(theta, b, kap)


def _illinois(fun, lo: float, f_lo: float, hi: float, f_hi: float, rel: float):
    """Bracket [lo, hi] of the sign change of a continuous increasing-sign function
    (regula falsi, Illinois variant); bisection where a value is infinite."""
    side = 0
    for _ in range(60):
        if hi - lo <= rel * hi:
            break
        if math.isfinite(f_lo) and math.isfinite(f_hi) and f_hi > f_lo:
            x = hi - f_hi * (hi - lo) / (f_hi - f_lo)
            x = min(max(x, lo + 1e-3 * (hi - lo)), hi - 1e-3 * (hi - lo))
        else:
            x = 0.5 * (lo + hi)
        fx = fun(x)
        if fx >= 0:
            hi, f_hi = x, fx
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            lo, f_lo = x, fx
            if side == -1:
                f_hi *= 0.5
            side = -1
    return lo, hi


def env_damping_bracket(
    port: SampledPort,
    *,
    operator: SampledOperator | None = None,
    rel: float = 2e-3,
    budget: int = 200_000,
) -> DampingBracket:
    """Bracket b*, the least damping B for which port + damper is passive (certified).

    A float search (bisection in B on a θ grid, refined around the critical
    frequency) gives b_est; then f(·; B = b_est (1 + rel)) ≥ 0 is proven on the
    whole band (upper) and f(θ*; b_est (1 − rel)) < 0 at the critical frequency
    (lower). A counterexample of the band proof raises the estimate and repeats.

    Parameters
    ----------
    port : SampledPort
    operator : SampledOperator, optional
    rel : float
        Relative half-width of the bracket around the estimate.
    budget : int
        Ball enclosures per band proof.

    Returns
    -------
    DampingBracket
        ``upper = inf`` when the closed loop is not stable.
    """
    with quiet():
        return _bracket(operator or SampledOperator(port), rel, budget)


def _bracket(op: SampledOperator, rel: float, budget: int) -> DampingBracket:
    """:func:`env_damping_bracket` of a prepared operator."""
    st = op.stability(radius=False)  # b* needs the verdict only
    _, w_worst, up = _first_harmonic(op)
    b1 = max(0.0, -up)  # proven: Re G00 + B < 0 at w_worst for every B < -up
    if st.stable is not True:
        return DampingBracket(0.0, math.inf, math.nan, False, b1, 0, "closed loop not stable")
    memo: dict = {}  # (grid, B) -> f on the grid: the search asks some B twice

    def fvals(grid: np.ndarray, k: np.ndarray, b: float) -> np.ndarray:
        key = (id(grid), b)
        hit = memo.get(key)
        if hit is None:
            hit = memo[key] = (grid, _fgrid(op, grid, k, b))  # keeps the grid (its id) alive
        return hit[1]

    theta = theta_grid(op, 600)
    kap = op.kappa_float(theta)
    lo = b1 if b1 > 0 else 0.0
    hi = max(2.0 * lo, 1e-6)
    f_lo = float(np.min(fvals(theta, kap, lo))) if lo > 0 else -math.inf
    for _ in range(80):
        f_hi = float(np.min(fvals(theta, kap, hi)))
        if f_hi >= 0:
            break
        lo, f_lo, hi = hi, f_hi, 2.0 * hi
    else:
        return DampingBracket(lo, math.inf, math.nan, False, b1, 0, "no passive damping found")
    lo, hi = _illinois(lambda b: float(np.min(fvals(theta, kap, b))), lo, f_lo, hi, f_hi, 1e-4)
    i = int(np.argmin(fvals(theta, kap, hi)))
    # refine: a local grid around the critical frequency
    loc = np.linspace(theta[max(i - 2, 0)], theta[min(i + 2, theta.size - 1)], 201)
    kl = op.kappa_float(loc)
    lo = lo * (1 - 1e-3)
    f_lo, f_hi = (float(np.min(fvals(loc, kl, b))) for b in (lo, hi))
    if f_lo < 0 <= f_hi:
        lo, hi = _illinois(lambda b: float(np.min(fvals(loc, kl, b))), lo, f_lo, hi, f_hi, 1e-6)
    b_est = hi
    w_star = float(loc[int(np.argmin(fvals(loc, kl, b_est)))])
    evaluated = 0
    note = ""
    upper = math.inf
    for _ in range(6):
        b_hi = b_est * (1.0 + rel)
        focus = focus_edges(op, w_star, op.switch_frequency(b_hi))
        res = _prove(op, b_hi, budget, focus)  # one round, typically
        evaluated += res.evaluated
        if res.status == "proven":
            upper = b_hi
            break
        if res.status != "counterexample" or res.x_cex is None:
            note = "band proof of the upper bound ran out of budget"
            break
        # the estimate missed a peak: re-estimate near the counterexample
        w_star = res.x_cex
        loc = np.linspace(w_star * (1 - 1e-3), w_star * (1 + 1e-3), 101)
        kl = op.kappa_float(loc)
        lo, hi = b_hi, 2 * b_hi
        while np.min(fvals(loc, kl, hi)) < 0:
            hi *= 2
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if np.min(fvals(loc, kl, mid)) >= 0:
                hi = mid
            else:
                lo = mid
        b_est = hi
        w_star = float(loc[int(np.argmin(fvals(loc, kl, b_est)))])
    lower, w_low = b1, w_worst
    for fac in (1.0 - rel, 1.0 - 2.5 * rel, 1.0 - 10 * rel):
        cand = b_est * fac
        if cand <= lower:
            break
        hi_c = op.criterion(ball(np.array([w_star]), 0.0), cand).real_hi
        if hi_c[0] < 0:
            lower, w_low = cand, w_star
            break
    first_ok = b1 == 0.0 or up < 0
    certified = math.isfinite(upper) and first_ok
    return DampingBracket(lower, upper, w_low, certified, b1, evaluated, note)
