"""Float estimates of the sampled criterion f(θ; B) on one θ grid at many dampings B.

The b* search (:mod:`.sampled_damping`) evaluates f(θ; B) =
|1 − κ ḡ_ab|² − |κ|² g_aa g_bb (:mod:`.sampled_operator`) on a fixed grid at 15–20
dampings. The closed forms (:meth:`~.sampled_operator.SampledOperator.gram_float`)
factor R_B = Re(n_z d̄) + B |d|² afresh for each B. Here the Gram sums are split:

    g(θ; B) = Σ_{|k| ≤ K} c_k/(2(r_k + B)) + (B_0/B) Σ_{|k| > K} c_k/(2(r_k + B_0)),

c_k the alias terms (|a_k|², |b_k|², conj(a_k b_k)) and r_k = Re Z_p(jω_k), tabulated
once on the grid; the remainder at |k| > K is the closed form at one reference damping
B_0 minus its first 2K + 1 terms, rescaled to B. The rescaling is exact up to a relative
O(r_k/B + r_k/B_0) (its error is Σ c_k r_k (B − B_0)/(2B(r_k + B)(r_k + B_0))), and r_k
decays fast (ω⁻⁴ for the SEA). K is the smallest of :data:`ALIAS_ORDERS` whose bound
ρ_K = max_θ |r_k| (k = ±(K + 1) and a few aliases further out) is ≤ :data:`TAIL_TOL`
times the least damping expected; a damping B with ρ_K > TAIL_TOL · B, or a port whose
Re Z_p does not decay, is evaluated by the closed forms. Against a direct alias sum the
estimate is within 1e-8 of the larger of |f| and the term it cancels, closer than the
float closed forms at small B, whose partial fractions lose digits there
(``tests/test_sampled_estimate.py``), at a fifth to an eighth of their cost. Estimates
only: they order the proofs, never decide them.
"""

from __future__ import annotations

import math

import numpy as np

from .sampled_operator import GramSums, SampledOperator

__all__ = ["ALIAS_ORDERS", "TAIL_TOL", "CriterionGrid"]

#: The explicit alias orders K tried, smallest first (2K + 1 terms per θ).
ALIAS_ORDERS = (4, 8, 16, 32)
#: max r_{±(K+1)}/B below which the remainder is rescaled rather than recomputed.
TAIL_TOL = 1e-10


class CriterionGrid:
    """f(θ; B) in float64 on a fixed real θ grid, for any damping B > 0 (estimates).

    Parameters
    ----------
    op : SampledOperator
        A port with a fixed delay.
    theta : ndarray
        The grid, rad/s (real, in the band).
    kappa : ndarray
        κ(θ) in float64 on the grid (:meth:`~.sampled_operator.SampledOperator.kappa_float`).
    damping_floor : float
        The least damping expected, N·m·s/rad: K is chosen for it; smaller ones fall back
        on the closed forms.
    reference : GramSums, optional
        Float closed forms of ``op`` at a reference damping B_0 (another grid's
        :attr:`reference`): the remainders are taken from them, not computed afresh at
        the first damping rescaled (when B_0 itself is rescaled and at most twice that
        damping: the remainder's rounding, rescaled by B_0/B, grows with it).
    decay_bounds : sequence of float, optional
        ρ_K of :data:`ALIAS_ORDERS` of a grid spanning this one (another grid's
        :attr:`decay_bounds`; its maxima bound this grid's): not computed again.
    """

    def __init__(
        self,
        op: SampledOperator,
        theta: np.ndarray,
        kappa: np.ndarray,
        damping_floor: float,
        reference: GramSums | None = None,
        decay_bounds: list[float] | None = None,
    ) -> None:
        self.op, self.theta, self.kappa = op, np.asarray(theta, dtype=float), kappa
        self.reference = reference  # the closed forms at B_0, once the first B is rescaled
        self._memo: dict[float, np.ndarray] = {}  # the b* search asks some B twice
        self._tails: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.order, self.decay = 0, math.inf  # no explicit aliases: closed forms only
        self.decay_bounds: list[float] = []
        if op.variable_delay is not None:
            return
        floor = max(float(damping_floor), 0.0)
        rhos = self.decay_bounds = decay_bounds or self._decay_bounds()
        for k, rho in zip(ALIAS_ORDERS, rhos):
            if rho <= TAIL_TOL * floor or k == ALIAS_ORDERS[-1]:
                self.order, self.decay = k, rho
                break
        if not math.isfinite(self.decay):
            self.order = 0
            return
        self._tables()

    def _decay_bounds(self) -> list[float]:
        """ρ_K of each of :data:`ALIAS_ORDERS`: max over the grid of |Re Z_p(jω_k)| at
        k = ±(K + 1) and further out (a rational Re Z_p decays monotonically once past its
        last mode; the far points catch a mode above K ω_s); inf when not finite. On every
        16th grid point and the last: past K ω_s, Re Z_p is smooth across a band's width
        (an estimate's guard, not a bound of a proof)."""
        op, p = self.op, self.op.port
        far = (1, -1, 2, -2, 8, -8, 64, -64)
        ks = np.array([m * (k + 1) for k in ALIAS_ORDERS for m in far], dtype=float)
        th = np.append(self.theta[::16], self.theta[-1:])
        s = 1j * (th[None, :] + (2.0 * np.pi / op.t) * ks[:, None])
        with np.errstate(all="ignore"):
            r = np.abs((op.poly_float(p.n_z, s) / op.poly_float(p.d, s)).real)
        r = r.reshape(len(ALIAS_ORDERS), -1)
        out = np.max(r, axis=1) if r.shape[1] else np.zeros(len(ALIAS_ORDERS))
        return [float(m) if math.isfinite(m) else math.inf for m in out]

    def _tables(self) -> None:
        """The alias terms c_k and r_k, (grid, 2K + 1) arrays."""
        op, p, t = self.op, self.op.port, self.op.t
        ks = np.arange(-self.order, self.order + 1)
        om = self.theta[:, None] + (2.0 * np.pi / t) * ks[None, :]
        s = 1j * om
        ev = op.poly_float
        d = ev(p.d, s)
        zp = ev(p.n_z, s) / d
        pp = ev(p.n_p, s) / d
        mm = zp if op.m_is_zp else ev(p.n_m, s) / ev(p.d_y, s)
        zero = om == 0.0
        # e^{-jω_k t} = e^{-jθt} and e^{-jω_k T_d} = e^{-jθT_d} e^{-j2πk T_d/t}: the
        # exponentials of one column and one row (ω_s t = 2π)
        th = self.theta[:, None]
        td = p.total_delay
        hold = np.where(zero, t, (1.0 - np.exp(-1j * t * th)) / (1j * np.where(zero, 1.0, om)))
        turns = np.exp(-2j * np.pi * np.remainder(ks * (td / t), 1.0))[None, :]
        a = pp * hold
        b = mm * (np.exp(-1j * td * th) * turns) / t
        self.r = zp.real
        c_ab = np.conj(a * b)
        # one (4, grid, 2K + 1) real table: c_aa, c_bb, Re c_ab, Im c_ab (one einsum a B)
        self._c = np.stack([np.abs(a) ** 2, np.abs(b) ** 2, c_ab.real, c_ab.imag])

    def _sums(self, inv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The explicit alias sums Σ_k c_k inv_k of g_aa, g_bb, g_ab on the grid."""
        s = np.einsum("mij,ij->mi", self._c, inv)
        return s[0], s[1], s[2] + 1j * s[3]

    def rescaled(self, damping: float) -> bool:
        """True when f at ``damping`` is the split form (else: the closed forms)."""
        return self.order > 0 and self.decay <= TAIL_TOL * damping

    def __call__(self, damping: float) -> np.ndarray:
        """f(θ; B) on the grid at B = ``damping`` > 0 (computed once per B)."""
        hit = self._memo.get(damping)
        if hit is None:
            hit = self._memo[damping] = self._evaluate(damping)
        return hit

    def _evaluate(self, damping: float) -> np.ndarray:
        op = self.op
        if not self.rescaled(damping):
            return op.criterion_float(self.theta, damping, self.kappa)
        if self._tails is None:  # B_0: the given reference, else the first B rescaled
            gs = self.reference
            # the remainder's rounding grows with B_0/B: a reference far above B is not used
            if gs is None or not self.rescaled(gs.damping) or gs.damping > 2.0 * damping:
                gs = self.reference = op.gram_float(damping)
            e_aa, e_bb, e_ab = self._sums(0.5 / (self.r + gs.damping))
            th = self.theta
            self._tails = (
                gs.aa.values(th).real - e_aa,
                gs.bb.values(th).real - e_bb,
                gs.ab.values(th) - e_ab,
            )
        assert self.reference is not None
        scale = self.reference.damping / damping
        t_aa, t_bb, t_ab = self._tails
        e_aa, e_bb, e_ab = self._sums(0.5 / (self.r + damping))
        gaa = e_aa + t_aa * scale
        gbb = e_bb + t_bb * scale
        gab = e_ab + t_ab * scale
        kap = self.kappa
        return np.abs(1.0 - kap * np.conj(gab)) ** 2 - np.abs(kap) ** 2 * gaa * gbb
