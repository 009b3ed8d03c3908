"""Robust α_max: passivity for every true plant in an uncertainty box (delay-free model).

The DOB keeps its nominal model H_n (the actuator passed in, with the gains);
the true plant (j, b, k) ranges over a box. Z = (1 − αQ) Z_c,true / (1 + αQ Δ_H)
with 1 + Δ_H = H_c,true / H_n (Fig. 2). Two exact facts reduce the box
(:mod:`sea_design.passivity.robust_exact`, derivation in ``docs/robust_alpha.md``):

1. sign Re Z(jω) = sign F(ω²; α, β) with β = b/j: it does not depend on k and
   F is affine in β, so for every ω and α the worst plant of the box is one of
   the two corners with the smallest or the largest b/j;
2. a true plant can only become unstable (a root of P crossing s = jω, ω > 0;
   P(0) does not depend on α) where its own F vanishes, and that forces
   F ≤ 0 for the smallest-b/j corner at that (ω, α). So strict positivity of
   that corner on (0, ∞) for every α' ∈ [0, α], together with stability of the
   whole box at α = 0 (checked on its corners: b + k K_D > 0, 1 + K_P > 0),
   proves stability of every plant for every α' ∈ [0, α] (zero exclusion).

α_max of each corner is found exactly (discriminant events in α, rational
samples); the robust α_max is the smaller one. A sampled-plant estimate
(corners + random plants, float) is reported next to it for comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import finite
from ..errors import InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..numerics.exact import q
from .rational import alpha_max_rational, normalized_model, rational_model
from .results import AlphaMaxResult, Certificate, PassivityResult
from .robust_box import UncertaintyBox, UncertaintySpec
from .robust_exact import AlphaScan, MismatchPolys, scan_alpha, strictly_positive

__all__ = [
    "RobustAlphaMaxResult",
    "RobustPassivityResult",
    "robust_alpha_max",
    "robust_check",
    "sampled_alpha_max",
    "robust_alpha_max_normalized",
]

METHOD = (
    "exact reduction of the box to its two extreme b/j corners (sign of Re Z independent "
    "of k, affine in b/j), exact alpha scan per corner (flint discriminant events in alpha, "
    "Arb real-root isolation at rational samples), stability by zero exclusion from alpha = 0"
)
MODEL = "eq. (7) delay-free, true plant in a box, DOB model H_n nominal"


@dataclass(frozen=True, kw_only=True)
class RobustAlphaMaxResult(AlphaMaxResult):
    """Certified α_max for every true plant in an uncertainty box.

    Besides the attributes of :class:`AlphaMaxResult`:

    Attributes
    ----------
    nominal_alpha : float
        Certified α_max of the nominal plant (eq. 28); None when no α is passive.
    worst_params : dict or None
        The plant that limits α (``jm``, ``bm``, ``k``); k does not change the sign of
        Re Z, any k of the box is equally worst (the nominal, clipped, is reported).
        None when α is capped at 1.
    sampled_alpha : float
        α_max estimated from sampled plants only (8 corners + random), float.
    sampled_overestimate : float
        ``sampled_alpha − alpha`` (> 0: the samples would have promised too much).
    random_alpha : float
        The estimate from the random plants alone (no corners).
    sampled_plants : int
    uncertainty : UncertaintyBox
    """

    nominal_alpha: float | None
    worst_params: dict | None
    sampled_alpha: float
    sampled_overestimate: float
    random_alpha: float
    sampled_plants: int
    uncertainty: UncertaintyBox

    def to_dict(self) -> dict:
        d = super().to_dict()
        d.update(
            {
                "robust": True,
                "nominal_alpha_max": self.nominal_alpha,
                "worst_params": self.worst_params,
                "sampled_alpha_max": self.sampled_alpha,
                "sampled_overestimate": self.sampled_overestimate,
                "random_alpha_max": self.random_alpha,
                "sampled_plants": self.sampled_plants,
                "uncertainty": self.uncertainty.to_dict(),
            }
        )
        return d


@dataclass(frozen=True, kw_only=True)
class RobustPassivityResult(PassivityResult):
    """Verdict on passivity at α for every true plant in an uncertainty box.

    ``min_re`` / ``omega_worst`` are float estimates over the extreme corners
    (both k ends); ``deficit`` is their estimate (not certified) when not passive.
    ``worst_params`` is the corner with the lowest Re Z found (or that fails).
    """

    worst_params: dict | None
    uncertainty: UncertaintyBox

    def to_dict(self) -> dict:
        d = super().to_dict()
        d.update(
            {
                "robust": True,
                "worst_params": self.worst_params,
                "uncertainty": self.uncertainty.to_dict(),
            }
        )
        return d


# -- set-up ---------------------------------------------------------------------------------


def _prepare(actuator: Actuator, gains: Gains, q_filter: DobFilter, spec: UncertaintySpec):
    box = UncertaintyBox.from_spec(actuator, spec)
    if actuator.has_delays or gains.d_filter_tau or box.has_delay:
        if box.has_delay:
            what = f"T_d = {box.delay[0]:g}..{box.delay[1]:g} s"
        elif actuator.has_delays:
            what = f"T_i = {actuator.ti:g} s, T_o = {actuator.to:g} s"
        else:
            what = f"d_filter_tau = {gains.d_filter_tau:g} s"
        raise InvalidParameter(
            "uncertainty",
            what,
            "the robust certificate covers the delay-free model only (T_i = T_o = 0, "
            "no D filter, no delay interval); drop the delays (CLI: --no-delays) or the "
            "uncertainty",
        )
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    model = rational_model(
        actuator.jm, actuator.bm, actuator.k, kp, kd, q_filter.omega_q, q_filter.damping
    )
    polys = MismatchPolys(model, q(actuator.k) / q(actuator.jm))
    return box, kp, kd, model, polys


def _box_stable_at_zero(box: UncertaintyBox, kp: float, kd: float) -> bool:
    """Every plant of the box is stable under the PD loop alone (α = 0), exactly.

    D = j s² + (b + k K_D) s + k (1 + K_P) is Hurwitz iff b + k K_D > 0 and 1 + K_P > 0;
    b + k K_D is affine in (b, k), so its minimum over the box is at a corner.
    """
    one_kp = 1 + q(kp)
    return one_kp > 0 and all(q(box.bm[0]) + q(k) * q(kd) > 0 for k in box.k)


def _corners(box: UncertaintyBox, k_nominal: float):
    """The two extreme corners (smallest, largest b/j) with their exact β."""
    p_lo, p_hi = box.extreme_plants(k_nominal)
    return [(p, q(p["bm"]) / q(p["jm"])) for p in (p_lo, p_hi)]


def _fmt_box(box: UncertaintyBox) -> str:
    return ", ".join(
        f"{k} in [{box.to_dict()[k][0]:.6g}, {box.to_dict()[k][1]:.6g}]" for k in ("jm", "bm", "k")
    )


# -- the sampled-plant estimate -------------------------------------------------------------


def _float_poly(p) -> np.ndarray:
    """Coefficients of an fmpq_poly as floats, highest power first."""
    return np.array([float(c) for c in reversed(p.coeffs())] or [0.0])


def _first_root(c0: np.ndarray, c1: np.ndarray, c2: np.ndarray) -> np.ndarray:
    """Smallest α > 0 with c0 + c1 α + c2 α² = 0 (inf if none), elementwise; c0 > 0."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = c1 * c1 - 4.0 * c2 * c0
        sq = np.sqrt(np.maximum(disc, 0.0))
        # numerically stable pair of roots
        t = -0.5 * (c1 + np.copysign(sq, c1))
        r1, r2 = t / c2, c0 / t
        lin = np.where(c1 < 0, -c0 / c1, np.inf)
        cands = np.stack([r1, r2])
        cands = np.where((cands > 0) & np.isfinite(cands), cands, np.inf)
        best = np.where(disc >= 0, cands.min(axis=0), np.inf)
        return np.where(c2 == 0, lin, best)


def sampled_alpha_max(
    polys: MismatchPolys, betas: np.ndarray, omega_range: tuple[float, float], n_omega: int = 1000
) -> tuple[np.ndarray, np.ndarray]:
    """Float α_max (capped at 1) and critical ω of plants with ratios ``betas`` = b/j, 1/s.

    For each ω the first α at which F(ω²; α, β) reaches zero is the smallest
    positive root of a quadratic in α; α_max is its minimum over a log grid of ω
    followed by a golden-section refinement (an estimate, not a certificate).
    """
    betas = np.asarray(betas, dtype=float)[:, None]
    e = [_float_poly(p) for p in polys.e]
    s = [_float_poly(p) for p in polys.s]

    def alpha_of(w: np.ndarray) -> np.ndarray:
        x = w * w  # (m,) shared by all plants, or (n, 1) one per plant
        c = [betas * np.polyval(ei, x) + np.polyval(si, x) for ei, si in zip(e, s)]
        return _first_root(*c)

    lw = np.linspace(math.log(omega_range[0]), math.log(omega_range[1]), n_omega)
    a = alpha_of(np.exp(lw))
    i = np.argmin(a, axis=1)
    lo = lw[np.maximum(i - 1, 0)][:, None]
    hi = lw[np.minimum(i + 1, n_omega - 1)][:, None]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = alpha_of(np.exp(x1)), alpha_of(np.exp(x2))
    for _ in range(45):
        left = f1 < f2  # the minimum lies in [lo, x2]
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        x1, x2, f1_old, f2_old = (
            np.where(left, hi - g * (hi - lo), x2),
            np.where(left, x1, lo + g * (hi - lo)),
            f1,
            f2,
        )
        f1 = np.where(left, alpha_of(np.exp(x1)), f2_old)
        f2 = np.where(left, f1_old, alpha_of(np.exp(x2)))
    ref = np.minimum(f1, f2)[:, 0]
    grid = a[np.arange(a.shape[0]), i]
    best = np.minimum(grid, ref)
    w_best = np.where(ref < grid, np.exp(np.where(f1 < f2, x1, x2))[:, 0], np.exp(lw[i]))
    return np.minimum(best, 1.0), w_best


def _sampled(polys: MismatchPolys, box: UncertaintyBox, model, n: int, seed: int):
    plants = np.vstack([box.corners(), box.sample(n, seed)])
    betas = plants[:, 1] / plants[:, 0]
    w_c, w_q = math.sqrt(model.c0), math.sqrt(model.q0)
    rng = (1e-5 * min(w_c, w_q), 1e3 * max(w_c, w_q))
    a, _ = sampled_alpha_max(polys, betas, rng)
    return float(a.min()), float(a[8:].min()) if n else math.nan, plants.shape[0]


# -- public ---------------------------------------------------------------------------------


def robust_alpha_max(
    actuator: Actuator,
    gains: Gains,
    q_filter: DobFilter,
    uncertainty: UncertaintySpec,
    *,
    samples: int = 256,
    seed: int = 0,
) -> RobustAlphaMaxResult:
    """Certified largest α ∈ [0, 1] with Z passive for every true plant in the box.

    Parameters
    ----------
    actuator : Actuator
        The nominal plant (the DOB model H_n); delay-free.
    gains : Gains
        K_P (–), K_D (s); no D filter.
    q_filter : DobFilter
        The DOB filter Q.
    uncertainty : UncertaintyBox or mapping
        See :meth:`UncertaintyBox.from_spec` (``{"jm": 0.1, "bm": 0.3, "k": 0.05}``).
    samples, seed : int
        Random plants (besides the 8 corners) of the sampled comparison estimate.

    Returns
    -------
    RobustAlphaMaxResult
        ``alpha`` is proven: for every plant in the box and every α' ∈ [0, alpha],
        Z is stable and Re Z(jω) ≥ 0 for all ω ≥ 0; ``alpha_upper`` is proven:
        the ``worst_params`` plant is not passive there.
    """
    box, kp, kd, model, polys = _prepare(actuator, gains, q_filter, uncertainty)
    nominal = alpha_max_rational(model).alpha
    sampled, rand, n_plants = _sampled(polys, box, model, samples, seed)
    corners = _corners(box, actuator.k)
    stable0 = _box_stable_at_zero(box, kp, kd)
    scans: list[AlphaScan] = (
        [scan_alpha(polys.numerator(beta)) for _, beta in corners]
        if stable0
        else [AlphaScan(0.0, 0.0, None, False, 0, 0)] * 2
    )
    i = int(np.argmin([s.alpha for s in scans]))
    worst, sc = corners[i][0], scans[i]
    uppers = [s.alpha_upper for s in scans if s.alpha_upper is not None]
    upper = min(uppers) if uppers else None
    details: dict[str, Any] = {
        "omega_q": q_filter.omega_q,
        "beta_range_1_s": [float(corners[0][1]), float(corners[1][1])],
        "corners": [
            {
                **p,
                "alpha": s.alpha,
                "alpha_upper": s.alpha_upper,
                "events": s.events,
                "samples": s.samples,
                "touch_and_return": s.touch,
            }
            for (p, _), s in zip(corners, scans)
        ],
        "stable_at_zero": stable0,
        "nominal_alpha_max": nominal,
        "k_independent": True,
    }
    if not stable0:
        alpha, upper, certified, w_crit = 0.0, 0.0, True, None
        worst = None
        statement = (
            f"some plant of the box ({_fmt_box(box)}) is unstable under the PD loop alone "
            "(b + k K_D <= 0 or 1 + K_P <= 0 at a corner): no alpha is robustly passive"
        )
    elif not sc.passive_at_zero:
        alpha, certified, w_crit = 0.0, sc.alpha_upper == 0.0, sc.omega_critical
        statement = (
            "not passive at alpha = 0 for the corner "
            f"jm={worst['jm']:.6g}, bm={worst['bm']:.6g} (Re Z's leading coefficient k K_D/j "
            "does not depend on alpha): no alpha is robustly passive"
        )
    else:
        alpha, certified, w_crit = sc.alpha, True, sc.omega_critical
        if alpha >= 1.0:
            worst = None
        up_txt = (
            f"; the plant jm={worst['jm']!r}, bm={worst['bm']!r} (any k) is not passive at "
            f"alpha = {upper!r}, hence {alpha!r} <= robust alpha_max <= {upper!r}"
            if upper is not None and worst is not None
            else " (alpha is capped at 1)"
        )
        statement = (
            f"proven for every plant with {_fmt_box(box)} and every alpha' in [0, {alpha!r}]: "
            f"Z stable and Re Z(jw) >= 0 for all w >= 0{up_txt}"
        )
    cert = Certificate(
        METHOD,
        (0.0, math.inf),
        statement,
        MODEL,
        None if upper is None else upper - alpha,
        details,
    )
    return RobustAlphaMaxResult(
        alpha,
        upper,
        w_crit,
        certified,
        cert,
        kp,
        kd,
        nominal_alpha=nominal,
        worst_params=worst,
        sampled_alpha=sampled,
        sampled_overestimate=sampled - alpha,
        random_alpha=rand,
        sampled_plants=n_plants,
        uncertainty=box,
    )


def _min_re_estimate(polys: MismatchPolys, plants: list[dict], alpha: float, model):
    """Float (min Re Z, ω, plant) over ``plants``: dense log grid, then a bounded
    scalar refinement around the grid minimum (an estimate)."""
    from scipy.optimize import minimize_scalar

    w_c, w_q = math.sqrt(model.c0), math.sqrt(model.q0)
    lw = np.linspace(math.log(1e-5 * min(w_c, w_q)), math.log(1e3 * max(w_c, w_q)), 4001)
    kn_jn = float(polys.kn_jn)
    dq, m0, m1 = (_float_poly(p) for p in (polys.dq, polys.m0, polys.m1))
    q0 = float(polys.q0)

    def re_z(p: dict, w: np.ndarray) -> np.ndarray:
        s = 1j * w
        d_a = np.polyval(dq, s) - alpha * q0
        mt = np.polyval(m0, s) + alpha * np.polyval(m1, s)
        zf = p["k"] * kn_jn * (p["jm"] * s + p["bm"]) * d_a
        return (zf / (kn_jn * s * (p["jm"] * s + p["bm"]) * d_a + p["k"] * mt)).real

    best: tuple[float, float, dict | None] = (math.inf, math.inf, None)
    for p in plants:
        re = re_z(p, np.exp(lw))
        j = int(np.argmin(re))
        lo, hi = lw[max(j - 1, 0)], lw[min(j + 1, lw.size - 1)]
        r = minimize_scalar(
            lambda t, p=p: float(re_z(p, np.array([math.exp(t)]))[0]),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12},
        )
        val, w = (float(r.fun), math.exp(r.x)) if r.fun < re[j] else (float(re[j]), math.exp(lw[j]))
        if val < best[0]:
            best = (val, w, p)
    return best


def robust_check(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q_filter: DobFilter,
    uncertainty: UncertaintySpec,
) -> RobustPassivityResult:
    """Certified verdict: is Z passive at ``alpha`` for every true plant in the box?

    Proven passive when the smallest-b/j corner has Re Z > 0 on (0, ∞), the
    largest-b/j corner Re Z ≥ 0 on [0, ∞), and one plant is stable at ``alpha``
    (exact Routh–Hurwitz; zero exclusion over the box then gives all).
    Proven not passive when a corner has Re Z < 0 somewhere or is unstable.
    """
    box, kp, kd, model, polys = _prepare(actuator, gains, q_filter, uncertainty)
    a = q(alpha)
    corners = _corners(box, actuator.k)
    verdicts = [strictly_positive(polys.at(beta, a)) for _, beta in corners]
    p0 = corners[0][0]
    stable = polys.plant_stable(p0["jm"], p0["bm"], p0["k"], alpha)
    extremes = [{**p, "k": k} for p, _ in corners for k in box.k]
    min_re, w_worst, worst = _min_re_estimate(polys, extremes, alpha, model)
    failing = [(p, roots) for (p, _), (_, nonneg, roots) in zip(corners, verdicts) if not nonneg]
    if failing:
        worst, roots = failing[0]
        passive, certified = False, True
        where = ", ".join(f"{math.sqrt(x):.6g}" for x in roots)
        statement = (
            f"proven not passive: Re Z of the plant jm={worst['jm']:.6g}, "
            f"bm={worst['bm']:.6g} (any k) changes sign at w = {where} rad/s"
        )
    elif not stable:
        worst, passive, certified = p0, False, True
        statement = f"proven not passive: the plant {p0} is unstable at alpha = {alpha!r}"
    elif verdicts[0][0]:
        passive, certified = True, True
        statement = (
            f"proven for every plant with {_fmt_box(box)}: Z stable and Re Z(jw) >= 0 "
            "for all w >= 0"
        )
    else:
        passive, certified = False, False
        statement = (
            "not certified: Re Z of the smallest-b/j corner touches 0 on (0, inf); the "
            "stability argument needs strict positivity"
        )
    if passive:
        min_re = max(min_re, 0.0)
    deficit = 0.0 if passive else max(-min_re, 0.0)
    cert = Certificate(
        METHOD,
        (0.0, math.inf),
        statement,
        MODEL,
        None,
        {"stable_plant_checked": p0, "stable": stable, "omega_q": q_filter.omega_q},
    )
    return RobustPassivityResult(
        passive,
        certified,
        min_re,
        w_worst,
        deficit,
        passive,
        cert,
        float(alpha),
        kp,
        kd,
        model="delay-free",
        worst_params=worst,
        uncertainty=box,
    )


def robust_alpha_max_normalized(
    jm_bm: float,
    omega_c: float,
    zeta_d: float,
    omega_q: float,
    zeta_q: float,
    rel_jm: float,
    rel_bm: float,
) -> tuple[float, float, float, bool]:
    """Robust α_max of one sweep point, with relative half-widths on j_m and b_m.

    The nominal design is parametrized as in the sweeps (b = 1/(j_m/b_m),
    c0 = ω_c², c1 = 2 ζ_d ω_c, rad/s); k and its uncertainty do not enter
    (Re Z's sign does not depend on k). Returns (alpha, alpha_upper (NaN if
    capped at 1), omega_critical (NaN if none), certified); α is NaN when the
    design needs K_D < 0 (c1 ≤ b), as in the nominal sweep.
    """
    model = normalized_model(jm_bm, omega_c, zeta_d, omega_q, zeta_q)
    _, b, _, c1, _, _ = model.exact
    if not c1 > b:
        return math.nan, math.nan, math.nan, False
    polys = MismatchPolys(model, q(1))
    r_j, r_b = q(rel_jm), q(rel_bm)
    scans = [
        scan_alpha(polys.numerator(b * (1 + sb) / (1 + sj)))
        for sb, sj in ((-r_b, r_j), (r_b, -r_j))
    ]
    sc = min(scans, key=lambda t: t.alpha)
    ups = [t.alpha_upper for t in scans if t.alpha_upper is not None]
    nan = math.nan
    return (
        sc.alpha,
        min(ups) if ups else nan,
        nan if sc.omega_critical is None else sc.omega_critical,
        sc.passive_at_zero,
    )
