"""Sampled-data design margin of the DOB filter synthesis (:mod:`sea_design.synthesis`).

The exact certificate of :func:`~sea_design.synthesis.basis.certify_q` is about the
delay-free *continuous* model Z = Z_c (1 − Q) of eq. (5). The controller runs
sampled (:mod:`sea_design.discrete.sections`): Tustin blocks at the rate f_s = 1/T, a
zero-order hold on the motor torque and a first-order D filter. Near a frequency
where the continuous Re Z is only just ≥ 0 this is enough to make the sampled
loop non-passive (``docs/q_synthesis_bench.md``).

:class:`SampledModel` is the first-harmonic frequency response of that loop, for
the delay-free actuator, at s = jω below Nyquist:

* the ZOH is G(jω) = (1 − e^{−jωT}) / (jωT) (≈ e^{−jωT/2}: half a sample of
  delay *inside* the PD loop, between controller and motor);
* every controller block (PD with the D filter, Q, Q H_n⁻¹) is evaluated at
  the Tustin image s_w = j c tan(ωT/2), c = ω_p / tan(ω_p T/2) prewarped at
  the bandwidth of H_n, as :func:`~sea_design.discrete.sections.discretize_general` does;
* C_d = K_P + K_D s_w / (τ_f s_w + 1),
  Z_c' = k (j_m s + b_m) / (j_m s² + b_m s + k (1 + G C_d)),
  H_c' = k G (1 + C_d) / (same), Δ' = H_c' / H_n(s_w) − 1, and

      Z_s(jω) = Z_c'(jω) (1 − Q(s_w)) / (1 + Q(s_w) Δ'(jω)).

Aliasing (the plant's response at f_s ± f fed back through the sampler) is not
modelled; it is small where the motor inertia dominates (for the Symbitron
k / (j_m ω_s²) ≈ 4e-5 at 1 kHz).

For the synthesis the denominator is frozen at a reference filter Q_ref (the
previous optimisation round), so that

    Z_s ≈ W(jω) (1 − Σ θ_i B_i(s_w)),   W = Z_c' / (1 + Q_ref(s_w) Δ')

is affine in θ (a fixed complex factor per frequency): the constraint

    Re Z_s(jω) ≥ μ(ω) |Z_s(jω)|     (μ(ω) → μ above the band's lower edge)

on a grid up to ``max_hz`` is a second-order cone. The synthesis re-solves with
Q_ref updated until the full model (no freezing) passes :func:`sampled_check` on
a dense grid. This is a design margin checked in floating point on a grid,
*not* a proof; the proof remains the delay-free certificate.

``max_hz`` defaults to 0.5 × ``pd_margin_hz``, where the sampled PD loop alone
(Q = 0) loses the margin (≈ 199 Hz for the Symbitron at 30 Hz, 1 kHz, μ = 0.02;
it is non-passive from ≈ 230 Hz on, near the D-filter cutoff). Above ``max_hz``
no constraint is imposed (near and above ``pd_margin_hz`` it is costly or
infeasible with Q(0) = 1); :func:`sampled_check` reports Re Z_s there up to
0.8 Nyquist next to PD alone's.

Note: a pure port delay, Re(e^{−jωT/2} Z_c (1 − Q)) ≥ 0, is *not* a model of
the sampled loop: near 10 Hz, where Im Z > 0, it raises Re Z instead of
lowering it (``docs/q_synthesis.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .._types import RealSequence
from .._units import TWO_PI
from .._validate import finite, positive
from ..discrete.bilinear import MIN_RATE_FACTOR, default_d_filter_hz
from ..errors import InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import Gains
from ..tuning.pd import measured_bandwidth
from .basis import GRID, SectionBasis

__all__ = [
    "SampledModel",
    "SampledCheck",
    "sampled_model",
    "sampled_check",
    "sampled_violations",
    "sampled_margin_profile",
    "DEFAULT_SAMPLED_MARGIN",
    "SAMPLED_TOP_FRACTION",
    "SAMPLED_PD_FRACTION",
]


#: Default relative margin μ of Re Z_s ≥ μ |Z_s| (a phase margin of asin μ ≈ 1.1°):
#: covers the first-harmonic model's error on the bench (≤ 0.006 N·m·s/rad, ≈ 0.4 % of
#: |Z|, near 10 Hz; ``docs/q_synthesis.md``) and the grid.
DEFAULT_SAMPLED_MARGIN = 0.02
#: Upper end of the reported (unconstrained) range as a fraction of Nyquist (the
#: first-harmonic model ignores aliasing, which grows towards Nyquist).
SAMPLED_TOP_FRACTION = 0.8
#: Default upper end of the constraint as a fraction of ``pd_margin_hz``. The margin binds
#: near the band edge; close to ``pd_margin_hz`` the PD loop has none to spare for a Q with
#: Q(0) = 1 (Symbitron, 30 Hz: 2 kHz up to 0.9 x 354 Hz costs +13 % of worst |Z|, 5 kHz up
#: to 0.9 x 665 Hz is infeasible; up to 0.5 x costs nothing more than up to 30 Hz).
SAMPLED_PD_FRACTION = 0.5


def sampled_margin_profile(omega: np.ndarray, band_lo_hz: float, margin: float) -> np.ndarray:
    """μ(ω) = margin · ω² / (ω² + ω_lo²), ω_lo = 2π band_lo_hz (rad/s).

    Z_s → 0 as ω → 0 when Q(0) = 1, with arg Z_s → 90°, so the relative margin
    has to vanish there; in and above the band it is ≈ ``margin``.
    """
    w = np.asarray(omega, dtype=float)
    w_lo = TWO_PI * band_lo_hz
    return margin * w * w / (w * w + w_lo * w_lo)


@dataclass(frozen=True)
class SampledModel:
    """First-harmonic model of the sampled controller on the delay-free actuator.

    Attributes
    ----------
    actuator : Actuator
        Delay-free (j_m, b_m, k are used).
    kp, kd : float
        PD gains, K_P (–), K_D (s).
    rate_hz : float
        Sample rate f_s, Hz.
    d_filter_hz : float
        D-filter cutoff, Hz (τ_f = 1/(2π f_d)).
    prewarp_hz : float
        Tustin prewarp frequency (the bandwidth of H_n), Hz.
    tustin_c : float
        c = ω_p / tan(ω_p T/2), rad/s.
    band_lo_hz : float
        Lower band edge of the synthesis, Hz (fades the margin in, see :meth:`mu`).
    margin : float
        μ of the constraint Re Z_s ≥ μ(ω)|Z_s| (relative).
    max_hz : float
        Upper end of the constrained range, Hz (≤ ``pd_margin_hz``).
    pd_margin_hz : float
        Lowest frequency where the sampled PD loop alone (Q = 0) has
        Re Z_pd < μ(ω)|Z_pd|, Hz (0.8 Nyquist if none below it).
    """

    actuator: Actuator
    kp: float
    kd: float
    rate_hz: float
    d_filter_hz: float
    prewarp_hz: float
    tustin_c: float
    band_lo_hz: float
    margin: float
    max_hz: float
    pd_margin_hz: float

    @property
    def period_s(self) -> float:
        """T = 1/f_s, s."""
        return 1.0 / self.rate_hz

    @property
    def nyquist_hz(self) -> float:
        """f_s/2, Hz."""
        return 0.5 * self.rate_hz

    def warp(self, omega: np.ndarray) -> np.ndarray:
        """Tustin image of s = jω: s_w = j c tan(ωT/2) (complex, rad/s); ω < π f_s."""
        w = np.asarray(omega, dtype=float)
        return 1j * self.tustin_c * np.tan(0.5 * w * self.period_s)

    def loop_terms(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Z_c'(jω) in N·m·s/rad, Δ'(jω)) of the sampled PD loop (see the module)."""
        w = np.asarray(omega, dtype=float)
        s = 1j * w
        sw = self.warp(w)
        x = w * self.period_s
        small = x < 1e-8
        zoh = np.where(
            small, 1.0 - 0.5j * x, (1.0 - np.exp(-1j * x)) / (1j * np.where(small, 1.0, x))
        )
        a = self.actuator
        tau_f = 1.0 / (TWO_PI * self.d_filter_hz)
        c_d = self.kp + self.kd * sw / (tau_f * sw + 1.0)
        den = a.jm * s * s + a.bm * s + a.k * (1.0 + zoh * c_d)
        zc = a.k * (a.jm * s + a.bm) / den
        hc = a.k * zoh * (1.0 + c_d) / den
        hn = (
            a.k
            * (1.0 + self.kp + self.kd * sw)
            / (a.jm * sw * sw + (a.bm + a.k * self.kd) * sw + a.k * (1.0 + self.kp))
        )
        return zc, hc / hn - 1.0

    def impedance(self, omega: np.ndarray, q_warped: np.ndarray | float = 0.0) -> np.ndarray:
        """Z_s(jω), N·m·s/rad, given Q at the Tustin image, Q(s_w) (complex; 0: PD alone)."""
        zc, dh = self.loop_terms(omega)
        qv = np.asarray(q_warped)
        return zc * (1.0 - qv) / (1.0 + qv * dh)

    def impedance_of(self, num: RealSequence, den: RealSequence, omega: np.ndarray) -> np.ndarray:
        """Z_s(jω) of Q = N/D (continuous coefficients, highest first, s in rad/s)."""
        w = np.asarray(omega, dtype=float)
        sw = self.warp(w)
        qv = np.polyval(np.asarray(num, float), sw) / np.polyval(np.asarray(den, float), sw)
        return self.impedance(w, qv)

    def factor(self, omega: np.ndarray, q_ref_warped: np.ndarray | float = 0.0) -> np.ndarray:
        """W(jω) = Z_c' / (1 + Q_ref(s_w) Δ'): Z_s ≈ W (1 − Q(s_w)), affine in Q."""
        zc, dh = self.loop_terms(omega)
        return zc / (1.0 + np.asarray(q_ref_warped) * dh)

    def basis_response(self, basis: SectionBasis, omega: np.ndarray) -> np.ndarray:
        """B_i(s_w) as a (len(ω), n) complex matrix (the Tustin blocks' responses)."""
        return basis.response_at(self.warp(omega))

    def mu(self, omega: np.ndarray) -> np.ndarray:
        """μ(ω) of :func:`sampled_margin_profile` (band_lo_hz, margin)."""
        return sampled_margin_profile(omega, self.band_lo_hz, self.margin)

    def grid(self, points: int, band_hz: RealSequence) -> np.ndarray:
        """Log grid GRID[0] … max_hz plus 201 band points, rad/s."""
        w_hi = TWO_PI * self.max_hz
        wb = np.geomspace(TWO_PI * band_hz[0], min(TWO_PI * band_hz[1], w_hi), 201)
        return np.unique(np.concatenate([np.geomspace(GRID[0], w_hi, points), wb]))

    def to_dict(self) -> dict:
        return {
            "model": "first harmonic: exact ZOH (1 - e^{-sT})/(sT) in the PD loop, "
            "Tustin controller blocks at s_w = j c tan(wT/2), D filter, "
            "delay-free actuator",
            "rate_hz": self.rate_hz,
            "d_filter_hz": self.d_filter_hz,
            "prewarp_hz": self.prewarp_hz,
            "tustin_c": self.tustin_c,
            "band_lo_hz": self.band_lo_hz,
            "margin": self.margin,
            "max_hz": self.max_hz,
            "pd_margin_hz": self.pd_margin_hz,
        }


def sampled_model(
    actuator: Actuator,
    gains: Gains,
    rate_hz: float,
    *,
    band_lo_hz: float = 0.1,
    d_filter_hz: float | None = None,
    margin: float = DEFAULT_SAMPLED_MARGIN,
    max_hz: float | None = None,
) -> SampledModel:
    """Build the :class:`SampledModel` of the discrete controller at ``rate_hz``.

    Parameters
    ----------
    actuator : Actuator
        Its delays are dropped (the sampled-data margin is, like the
        certificate, about the delay-free actuator).
    gains : Gains
        K_P, K_D (and ``d_filter_tau``, s, if set and ``d_filter_hz`` is None).
    rate_hz : float
        Sample rate, Hz; ≥ 10 × the bandwidth of H_n (the rule of
        :func:`~sea_design.discrete.discretize`).
    band_lo_hz : float
        Lower band edge, Hz (> 0).
    d_filter_hz : float, optional
        D-filter cutoff, Hz, below Nyquist. Default: as
        :func:`~sea_design.discrete.sections.discretize_general` (the gains' filter, else
        :func:`~sea_design.discrete.default_d_filter_hz`).
    margin : float
        Relative margin μ ∈ [0, 0.5].
    max_hz : float, optional
        Upper end of the constrained range, Hz; at most the frequency where
        the sampled PD loop alone loses the margin (default:
        :data:`SAMPLED_PD_FRACTION` × that frequency).

    Raises
    ------
    InvalidParameter
        Rate below the rule, D filter at or above Nyquist, bad margin, ``max_hz``
        above the PD loop's margin frequency.
    """
    rate = positive("sample_rate_hz", rate_hz)
    lo = positive("band_lo_hz", band_lo_hz)
    mu = finite("sampled_margin", margin)
    if not 0.0 <= mu <= 0.5:
        raise InvalidParameter("sampled_margin", margin, "must lie in [0, 0.5]")
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    nd = actuator.without_delays()
    f_bw = measured_bandwidth(nd, gains.kp, gains.kd) / TWO_PI
    if rate < MIN_RATE_FACTOR * f_bw * (1.0 - 1e-9):
        raise InvalidParameter(
            "sample_rate_hz",
            rate_hz,
            f"must be >= {MIN_RATE_FACTOR:g} x the bandwidth {f_bw:.6g} Hz",
        )
    nyq = 0.5 * rate
    tau_f = float(gains.d_filter_tau)
    if d_filter_hz is not None:
        fd = positive("d_filter_hz", d_filter_hz)
    else:  # as discretize_general: the gains' own filter, else the controller's default
        fd = 1.0 / (TWO_PI * tau_f) if tau_f > 0 else default_d_filter_hz(f_bw, rate)
    if fd >= nyq:
        raise InvalidParameter("d_filter_hz", d_filter_hz, f"must be below Nyquist {nyq:g} Hz")
    w_p = TWO_PI * f_bw
    c = w_p / math.tan(w_p / (2.0 * rate))
    top = SAMPLED_TOP_FRACTION * nyq
    model = SampledModel(nd, kp, kd, rate, fd, f_bw, c, lo, mu, top, top)
    w = np.geomspace(GRID[0], TWO_PI * top, 20001)
    zp = model.impedance(w)
    bad = w[zp.real < model.mu(w) * np.abs(zp)]
    pd_hz = float(bad.min() / TWO_PI) if bad.size else float(top)
    if max_hz is None:
        use = SAMPLED_PD_FRACTION * pd_hz
    else:
        use = positive("sampled_max_hz", max_hz)
        if use > pd_hz:
            raise InvalidParameter(
                "sampled_max_hz",
                max_hz,
                f"must be <= {pd_hz:.6g} Hz, where the sampled PD loop alone loses the margin",
            )
    return replace(model, max_hz=float(use), pd_margin_hz=pd_hz)


@dataclass(frozen=True)
class SampledCheck:
    """Dense-grid float check of the sampled-data design margin (not a proof).

    Attributes
    ----------
    ok : bool
        Re Z_s ≥ 0 on every grid point of [GRID[0], ``model.max_hz``] (full
        model, no freezing).
    margin_ok : bool
        Re Z_s ≥ (1 − 10⁻³) μ(ω)|Z_s| on the same grid (the design constraint).
    min_re, min_re_hz : float
        min Re Z_s from the band's lower edge to ``max_hz``, N·m·s/rad, and where,
        Hz (below the band Re Z_s → 0 as ω → 0 when Q(0) = 1).
    min_ratio : float
        min Re Z_s/|Z_s| over the same range.
    above_min_re, above_min_re_hz : float
        min Re Z_s from ``max_hz`` to 0.8 Nyquist (not constrained), N·m·s/rad,
        and where, Hz.
    pd_above_min_re : float
        The same for PD alone (Q = 0), for comparison.
    points : int
        Size of the log grid [GRID[0], max_hz].
    model : SampledModel
    """

    ok: bool
    margin_ok: bool
    min_re: float
    min_re_hz: float
    min_ratio: float
    above_min_re: float
    above_min_re_hz: float
    pd_above_min_re: float
    points: int
    model: SampledModel

    @property
    def statement(self) -> str:
        m = self.model
        txt = (
            f"designed and float-checked on {self.points} grid points (not proven): "
            f"sampled-data model at {m.rate_hz:g} Hz (ZOH, Tustin, D filter "
            f"{m.d_filter_hz:.4g} Hz), delay-free actuator: Re Z_s "
            f"{'>=' if self.ok else '<'} 0 up to {m.max_hz:.4g} Hz (over "
            f"{m.band_lo_hz:g}-{m.max_hz:.4g} Hz min {self.min_re:.3g} N·m·s/rad at "
            f"{self.min_re_hz:.3g} Hz, min Re/|Z| {self.min_ratio:.3g} vs margin "
            f"{m.margin:g}); not constrained {m.max_hz:.4g}-"
            f"{SAMPLED_TOP_FRACTION * m.nyquist_hz:.4g} Hz: min Re Z_s "
            f"{self.above_min_re:.3g} at {self.above_min_re_hz:.3g} Hz (PD alone "
            f"{self.pd_above_min_re:.3g})"
        )
        return txt + ("" if self.margin_ok else "; design constraint NOT met")

    def to_dict(self) -> dict:
        return {
            "ok": self.ok,
            "margin_ok": self.margin_ok,
            "min_re": self.min_re,
            "min_re_hz": self.min_re_hz,
            "min_ratio": self.min_ratio,
            "above_min_re": self.above_min_re,
            "above_min_re_hz": self.above_min_re_hz,
            "pd_above_min_re": self.pd_above_min_re,
            "points": self.points,
            "model": self.model.to_dict(),
            "statement": self.statement,
        }


def _deficit(
    model: SampledModel, num: RealSequence, den: RealSequence, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(Z_s, (1 − 10⁻³) μ|Z_s| − Re Z_s) on ω (rad/s); deficit > 0 violates."""
    z = model.impedance_of(num, den, w)
    return z, (1.0 - 1e-3) * model.mu(w) * np.abs(z) - z.real


def sampled_check(
    model: SampledModel, num: RealSequence, den: RealSequence, *, points: int = 20001
) -> SampledCheck:
    """Evaluate the full sampled model Z_s of Q = N/D on a dense log grid (complex128).

    Parameters
    ----------
    model : SampledModel
    num, den : sequence of float
        Q(s), continuous coefficients, highest power first, s in rad/s.
    points : int
        Size of the log grid over [GRID[0], model.max_hz].
    """
    w = np.geomspace(GRID[0], TWO_PI * model.max_hz, points)
    z, deficit = _deficit(model, num, den, w)
    sel = w >= TWO_PI * model.band_lo_hz
    if not sel.any():
        sel[-1] = True
    i = int(np.flatnonzero(sel)[np.argmin(z.real[sel])])
    ratio = float(np.min(z.real[sel] / np.abs(z[sel])))
    top = SAMPLED_TOP_FRACTION * model.nyquist_hz
    if top > model.max_hz:
        wa = np.geomspace(TWO_PI * model.max_hz, TWO_PI * top, 4001)
        za = model.impedance_of(num, den, wa)
        j = int(np.argmin(za.real))
        above_re, above_hz = float(za.real[j]), float(wa[j] / TWO_PI)
        pd_above = float(np.min(model.impedance(wa).real))
    else:
        above_re = above_hz = pd_above = math.nan
    return SampledCheck(
        bool(z.real.min() >= 0.0),
        bool(np.all(deficit <= 0.0)),
        float(z.real[i]),
        float(w[i] / TWO_PI),
        ratio,
        above_re,
        above_hz,
        pd_above,
        int(points),
        model,
    )


def sampled_violations(
    check: SampledCheck, num: RealSequence, den: RealSequence, limit: int = 32
) -> list[float]:
    """Frequencies (rad/s) to add to the sampled-data grid after a failed check.

    The ``limit`` dense-grid points with the largest deficit of the design
    constraint, each with neighbours at ±0.2 % and ±0.4 %.
    """
    m = check.model
    w = np.geomspace(GRID[0], TWO_PI * m.max_hz, check.points)
    _, deficit = _deficit(m, num, den, w)
    idx = np.flatnonzero(deficit > 0)
    idx = idx[np.argsort(-deficit[idx])[:limit]]
    out = [float(w[i] * (1.0 + k * 2e-3)) for i in idx for k in (-2, -1, 0, 1, 2)]
    return [x for x in out if x < TWO_PI * m.max_hz]
