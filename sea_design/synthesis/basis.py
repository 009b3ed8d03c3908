"""Building blocks of the DOB filter synthesis (:mod:`sea_design.synthesis`).

* :class:`SectionBasis` — the fixed-pole filter basis
  B_i(s) = p_i² / (s² + 2 ζ p_i s + p_i²) (ζ = 1: the Laguerre-like
  p_i²/(s + p_i)²). Q = Σ θ_i B_i has the fixed denominator
  D(s) = Π_i (s² + 2ζ p_i s + p_i²) and a numerator affine in θ of degree
  ≤ deg D − 2, so Q·H_n⁻¹ is strictly proper for every θ.
* :func:`certify_q` — the exact certificate of a *given* rational Q (float
  coefficient arrays, taken as the rationals they are): Z = Z_c (1 − Q) with
  the delay-free eq. (5) is positive real iff its denominator is Hurwitz and
  the numerator of Re Z(jω), a polynomial in x = ω², is ≥ 0 on [0, ∞).
* :func:`robustness_check` — |Q(jω) Δ_H(jω)| on a dense grid plus a tail bound.
* :func:`sos_factor` — Q as cascaded second-order sections.
* :func:`design_metrics`, :func:`comparison_rows` — the independent
  frequency-response figures of the comparison table.

All frequencies are angular, rad/s; polynomials are in s (rad/s), highest
power first; impedances in N·m·s/rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import flint
import numpy as np

from .._types import RealSequence
from .._units import TWO_PI
from ..discrete.sections import sos_response
from ..errors import InfeasibleDesign, InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..model.transfer import controlled_impedance, dob_filter_response, model_error
from ..numerics.exact import halfline_sign, hurwitz_stable, q
from ..passivity.certify import alpha_max

__all__ = [
    "SectionBasis",
    "QCertificate",
    "RobustnessCheck",
    "certify_q",
    "robustness_check",
    "zc_polynomials",
    "sos_factor",
    "sos_response",
    "polyval_jw",
    "DesignMetrics",
    "design_metrics",
    "comparison_rows",
    "GRID",
]

#: (ω_lo, ω_hi) of the optimisation and check grids, rad/s.
GRID = (1e-2, 1e5)


@dataclass(frozen=True)
class SectionBasis:
    """Fixed-pole second-order basis B_i(s) = p_i² / (s² + 2 ζ p_i s + p_i²).

    Parameters
    ----------
    poles : tuple of float
        Section frequencies p_i, rad/s (distinct, > 0).
    damping : float
        Common section damping ζ (1: double real pole at −p_i).
    """

    poles: tuple[float, ...]
    damping: float = 1.0

    def __post_init__(self) -> None:
        p = tuple(float(v) for v in self.poles)
        if not p or any(not (math.isfinite(v) and v > 0) for v in p):
            raise InvalidParameter("poles", self.poles, "need at least one finite pole > 0 rad/s")
        if len(set(p)) != len(p):
            raise InvalidParameter("poles", self.poles, "must be distinct")
        if not (math.isfinite(self.damping) and self.damping > 0):
            raise InvalidParameter("damping", self.damping, "must be > 0")
        object.__setattr__(self, "poles", p)

    @classmethod
    def log_spaced(
        cls, n: int, f_lo_hz: float, f_hi_hz: float, damping: float = 1.0
    ) -> SectionBasis:
        """``n`` sections log-spaced between ``f_lo_hz`` and ``f_hi_hz`` (Hz)."""
        if n < 1:
            raise InvalidParameter("n", n, "need at least one section")
        if not (0 < f_lo_hz < f_hi_hz) and n > 1:
            raise InvalidParameter(
                "f_lo_hz/f_hi_hz", (f_lo_hz, f_hi_hz), "need 0 < f_lo_hz < f_hi_hz"
            )
        f = np.geomspace(f_lo_hz, f_hi_hz, n) if n > 1 else np.array([f_lo_hz])
        return cls(tuple(2.0 * math.pi * f), damping)

    @property
    def size(self) -> int:
        return len(self.poles)

    def section_denominators(self) -> list[np.ndarray]:
        """[1, 2ζp_i, p_i²] per section."""
        z = self.damping
        return [np.array([1.0, 2.0 * z * p, p * p]) for p in self.poles]

    def response(self, omega: np.ndarray) -> np.ndarray:
        """B_i(jω) as a (len(ω), n) complex matrix."""
        return self.response_at(1j * np.asarray(omega, dtype=float))

    def response_at(self, s: np.ndarray) -> np.ndarray:
        """B_i(s) at arbitrary complex s (rad/s) as a (len(s), n) complex matrix."""
        s = np.asarray(s, dtype=complex)[:, None]
        p = np.asarray(self.poles)[None, :]
        return p * p / (s * s + 2.0 * self.damping * p * s + p * p)

    def denominator(self) -> np.ndarray:
        """D(s) = Π_i (s² + 2ζp_i s + p_i²), float coefficients, highest first."""
        d = np.array([1.0])
        for sec in self.section_denominators():
            d = np.polymul(d, sec)
        return d

    def numerator(self, theta: RealSequence) -> np.ndarray:
        """N(s) = Σ θ_i p_i² Π_{j≠i} D_j(s), degree 2n − 2, highest first."""
        theta = np.asarray(theta, dtype=float)
        secs = self.section_denominators()
        num = np.zeros(2 * self.size - 1)
        for i, (th, p) in enumerate(zip(theta, self.poles)):
            rest = np.array([1.0])
            for j, sec in enumerate(secs):
                if j != i:
                    rest = np.polymul(rest, sec)
            num = num + th * p * p * rest
        return num


def polyval_jw(coeffs: RealSequence, omega: np.ndarray) -> np.ndarray:
    """c(jω) by Horner in complex128 (coefficients highest first)."""
    return np.polyval(np.asarray(coeffs, dtype=float), 1j * np.asarray(omega, dtype=float))


def zc_polynomials(act: Actuator, gains: Gains) -> tuple[np.ndarray, np.ndarray]:
    """Delay-free Z_c of eq. (5): (k j_m s + k b_m) / (j_m s² + (b_m + k K_D) s + k(1 + K_P))."""
    jm, bm, k = act.jm, act.bm, act.k
    return (np.array([k * jm, k * bm]), np.array([jm, bm + k * gains.kd, k * (1.0 + gains.kp)]))


def _fpoly(coeffs_high_first: RealSequence | Sequence[flint.fmpq]) -> flint.fmpq_poly:
    return flint.fmpq_poly(
        [
            q(float(c)) if not isinstance(c, flint.fmpq) else c
            for c in reversed(list(coeffs_high_first))
        ]
    )


def _reflect(p: flint.fmpq_poly) -> flint.fmpq_poly:
    """p(−s)."""
    return flint.fmpq_poly([c if i % 2 == 0 else -c for i, c in enumerate(p.coeffs())])


def _re_numerator_x(num: flint.fmpq_poly, den: flint.fmpq_poly) -> list:
    """Coefficients (highest first, in x = ω²) of Re[num(jω) · den(−jω)], exact."""
    e = (num * _reflect(den)).coeffs()  # low first
    px = [(-1 if m % 2 else 1) * e[2 * m] for m in range((len(e) + 1) // 2)]
    return list(reversed([flint.fmpq(c) for c in px]))


@dataclass(frozen=True)
class QCertificate:
    """Exact verdict on Z = Z_c (1 − Q), delay-free, for Q given by float coefficients.

    Attributes
    ----------
    passive : bool
        Proven positive real: ``stable`` and ``re_nonnegative``.
    stable : bool
        Routh–Hurwitz (exact) on the Q denominator and the Z_c denominator.
    re_nonnegative : bool
        Re Z(jω) ≥ 0 for all ω ≥ 0, by Arb real-root isolation of its numerator
        polynomial in x = ω² (exact rational coefficients).
    sign_change_omegas : tuple of float
        ω (rad/s) where Re Z changes sign (empty when ``re_nonnegative``).
    touch_omegas : tuple of float
        ω (rad/s) where Re Z touches zero without changing sign.
    degree : int
        Degree of the Re-numerator polynomial in x.
    method, statement : str
    """

    passive: bool
    stable: bool
    re_nonnegative: bool
    sign_change_omegas: tuple[float, ...]
    touch_omegas: tuple[float, ...]
    degree: int
    method: str
    statement: str

    def to_dict(self) -> dict:
        return {
            "passive": self.passive,
            "stable": self.stable,
            "re_nonnegative": self.re_nonnegative,
            "sign_change_omegas_rad_s": list(self.sign_change_omegas),
            "touch_omegas_rad_s": list(self.touch_omegas),
            "degree_in_x": self.degree,
            "method": self.method,
            "statement": self.statement,
        }


def certify_q(act: Actuator, gains: Gains, num: RealSequence, den: RealSequence) -> QCertificate:
    """Exactly decide whether Z = Z_c (1 − N/D) (delay-free eq. 5) is positive real.

    Parameters
    ----------
    act : Actuator
        Only j_m, b_m, k are used (delay-free model).
    gains : Gains
        K_P, K_D.
    num, den : sequence of float
        Q(s) = N(s)/D(s), coefficients highest first, s in rad/s. Every float
        is taken as the exact rational it represents.

    Returns
    -------
    QCertificate
    """
    J, B, K, KP, KD = (q(v) for v in (act.jm, act.bm, act.k, gains.kp, gains.kd))
    n_q, d_q = _fpoly(num), _fpoly(den)
    den_c = flint.fmpq_poly([K * (1 + KP), B + K * KD, J])
    num_c = flint.fmpq_poly([K * B, K * J])
    d_list = list(reversed(d_q.coeffs()))
    c_list = list(reversed(den_c.coeffs()))
    stable = bool(d_q.degree() >= 0 and hurwitz_stable(d_list) and hurwitz_stable(c_list))
    z_num = num_c * (d_q - n_q)
    z_den = den_c * d_q
    px = _re_numerator_x(z_num, z_den)
    sign = halfline_sign(px)
    odd = tuple(math.sqrt(x) for x in sign.sign_change_roots)
    even = tuple(math.sqrt(x) for x in sign.touch_roots)
    method = (
        "exact rational: Routh-Hurwitz on the denominators; Arb real-root isolation "
        "of the numerator of Re Z(jw) in x = w^2 (python-flint)"
    )
    passive = stable and sign.nonnegative
    if passive:
        statement = (
            "proven: Z = Z_c (1 - Q) (delay-free eq. 5) is stable and Re Z(jw) >= 0 "
            "for every w >= 0, hence positive real"
        )
    elif not stable:
        statement = "Z = Z_c (1 - Q) has a pole in the closed right half plane: not positive real"
    else:
        roots = ", ".join(f"{w:.6g}" for w in odd) or "(leading coefficient negative)"
        statement = f"proven not passive: Re Z(jw) changes sign at w = {roots} rad/s"
    return QCertificate(
        passive, stable, bool(sign.nonnegative), odd, even, sign.degree, method, statement
    )


@dataclass(frozen=True)
class RobustnessCheck:
    """|Q(jω) Δ_H(jω)| (Δ_H with the actuator's delays) against a bound.

    Attributes
    ----------
    ok : bool
        ``max_grid <= bound`` and ``tail <= bound``.
    max_grid : float
        Largest |Q Δ_H| on the dense grid.
    omega_max : float
        Where it occurs, rad/s.
    grid : tuple of float
        (ω_lo, ω_hi, number of points) of the log grid, rad/s.
    tail : float
        Analytic upper bound of |Q Δ_H| for every ω ≥ ω_hi (inf when the bound
        does not apply there).
    violations : tuple of float
        Grid frequencies (rad/s) where the bound is exceeded (at most 32).
    """

    ok: bool
    bound: float
    max_grid: float
    omega_max: float
    grid: tuple[float, float, int]
    tail: float
    violations: tuple[float, ...] = field(default=())

    def to_dict(self) -> dict:
        return {
            "ok": self.ok,
            "bound": self.bound,
            "max_grid": self.max_grid,
            "omega_max_rad_s": self.omega_max,
            "grid_rad_s": list(self.grid),
            "tail_bound": self.tail,
            "violations_rad_s": list(self.violations),
            "statement": "dense-grid check of |Q dH| <= bound (not a proof between grid "
            "points) plus a float upper bound above the grid's end",
        }


def _tail_bound(act: Actuator, gains: Gains, num: np.ndarray, den: np.ndarray, w: float) -> float:
    """Upper bound of |Q(jω) Δ_H(jω)| for all ω ≥ w (float arithmetic, generous).

    |Q| ≤ Σ|n_i| ω^i / lower(|D|), with |D(jω)| ≥ |d_0| ω^m − Σ_{i<m} |d_i| ω^i;
    both bounds divided by ω^(m−2) are monotone in ω. |Δ_H| ≤ 1 + |H_c/H_n| =
    1 + |den_n| / |den_c,delayed| with the delayed denominator bounded below
    by j_m ω² − b_m ω − k (1 + |K_P| + |K_D| ω).
    """
    num = np.trim_zeros(np.asarray(num, float), "f")
    den = np.asarray(den, float)
    m = den.size - 1
    if num.size == 0:
        return 0.0
    deg_n = num.size - 1
    if deg_n > m - 2:
        return math.inf
    upper_n = sum(abs(c) * w ** (deg_n - i) for i, c in enumerate(num)) / w ** (m - 2)
    lower_d = (
        abs(den[0]) * w**m - sum(abs(c) * w ** (m - i) for i, c in enumerate(den) if i > 0)
    ) / w ** (m - 2)
    if lower_d <= 0 or 2.0 * abs(den[0]) * w <= abs(den[1]):  # bound must increase for ω ≥ w
        return math.inf
    q_bound = upper_n / lower_d
    jm, bm, k, kp, kd = act.jm, act.bm, act.k, gains.kp, gains.kd
    lo_c = jm * w * w - bm * w - k * (1.0 + abs(kp) + abs(kd) * w)
    if lo_c <= 0:
        return math.inf
    # |den_n| ≤ j_m ω² + (b_m + k|K_D|) ω + k|1 + K_P|; its ratio to lo_c tends to 1 from
    # above; it is evaluated at w after checking that it decreases on [w, 10⁶ w]
    ws = w * np.geomspace(1.0, 1e6, 400)
    hi_n = jm * ws * ws + (bm + k * abs(kd)) * ws + k * abs(1.0 + kp)
    lo = jm * ws * ws - bm * ws - k * (1.0 + abs(kp) + abs(kd) * ws)
    ratio = hi_n / lo
    if np.any(lo <= 0) or np.any(np.diff(ratio) > 0):
        return math.inf
    return float(q_bound * (1.0 + ratio[0]))


def robustness_check(
    act: Actuator,
    gains: Gains,
    num: RealSequence,
    den: RealSequence,
    bound: float,
    *,
    omega_lo: float = 1e-2,
    omega_hi: float = 1e5,
    points: int = 20000,
) -> RobustnessCheck:
    """Check |Q(jω) Δ_H(jω)| ≤ ``bound`` (Δ_H of eq. 7 with the actuator's delays).

    Parameters
    ----------
    act, gains
        The actuator (its delays define Δ_H) and PD gains.
    num, den : sequence of float
        Q(s), highest power first, s in rad/s.
    bound : float
        Required bound (< 1 gives DOB-loop stability by the small-gain theorem
        when H_c with delays is stable).
    omega_lo, omega_hi : float
        Log grid range, rad/s.
    points : int
        Grid size.
    """
    w = np.geomspace(omega_lo, omega_hi, points)
    qv = polyval_jw(num, w) / polyval_jw(den, w)
    mag = np.abs(qv * model_error(act, gains, w))
    i = int(np.argmax(mag))
    tail = _tail_bound(act, gains, np.asarray(num, float), np.asarray(den, float), omega_hi)
    bad = w[mag > bound]
    if bad.size > 32:
        bad = bad[np.argsort(-mag[mag > bound])[:32]]
    ok = bool(mag[i] <= bound and tail <= bound)
    return RobustnessCheck(
        ok,
        float(bound),
        float(mag[i]),
        float(w[i]),
        (float(omega_lo), float(omega_hi), int(points)),
        tail,
        tuple(float(v) for v in np.sort(bad)),
    )


def _pair_roots(roots: np.ndarray, tol: float = 1e-9) -> list[np.ndarray]:
    """Group roots into real-coefficient factors of degree ≤ 2 (highest first)."""
    roots = np.asarray(roots, dtype=complex)
    cplx = [r for r in roots if abs(r.imag) > tol * max(1.0, abs(r))]
    real = sorted((r.real for r in roots if abs(r.imag) <= tol * max(1.0, abs(r))), key=abs)
    factors = []
    for r in cplx:
        if r.imag > 0:
            factors.append(np.array([1.0, -2.0 * r.real, abs(r) ** 2]))
    for i in range(0, len(real) - 1, 2):
        a, b = real[i], real[i + 1]
        factors.append(np.array([1.0, -(a + b), a * b]))
    if len(real) % 2:
        factors.append(np.array([1.0, -real[-1]]))
    return factors


def sos_factor(basis: SectionBasis, num: RealSequence) -> np.ndarray:
    """Q = N/D as cascaded second-order sections.

    Returns
    -------
    numpy.ndarray, shape (n_sections, 6)
        Rows ``[b0, b1, b2, a0, a1, a2]``: section b0 s² + b1 s + b2 over
        a0 s² + a1 s + a2 (continuous time, s in rad/s). Denominators are the
        basis sections; numerators pair the zeros of N (found numerically),
        matched to poles by magnitude; every section but the first has unit DC
        gain where its zeros allow it, the first carries the overall gain.
    """
    num = np.trim_zeros(np.asarray(num, float), "f")
    dens = sorted(basis.section_denominators(), key=lambda d: d[2])
    n = len(dens)
    if num.size == 0:
        out = np.zeros((n, 6))
        out[:, 3:] = np.array(dens)
        return out
    lead = num[0]
    facs = _pair_roots(np.roots(num)) if num.size > 1 else []
    facs = sorted(facs, key=lambda f: abs(f[-1]) ** (1.0 / (len(f) - 1)))
    if len(facs) > n:
        raise InvalidParameter("num", len(num), "more zero factors than sections")
    rows = []
    gain = lead
    for i, d in enumerate(dens):
        b = np.zeros(3)
        if i < len(facs):
            f = facs[i]
            b[3 - len(f) :] = f
        else:
            b[2] = 1.0
        if b[2] != 0.0:  # normalise to unit DC gain, move the factor into the overall gain
            scale = d[2] / b[2]
            b = b * scale
            gain = gain / scale
        rows.append(np.concatenate([b, d]))
    out = np.array(rows)
    out[0, :3] *= gain
    return out


@dataclass(frozen=True)
class DesignMetrics:
    """Independent frequency-response figures of one DOB design (one table row).

    Attributes
    ----------
    label : str
    worst_abs_z : float
        max |Z(jω)| over the band, delay-free nominal model, N·m·s/rad.
    worst_freq_hz : float
        Where the maximum is attained, Hz.
    abs_z_1hz : float
        |Z(j 2π·1 Hz)|, N·m·s/rad.
    min_re_z : float
        min Re Z(jω) on a dense log grid 0.01 rad/s – 1 kHz, delay-free, N·m·s/rad
        (the infimum over all ω is 0, the limit ω → ∞).
    min_re_z_hz : float
        Where it occurs, Hz.
    max_q_dh : float
        max |αQ Δ_H| on a log grid 0.01–10⁵ rad/s (Δ_H with the actuator's delays).
    passive_certified : bool
        Exact certificate of the delay-free Z (see :func:`certify_q`).
    worst_abs_z_delayed, min_re_z_delayed, min_re_z_delayed_hz : float
        The same figures for eq. (7) with the actuator's delays (min Re over
        0.01 rad/s – 1 kHz, and where, Hz); no certificate, for information.
    """

    label: str
    worst_abs_z: float
    worst_freq_hz: float
    abs_z_1hz: float
    min_re_z: float
    min_re_z_hz: float
    max_q_dh: float
    passive_certified: bool
    worst_abs_z_delayed: float
    min_re_z_delayed: float
    min_re_z_delayed_hz: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def design_metrics(
    label: str,
    actuator: Actuator,
    gains: Gains,
    q_of_omega,
    band_hz: RealSequence,
    passive_certified: bool,
) -> DesignMetrics:
    """Evaluate a design from its Q(jω) alone (complex128, eqs. 5 and 7).

    Parameters
    ----------
    label : str
    actuator : Actuator
        With its delays (used for Δ_H and the delayed columns).
    gains : Gains
    q_of_omega : callable
        ω (rad/s, array) → α Q(jω) (complex array).
    band_hz : (float, float)
        Band of the worst-case |Z|, Hz.
    passive_certified : bool
        Recorded as given (from the caller's exact certificate).
    """
    lo, hi = (float(v) for v in band_hz)
    nd = actuator.without_delays()
    wb = np.geomspace(TWO_PI * lo, TWO_PI * hi, 4001)
    zb = controlled_impedance(nd, gains, wb) * (1.0 - q_of_omega(wb))
    i = int(np.argmax(np.abs(zb)))
    w1 = np.array([TWO_PI])
    z1 = controlled_impedance(nd, gains, w1) * (1.0 - q_of_omega(w1))
    wg = np.geomspace(*GRID, 40001)
    qg = q_of_omega(wg)
    qdh = np.abs(qg * model_error(actuator, gains, wg))
    wd = np.geomspace(GRID[0], TWO_PI * 1000.0, 40001)
    qd = q_of_omega(wd)
    zg = controlled_impedance(nd, gains, wd) * (1.0 - qd)
    zd = (
        controlled_impedance(actuator, gains, wd)
        * (1.0 - qd)
        / (1.0 + qd * model_error(actuator, gains, wd))
    )
    qbd = q_of_omega(wb)
    zbd = (
        controlled_impedance(actuator, gains, wb)
        * (1.0 - qbd)
        / (1.0 + qbd * model_error(actuator, gains, wb))
    )
    k = int(np.argmin(zg.real))
    return DesignMetrics(
        label,
        float(np.abs(zb[i])),
        float(wb[i] / TWO_PI),
        float(np.abs(z1[0])),
        float(zg.real[k]),
        float(wd[k] / TWO_PI),
        float(qdh.max()),
        bool(passive_certified),
        float(np.abs(zbd).max()),
        float(zd.real.min()),
        float(wd[int(np.argmin(zd.real))] / TWO_PI),
    )


def comparison_rows(
    actuator: Actuator,
    gains: Gains,
    band_hz: RealSequence,
    num: RealSequence,
    den: RealSequence,
    certified: bool,
    butterworth_hz: float = 10.0,
) -> tuple[tuple[DesignMetrics, ...], float]:
    """PD only, Butterworth Q at its certified α_max (delay-free), and the given Q.

    Returns the three :class:`DesignMetrics` rows and the Butterworth α_max.
    """
    nd = actuator.without_delays()
    am = alpha_max(nd, gains, butterworth_hz)
    if am.alpha is None:
        raise InfeasibleDesign(
            f"Butterworth {butterworth_hz:g} Hz reference: no passive alpha ({am.status})",
            constraint="passivity",
        )
    qb = DobFilter(cutoff_hz=butterworth_hz)
    b_cert = certify_q(nd, gains, [am.alpha * qb.q0], [1.0, qb.q1, qb.q0])
    pd_cert = certify_q(nd, gains, [0.0], [1.0])
    num, den = np.asarray(num, float), np.asarray(den, float)
    rows = (
        design_metrics(
            "PD only (alpha = 0)",
            actuator,
            gains,
            lambda w: np.zeros(np.shape(w), complex),
            band_hz,
            pd_cert.passive,
        ),
        design_metrics(
            f"Butterworth {butterworth_hz:g} Hz, alpha_max = {am.alpha:.4f}",
            actuator,
            gains,
            lambda w: am.alpha * dob_filter_response(qb, w),
            band_hz,
            b_cert.passive and am.certified,
        ),
        design_metrics(
            "synthesized Q",
            actuator,
            gains,
            lambda w: polyval_jw(num, w) / polyval_jw(den, w),
            band_hz,
            certified,
        ),
    )
    return rows, float(am.alpha)
