"""Closed forms of sums over the harmonics ω_k = θ + k ω_s of a rational function.

The frequency-response operator of a sampled-data loop couples the baseband
frequency θ ∈ [0, π/T] with all its aliases ω_k = θ + k ω_s (ω_s = 2π/T).
Every quantity the passivity criterion needs is a sum

    S(θ) = pref(θ) · Σ_{k ∈ Z} F(ω_k) e^{j ω_k τ},        F = N(ω) / (ω^m Den(ω)),

of a rational function F (exact Gaussian-rational coefficients, decaying at
least like ω⁻², so the sum converges absolutely) with a delay phase (τ ∈ R).
With the partial fractions of F and, for τ = (M + φ)T, M integer, φ ∈ [0, 1],

    Σ_k e^{2πi k φ}/(x + k) = 2πi e^{−2πi x φ}/(1 − e^{−2πi x})       (0 < φ < 1)

(the Fourier series of e^{−2πi x t} on (0, 1); the same formula at φ = 0 and
φ = 1 because the residues of F sum to zero), each simple pole p of F adds

    r · jT e^{jθMT} e^{jpφT} / (1 − e^{−j(θ−p)T})                      (Im p > 0)
    r · (−jT) e^{jθ(M+1)T} e^{−jp(1−φ)T} / (1 − e^{j(θ−p)T})           (Im p < 0)

(two equal forms; each keeps its exponentials ≤ 1 in modulus). A pole at
ω = 0 (order m ≤ 2) is combined with the prefactor analytically where the two
cancel — the ZOH factors 1 − e^{∓jθT} against 1/ω, 1 − cos θT against 1/ω² —
so the result is smooth at θ = 0. These are the modified z-transforms of the
sampled responses; in terms of z = e^{jθT} they are rational in z with
coefficients e^{jpT}.

Poles and residues are computed in Arb (python-flint, 200 bits) from exact
polynomials and enclosed in float balls (:mod:`sea_design.numerics.balls`);
the sums are then evaluated for vectors of θ-balls (and optionally φ-balls).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import flint
import numpy as np

from ..errors import CertificationError
from ..numerics.balls import CBall, exp_i, from_acb, from_interval, polyval_rows
from ..numerics.interval import enclose_q
from .harmonic_kernels import d2_kernel, e_coefficients, e_kernel, sinc_half
from .harmonic_poly import (
    PREC,
    Factor,
    GPoly,
    PartialFractions,
    acb_poly_of,
    at_jw,
    by_identity,
    gabs2,
    gadd,
    gconj,
    gmul,
    partial_fractions,
)

__all__ = [
    "GPoly",
    "Factor",
    "at_jw",
    "gmul",
    "gadd",
    "gabs2",
    "gconj",
    "PoleGroup",
    "HarmonicSum",
    "harmonic_sum",
    "PartialFractions",
    "partial_fractions",
    "Prefactor",
    "PREC",
    "polyvals",
    "prefill_polyvals",
    "theta_cached",
]

Poly = flint.fmpq_poly
Prefactor = Literal["none", "hold-", "hold+", "cos"]


@dataclass(frozen=True, eq=False)
class PoleGroup:
    """Simple poles p (ω-plane, rad/s, shape (n, 1)) on one side of the real axis.

    ``upper``: Im p > 0, kernel 1/(1 − e^{−jθT} e^{jpT}); else Im p < 0, kernel
    e^{jθT}/(1 − e^{jθT} e^{−jpT}) (both |e^{±jpT}| < 1). Groups are shared by the
    sums with the same denominator factor, so one kernel evaluation serves all.
    """

    poles: CBall
    upper: bool
    period: float

    @property
    def e(self) -> CBall:
        """e^{±jpT} (balls; computed on first use: float-only groups never need it)."""
        e = self.__dict__.get("_e")
        if e is None:
            t = self.period
            e = exp_i(self.poles * (t if self.upper else -t))
            object.__setattr__(self, "_e", e)
        return e

    def kernel(self, w: CBall, z: CBall) -> CBall:
        """(n, N) balls of the kernel at the θ-balls (w = e^{−jθT}, z = e^{jθT})."""
        if self.upper:
            return (1.0 - w.reshape(1, -1) * self.e).inv()
        return (1.0 - z.reshape(1, -1) * self.e).inv() * z.reshape(1, -1)

    def consts(self, res: CBall, phi: CBall | float) -> CBall:
        """Residue × jT e^{jpφT} (upper) or × (−jT) e^{−jp(1−φ)T} (lower)."""
        t = self.period
        if self.upper:
            return res * exp_i(self.poles * (phi * t)) * (1j * t)
        return res * exp_i(self.poles * ((1.0 - phi) * (-t))) * (-1j * t)


def theta_cached(cache: dict, key: tuple, make):
    """``cache[key]``, made by ``make()`` the first time (values at the cache's θ-balls)."""
    v = cache.get(key)
    if v is None:
        v = cache[key] = make()
    return v


def polyvals(cache: dict, polys: list, x, tag: str) -> list:
    """The coefficient balls ``polys`` evaluated at ``x`` (θ or w, named by ``tag``) through
    ``cache``: the ones not there yet in one :func:`polyval_rows` pass."""
    keys = [("pv", tag, id(p)) for p in polys]
    miss = [p for p, k in zip(polys, keys) if k not in cache]
    if miss:
        for p, v in zip(miss, polyval_rows(miss, x)):
            cache[("pv", tag, id(p))] = (p, v)  # p kept: its id stays unique
    return [cache[k][1] for k in keys]


def prefill_polyvals(cache: dict, theta, at_theta, at_w) -> None:
    """The polynomials of ``term0`` (at θ) of the sums ``at_theta`` and of ``rational_at``
    (at w = ``cache["w"]``) of the sums ``at_w``, each set in one pass."""
    ps = [q for hs in at_theta if hs is not None and hs.direct is not None for q in hs.direct[:2]]
    polyvals(cache, ps, theta, "theta")
    rs = []
    for hs in at_w:
        if hs is not None and hs.rational is not None:
            rs += hs.rational_parts[1:]
    polyvals(cache, rs, cache["w"], "w")


_GROUPS: dict = {}


def _group(key, poles: list, upper: bool, period: float) -> PoleGroup:
    k = (key, upper, period)
    g = _GROUPS.get(k)
    if g is None:
        if len(_GROUPS) > 512:
            _GROUPS.clear()
        g = PoleGroup(from_acb(poles).reshape(-1, 1), upper, period)
        _GROUPS[k] = g
    return g


@dataclass(frozen=True, eq=False)
class HarmonicSum:
    """S(θ) = pref(θ) Σ_k F(ω_k) e^{jω_kτ} in closed form (see the module docstring).

    Attributes
    ----------
    period : float
        T, s (an exact float).
    groups : tuple of (PoleGroup, CBall)
        Pole groups with the residues of F at them (shape (n, 1)).
    c1, c2 : CBall
        Laurent coefficients of F at ω = 0 (of 1/ω and 1/ω²).
    order0 : int
        Order of the pole at ω = 0 (0, 1 or 2).
    shift : int
        M in τ = (M + φ)T.
    phi : CBall or None
        An enclosure of φ for a fixed τ; None: supplied per evaluation.
    pref : str
        "none", "hold-" (1 − e^{−jθT}), "hold+" (1 − e^{jθT}) or "cos" (1 − cos θT).
    rational : tuple or None
        (e, N, D) of S = w^e N(w)/D(w), w = e^{−jθT}, for a fixed delay: the
        well-conditioned form at high θ (:meth:`rational_at`); built on first use
        (:attr:`rational_parts`).
    direct : tuple or None
        (N, Den, τ) ball coefficients of F = N/(ω^m Den) and the delay ball, for
        the k = 0 term (:meth:`term0`).
    ecoef : CBall or None
        a_n = B_n(φ)(−j)ⁿ/n!, n = 1…, of E_φ(y) = Σ_{k≠0} e^{2πikφ}/(y + 2πk)
        (:meth:`rest`).
    """

    period: float
    groups: tuple
    c1: CBall
    c2: CBall
    order0: int
    shift: int
    phi: CBall | None
    pref: str
    rational: tuple | _LazyRational | None = None
    direct: tuple | None = None
    ecoef: CBall | None = None

    @property
    def _consts(self) -> tuple:
        """The pole constants at the fixed φ (balls; computed on first use)."""
        c = self.__dict__.get("_consts_v")
        if c is None:
            assert self.phi is not None
            c = tuple(g.consts(r, self.phi) for g, r in self.groups)
            object.__setattr__(self, "_consts_v", c)
        return c

    def __call__(self, theta: CBall, phi: CBall | None = None, cache: dict | None = None) -> CBall:
        """Enclosures of S at the θ-balls (rad/s, 1-D).

        ``phi``: balls in [0, 1] (per θ or one) when τ is not fixed; ``cache``: a
        dict shared by the sums evaluated at the same θ-balls (kernels, e^{∓jθT}).
        """
        t = self.period
        n = theta.mid.shape[0]
        cache = {} if cache is None else cache
        if "w" not in cache:
            cache["w"] = exp_i(theta * (-t))
            cache["z"] = cache["w"].conj()
        w, z = cache["w"], cache["z"]
        if phi is not None:
            ph = phi.reshape(1, -1) if phi.mid.size > 1 else phi
            consts = tuple(g.consts(r, ph) for g, r in self.groups)
        elif self.phi is not None:
            consts = self._consts
        else:
            raise ValueError("this sum needs phi")
        acc = CBall.exact(np.zeros(n, dtype=complex))
        for (g, _), c in zip(self.groups, consts):
            kern = cache.get(id(g))
            if kern is None:
                kern = cache[id(g)] = g.kernel(w, z)
            acc = acc + (c * kern).sum(0)
        key = ("lead", self.shift)
        lead = cache.get(key)
        if lead is None:
            lead = cache[key] = exp_i(theta * t * float(self.shift))  # e^{jθMT}
        acc = acc * lead
        if self.pref == "hold-":
            acc = acc * (1.0 - w)
        elif self.pref == "hold+":
            acc = acc * (1.0 - z)
        elif self.pref == "cos":
            acc = acc * ((1.0 - w).abs2() * 0.5)
        return acc + self._zero_terms(w, z, lead, n)

    @property
    def rational_parts(self) -> tuple:
        """(e, N, D) of the rational form (built in Arb on first use: only the high band
        needs it)."""
        r = self.rational
        if isinstance(r, _LazyRational):
            r = r.build()
            object.__setattr__(self, "rational", r)
        assert r is not None
        return r

    def rational_at(self, theta, cache: dict | None = None):
        """S(θ) from the rational form w^e N(w)/D(w) (balls or Taylor models in θ)."""
        if self.rational is None:
            raise ValueError("no rational form (variable delay)")
        e, nb, db = self.rational_parts
        cache = {} if cache is None else cache
        if "w" not in cache:
            cache["w"] = exp_i(theta * (-self.period))
            cache["z"] = cache["w"].conj()
        w = cache["w"]
        n, d = polyvals(cache, [nb, db], w, "w")
        val = n / d
        if e:
            val = val * exp_i(theta * (-self.period) * float(e))
        return val

    def _pref_over(self, theta, w, z, cache: dict | None = None):
        """pref(θ)/θ^m (m = order0), smooth at θ = 0 where the two cancel (``cache``: the
        sinc and the half-period phases, shared by the sums and the hold at these θ)."""
        t = self.period
        cache = {} if cache is None else cache
        m, pref = self.order0, self.pref
        if m == 0:
            return {
                "none": None,
                "hold-": 1.0 - w,
                "hold+": 1.0 - z,
                "cos": (1.0 - w).abs2() * 0.5,
            }[pref]
        s = theta_cached(cache, ("sinc", t), lambda: sinc_half(theta, t))
        if m == 1 and pref == "hold-":
            half = theta_cached(cache, ("half-", t), lambda: exp_i(theta * (-0.5 * t)))
            return half * s * (1j * t)
        if m == 1 and pref == "hold+":
            half = theta_cached(cache, ("half+", t), lambda: exp_i(theta * (0.5 * t)))
            return half * s * (-1j * t)
        if pref == "cos":
            sq = s * s * (0.5 * t * t)
            return sq * theta if m == 1 else sq
        pw = theta if m == 1 else theta * theta
        base = {"none": 1.0, "hold-": 1.0 - w, "hold+": 1.0 - z}[pref]
        return pw.inv() * base

    def term0(self, theta, cache: dict | None = None):
        """The k = 0 term pref(θ) F(θ) e^{jθτ} (balls or Taylor models, θ ≥ 0)."""
        if self.direct is None:
            raise ValueError("no direct form")
        nb, db, tau = self.direct
        cache = {} if cache is None else cache
        if "w" not in cache:
            cache["w"] = exp_i(theta * (-self.period))
            cache["z"] = cache["w"].conj()
        n, d = polyvals(cache, [nb, db], theta, "theta")
        val = n / d
        if tau is not None and not (tau.mid == 0 and tau.rad == 0):
            val = val * exp_i(theta * tau)
        pre = self._pref_over(theta, cache["w"], cache["z"], cache)
        return val if pre is None else val * pre

    def rest(self, theta, cache: dict | None = None):
        """Σ_{k≠0} (the sum without its k = 0 term), from the kernels E_φ (fixed delay)."""
        if self.ecoef is None or self.direct is None:
            raise ValueError("no rest form (variable delay)")
        t = self.period
        tau = self.direct[2]
        cache = {} if cache is None else cache
        if "w" not in cache:
            cache["w"] = exp_i(theta * (-t))
            cache["z"] = cache["w"].conj()
        w, z = cache["w"], cache["z"]
        phi = self.phi
        pkey = float(phi.mid.real) if phi is not None else 0.0
        n = theta.mid.shape[0]
        acc = CBall.exact(np.zeros(n, dtype=complex))
        for g, r in self.groups:
            key: tuple = ("E", id(g), pkey)  # shared by the sums with the same poles and phase
            ker = cache.get(key)
            if ker is None:
                y = (theta.reshape(1, -1) - g.poles) * t
                ker = cache[key] = e_kernel(y, self.ecoef, phi)
            acc = acc + (r * ker).sum(0)
        if self.order0 >= 1:
            key = ("E0", pkey)
            ker = cache.get(key)
            if ker is None:
                ker = cache[key] = e_kernel(theta * t, self.ecoef, phi)
            acc = acc + ker * self.c1
        acc = acc * t
        if tau is not None and not (tau.mid == 0 and tau.rad == 0):
            acc = acc * exp_i(theta * tau)
        if self.order0 == 2:
            acc = acc + d2_kernel(theta * t) * self.c2 * (t * t)
        pre = {"none": None, "hold-": 1.0 - w, "hold+": 1.0 - z, "cos": (1.0 - w).abs2() * 0.5}[
            self.pref
        ]
        return acc if pre is None else acc * pre

    def _zero_terms(self, w: CBall, z: CBall, lead: CBall, n: int) -> CBall:
        t = self.period
        out = CBall.exact(np.zeros(n, dtype=complex))
        if self.order0 >= 1:
            c1 = self.c1 * (1j * t)
            if self.pref == "hold-":
                out = out + lead * c1
            elif self.pref == "hold+":
                out = out - lead * z * c1
            elif self.pref == "cos":
                out = out + lead * (1.0 - z) * c1 * 0.5
            else:
                out = out + lead / (1.0 - w) * c1
        if self.order0 == 2:
            c2 = self.c2 * t * t
            if self.pref == "cos":
                out = out + c2 * 0.5
            else:
                s2 = (1.0 - w).abs2().inv()  # Σ 1/ω_k² = T²/|1 − e^{−jθT}|²
                pre = {"none": CBall.exact(np.ones(n)), "hold-": 1.0 - w, "hold+": 1.0 - z}
                out = out + s2 * pre[self.pref] * c2
        return out

    def values(self, theta: np.ndarray, phi: float | None = None) -> np.ndarray:
        """Float values at real θ (rad/s): the same formulas on the midpoints (estimates)."""
        t = self.period
        th = np.asarray(theta, dtype=float)
        ph = float(np.ravel(self.phi.mid.real)[0]) if phi is None and self.phi is not None else phi
        if ph is None:
            raise ValueError("this sum needs phi")
        w, z, one_cos, leads = _float_theta(th, t)
        acc = np.zeros(th.shape, dtype=complex)
        for g, r in self.groups:
            p, rr = g.poles.mid, r.mid
            if g.upper:
                acc = acc + np.sum(
                    rr * np.exp(1j * p * ph * t) * (1j * t) / (1.0 - w * np.exp(1j * p * t)), 0
                )
            else:
                acc = acc + z * np.sum(
                    rr
                    * np.exp(-1j * p * (1.0 - ph) * t)
                    * (-1j * t)
                    / (1.0 - z * np.exp(-1j * p * t)),
                    0,
                )
        lead = leads.get(self.shift)
        if lead is None:
            lead = leads[self.shift] = np.exp(1j * th * t * self.shift)
        pref: dict[str, Any] = {"none": 1.0, "hold-": 1.0 - w, "hold+": 1.0 - z, "cos": one_cos}
        acc = acc * lead * pref[self.pref]
        c1 = complex(np.ravel(self.c1.mid)[0]) * 1j * t
        c2 = complex(np.ravel(self.c2.mid)[0]) * t * t
        pre: Any = pref[self.pref]
        if self.order0 >= 1:
            if self.pref == "hold-":
                acc = acc + c1 * lead
            elif self.pref == "hold+":
                acc = acc - c1 * lead * z
            elif self.pref == "cos":
                acc = acc + c1 * lead * (1.0 - z) * 0.5
            else:
                acc = acc + c1 * lead / (1.0 - w)
        if self.order0 == 2:
            if self.pref == "cos":
                acc = acc + 0.5 * c2
            else:
                acc = acc + c2 / np.abs(1.0 - w) ** 2 * pre
        return acc


_FTHETA: dict = {}


def _float_theta(th: np.ndarray, t: float) -> tuple:
    """(e^{−jθT}, e^{jθT}, 1 − cos θT, {M: e^{jθMT}}) of a float θ grid (cached: a search
    evaluates many sums on the same grid; the grid is kept, so its id stays unique)."""
    key = (id(th), t)
    hit = _FTHETA.get(key)
    if hit is None or hit[0] is not th:
        if len(_FTHETA) > 16:
            _FTHETA.clear()
        w = np.exp(-1j * th * t)
        hit = _FTHETA[key] = (th, w, np.conj(w), 1.0 - np.cos(th * t), {})
    return hit[1:]


def harmonic_sum(
    num: GPoly,
    factors: Sequence[Factor],
    period: flint.fmpq,
    tau: flint.fmpq | None,
    pref: Prefactor = "none",
    *,
    scale: complex = 1.0,
    shift: int | None = None,
) -> HarmonicSum:
    """Prepare the closed form of pref(θ) Σ_k N(ω_k)/Den(ω_k) e^{jω_kτ}, Den = Π factors.

    Parameters
    ----------
    num : GPoly
        N(ω), exact.
    factors : sequence
        ("w", p): p(ω); ("s", p, σ): p(σ j ω), p an exact real polynomial (lowest
        degree first). Zero roots are split off as the pole at ω = 0.
    period : fmpq
        T, s (an exact float).
    tau : fmpq or None
        The delay of the phase factor, s; None: τ varies (give ``shift`` = M and
        pass φ to the evaluation).
    pref : {"none", "hold-", "hold+", "cos"}
    scale : complex
        Constant factor (exact; applied to the residues in Arb).
    shift : int, optional
        M for a variable τ.

    Raises
    ------
    CertificationError
        Multiple or coincident poles, a pole of order > 2 at 0 (or of order 2
        with a delay), or a decay slower than ω⁻².
    """
    old = flint.ctx.prec
    flint.ctx.prec = PREC
    try:
        pf = partial_fractions(num, factors)
        if pf.order0 == 2 and tau is not None and tau != 0:
            raise CertificationError("a double pole at omega = 0 with a delay is not supported")
        phi: CBall | None
        if tau is None:
            if shift is None:
                raise ValueError("a variable delay needs shift")
            m_shift, phi, ecoef = int(shift), None, None
        else:
            m_shift, phq, phi, ecoef, tau_ball = _phase(tau, period)
        sc = flint.acb(scale)
        t = float(period)
        groups = []
        for key, ps, rs in pf.blocks:
            for upper in (True, False):
                idx = [i for i, p in enumerate(ps) if (p.imag > 0 if upper else p.imag < 0)]
                if idx:
                    g = _group(key, [ps[i] for i in idx], upper, t)
                    groups.append((g, from_acb([rs[i] * sc for i in idx]).reshape(-1, 1)))
            if any(not (p.imag > 0 or p.imag < 0) for p in ps):
                raise CertificationError("a pole of a harmonic sum on the real axis")
        c1b, c2b = from_acb([pf.c1 * sc]), from_acb([pf.c2 * sc])
        rational = direct = None
        if tau is not None:
            rational = _LazyRational(pf, sc, period, phq, m_shift, pref)
            assert pf.num is not None and pf.den is not None and pf.const is not None
            nb = by_identity(_NUM_BALLS, pf.num, _cpoly_ball, PREC)  # N: the same at every B
            db = _cpoly_ball(pf.den, pf.const / sc)
            direct = (nb, db, tau_ball)
    finally:
        flint.ctx.prec = old
    return HarmonicSum(
        t, tuple(groups), c1b, c2b, pf.order0, m_shift, phi, pref, rational, direct, ecoef
    )


_PHASES: dict = {}
_NUM_BALLS: dict = {}


def _phase(tau: flint.fmpq, period: flint.fmpq) -> tuple:
    """(M, φ, φ as a ball, the E_φ coefficients, τ as a ball) of τ/T = M + φ, 0 ≤ φ < 1
    (cached per exact τ and T: every damping B's sums have the same delay)."""
    key = (int(tau.p), int(tau.q), int(period.p), int(period.q))
    hit = _PHASES.get(key)
    if hit is None:
        x = tau / period
        m_shift = int(x.floor())
        phq = x - m_shift
        lo, hi = enclose_q(phq)
        tlo, thi = enclose_q(tau)
        hit = (m_shift, phq, from_interval(lo, hi), e_coefficients(phq), from_interval(tlo, thi))
        if len(_PHASES) > 256:
            _PHASES.clear()
        _PHASES[key] = hit
    return hit


def _cpoly_ball(g: GPoly, scale: flint.acb | None = None) -> CBall:
    """Ball coefficients of a Gaussian polynomial (times an Arb scale)."""
    p = acb_poly_of(g)
    if scale is not None:
        p = p * scale
    return from_acb(p.coeffs() or [flint.acb(0)])


class _LazyRational:
    """The arguments of :func:`_rational_form`, built when first needed (at PREC)."""

    __slots__ = ("args",)

    def __init__(self, *args) -> None:
        self.args = args

    def build(self) -> tuple:
        old = flint.ctx.prec
        flint.ctx.prec = PREC
        try:
            return _rational_form(*self.args)
        finally:
            flint.ctx.prec = old


def _rational_form(pf, sc, period, phi, shift: int, pref: str):
    """S(w) = w^e N(w)/D(w) (w = e^{−jθT}) of a fixed-delay sum, built in Arb.

    Every pole term is r jT e^{jpφT}/(1 − w e^{jpT}) (both forms of the module
    docstring are this expression); the prefactors are Laurent polynomials in w.
    At high θ the pole sum cancels many digits (F decays fast while its pole
    terms do not), this form does not.
    """
    one = flint.acb_poly([1])
    wp = flint.acb_poly([0, 1])
    t = flint.arb(period)
    ph = flint.arb(phi)
    j = flint.acb(0, 1)
    qs = [(j * p * t).exp() for p in pf.poles]
    cs = [r * sc * j * t * (j * p * ph * t).exp() for p, r in zip(pf.poles, pf.residues)]
    facs = [one - wp * q for q in qs]
    bp = one
    for f in facs:
        bp = bp * f
    ap = flint.acb_poly([0])
    for i, c in enumerate(cs):
        part = flint.acb_poly([c])
        for k, f in enumerate(facs):
            if k != i:
                part = part * f
        ap = ap + part
    omw = one - wp  # 1 - w
    o0 = pf.order0
    k = 0
    if o0 >= 1 and pref == "none":
        k = 1
    if o0 == 2:
        k = 2 if pref in ("none", "hold-") else max(k, 1 if pref == "hold+" else 0)
    den = bp * omw**k
    # terms as (exponent e, numerator over den): value = w^e * num / den
    terms = []
    pa = ap * omw**k
    pref_num = {"none": (0, one), "hold-": (0, omw), "hold+": (-1, wp - one)}
    if pref == "cos":
        e0, pn = -1, -(omw * omw) * flint.acb(flint.arb(1) / 2)
    else:
        e0, pn = pref_num[pref]
    terms.append((-shift + e0, pa * pn))
    c1 = pf.c1 * sc * j * t
    c2 = pf.c2 * sc * t * t
    if o0 >= 1:
        if pref == "hold-":
            terms.append((-shift, bp * omw**k * c1))
        elif pref == "hold+":
            terms.append((-shift - 1, -(bp * omw**k) * c1))
        elif pref == "cos":
            terms.append((-shift - 1, bp * omw**k * (wp - one) * (c1 / 2)))
        else:
            terms.append((-shift, bp * omw ** (k - 1) * c1))
    if o0 == 2:
        if pref == "cos":
            terms.append((0, bp * omw**k * (c2 / 2)))
        elif pref == "none":
            terms.append((1, -(bp * omw ** (k - 2)) * c2))
        elif pref == "hold-":
            terms.append((1, -(bp * omw ** (k - 1)) * c2))
        else:
            terms.append((0, bp * omw ** (k - 1) * c2))
    e = min(te for te, _ in terms)
    num = flint.acb_poly([0])
    for te, tn in terms:
        num = num + tn * flint.acb_poly([0] * (te - e) + [1])
    nb = from_acb(num.coeffs()) if num.degree() >= 0 else CBall.exact(np.zeros(1))
    db = from_acb(den.coeffs())
    return (e, nb, db)
