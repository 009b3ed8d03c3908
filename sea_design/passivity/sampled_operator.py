"""The frequency-response operator of a sampled port and its passivity criterion.

Lifting (Yamamoto & Khargonekar 1996; Fardad & Bamieh, IEEE TAC 54(3), 2009)
turns the sampled-data loop of a :class:`~.sampled_port.SampledPort` into a
multiplication operator: at each baseband frequency θ ∈ [0, π/T] the input
components V_k at the aliases ω_k = θ + k ω_s map to the outputs

    F̂ = Ĝ(θ) V̂,    Ĝ(θ) = diag(Z_p(jω_k)) − κ(θ) a bᵀ,

    a_k = P(jω_k) H(jω_k) e^{−jω_k T_i},   H(jω) = (1 − e^{−jωT})/(jω)   (ZOH)
    b_k = M(jω_k) e^{−jω_k T_o} / T                                       (sampler)
    κ = K_y/(1 + P_d K_y),   P_d(θ) = (1/T) Σ_k P_y H e^{−jω_k T_d}  (the sampled plant)

(derivation in ``docs/sampled_passivity.md``). The loop (with an environment
damper B in parallel) is passive iff the closed loop is stable and
M(θ) = Ĝ + Ĝ* + 2B·I ⪰ 0 for every θ. M = Δ − W C W* with Δ = diag(d_k),
d_k = 2(Re Z_p(jω_k) + B), W = [a, b̄], C = [[0, κ], [κ̄, 0]]. For B > 0,
Δ^{−1/2} W has square-summable columns, and I − (rank 2) ⪰ 0 reduces to a
2 × 2 determinant: with the Gram sums

    g_aa = Σ |a_k|²/d_k,   g_bb = Σ |b_k|²/d_k,   g_ab = Σ conj(a_k b_k)/d_k,

    M(θ) ⪰ 0  ⇔  f(θ) = |1 − κ conj(g_ab)|² − |κ|² g_aa g_bb ≥ 0

(necessary and sufficient: the nonzero eigenvalues of W C W* relative to Δ
are those of C Γ, Γ the Gram matrix, one ≤ 0 and one ≥ 0; f = det(I − CΓ)).
Only the total delay T_d = T_i + T_o enters (moving delay from input to
output is the unitary similarity diag(e^{−jω_k δ})). The sums are the closed
forms of :mod:`.harmonic`; every quantity is enclosed in float balls.

For B = 0 and a plant with Re Z_p → 0 faster than |M|² (the SEA: ω⁻⁴ against
ω⁻²), g_bb = ∞: a load vibration near an alias of the baseband is almost
lossless at the port but is sampled undiminished, so *no* controller with
κ ≠ 0 is passive; :meth:`SampledOperator.minor` exhibits the proof as a 2 × 2
principal minor of M(θ) on the harmonics {0, K} that is proven negative.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import flint
import numpy as np

from ..errors import CertificationError
from ..numerics.balls import CBall, CJet, ball, exp_i, from_interval, quiet
from ..numerics.exact import q as qx
from ..numerics.interval import enclose_q
from .harmonic import (
    HarmonicSum,
    at_jw,
    gabs2,
    gmul,
    harmonic_sum,
    polyvals,
    prefill_polyvals,
    theta_cached,
)
from .harmonic_float import harmonic_sum_float
from .harmonic_kernels import SINC_MAX, prefill_e_kernels, sinc_half
from .harmonic_poly import by_identity
from .sampled_port import DobKy, RationalKy, SampledPort, StackedKy, _cpoly, poly_ball
from .sampled_stability import Stability, operator_stability, schur_cohn, spectral_radius_of

__all__ = ["SampledOperator", "Stability", "schur_cohn", "GramSums", "poly_ball", "theta_cells"]

Poly = flint.fmpq_poly
_S = Poly([0, 1])


@dataclass(frozen=True, eq=False)
class GramSums:
    """g_aa, g_bb, g_ab at one environment damping B (closed forms)."""

    damping: float
    aa: HarmonicSum
    bb: HarmonicSum
    ab: HarmonicSum


@dataclass(eq=False)
class SampledOperator:
    """Ĝ(θ) of a :class:`SampledPort`, evaluated on θ-balls (see the module docstring).

    Parameters
    ----------
    port : SampledPort
    variable_delay : int, optional
        N: prepare for total delays T_d = (N + φ) T, φ ∈ [0, 1] given per
        evaluation as balls (delay margins); default: the port's fixed delay.
    """

    port: SampledPort
    variable_delay: int | None = None
    _gram: dict = field(default_factory=dict, repr=False)
    _switch: dict = field(default_factory=dict, repr=False)
    _float_loop: dict = field(default_factory=dict, repr=False)
    _stack_keys: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        p = self.port
        self.T = p.period
        self.t = float(self.T)
        self.nz_j, self.d_j = at_jw(p.n_z), at_jw(p.d)
        self.np_j, self.nm_j, self.dy_j = at_jw(p.n_p), at_jw(p.n_m), at_jw(p.d_y)
        self.re_zd = self.nz_j[0] * self.d_j[0] + self.nz_j[1] * self.d_j[1]  # Re(n_z conj d)
        self.d2 = gabs2(self.d_j)
        self.td = qx(p.total_delay) if self.variable_delay is None else None
        # the band: [0, π/T], except when the measurement integrates the port velocity
        # (M has a pole at 0, e.g. a position sensor): Ĝ is singular at θ = 0
        top = float(np.pi / self.t)
        singular = p.d_y.degree() >= 0 and p.d_y.coeffs()[0] == 0
        self.band = (1e-3 * top if singular else 0.0, top)
        # the port measures its own output (M = Z_p, P_y = P): Ĝ_00 has a product form
        self.self_measured = (p.n_m == p.n_z) and (p.d_y == p.d) and (p.n_py == p.n_p)
        dy2 = gabs2(self.dy_j)
        g = self.d2.gcd(dy2)
        self.dy2_red = _exact_div(dy2, g)
        self.num_bb = gabs2(self.nm_j) * _exact_div(self.d2, g) * (1 / (2 * self.T * self.T))
        t_over = 1 / self.T
        # P_d = (1 - w)/T Σ_k P_y(jω_k) e^{-jω_k T_d}/(jω_k)
        if p.n_py.degree() < 0:
            self.pd: HarmonicSum | None = None
        else:
            self.pd = harmonic_sum(
                (at_jw(p.n_py)[0] * t_over, at_jw(p.n_py)[1] * t_over),
                [("s", _S, 1), ("s", p.d_y, 1)],
                self.T,
                None if self.td is None else -self.td,
                "hold-",
                shift=None if self.variable_delay is None else -self.variable_delay - 1,
            )
        self.z_num, self.z_den = _cpoly(self.nz_j), _cpoly(self.d_j)
        self.p_num = _cpoly(self.np_j)
        self.m_num, self.m_den = _cpoly(self.nm_j), _cpoly(self.dy_j)
        self.m_is_zp = (p.n_m == p.n_z) and (p.d_y == p.d)
        self._port_polys = [self.z_den, self.z_num, self.p_num]
        if not self.m_is_zp:
            self._port_polys += [self.m_num, self.m_den]

    @property
    def controller(self) -> RationalKy | DobKy | StackedKy:
        """The K_y the ball evaluations use (the port's; a stack's: one per θ-ball)."""
        return self.port.controller

    # -- the B-independent parts ------------------------------------------------------
    def _phi_pd(self, phi: CBall | None) -> CBall | None:
        return None if phi is None else 1.0 - phi  # −T_d/T = −N−1 + (1 − φ)

    @staticmethod
    def _eval(hs: HarmonicSum, theta, phi, cache: dict | None, high: bool):
        if high and phi is None and hs.rational is not None:
            return hs.rational_at(theta, cache)
        return hs(theta, phi, cache)

    def sampled_plant(self, theta, phi=None, high: bool = False):
        """P_d(e^{jθT}), the sampled plant with the total delay (``high``: rational form)."""
        if self.pd is None:
            return CBall.exact(np.zeros(theta.mid.shape, dtype=complex))
        return self._eval(self.pd, theta, self._phi_pd(phi), None, high)

    def kappa(self, theta, phi=None, beta: CBall | None = None, high: bool = False):
        """κ = K_y/(1 + P_d K_y) = N/(D + P_d N) at e^{jθT}, K_y = N/D as the controller
        evaluates it; ``beta`` (a ball) overrides the DOB's β = α L."""
        w = exp_i(theta * (-self.t))
        nk, dk = self.controller.evaluate(w, beta)
        return nk / (dk + self.sampled_plant(theta, phi, high) * nk)

    def switch_frequency(self, damping: float) -> float:
        """θ above which the rational forms are used: max(4 |p|_max, 0.3 π/T) ≤ π/T, rad/s
        (per damping, computed once: each round of a band proof asks)."""
        memo = self._switch
        hit = memo.get(damping)
        if hit is None:
            gs = self.gram(damping)
            mods = [0.0]
            for hs in (gs.aa, gs.bb, gs.ab) + ((self.pd,) if self.pd is not None else ()):
                for g, _ in hs.groups:
                    mods.append(float(np.max(np.abs(g.poles.mid))))
            hit = memo[damping] = min(max(4.0 * max(mods), 0.3 * np.pi / self.t), np.pi / self.t)
        return hit

    def port_values(self, omega: Any, cache: dict | None = None) -> tuple[Any, Any, Any]:
        """(Z_p, P, M) at jω (ω-balls; ``cache``: the polynomial values at these ω)."""
        vals = polyvals({} if cache is None else cache, self._port_polys, omega, "theta")
        zp = vals[1] / vals[0]
        pp = vals[2] / vals[0]
        if self.m_is_zp:  # M = Z_p (the SEA measures its port output): the same enclosure
            return zp, pp, zp
        return zp, pp, vals[3] / vals[4]

    def hold(self, omega, cache: dict | None = None):
        """H(jω)/T = (1 − e^{−jωT})/(jωT) (a ball or a Taylor model in ω ≥ 0).

        For 0 ≤ ω ≤ 4/T as e^{−jωT/2} sinc(ωT/2) (:func:`~.harmonic.sinc_half`);
        beyond, by the quotient. ``cache``: the sinc and the phase at these ω, shared
        with the sums (:meth:`~.harmonic.HarmonicSum.term0`).
        """
        rng = omega.range() if isinstance(omega, CJet) else omega
        base = (rng.real_hi * (0.5 * self.t) <= SINC_MAX) & (rng.mid.imag == 0)
        base &= rng.real_lo >= -1e-12  # sinc even; sinc'(x) <= |x|/3 is inside the margin
        if not np.all(base):
            if np.any(base):
                raise ValueError("hold: mixed near/far frequency balls")
            return (1.0 - exp_i(omega * (-self.t))) / (omega * (1j * self.t))
        c = {} if cache is None else cache
        t = self.t
        half = theta_cached(c, ("half-", t), lambda: exp_i(omega * (-0.5 * t)))
        return half * theta_cached(c, ("sinc", t), lambda: sinc_half(omega, t))

    def delay_phase(self, omega: Any, phi: CBall | None = None) -> Any:
        """e^{−jωT_d}."""
        if phi is None:
            assert self.td is not None
            lo, hi = _enclose(self.td)
            return exp_i(omega * from_interval(-hi, -lo))
        assert self.variable_delay is not None
        td = (phi + float(self.variable_delay)) * self.t
        return exp_i(omega * (-td))

    def first_harmonic(self, theta, phi: CBall | None = None, product: bool = True):
        """Ĝ_00(θ) = Z_p(jθ) − κ a_0 b_0: the apparent impedance a single sinusoid sees.

        For a self-measured port (the SEA: M = Z_p, P_y = P) in the product form
        Z_p (D + N P_d,r)/(D + N P_d) (no cancellation; P_d,r the aliases of P_d);
        ``product=False``: the direct form (cheaper; fine for point balls).
        """
        zp, pp, mm = self.port_values(theta)
        if product and phi is None and self.self_measured and self.pd is not None:
            high = theta.real_lo >= self.switch_frequency_plant()
            out = []
            for sel, h in ((~high, False), (high, True)):
                if np.any(sel):
                    th = theta[sel]
                    _, nk, dk, pdr, den = self.kappa_split(th, h)
                    out.append((sel, self.port_values(th)[0] * (dk + nk * pdr) / den))
            if len(out) == 1:
                return out[0][1]
            mid = np.zeros(theta.mid.shape, dtype=complex)
            rad = np.zeros(theta.mid.shape)
            for sel, v in out:
                mid[sel], rad[sel] = v.mid, v.rad
            return CBall(mid, rad)
        ab = pp * mm * self.hold(theta) * self.delay_phase(theta, phi)
        return zp - self.kappa(theta, phi) * ab

    def plant_float(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P_d, its k = 0 term) in float64 at real θ (estimates)."""
        th = np.asarray(theta, dtype=float)
        if self.pd is None:
            z = np.zeros(th.shape, dtype=complex)
            return z, z
        pd = self.pd.values(th)
        p = self.port
        s = 1j * th
        ev = self.poly_float
        hold = np.exp(-0.5j * th * self.t) * np.sinc(th * self.t / (2 * np.pi))
        p0 = ev(p.n_py, s) / ev(p.d_y, s) * hold * np.exp(-1j * th * float(self.td or 0))
        return pd, p0

    def poly_float(self, q: Poly, s: np.ndarray) -> np.ndarray:
        """q(s) in float64 (the coefficients converted once per polynomial of the port)."""
        c = by_identity(self.__dict__.setdefault("_fcoef", {}), q, _float_highest_first)
        return _horner(c, s)

    def _loop_float(self, th: np.ndarray) -> tuple[np.ndarray, ...]:
        """(N_K, D_K, P_d, its k = 0 term) in float64 at real θ: what κ and Ĝ_00 share,
        kept for the last few grids (the b* search asks both on one grid)."""
        memo = self._float_loop
        key = (th.size, float(th[0]), float(th[-1])) if th.size else (0,)
        hit = memo.get(key)
        if hit is not None and np.array_equal(hit[0], th):
            return hit[1]
        nk, dk = self.port.controller.evaluate_float(np.exp(-1j * th * self.t))
        vals = (nk, dk, *self.plant_float(th))
        if len(memo) >= 4:
            memo.clear()
        memo[key] = (th.copy(), vals)
        return vals

    def first_harmonic_float(self, theta: np.ndarray) -> np.ndarray:
        """Ĝ_00 in float64 at real θ (estimates; the product form for self-measured ports)."""
        th = np.asarray(theta, dtype=float)
        nk, dk, pd, p0 = self._loop_float(th)
        s = 1j * th
        p = self.port

        def ev(q: Poly) -> np.ndarray:
            return self.poly_float(q, s)

        zp = ev(p.n_z) / ev(p.d)
        if self.self_measured:
            return zp * (dk + nk * (pd - p0)) / (dk + nk * pd)
        w = np.exp(-1j * th * self.t)
        hold = np.where(th == 0, 1.0, (1 - w) / (1j * np.where(th == 0, 1.0, th) * self.t))
        ab = (
            ev(p.n_p)
            / ev(p.d)
            * ev(p.n_m)
            / ev(p.d_y)
            * hold
            * np.exp(-1j * th * float(self.td or 0))
        )
        return zp - nk / (dk + pd * nk) * ab

    def kappa_float(self, theta: np.ndarray) -> np.ndarray:
        """κ in float64 at real θ (estimates)."""
        nk, dk, pd, _ = self._loop_float(np.asarray(theta, dtype=float))
        return nk / (dk + pd * nk)

    def switch_frequency_plant(self) -> float:
        """θ above which the rational form of P_d is used, rad/s."""
        mods = [0.0]
        if self.pd is not None:
            for g, _ in self.pd.groups:
                mods.append(float(np.max(np.abs(g.poles.mid))))
        return min(max(4.0 * max(mods), 0.3 * np.pi / self.t), np.pi / self.t)

    def ab(self, theta: CBall, k: int, phi: CBall | None = None) -> tuple[CBall, CBall]:
        """(a_k, b_k) at ω_k = θ + k ω_s (the delay put on the output side)."""
        om = theta + (2.0 * np.pi / self.t) * k
        om = CBall(om.mid, om.rad + 4 * 2.0**-52 * np.abs(om.mid))  # rounding of k ω_s
        _, pp, mm = self.port_values(om)
        a = pp * self.hold(om) * self.t
        b = mm * self.delay_phase(om, phi) * (1.0 / self.t)
        return a, b

    # -- the Gram sums at a damping B ---------------------------------------------------
    def gram(self, damping: float) -> GramSums:
        """The closed forms of g_aa, g_bb, g_ab at environment damping B > 0 (cached)."""
        bq = qx(float(damping))
        key = (bq.p, bq.q)
        if key in self._gram:
            return self._gram[key]
        if not damping > 0:
            raise CertificationError("the Gram sums need B > 0")
        T = self.T
        rb = ("w", self.re_zd + bq * self.d2)  # R_B(ω) = Re(n_z conj d) + B |d|²
        n_aa, f_aa, n_bb, f_bb, n_ab, f_ab, _ = self._gram_parts()
        aa = harmonic_sum(n_aa, [f_aa, rb], T, qx(0), "cos")
        bb = harmonic_sum(n_bb, [f_bb, rb], T, qx(0))
        ab = harmonic_sum(n_ab, [*f_ab, rb], T, self.td, "hold+", shift=self.variable_delay)
        out = GramSums(float(damping), aa, bb, ab)
        self._gram[key] = out
        return out

    def _gram_parts(self) -> tuple:
        """The B-independent numerators and factors of :meth:`gram` and :meth:`gram_float`
        (built once: the same objects at every B, whose preparation
        :func:`~.harmonic_poly.partial_fractions` keeps)."""
        fp = self.__dict__.get("_fparts")
        if fp is None:
            p, T = self.port, self.T
            num_ab = gmul(gmul(at_jw(p.n_p, -1), at_jw(p.n_m, -1)), self.d_j)
            scale = 1 / (2 * T)
            fp = self._fparts = (
                (gabs2(self.np_j), Poly([])),
                ("w", Poly([0, 0, 1])),
                (self.num_bb, Poly([])),
                ("w", self.dy2_red),
                (num_ab[0] * scale, num_ab[1] * scale),
                (("s", _S, -1), ("s", p.d_y, -1)),
                self.td if self.td is not None else qx(0),
            )
        return fp

    def gram_float(self, damping: float) -> GramSums:
        """:meth:`gram` with float64 poles and residues (estimates; not enclosures)."""
        bq = qx(float(damping))
        rb = self.re_zd + bq * self.d2
        T = self.T
        n_aa, f_aa, n_bb, f_bb, n_ab, f_ab, td = self._gram_parts()
        aa = harmonic_sum_float(n_aa, [f_aa, ("w", rb)], T, qx(0), "cos")
        bb = harmonic_sum_float(n_bb, [f_bb, ("w", rb)], T, qx(0))
        ab = harmonic_sum_float(n_ab, [*f_ab, ("w", rb)], T, td, "hold+")
        return GramSums(float(damping), aa, bb, ab)

    def criterion_float(
        self, theta: np.ndarray, damping: float, kappa: np.ndarray, gs: GramSums | None = None
    ) -> np.ndarray:
        """Float f(θ) (estimate) given κ(θ) (float) at real θ."""
        gs = gs or self.gram_float(damping)
        gaa, gbb = gs.aa.values(theta).real, gs.bb.values(theta).real
        gab = gs.ab.values(theta)
        return np.abs(1.0 - kappa * np.conj(gab)) ** 2 - np.abs(kappa) ** 2 * gaa * gbb

    def criterion_full(self, theta, damping: float, phi=None, high: bool = False):
        """f(θ) = |1 − κ ḡ_ab|² − |κ|² g_aa g_bb from the full sums (any delay, φ-balls).

        f ≥ 0 ⇔ M(θ) ⪰ 0. Poorly conditioned where the k = 0 harmonic dominates
        Γ (its part cancels in det Γ); :meth:`criterion` avoids that.
        """
        gs = self.gram(damping)
        kap = self.kappa(theta, phi, high=high)
        cache: dict = {}
        gaa = self._eval(gs.aa, theta, None, cache, high).real()
        gbb = self._eval(gs.bb, theta, None, cache, high).real()
        gab = self._eval(gs.ab, theta, phi, cache, high)
        u = 1.0 - kap * gab.conj()
        return u.abs2() - kap.abs2() * gaa * gbb

    def _rests(self, hs: HarmonicSum, theta, cache: dict, high: bool):
        if high:
            return hs.rational_at(theta, cache) - hs.term0(theta, cache)
        return hs.rest(theta, cache)

    def theta_parts(self, theta) -> tuple:
        """The pieces of :meth:`criterion` that depend on θ alone (not on B, not on the
        form): (w = e^{−jθT}, N_K, D_K, Z_p, a_0, b_0, the k = 0 term of P_d or None).
        Elementwise in θ: the parts of a subset of balls are the subset of the parts."""
        w = exp_i(theta * (-self.t))
        nk, dk = self.controller.evaluate(w)
        cache: dict = {"w": w, "z": w.conj()}
        extra = [] if self.pd is None or self.pd.direct is None else list(self.pd.direct[:2])
        polyvals(cache, self._port_polys + extra, theta, "theta")  # P_d's k = 0 term's too
        zp, pp, mm = self.port_values(theta, cache)
        a0 = pp * self.hold(theta, cache) * self.t
        b0 = mm * self.delay_phase(theta) * (1.0 / self.t)
        p0 = None if self.pd is None else self.pd.term0(theta, cache)
        return w, nk, dk, zp, a0, b0, p0

    def kappa_split(
        self, theta, high: bool = False, parts: tuple | None = None, cache: dict | None = None
    ):
        """(κ, N, D, P_d,r, D + N P_d): κ with P_d = (k = 0 term) + (the aliases) P_d,r,
        or from the rational P_d when ``high`` (then P_d,r = P_d − k = 0 term).
        ``parts``: :meth:`theta_parts` at ``theta`` (computed when not given); ``cache``:
        the kernel cache of the sums at ``theta`` (shared with :meth:`criterion`)."""
        if parts is None:
            w = exp_i(theta * (-self.t))
            nk, dk = self.controller.evaluate(w)
            p0 = None
        else:
            w, nk, dk, _, _, _, p0 = parts
        if self.pd is None:
            zero = CBall.exact(np.zeros(theta.mid.shape, dtype=complex))
            return nk / dk, nk, dk, zero, dk
        if cache is None:
            cache = {"w": w, "z": w.conj()}
        if p0 is None:
            p0 = self.pd.term0(theta, cache)
        if high:
            pdv = self.pd.rational_at(theta, cache)
            pdr = pdv - p0
        else:
            pdr = self.pd.rest(theta, cache)
            pdv = p0 + pdr
        den = dk + pdv * nk
        return nk / den, nk, dk, pdr, den

    def criterion(
        self,
        theta,
        damping: float | np.ndarray,
        high: bool = False,
        parts: tuple | None = None,
        gram: GramSums | None = None,
    ):
        """φ(θ) = (d_0/2) f(θ), N·m·s/rad, with the k = 0 harmonic split off (fixed delay).

        With Γ = Γ_0 + Γ_r (Γ_0 = w_0 w_0*/d_0, w_0 = [ā_0, b_0]ᵀ, the baseband part), the matrix
        determinant lemma gives det Γ = det Γ_r + w_0* adj(Γ_r) w_0/d_0, so

            φ = Re Ĝ_00 + B − d_0 Re(κ ḡ_ab,r)
                − |κ|²/2 [|a_0|² g_bb,r + |b_0|² g_aa,r − 2 Re(g_ab,r a_0 b_0) + d_0 det Γ_r]

        (sums ",r" over k ≠ 0): the first-harmonic damping minus what aliasing
        costs. φ ≥ 0 ⇔ M(θ) ⪰ 0. ``high``: rational forms (above
        :meth:`switch_frequency`); ``parts``: :meth:`theta_parts` at ``theta``; ``gram``:
        the Gram sums at B (a stack's, with B per θ-ball; default :meth:`gram`).
        """
        gs = self.gram(float(damping)) if gram is None else gram
        if parts is None:
            parts = self.theta_parts(theta)
        w, _, _, zp, a0, b0, _ = parts
        cache: dict = {"w": w, "z": w.conj()}
        if high:  # the polynomials of the four sums, one pass at θ and one at w
            prefill_polyvals(cache, theta, (gs.aa, gs.bb, gs.ab), (gs.aa, gs.bb, gs.ab, self.pd))
        else:  # the E_φ kernels of the four sums, one call per phase
            prefill_e_kernels((gs.aa, gs.bb, gs.ab, self.pd), theta, self.t, cache)
        gaa = self._rests(gs.aa, theta, cache, high).real()
        gbb = self._rests(gs.bb, theta, cache, high).real()
        gab = self._rests(gs.ab, theta, cache, high)
        kap, nk, dk, pdr, den = self.kappa_split(theta, high, parts, cache)
        ab0 = a0 * b0
        re_z = zp.real() + damping
        d0 = re_z * 2.0
        if self.self_measured:
            # Ĝ_00 = Z_p (1 − κ P H e^{−jθT_d}/T) = Z_p (D + N P_d,r)/(D + N P_d): no cancellation
            g00 = zp * (dk + nk * pdr) / den
        else:
            g00 = zp - kap * ab0
        k2 = kap.abs2()
        det_r = gaa * gbb - gab.abs2()
        bracket = a0.abs2() * gbb + b0.abs2() * gaa - (gab * ab0).real() * 2.0 + d0 * det_r
        return g00.real() + damping - d0 * (kap * gab.conj()).real() - k2 * bracket * 0.5

    def criterion_box(
        self, a: np.ndarray, b: np.ndarray, damping: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(lower bound of f on [a_i, b_i], upper bound of f at the centres).

        The range is the mean-value form of a first-order Taylor model
        (:class:`~sea_design.numerics.balls.CJet`) propagated through the whole
        computation.
        """
        high = a >= self.switch_frequency(damping)
        lo, hi = np.empty(a.shape), np.empty(a.shape)
        with quiet():
            theta = theta_cells(a, b)
            parts = self.theta_parts(theta)  # once for both forms
            for sel, h in ((~high, False), (high, True)):
                if np.all(sel):
                    f = self.criterion(theta, damping, high=h, parts=parts)
                elif np.any(sel):
                    sub = tuple(None if x is None else x[sel] for x in parts)
                    f = self.criterion(theta[sel], damping, high=h, parts=sub)
                else:
                    continue
                lo[sel], hi[sel] = f.real_lo, f.v.real_hi
        return lo, hi

    def minor(self, theta: float, k: int, damping: float) -> tuple[float, float, float]:
        """Upper bounds of the 2 × 2 principal minor of M(θ) on the harmonics {0, k}.

        Returns (upper bound of M_00, upper bound of M_kk, upper bound of the
        determinant); any of them < 0 proves M(θ) is not ⪰ 0 (not passive).
        """
        th = ball(np.array([theta]), 0.0)
        kap = self.kappa(th)
        a0, b0 = self.ab(th, 0)
        ak, bk = self.ab(th, k)
        zp0 = self.port_values(th)[0]
        omk = th + (2.0 * np.pi / self.t) * k
        omk = CBall(omk.mid, omk.rad + 4 * 2.0**-52 * np.abs(omk.mid))
        zpk = self.port_values(omk)[0]
        m00 = (zp0 + damping) * 2.0 - (kap * a0 * b0) * 2.0
        mkk = (zpk + damping) * 2.0 - (kap * ak * bk) * 2.0
        m0k = -(kap * a0 * bk) - kap.conj() * b0.conj() * ak.conj()
        det = m00.real() * mkk.real() - m0k.abs2()
        return float(m00.real_hi[0]), float(mkk.real_hi[0]), float(det.real_hi[0])

    # -- stability -------------------------------------------------------------------------
    def stability(self, radius: bool = True) -> Stability:
        """Schur–Cohn test of χ(w) = D_Pd D_K + N_Pd N_K
        (:func:`.sampled_stability.operator_stability`; decided once per operator).
        ``radius=False``: the spectral radius may be NaN (not needed, not computed)."""
        st = self.__dict__.get("_stability")
        if st is None:
            st = self._stability = operator_stability(self, radius)
        if radius and math.isnan(st.spectral_radius) and "_chi_coeffs" in self.__dict__:
            st = self._stability = dataclasses.replace(st, spectral_radius=spectral_radius_of(self))
        return st


def _float_highest_first(q: Poly) -> np.ndarray:
    return np.array([float(c) for c in q.coeffs()] or [0.0])[::-1]


def _horner(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """np.polyval(c, x) (highest degree first) with the same operations in place: on the
    estimates' (grid × aliases) arrays, a temporary per step costs more than the step."""
    y = np.zeros(np.shape(x), dtype=np.result_type(c, x))
    for cv in c:
        y *= x
        y += cv
    return y


def theta_cells(a: np.ndarray, b: np.ndarray) -> CJet:
    """The frequency as a Taylor model on each interval [a_i, b_i] (rad/s): centre and a
    radius rounded outward, so that the model covers the interval's float ends."""
    c = 0.5 * (a + b)
    return CJet.variable(c, np.maximum(b - c, c - a) * (1.0 + 2.0**-50))


def _exact_div(a: Poly, b: Poly) -> Poly:
    qq, rr = divmod(a, b)
    if rr != 0:
        raise CertificationError("inexact polynomial division")
    return qq


def _enclose(x: flint.fmpq) -> tuple[float, float]:
    return enclose_q(x)
