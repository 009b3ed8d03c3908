"""Coupled stability of the implemented loop with a family of mass–spring–damper environments.

The environment at the port is Z_e(s) = m s + b + k_e/s (a load inertia m,
damping b and stiffness k_e to ground, on the load side of the spring), with
each parameter in an interval: an :class:`EnvironmentFamily` (e.g. a human
limb, or a stiff contact). Coupled with the sampled loop, the characteristic
function on the unit circle is (``docs/sampled_passivity.md``)

    N(θ) = 1 − κ(θ) Σ_k a_k b_k / (Z_e(jω_k) + Z_p(jω_k)),

zero iff the coupled loop has a pole on the unit circle. For a real θ-interval
the set of Z_e(jθ) over the family is the rectangle R = [b_lo, b_hi] + j[X_lo, X_hi],
X = mθ − k_e/θ (exactly, since m, b, k_e vary independently). Along the
homotopy t ∈ [0, 1] from the locked port (t = 0, stable: proven) to the
family, a pole can only leave the unit disk through N = 0, i.e. at

    Z_e(jθ) = t κ a_0 b_0 u − Z_p(jθ),   u ∈ 1/(1 − t κ δ),   |κ δ| ≤ ρ(θ),

where ρ bounds the aliases k ≠ 0 (|Y_k| ≤ 1/(b_lo + Re Z_p(jω_k)) for every
passive environment with damping ≥ b_lo; a truncated sum plus a proven tail).
**Zero exclusion**: if this (thickened) segment from −Z_p to −Ĝ_00 misses R
for every θ ∈ [0, π/T], every member of the family is stable — proven with
ball arithmetic on a partition of the band. A family with
b_lo ≥ b* (the passivity damping) is stable for any environment at all and
is decided at once.

When the segment meets R, the member whose impedance at θ equals −Ĝ_00(θ)
(damping −Re Ĝ_00, the first-harmonic deficit) is marginally stable; a member
with less damping oscillates — found and confirmed by the closed-loop
eigenvalues of the exact ZOH model (a float check, reported as such).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .._numbers import NUMBER_PATTERN
from .._validate import nonnegative
from ..errors import InvalidParameter
from ..model.plant import Environment, delay_samples, discretize_plant
from ..model.sampled import controller_state_space
from ..numerics.balls import CBall, CJet, from_interval
from .harmonic import at_jw, gmul
from .sampled import DampingBracket, theta_grid
from .sampled_operator import SampledOperator
from .sampled_port import SampledPort

__all__ = [
    "EnvironmentFamily",
    "HUMAN_CONTACT",
    "CoupledStability",
    "coupled_stability",
    "parse_environment_family",
]


@dataclass(frozen=True)
class EnvironmentFamily:
    """Mass–spring–damper environments Z_e = m s + b + k_e/s with interval parameters.

    Attributes
    ----------
    mass : tuple of float
        [m_lo, m_hi], kg·m² (≥ 0).
    damping : tuple of float
        [b_lo, b_hi], N·m·s/rad (≥ 0).
    stiffness : tuple of float
        [k_lo, k_hi], N·m/rad (≥ 0).
    name : str
    """

    mass: tuple[float, float]
    damping: tuple[float, float]
    stiffness: tuple[float, float]
    name: str = ""

    def __post_init__(self) -> None:
        for fname in ("mass", "damping", "stiffness"):
            v = getattr(self, fname)
            if len(v) != 2:
                raise InvalidParameter(fname, v, "must be an interval (lo, hi)")
            lo = nonnegative(f"{fname}_lo", v[0])
            hi = float(v[1])
            if not (hi >= lo) or math.isnan(hi):
                raise InvalidParameter(fname, v, "needs lo <= hi")
            object.__setattr__(self, fname, (lo, hi))

    def to_dict(self) -> dict:
        return {
            "mass": list(self.mass),
            "damping": list(self.damping),
            "stiffness": list(self.stiffness),
            "name": self.name,
        }

    def label(self) -> str:
        m, b, k = self.mass, self.damping, self.stiffness
        return f"m={m[0]:g}:{m[1]:g},b={b[0]:g}:{b[1]:g},k={k[0]:g}:{k[1]:g}"


#: A default human-contact family (joint side): limb inertia up to 0.5 kg·m², damping
#: 0.5–5 N·m·s/rad, stiffness up to 1e5 N·m/rad (from a relaxed limb to a braced contact).
HUMAN_CONTACT = EnvironmentFamily((0.0, 0.5), (0.5, 5.0), (0.0, 1e5), "human contact")

_ENV_RE = re.compile(
    rf"^\s*([mbk])\s*=\s*({NUMBER_PATTERN})\s*:\s*({NUMBER_PATTERN})\s*$", re.ASCII
)


def parse_environment_family(text: str) -> EnvironmentFamily:
    """Parse ``"m=0:0.5,b=0.5:5,k=0:1e5"`` (each part lo:hi; all three required).

    Raises
    ------
    InvalidParameter
        Naming the offending part.
    """
    got: dict[str, tuple[float, float]] = {}
    for part in str(text).split(","):
        mt = _ENV_RE.match(part)
        if not mt:
            raise InvalidParameter("env", text, f"part {part!r} is not NAME=lo:hi (m, b, k)")
        key = mt.group(1)
        try:
            lo, hi = float(mt.group(2)), float(mt.group(3))
        except ValueError:
            raise InvalidParameter(
                "env", text, f"part {part!r}: lo and hi must be numbers"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InvalidParameter("env", text, f"part {part!r}: lo and hi must be finite")
        if key in got:
            raise InvalidParameter("env", text, f"{key} given twice")
        got[key] = (lo, hi)
    missing = [k for k in "mbk" if k not in got]
    if missing:
        raise InvalidParameter("env", text, f"missing {', '.join(missing)} (need m, b and k)")
    return EnvironmentFamily(got["m"], got["b"], got["k"], text.strip())


@dataclass(frozen=True)
class CoupledStability:
    """Verdict on the stability of the loop coupled to every member of a family.

    Attributes
    ----------
    verdict : str
        ``"stable"`` (proven for every member), ``"unstable"`` (a member found
        whose closed loop has a pole outside the unit circle, float eigenvalues)
        or ``"undecided"``.
    certified : bool
        ``"stable"`` is a proof; ``"unstable"`` is a float check.
    method : str
    family : EnvironmentFamily
    omega : float or None
        rad/s: where the exclusion is tightest (or where the member resonates).
    member : dict or None
        The unstable member (mass, damping, stiffness) and its spectral radius.
    statement : str
    details : dict
    """

    verdict: str
    certified: bool
    method: str
    family: EnvironmentFamily
    omega: float | None
    member: dict | None
    statement: str
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "verdict": self.verdict,
            "certified": self.certified,
            "method": self.method,
            "family": self.family.to_dict(),
            "omega": self.omega,
            "member": self.member,
            "statement": self.statement,
            **self.details,
        }


_K0 = 6  # aliases summed explicitly; the rest by the proven tail


def _coef_bound(g) -> np.ndarray:
    re, im = g[0].coeffs(), g[1].coeffs()
    n = max(len(re), len(im))
    out = np.zeros(n)
    for i in range(n):
        a = abs(float(re[i])) if i < len(re) else 0.0
        b = abs(float(im[i])) if i < len(im) else 0.0
        out[i] = (a + b) * (1 + 1e-12)
    return out


def _tail_bound(op: SampledOperator, b_lo: float) -> float:
    """Σ_{|k|>K0} |a_k b_k|/(b_lo + Re Z_p(jω_k)) ≤ this, for every θ ∈ [0, π/T]."""
    p = op.port
    num = _coef_bound(gmul(at_jw(p.n_p), at_jw(p.n_m)))
    den_g = gmul(at_jw(p.d), at_jw(p.d_y))
    den = _coef_bound(den_g)
    n, m = den.size - 1, num.size - 1
    re, im = den_g[0].coeffs(), den_g[1].coeffs()
    lead = abs(complex(float(re[n]) if len(re) > n else 0.0, float(im[n]) if len(im) > n else 0.0))
    lead *= 1 - 1e-12
    ws = 2 * math.pi / op.t
    omega = (_K0 + 0.5) * ws  # |ω_k| ≥ (|k| − 1/2) ω_s ≥ this for |k| > K0
    low = lead - sum(den[i] * omega ** (i - n) for i in range(n))
    if low <= 0 or n - m < 1 or b_lo <= 0:
        return math.inf
    c = sum(num[i] * omega ** (i - m) for i in range(m + 1)) / low  # |P M| <= c |ω|^{m-n}
    q = n - m  # |a_k b_k| <= 2 c |ω|^{m-n-1}/T  (|H| <= 2/|ω|)
    integral = (_K0 + 0.5) ** (-q) * ws ** (-q - 1) / q
    return 2 * 2 * c / op.t * integral / b_lo * (1 + 1e-9)


def _alias_radius(op: SampledOperator, theta: CBall, b_lo: float, tail: float) -> np.ndarray:
    """Upper bound of |κ| Σ_{k≠0} |a_k b_k| |Y_k| over the family (|Y_k| ≤ 1/(b_lo + Re Z_p,k))."""
    kap = op.kappa(theta)
    tot = np.full(theta.mid.shape, tail)
    for k in range(-_K0, _K0 + 1):
        if k == 0:
            continue
        a, b = op.ab(theta, k)
        om = theta + (2.0 * math.pi / op.t) * k
        om = CBall(om.mid, om.rad + 4 * 2.0**-52 * np.abs(om.mid))
        rez = op.port_values(om)[0].real_lo
        den = np.maximum(b_lo + np.maximum(rez, 0.0), 0.0)
        with np.errstate(divide="ignore"):
            tot = tot + (a * b).abs_hi() / np.where(den > 0, den, 0.0)
    return kap.abs_hi() * tot * (1 + 1e-12)


def _excluded(
    op: SampledOperator, lo: np.ndarray, hi: np.ndarray, fam: EnvironmentFamily, tail: float
) -> np.ndarray:
    """Per θ-interval: distance between the thickened segment {t κ a_0 b_0 u − Z_p} and R
    minus the thickening (> 0: excluded; −inf: the aliases are not bounded)."""
    th = from_interval(lo, hi)
    c = 0.5 * (lo + hi)
    x = CJet.variable(c, np.maximum(hi - c, c - lo) * (1 + 2.0**-50))
    zp_m, pp, mm = op.port_values(x)
    a0b0 = pp * mm * op.hold(x) * op.delay_phase(x)
    big_a = (op.kappa_split(x)[0] * a0b0).range()
    zp = zp_m.range()
    rho = _alias_radius(op, th, fam.damping[0], tail)
    ok_rho = rho < 0.5
    # 1/(1 - x), |x| <= rho: within rho/(1 - rho) of 1
    u_rad = np.where(ok_rho, rho / (1 - np.minimum(rho, 0.5)) * (1 + 1e-12), np.inf)
    # the rectangle over the θ-interval (X = mθ − k/θ increases with θ)
    (m_lo, m_hi), (b_lo, b_hi), (k_lo, k_hi) = fam.mass, fam.damping, fam.stiffness
    with np.errstate(divide="ignore"):
        x_lo = np.where(lo > 0, m_lo * lo - k_hi / np.where(lo > 0, lo, 1.0), -np.inf)
        x_lo = np.where((lo > 0) | (k_hi == 0), x_lo, -np.inf)
        x_lo = np.where(k_hi == 0, m_lo * lo, x_lo)
        x_hi = m_hi * hi - np.where(hi > 0, k_lo / np.where(hi > 0, hi, 1.0), np.inf)
        x_hi = np.where((k_lo == 0), m_hi * hi, x_hi)
    x_lo = x_lo - 1e-12 * np.abs(x_lo) - 1e-300
    x_hi = x_hi + 1e-12 * np.abs(x_hi)
    # the thick segment {t A' u − Z_p'}: the segment [−Z_p, A − Z_p] (midpoints) plus a disk
    p0 = -zp.mid
    p1 = big_a.mid - zp.mid
    with np.errstate(invalid="ignore"):
        r = zp.rad + big_a.rad + big_a.abs_hi() * np.where(np.isfinite(u_rad), u_rad, 0.0)
    r = np.where(np.isnan(r), np.inf, r) * (1 + 1e-9)
    with np.errstate(invalid="ignore"):
        d = _segment_rectangle_distance(p0, p1, (b_lo, b_hi), x_lo, x_hi) * (1 - 1e-9)
        scale = np.abs(p0) + np.abs(p1) + 1.0
        margin = d - r - 1e-13 * scale
    return np.where(ok_rho & np.isfinite(margin), margin, -np.inf)


def _point_rectangle(x, y, bx, x_lo, x_hi):
    dx = np.maximum(np.maximum(bx[0] - x, x - bx[1]), 0.0)
    dy = np.maximum(np.maximum(x_lo - y, y - x_hi), 0.0)
    return np.hypot(dx, dy)


def _segment_rectangle_distance(p0, p1, bx, x_lo, x_hi) -> np.ndarray:
    """Euclidean distance between segments [p0, p1] (complex) and rectangles
    [bx] × [x_lo, x_hi] (0 where they meet; sides may be infinite)."""
    x0, y0, x1, y1 = p0.real, p0.imag, p1.real, p1.imag
    dxs, dys = x1 - x0, y1 - y0
    # Liang–Barsky clipping: does the segment enter the rectangle?
    t0 = np.zeros_like(x0)
    t1 = np.ones_like(x0)
    meets = np.ones(x0.shape, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for p, q in (
            (-dxs, x0 - bx[0]),
            (dxs, bx[1] - x0),
            (-dys, y0 - x_lo),
            (dys, x_hi - y0),
        ):
            q = np.where(np.isnan(q), np.inf, q)
            zero = p == 0
            meets &= ~(zero & (q < 0))
            r = np.where(zero, 0.0, q / np.where(zero, 1.0, p))
            t0 = np.where(~zero & (p < 0), np.maximum(t0, r), t0)
            t1 = np.where(~zero & (p > 0), np.minimum(t1, r), t1)
    meets &= t0 <= t1
    d = np.minimum(
        _point_rectangle(x0, y0, bx, x_lo, x_hi), _point_rectangle(x1, y1, bx, x_lo, x_hi)
    )
    den = dxs * dxs + dys * dys
    for cx in bx:
        for cy in (x_lo, x_hi):
            fin = np.isfinite(cy)
            cyf = np.where(fin, cy, 0.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                tt = np.clip(
                    ((cx - x0) * dxs + (cyf - y0) * dys) / np.where(den > 0, den, 1.0), 0, 1
                )
            dd = np.hypot(x0 + tt * dxs - cx, y0 + tt * dys - cyf)
            d = np.where(fin, np.minimum(d, dd), d)
    return np.where(meets, 0.0, d)


def _member(op: SampledOperator, fam: EnvironmentFamily, theta: float) -> dict | None:
    """The member resonating with −Ĝ_00 at θ, with 5 % less damping than −Re Ĝ_00."""
    g = complex(op.first_harmonic_float(np.array([theta]))[0])
    b = -g.real * 0.95
    if not (fam.damping[0] <= b <= fam.damping[1]):
        b = min(max(b, fam.damping[0]), fam.damping[1])
    x = -g.imag  # want m θ − k/θ = x
    m_lo, m_hi = fam.mass
    k_lo, k_hi = fam.stiffness
    for m in np.linspace(max(m_lo, 1e-6), max(m_hi, 1e-6), 41):
        k = (m * theta - x) * theta
        if k_lo <= k <= k_hi:
            return {"mass": float(m), "damping": float(b), "stiffness": float(k), "omega": theta}
    return None


def _member_at(fam: EnvironmentFamily, theta: float, g00: complex, b: float) -> dict | None:
    """The member with damping b whose reactance m θ − k_e/θ equals −Im Ĝ_00(θ) (None: no
    mass and stiffness of the family reach it); m > 0 (the bench needs a mass)."""
    if not (theta > 0 and fam.damping[0] <= b <= fam.damping[1]):
        return None
    x = -g00.imag  # want m θ − k/θ = x, i.e. k = (m θ − x) θ
    m_lo, m_hi = max(fam.mass[0], 1e-6), max(fam.mass[1], 1e-6)
    k_lo = max(fam.stiffness[0], (m_lo * theta - x) * theta)
    k_hi = min(fam.stiffness[1], (m_hi * theta - x) * theta)
    if not k_lo <= k_hi:
        return None
    k = k_lo  # the lightest member that reaches it
    m = min(max((x + k / theta) / theta, m_lo), m_hi)
    return {"mass": float(m), "damping": float(b), "stiffness": float(k), "omega": float(theta)}


def _member_candidates(
    op: SampledOperator, fam: EnvironmentFamily, open_set: list[tuple[float, float]]
) -> tuple[list[dict], float]:
    """Members that resonate with −Ĝ_00(θ) with less damping than the first-harmonic deficit
    −Re Ĝ_00(θ), on a grid of the band and of the intervals the exclusion left open; the
    member of the largest deficit first. Also returns the largest deficit."""
    th = theta_grid(op, 800)
    pts = [np.linspace(a, b, 9) for a, b in open_set[:200]]
    grid = np.unique(np.concatenate([th, *pts]))
    grid = grid[grid > 0]
    g = op.first_harmonic_float(grid)
    need = -g.real
    need_max = float(np.max(need))
    out: list[tuple[float, dict]] = []
    # first the member of the first-harmonic peak (5 % less damping, lightest mass on a grid)
    i0 = int(np.argmax(need))
    if need[i0] > fam.damping[0]:
        c0 = _member(op, fam, float(grid[i0]))
        if c0 is not None:
            out.append((-math.inf, c0))
    for i in np.argsort(-need)[:400]:
        d = float(need[i])
        if not d > fam.damping[0]:
            break
        for b in (0.95 * d, 0.8 * d, fam.damping[0]):
            b = min(max(b, fam.damping[0]), fam.damping[1])
            if b >= d:
                continue
            c = _member_at(fam, float(grid[i]), complex(g[i]), b)
            if c is not None:
                out.append((-d, c))
                break
    out.sort(key=lambda r: r[0])
    # spread: at most one member per 1 % of θ
    chosen: list[dict] = []
    for _, c in out:
        if all(abs(c["omega"] - o["omega"]) > 0.01 * o["omega"] for o in chosen):
            chosen.append(c)
        if len(chosen) >= 12:
            break
    return chosen, need_max


def _open_band(a: np.ndarray, b: np.ndarray) -> list[tuple[float, float]]:
    """The union of the intervals [a_i, b_i], merged where they touch, sorted."""
    if a.size == 0:
        return []
    idx = np.argsort(a)
    out: list[list[float]] = []
    for lo, hi in zip(a[idx], b[idx]):
        if out and lo <= out[-1][1] * (1 + 1e-12):
            out[-1][1] = max(out[-1][1], float(hi))
        else:
            out.append([float(lo), float(hi)])
    return [(lo, hi) for lo, hi in out]


def _exclude(enclose, edges: np.ndarray, budget: int, min_rel: float = 1e-9):
    """Bisect the θ-intervals until each is excluded (margin > 0) or the budget or the
    width floor is reached. Returns (proven, evaluated, open a, open b)."""
    a, b = edges[:-1].copy(), edges[1:].copy()
    floor = min_rel * float(edges[-1])
    evaluated = 0
    while a.size:
        evaluated += a.size
        m = enclose(a, b)
        keep = ~(m > 0)
        a, b = a[keep], b[keep]
        if a.size == 0:
            break
        if evaluated + 2 * a.size > budget or np.any(b - a < floor):
            return False, evaluated, a, b
        c = 0.5 * (a + b)
        a, b = np.concatenate([a, c]), np.concatenate([c, b])
    return True, evaluated, a, b


def coupled_stability(
    port: SampledPort,
    family: EnvironmentFamily = HUMAN_CONTACT,
    *,
    bracket: DampingBracket | None = None,
    operator: SampledOperator | None = None,
    budget: int = 20_000,
    actuator=None,
    design=None,
) -> CoupledStability:
    """Decide the stability of the implemented loop coupled to every member of ``family``.

    Parameters
    ----------
    port : SampledPort
    family : EnvironmentFamily
    bracket : DampingBracket, optional
        b* of the port: a family with b_lo ≥ b* is stable by passivity.
    operator : SampledOperator, optional
    budget : int
        θ-intervals examined at most.
    actuator, design : optional
        For the float confirmation of an unstable member (the exact ZOH bench
        model and the controller realization).
    """
    op = operator or SampledOperator(port)
    st = op.stability()
    method = (
        "zero exclusion of the coupled characteristic function over the family "
        "(homotopy from the locked port; aliases bounded by b_lo); ball arithmetic"
    )
    if st.stable is not True:
        return CoupledStability(
            "undecided", False, method, family, None, None, "closed loop not proven stable"
        )
    if bracket is not None and bracket.certified and family.damping[0] >= bracket.upper:
        return CoupledStability(
            "stable",
            True,
            "passivity: b_lo >= b* (proven)",
            family,
            bracket.omega,
            None,
            f"stable with every environment of damping >= {family.damping[0]:g} N·m·s/rad "
            f"(b* <= {bracket.upper:.4g}), any mass and stiffness, even time-varying",
        )
    lo, top = op.band
    if lo > 0:
        return CoupledStability(
            "undecided", False, method, family, None, None, "band does not reach 0"
        )
    tail = _tail_bound(op, family.damping[0])
    edges = np.concatenate([[0.0], np.geomspace(1e-3 * top, top, 256)])

    def enclose(lo_: np.ndarray, hi_: np.ndarray) -> np.ndarray:
        return _excluded(op, lo_, hi_, family, tail)  # > 0: excluded; split until proven

    proven, used, open_a, open_b = _exclude(enclose, edges, budget)
    if proven:
        return CoupledStability(
            "stable",
            True,
            method,
            family,
            None,
            None,
            f"stable for every member of {family.label()} (zero exclusion proven on "
            f"[0, {top:.6g}] rad/s with {used} intervals)",
            {"intervals": used},
        )
    open_set = _open_band(open_a, open_b)
    band = (open_set[0][0], open_set[-1][1])
    open_width = float(sum(hi - lo for lo, hi in open_set))
    extra = {
        "intervals": used,
        "open_band": [band[0], band[1]],
        "open_intervals": len(open_set),
        "open_width": open_width,
    }
    # not excluded: look for a member that resonates with -G00 in (or near) the open band,
    # and confirm it with the closed-loop eigenvalues of the exact ZOH model
    cands, need_max = _member_candidates(op, family, open_set)
    whole = actuator is not None and design is not None and _whole_samples(actuator, design)
    tried: list[dict] = []
    if whole:
        for cand in cands:
            rho = _member_radius(actuator, design, cand)
            cand["spectral_radius"] = rho
            tried.append(cand)
            if rho > 1.0:
                th_c = cand["omega"]
                g = complex(op.first_harmonic_float(np.array([th_c]))[0])
                return CoupledStability(
                    "unstable",
                    False,
                    method + "; member confirmed by float closed-loop eigenvalues",
                    family,
                    th_c,
                    cand,
                    f"unstable member m={cand['mass']:.4g}, b={cand['damping']:.4g}, "
                    f"k={cand['stiffness']:.4g} (spectral radius {rho:.6f} > 1): it resonates "
                    f"at {th_c:.4g} rad/s where the first-harmonic deficit "
                    f"{-g.real:.4g} N·m·s/rad exceeds its damping (b_lo = "
                    f"{family.damping[0]:g}); zero exclusion open on [{band[0]:.4g}, "
                    f"{band[1]:.4g}] rad/s",
                    extra,
                )
    why = (
        f"{len(tried)} resonant members checked, none unstable"
        if tried
        else (
            "no member of the family resonates with a first-harmonic deficit"
            if not cands
            else "the closed-loop confirmation needs the actuator and design with whole-sample "
            "delays"
        )
    )
    best = tried[0] if tried else (cands[0] if cands else None)
    return CoupledStability(
        "undecided",
        False,
        method,
        family,
        0.5 * (band[0] + band[1]),
        best,
        f"zero exclusion left open {len(open_set)} interval(s) in [{band[0]:.4g}, "
        f"{band[1]:.4g}] rad/s ([{band[0] / (2 * math.pi):.4g}, {band[1] / (2 * math.pi):.4g}] "
        f"Hz; total width {open_width:.3g} rad/s) after {used} intervals "
        f"(b_lo = {family.damping[0]:g}; first-harmonic deficit up to {need_max:.4g} "
        f"N·m·s/rad); {why}",
        extra,
    )


def _whole_samples(actuator, design) -> bool:
    """The loop delays are whole samples (the eigenvalue model rounds them)."""
    rate = design.rate_hz
    return all(abs(delay_samples(d, rate)[1]) * rate < 1e-9 for d in (actuator.ti, actuator.to))


def _member_radius(actuator, design, member: dict) -> float:
    """Spectral radius of the controller coupled to the exact ZOH model with the environment."""
    env = Environment(max(member["mass"], 1e-6), member["damping"], member["stiffness"])
    rate = design.rate_hz
    plant = discretize_plant(actuator, rate, env)
    ni = delay_samples(actuator.ti, rate)[0]
    no = delay_samples(actuator.to, rate)[0]
    ss = controller_state_space(design)
    n = plant.ad.shape[0]
    nc = ss.a.shape[0]
    # states: plant x (n), controller (nc), command history (ni), measurement history (no)
    dim = n + nc + ni + no
    big = np.zeros((dim, dim))
    ck = plant.c_out[0]  # tau_k = k * deflection

    # measurement y[n] = tau_k(n - no): the oldest of the measurement line, or tau_k now
    def y_row() -> np.ndarray:
        r = np.zeros(dim)
        if no == 0:
            r[:n] = ck
        else:
            r[n + nc + ni + no - 1] = 1.0
        return r

    yr = y_row()
    # controller: xc+ = A xc + B[:,1] y ; u = C xc + D[:,1] y
    urow = np.zeros(dim)
    urow[n : n + nc] = ss.c[0]
    urow += ss.d[0, 1] * yr
    # the motor applies u[n - ni]
    if ni == 0:
        um = urow
    else:
        um = np.zeros(dim)
        um[n + nc + ni - 1] = 1.0
    big[:n, :n] = plant.ad
    big[:n] += np.outer(plant.bd, um)
    big[n : n + nc, n : n + nc] = ss.a
    big[n : n + nc] += np.outer(ss.b[:, 1], yr)
    if ni:
        big[n + nc] = urow
        for i in range(1, ni):
            big[n + nc + i, n + nc + i - 1] = 1.0
    if no:
        row = np.zeros(dim)
        row[:n] = ck
        big[n + nc + ni] = row
        for i in range(1, no):
            big[n + nc + ni + i, n + nc + ni + i - 1] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(big))))
