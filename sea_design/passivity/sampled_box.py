"""The sampled-data criterion of the SEA port over boxes of plants, delays and frequencies.

The per-plant certificate (:mod:`.sampled_operator`) sums the aliases in closed
form from exact polynomials, so its plant is a point. Here the plant
parameters (j_m, b_m, k) and the total loop delay T_d are *variables*, next to
the baseband frequency θ: every quantity of the criterion is a first-order
Taylor model (:class:`~sea_design.numerics.balls.CJet`) in the five variables
(θ, j_m, b_m, k, T_d) over a cell, and the alias sums are truncated at
|k| ≤ K with a rigorous enclosure of the rest.

The port is the SEA of eq. (1) measured at its own output (M = Z_p, P_y = P;
:func:`~.sampled_port.actuator_port`), with the delay on the output side
(only the total delay enters). With ω_k = θ + k ω_s, s_k = jω_k,
d = j_m s² + b_m s + k, P = k/d, Z_p = k(j_m s + b_m)/d, hold h = (1 − e^{−jωT})/(jωT):

    a_k = P h T,  b_k = Z_p e^{−jω_k T_d}/T,  d_k = 2(Re Z_p + B),
    P_d = Σ_k P h e^{−jω_k T_d},  κ = N_K/(D_K + P_d N_K),

and the criterion φ(θ) of :meth:`.sampled_operator.SampledOperator.criterion`
(the k = 0 harmonic split off; φ ≥ 0 ⇔ M(θ) ⪰ 0 for B > 0).

The rest of each sum over |k| > K uses |ω_k| ≥ (|k| − ½) ω_s and, for
|ω| ≥ Ω = (K + ½) ω_s, the bounds |d| ≥ γ ω² (γ = j_lo − k_hi/Ω²),
|P| ≤ k_hi/(γ ω²), |h| ≤ 2/(|ω| T), |Z_p| ≤ k_hi (j_hi + b_hi/Ω)/(γ |ω|),
|Re Z_p| ≤ k_hi²/(γ |ω|³) (from Z_p = (k/s)(1 − k/d)), and
Σ_{|k|>K} |ω_k|⁻ⁿ ≤ 2 ω_s⁻ⁿ (K − ½)^{1−n}/(n − 1). g_bb decays only like ω⁻², so
its leading term k²/(2 B T² ω²) is summed apart: Σ_{|k|>K} ω_k⁻² is enclosed
between the integrals of its two monotone halves, and the remainder is
bounded by the relative deviation δ of |1 − k/d|²/(1 + Re Z_p/B) from 1.
A rest enters as an uncertain constant (a ball added to a Taylor model): for
each value in the ball the model is valid, so the result encloses the true
value.

Every exponential has a real argument, so e^{jx} is enclosed on the unit
circle (|e^{jy} − e^{jx}| ≤ min(|y − x|, 2)) rather than by the complex-ball
bound e^{rad} − 1, which would blow up for ω_K T_d-wide cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import CertificationError
from ..numerics.balls import CBall, CJet, quiet
from .harmonic_kernels import sinc_half
from .sampled_port import DobKy

__all__ = ["N_VARIABLES", "VARIABLES", "DEFAULT_ALIASES", "Cells", "CellBounds", "BoxKernel"]

#: The variables of a cell, in order.
VARIABLES = ("theta", "jm", "bm", "k", "delay")
N_VARIABLES = len(VARIABLES)
#: Aliases summed term by term on each side (the rest is enclosed).
DEFAULT_ALIASES = 16
_EPS = 2.0**-52


@dataclass(frozen=True, eq=False)
class Cells:
    """A batch of cells: per variable (θ, j_m, b_m, k, T_d) the lower and upper ends.

    ``lo`` and ``hi`` have shape (5, n): rad/s, kg·m², N·m·s/rad, N·m/rad, s.
    ``scale`` (5, n): the widths a cell's variables are measured against when
    choosing where to split (its initial θ cell, the whole box).
    """

    lo: np.ndarray
    hi: np.ndarray
    scale: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    @property
    def radius(self) -> np.ndarray:
        c = self.centre
        return np.maximum(self.hi - c, c - self.lo) * (1.0 + 2.0**-50)

    def __len__(self) -> int:
        return int(self.lo.shape[1])

    def take(self, idx: np.ndarray) -> Cells:
        return Cells(self.lo[:, idx], self.hi[:, idx], self.scale[:, idx])

    def split(self, dims: np.ndarray) -> Cells:
        """Halve every cell along its dimension ``dims[i]``: 2n cells."""
        n = len(self)
        cols = np.arange(n)
        mid = self.centre[dims, cols]
        lo1, hi1 = self.lo.copy(), self.hi.copy()
        lo2, hi2 = self.lo.copy(), self.hi.copy()
        hi1[dims, cols] = mid
        lo2[dims, cols] = mid
        sc = np.concatenate([self.scale, self.scale], 1)
        return Cells(np.concatenate([lo1, lo2], 1), np.concatenate([hi1, hi2], 1), sc)

    @staticmethod
    def concat(parts: list[Cells]) -> Cells:
        return Cells(
            *(np.concatenate([getattr(p, a) for p in parts], 1) for a in ("lo", "hi", "scale"))
        )


@dataclass(frozen=True, eq=False)
class CellBounds:
    """What a batch evaluation proves, per cell.

    Attributes
    ----------
    lower : ndarray
        A lower bound of φ over the cell, N·m·s/rad (−inf where undecided).
    centre_upper : ndarray
        An upper bound of φ at the cell's centre (< 0 proves "not passive" for
        the centre's plant and delay, at the centre's θ).
    den_excluded : ndarray of bool
        D_K + P_d N_K ≠ 0 on the whole cell (no closed-loop pole on |z| = 1).
    spread : ndarray
        (5, n): |∂φ/∂x_i| · r_i, the share of each variable in the width (where to split).
    """

    lower: np.ndarray
    centre_upper: np.ndarray
    den_excluded: np.ndarray
    spread: np.ndarray


def _exp_i_real(x):
    """e^{jx} for a ball or Taylor model x of a *real* quantity (see the module docstring)."""
    if isinstance(x, CJet):
        v = _exp_i_real(x.v)
        rg = x.range()
        er = _exp_i_real(rg)
        wide = er.rad >= 0.5  # the unit disc is the tighter range there
        er = CBall(np.where(wide, 0.0, er.mid), np.where(wide, 1.0 + 4 * _EPS, er.rad))
        return CJet(v, tuple(er * a * 1j for a in x.ds), x.r)
    m = x.mid.real
    r = np.minimum(x.rad, 2.0) * (1.0 + 4 * _EPS) + 8 * _EPS
    return CBall(np.exp(1j * m), r)


def _cell_bounds(g: CJet, den: CJet) -> CellBounds:
    """The :class:`CellBounds` of a Taylor model g with the loop's denominator ``den``
    (u (D_K + P_d N_K); u ≠ 0 where b_m θ > 0 or k > 0, so den ≠ 0 ⇔ D_K + P_d N_K ≠ 0)."""
    lower, centre = g.real_lo, g.v.real_hi
    spread = np.array([d.abs_hi() * r for d, r in zip(g.ds, g.r)])
    return CellBounds(
        np.where(np.isfinite(lower), lower, -np.inf),
        np.where(np.isfinite(centre), centre, np.inf),
        den.range().abs_lo() > 0,
        np.where(np.isfinite(spread), spread, np.inf),
    )


def _jets(cells: Cells, rows: int | None = None) -> list[CJet]:
    """The five variables as Taylor models, shape (n,) or tiled to (rows, n)."""
    c, r = cells.centre, cells.radius
    if rows is not None:
        c = np.broadcast_to(c[:, None, :], (N_VARIABLES, rows, c.shape[1])).copy()
        r = np.broadcast_to(r[:, None, :], (N_VARIABLES, rows, r.shape[1])).copy()
    return CJet.box(list(c), list(r))


def _up(x: np.ndarray | float) -> np.ndarray:
    return np.asarray(x, dtype=float) * (1.0 + 1e-12) + 1e-300


def _down(x: np.ndarray | float) -> np.ndarray:
    return np.asarray(x, dtype=float) * (1.0 - 1e-12)


class BoxKernel:
    """φ(θ; j_m, b_m, k, T_d) of the deployed controller over cells (see the module docstring).

    Parameters
    ----------
    controller : DobKy
        The exported controller's exact coefficients (fixed: built on the nominal model).
    rate_hz : float
        Sample rate, Hz.
    aliases : int
        K: aliases |k| ≤ K summed term by term.
    """

    def __init__(self, controller: DobKy, rate_hz: float, aliases: int = DEFAULT_ALIASES) -> None:
        if aliases < 4:
            raise ValueError("aliases must be at least 4")
        self.controller = controller
        self.rate_hz = float(rate_hz)
        self.t = float(1.0 / self.rate_hz)
        self.ws = 2.0 * math.pi / self.t
        self.aliases = int(aliases)
        ks = np.concatenate([np.arange(-aliases, 0), np.arange(1, aliases + 1)])
        self._offsets = (ks * self.ws).reshape(-1, 1)
        self.band = (0.0, math.pi / self.t)

    # -- tails ---------------------------------------------------------------------------
    def _gamma(self, cells: Cells) -> np.ndarray:
        """γ = j_lo − k_hi/Ω² > 0: |d(jω)| ≥ γ ω² beyond the truncation (per cell)."""
        om = (self.aliases + 0.5) * self.ws
        jm_lo, k_lo, k_hi = cells.lo[1], cells.lo[3], cells.hi[3]
        gamma = _down(jm_lo - _up(k_hi / (om * om)))
        if np.any(gamma <= 0) or np.any(jm_lo <= 0) or np.any(k_lo <= 0):
            raise CertificationError("alias tail: the plant box is not far below the sample rate")
        return gamma

    def _s_n(self, n: int) -> float:
        """≥ Σ_{|k|>K} |ω_k|⁻ⁿ for θ ∈ [0, π/T]."""
        K, ws = self.aliases, self.ws
        return float(_up(2.0 * ws**-n * (K - 0.5) ** (1 - n) / (n - 1)))

    def _pd_tail(self, cells: Cells, gamma: np.ndarray) -> np.ndarray:
        """≥ |Σ_{|k|>K} P h e^{−jω_k τ}| for any delay τ (|P h| ≤ 2 k_hi/(γ T |ω|³))."""
        return _up(2.0 * cells.hi[3] / (gamma * self.t)) * self._s_n(3)

    def _tails(self, cells: Cells, damping: float) -> dict:
        """Enclosures of the rests over |k| > K (per cell), and the Kummer interval of g_bb."""
        K, ws, t = self.aliases, self.ws, self.t
        th_lo = cells.lo[0]
        th_hi, jm_hi, bm_hi, k_hi, _ = cells.hi
        om = (K + 0.5) * ws
        gamma = self._gamma(cells)
        b_minus = _down(damping - _up(k_hi * k_hi / (gamma * om**3)))
        if np.any(b_minus <= 0):
            raise CertificationError("alias tail: the damping is too small for the tail bound")

        s_n = self._s_n
        z1 = _up(k_hi * (jm_hi + bm_hi / om) / gamma)
        pd = self._pd_tail(cells, gamma)
        aa = _up(2.0 * k_hi * k_hi / (gamma * gamma * b_minus)) * s_n(6)
        ab = _up(k_hi * z1 / (gamma * t * b_minus)) * s_n(4)
        # g_bb: Σ_{|k|>K} ω_k^-2 between the integrals of its two monotone halves
        l_lo = _down(1.0 / (ws * (th_hi + (K + 1) * ws)) + 1.0 / (ws * ((K + 1) * ws - th_lo)))
        l_hi = _up(1.0 / (ws * (th_lo + K * ws)) + 1.0 / (ws * (K * ws - th_hi)))
        e = _up(k_hi / (gamma * om * om))
        rho = _up(k_hi * k_hi / (gamma * om**3 * damping))
        if np.any(e >= 1) or np.any(rho >= 1):
            raise CertificationError("alias tail: bounds not small at the truncation")
        delta = _up(np.maximum((1 + e) ** 2 / (1 - rho) - 1, 1 - (1 - e) ** 2 / (1 + rho)))
        c_hi = _up(k_hi * k_hi / (2.0 * damping * t * t))
        bb_rest = _up(c_hi * delta) * s_n(2)
        return {"pd": pd, "aa": aa, "ab": ab, "l": (l_lo, l_hi), "bb": bb_rest}

    # -- the criterion -------------------------------------------------------------------
    def _plant(self, om, jm, bm, k):
        """(P, Z_p) at s = jω (Taylor models)."""
        s = om * 1j
        d = jm * (s * s) + bm * s + k
        dinv = d.inv()
        return k * dinv, k * (jm * s + bm) * dinv

    def _check_theta(self, cells: Cells) -> None:
        if np.any(cells.lo[0] < 0) or np.any(cells.hi[0] > self.band[1] * (1 + 1e-12)):
            raise ValueError("theta outside [0, pi/T]")

    def _aliases(self, cells: Cells):
        """(ω_k, P, Z_p, h, T_d) of the aliases 0 < |k| ≤ K as Taylor models, shape (2K, n)."""
        t = self.t
        thr, jmr, bmr, kkr, tdr = _jets(cells, 2 * self.aliases)
        om = thr + self._offsets
        om = om + CBall(np.zeros(om.v.mid.shape, dtype=complex), 4 * _EPS * np.abs(om.v.mid))
        p, zp = self._plant(om, jmr, bmr, kkr)
        hold = (1.0 - _exp_i_real(om * (-t))) / (om * (1j * t))
        return om, p, zp, hold, tdr

    def evaluate(self, cells: Cells, damping: float) -> CellBounds:
        """Bounds of φ at environment damping ``damping`` (> 0) on every cell."""
        if not damping > 0:
            raise CertificationError("the criterion over a box needs B > 0")
        n = len(cells)
        self._check_theta(cells)
        t, b = self.t, float(damping)
        tails = self._tails(cells, b)
        with quiet():
            th, jm, bm, kk, td = _jets(cells)
            # -- the aliases k ≠ 0, |k| ≤ K -----------------------------------------
            om, p, zp, hold, tdr = self._aliases(cells)
            ph = _exp_i_real(om * tdr * (-1.0))
            a = p * hold * t
            bk = zp * ph * (1.0 / t)
            dinv = ((zp.real() + b) * 2.0).inv()
            gaa = (a.abs2() * dinv).sum(0)
            gbb = (bk.abs2() * dinv).sum(0)
            gab = ((a * bk).conj() * dinv).sum(0)
            pdr = (p * hold * ph).sum(0)
            # -- the rests |k| > K (uncertain constants) ------------------------------
            gaa = gaa + CBall(np.zeros(n, dtype=complex), tails["aa"])
            gab = gab + CBall(np.zeros(n, dtype=complex), tails["ab"])
            pdr = pdr + CBall(np.zeros(n, dtype=complex), tails["pd"])
            l_lo, l_hi = tails["l"]
            lead = CBall(0.5 * (l_lo + l_hi) + 0j, _up(0.5 * (l_hi - l_lo)))
            gbb = gbb + kk * kk * (1.0 / (2.0 * b * t * t)) * lead
            gbb = gbb + CBall(np.zeros(n, dtype=complex), tails["bb"])
            # -- the baseband k = 0, multiplied through by u = d(jθ): near the plant's
            # resonance P, Z_p and D_K + P_d N_K all carry 1/u and their ratios would lose
            # everything to the dependency of u on (θ, j_m, k)
            s0 = th * 1j
            u = jm * (s0 * s0) + bm * s0 + kk
            num_z = kk * (jm * s0 + bm)  # Z_p = num_z/u
            hold0 = _exp_i_real(th * (-0.5 * t)) * sinc_half(th, t)
            ph0 = _exp_i_real(th * td * (-1.0))
            w = _exp_i_real(th * (-t))
            nk, dk = self.controller.evaluate(w)
            den = u * dk + (kk * hold0 * ph0 + u * pdr) * nk  # u (D_K + P_d N_K)
            dinv0 = den.inv()
            g00 = num_z * (dk + nk * pdr) * dinv0
            x = nk * kk * hold0 * (t * 1.0) * dinv0  # κ a_0
            y = nk * num_z * ph0 * (1.0 / t) * dinv0  # κ b_0
            q = (kk * kk * bm + u.abs2() * b) * 2.0  # d_0 |u|²
            # conj(κ) b_0 = conj(y) · (b_0 / conj(b_0)), b_0 ∝ num_z ph0 conj(u) (a unit
            # phase: no 1/u), and d_0 κ = q nk/(conj(u) den)
            wb = num_z * ph0 * u.conj()
            ratio = wb * wb.conj().inv()
            kb = y.conj() * ratio
            d0k = q * nk * (u.conj() * den).inv()
            k2d0 = (nk.abs2() * q) * (den.abs2()).inv()  # |κ|² d_0
            det_r = gaa.real() * gbb.real() - gab.abs2()
            bracket = (
                x.abs2() * gbb.real()
                + y.abs2() * gaa.real()
                - (gab * x * kb).real() * 2.0
                + k2d0 * det_r
            )
            phi = g00.real() + b - (d0k * gab.conj()).real() - bracket * 0.5
            return _cell_bounds(phi, den)

    # -- the torque transfer of the loop (the tuning's bandwidth and peak) ---------------
    def _transfer(self, cells: Cells, ti_fraction: float):
        """T = τ_k/τ_d of the loop at the cells (Taylor models, shape (n,)).

        T = P_i K_r/(1 + P_y K_y) with P_i the sampled plant with the input delay
        T_i = ``ti_fraction`` · T_d and P_y with T_d, K_r = (1 + C) L/X'; multiplied
        through by u = d(jθ) and X' as the certificate is.
        """
        t = self.t
        n = len(cells)
        tail = CBall(np.zeros(n, dtype=complex), self._pd_tail(cells, self._gamma(cells)))
        th, jm, bm, kk, td = _jets(cells)
        om, p, _, hold, tdr = self._aliases(cells)
        ph = hold * p
        pyr = (ph * _exp_i_real(om * tdr * (-1.0))).sum(0) + tail
        pir = (ph * _exp_i_real(om * tdr * (-float(ti_fraction)))).sum(0) + tail
        s0 = th * 1j
        u = jm * (s0 * s0) + bm * s0 + kk
        hold0 = _exp_i_real(th * (-0.5 * t)) * sinc_half(th, t)
        w = _exp_i_real(th * (-t))
        nk, dk = self.controller.evaluate(w)
        den = u * dk + (kk * hold0 * _exp_i_real(th * td * (-1.0)) + u * pyr) * nk
        num = kk * hold0 * _exp_i_real(th * td * (-float(ti_fraction))) + u * pir
        return num * self.controller.reference(w) * den.inv(), den

    def transfer_bounds(
        self, cells: Cells, ti_fraction: float, level: float, side: Literal["above", "below"]
    ) -> CellBounds:
        """Bounds of g = |T(θ)|²/|T(0)|² − ``level`` (``side="above"``: g ≥ 0 wanted) or
        ``level`` − |T(θ)|²/|T(0)|² (``"below"``) on every cell; T(0) of the same plant."""
        self._check_theta(cells)
        zero = Cells(cells.lo.copy(), cells.hi.copy(), cells.scale)
        zero.lo[0] = 0.0
        zero.hi[0] = 0.0
        with quiet():
            tv, den = self._transfer(cells, ti_fraction)
            t0, _ = self._transfer(zero, ti_fraction)
            ratio = tv.abs2() * t0.abs2().inv()
            g = ratio - float(level) if side == "above" else float(level) - ratio
            return _cell_bounds(g, den)
