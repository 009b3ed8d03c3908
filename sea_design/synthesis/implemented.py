"""Q synthesis on the loop that runs (``synthesize_q(..., model="implemented")``).

The synthesized Q is exported as Tustin sections (one constant c) inside the
discrete controller of :mod:`sea_design.discrete.design`; the loop that runs is
that controller on the ZOH plant with the delays T_i, T_o, seen from a
continuous environment port (:mod:`sea_design.passivity.sampled_port`). With
the DOB gain in Q (α = 1) the exported controller is, exactly,

    K_y = N/D,  N = C + Q E,  D = 1 − Q,  E = (1 + C) H_n⁻¹ − C

(C the Tustin PD with its D filter, H_n⁻¹ and Q at the Tustin image
s_w = j c tan(θT/2)), and Q(s_w) = Σ θ_i B_i(s_w) is linear in the basis weights.
At each baseband frequency θ ∈ [0, π/T] the criterion of
:mod:`sea_design.passivity.sampled_operator` (first harmonic minus what the
aliases cost) is

    φ(θ) = Re Z_p + B − Re(κ w) − β |κ|²,   κ = N / (D + N P_d)

with w = a_0 b_0 + d_0 ḡ_ab,r, β = (the bracket)/2 ≥ 0 and Re Z_p fixed by the
plant and B; κ (the Youla parameter of the loop) is a Möbius function of the
single complex number q = Q(s_w). Multiplying by |D + N P_d|²,

    φ ≥ μ  ⇔  F(q) = a |q|² + 2 Re(g q) + e ≥ 0

with real a, e and complex g per θ (:meth:`LoopTerms.criterion_form`): exactly,
with no approximation. Where a ≤ 0 this is a convex quadratic constraint on θ;
where a > 0, |q|² is replaced by its tangent at the previous round's Q (a lower
bound: the constraint is then a convex *restriction*, exact at the previous
round; a convex–concave procedure). The objective, the worst first-harmonic
|Ĝ_00| = |g_0 + q g_1| / |d_0 + q d_1| over the band, is lowered by Dinkelbach
rounds: minimise max (|g_0 + q g_1| − t ℓ(q)) / |d_ref| with t the previous
round's worst |Ĝ_00| and ℓ ≤ |d_0 + q d_1| the tangent of |·| at the previous
round. A trust region |q − q_ref| ≤ ρ |d_ref| / |d_1| keeps the closed loop's
characteristic function within ρ < 1 of the previous round's (Rouché, on the
grid; stability is proven afterwards). Every round's θ stays feasible on the
grid, and the worst |Ĝ_00| does not increase.

The result is then **certified** by :func:`~sea_design.passivity.sampled.check_sampled`
with the same B on the actual exported controller (its float coefficients, the
sections of :func:`~sea_design.synthesis.basis.sos_factor` paired by
:func:`~sea_design.discrete.design.discretize`). Where the proof fails, its
witness frequency is added to the grid with a larger margin nearby and the
program re-solved; an outcome that is still not proven is returned with
``certified=False`` and the witness, never as certified.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._units import TWO_PI
from .._validate import finite, positive
from ..discrete.design import DiscreteControllerDesign, discretize
from ..errors import CertificationError, InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..model.sampled import sampled_loop
from ..passivity.certify import alpha_max
from ..passivity.sampled import METHOD, check_sampled, env_damping_bracket, theta_grid
from ..passivity.sampled_operator import SampledOperator
from ..passivity.sampled_port import actuator_port
from ..tuning.pd import tune_pd
from .basis import SectionBasis, sos_factor
from .loop import LoopProgram, Tracking, convex_rounds, loop_terms

__all__ = [
    "SynthesisModel",
    "IMPLEMENTED_METHOD",
    "IMPLEMENTED_MODEL",
    "DEFAULT_IMPLEMENTED_MARGIN",
    "ImplementedMetrics",
    "ImplementedCheck",
    "ImplementedSolution",
    "implemented_metrics",
    "implemented_basis",
    "synthesize_implemented",
    "deployed_gains",
]

SynthesisModel = Literal["continuous", "implemented"]

#: What the certificate of ``model="implemented"`` is about.
IMPLEMENTED_MODEL = (
    "the loop that runs: the exported controller (its float coefficients, Q as Tustin "
    "sections), ZOH plant with the delays T_i, T_o, continuous environment port with a "
    "damper B, all aliases"
)
#: How the synthesis and its certificate are computed.
IMPLEMENTED_METHOD = (
    "convex-concave rounds (cvxpy SOCP) on the exact per-frequency quadratic form of the "
    "sampled-data criterion f(theta) (first harmonic and alias terms) in q = Q(s_w), on a "
    "theta-grid of [0, pi/T]; certified afterwards by check_sampled with the same B: " + METHOD
)
#: Solve/check passes at most (dense-grid refinements and certificate refinements).
_MAX_PASSES = 6
#: ``match_bandwidth``: |H| ≥ 1/√2 is imposed up to this fraction of the matched bandwidth.
_BW_FLOOR = 0.97
#: Default margin μ of φ ≥ μ on the grid, as a fraction of B (N·m·s/rad after scaling).
DEFAULT_IMPLEMENTED_MARGIN = 0.01


@dataclass(frozen=True)
class ImplementedMetrics:
    """One design measured on the loop that runs (first-harmonic Ĝ_00 of its exported controller).

    Attributes
    ----------
    label : str
    worst_abs_z, worst_freq_hz : float
        max |Ĝ_00| over the band (N·m·s/rad, 2001 log points) and where (Hz).
    abs_z_1hz : float
        |Ĝ_00| at 1 Hz, N·m·s/rad.
    b_star_lower, b_star_upper : float
        Certified bracket of b*, the least environment damping for a passive
        coupling, N·m·s/rad (:func:`~sea_design.passivity.sampled.env_damping_bracket`).
    b_star_certified : bool
    bandwidth_hz, peak_db : float
        −3 dB bandwidth (Hz) and peak (dB) of the torque response τ_k/τ_d of the
        loop that runs (:func:`~sea_design.model.sampled.sampled_loop`, a state-space
        code path), on 4000 log points from 0.1 Hz to 0.8 Nyquist.
    """

    label: str
    worst_abs_z: float
    worst_freq_hz: float
    abs_z_1hz: float
    b_star_lower: float
    b_star_upper: float
    b_star_certified: bool
    bandwidth_hz: float = math.nan
    peak_db: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "worst_abs_z": self.worst_abs_z,
            "worst_freq_hz": self.worst_freq_hz,
            "abs_z_1hz": self.abs_z_1hz,
            "b_star_lower": self.b_star_lower,
            "b_star_upper": self.b_star_upper,
            "b_star_certified": self.b_star_certified,
            "bandwidth_hz": self.bandwidth_hz,
            "peak_db": self.peak_db,
        }


def implemented_metrics(
    label: str,
    design: DiscreteControllerDesign,
    actuator: Actuator,
    band_hz: tuple[float, float],
    *,
    b_star: bool = True,
) -> ImplementedMetrics:
    """:class:`ImplementedMetrics` of an exported ``design`` on ``actuator`` (its delays)."""
    op = SampledOperator(actuator_port(design, actuator))
    w = TWO_PI * np.geomspace(band_hz[0], band_hz[1], 2001)
    z = np.abs(op.first_harmonic_float(w))
    z1 = float(np.abs(op.first_harmonic_float(np.array([TWO_PI])))[0])
    i = int(np.argmax(z))
    lo = hi = math.nan
    ok = False
    if b_star:
        br = env_damping_bracket(op.port, operator=op)
        lo, hi, ok = br.lower, br.upper, br.certified
    f = np.geomspace(0.1, 0.4 * design.rate_hz, 4000)
    h = np.abs(sampled_loop(design, actuator).torque_response(TWO_PI * f))
    return ImplementedMetrics(
        label, float(z[i]), float(w[i] / TWO_PI), z1, lo, hi, ok, _bandwidth(f, h), _peak_db(h)
    )


def _bandwidth(f: np.ndarray, h: np.ndarray) -> float:
    """First crossing of |H| below |H(f_0)|/√2 (linear in f and dB between points), Hz."""
    db = 20.0 * np.log10(h)
    lvl = db[0] - 10.0 * math.log10(2.0)
    below = np.flatnonzero(db < lvl)
    if below.size == 0 or below[0] == 0:
        return math.nan
    i = int(below[0])
    return float(f[i - 1] + (lvl - db[i - 1]) / (db[i] - db[i - 1]) * (f[i] - f[i - 1]))


def _peak_db(h: np.ndarray) -> float:
    return float(20.0 * np.log10(np.max(h) / h[0]))


@dataclass(frozen=True)
class ImplementedCheck:
    """The certificate of a Q synthesized on the loop that runs, and what it achieves.

    Attributes
    ----------
    certified : bool
        Passivity of the exported controller's loop with environment damping B
        *proven* (:func:`~sea_design.passivity.sampled.check_sampled`); False for
        "not passive" and for "undecided".
    passive, verdict_certified : bool
        The check's verdict and whether that verdict (either way) is a proof.
    env_damping : float
        B, N·m·s/rad; ``env_damping_source`` says where it came from.
    statement : str
        The certificate's statement.
    witness : dict or None
        The proof of "not passive" (kind, omega in rad/s, harmonic, bound).
    method, model : str
    rate_hz, d_filter_hz, total_delay_s : float
        The exported controller's rate and D filter (Hz) and T_i + T_o (s).
    margin : float
        μ of φ ≥ μ on the grid, N·m·s/rad.
    grid_points : int
        θ-grid size of the last solve.
    min_criterion_grid : float
        min φ on that grid (float, N·m·s/rad).
    grid_feasible : bool
        φ ≥ 0 on the grid (float): False means the convex rounds found no Q that
        meets the criterion with this B even on the grid (B too small for these
        gains, or a solver breakdown; see ``notes``).
    rounds, certificate_rounds : int
        Convex rounds in total, and certify/refine passes.
    design : ImplementedMetrics
        The synthesized Q's exported controller measured on the loop that runs.
    comparison : tuple of ImplementedMetrics
        PD alone (α = 0) and the Butterworth DOB at the same gains and rate.
    butterworth_alpha : float
        α of the Butterworth comparison.
    notes : tuple of str
    """

    certified: bool
    passive: bool
    verdict_certified: bool
    env_damping: float
    env_damping_source: str
    statement: str
    witness: dict[str, Any] | None
    method: str
    model: str
    rate_hz: float
    d_filter_hz: float
    total_delay_s: float
    margin: float
    grid_points: int
    min_criterion_grid: float
    grid_feasible: bool
    rounds: int
    certificate_rounds: int
    design: ImplementedMetrics
    comparison: tuple[ImplementedMetrics, ...] = ()
    butterworth_alpha: float = math.nan
    notes: tuple[str, ...] = field(default=())

    @property
    def improvement(self) -> float | None:
        """Butterworth worst |Ĝ_00| / synthesized worst |Ĝ_00| on the loop that runs."""
        bw = [m for m in self.comparison if m.label.startswith("Butterworth")]
        return bw[0].worst_abs_z / self.design.worst_abs_z if bw else None

    def to_dict(self) -> dict[str, Any]:
        return {
            "certified": self.certified,
            "passive": self.passive,
            "verdict_certified": self.verdict_certified,
            "env_damping": self.env_damping,
            "env_damping_source": self.env_damping_source,
            "statement": self.statement,
            "witness": self.witness,
            "method": self.method,
            "model": self.model,
            "rate_hz": self.rate_hz,
            "d_filter_hz": self.d_filter_hz,
            "total_delay_s": self.total_delay_s,
            "margin": self.margin,
            "grid_points": self.grid_points,
            "min_criterion_grid": self.min_criterion_grid,
            "grid_feasible": self.grid_feasible,
            "rounds": self.rounds,
            "certificate_rounds": self.certificate_rounds,
            "design": self.design.to_dict(),
            "comparison": [m.to_dict() for m in self.comparison],
            "butterworth_alpha": self.butterworth_alpha,
            "improvement": self.improvement,
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class ImplementedSolution:
    """What :func:`synthesize_implemented` returns (wrapped into a ``QSynthesis``).

    ``theta``: basis weights; ``num``, ``den``: Q's continuous coefficients (highest
    first, s in rad/s; Q(0) set exactly); ``design``: the exported controller
    (α = 1); ``check``: its certificate; ``value``: the last worst |Ĝ_00| on the
    band grid; ``seconds``: wall time.
    """

    theta: np.ndarray
    num: np.ndarray
    den: np.ndarray
    design: DiscreteControllerDesign
    check: ImplementedCheck
    value: float
    seconds: float


def implemented_basis(rate_hz: float) -> SectionBasis:
    """Default basis of ``model="implemented"``: 16 double real poles log-spaced over
    0.02 Hz – min(300 Hz, 0.3 rate_hz).

    Wider and denser than the continuous default (10 over 0.05–200 Hz): with the
    torque bandwidth held at the Butterworth design's, the worst |Z| of the loop
    that runs is set below 1 Hz, where the default basis's lowest pole (0.05 Hz)
    cannot shape Q (``docs/q_synthesis_implemented.md``).
    """
    top = min(300.0, 0.3 * positive("rate_hz", rate_hz))
    return SectionBasis.log_spaced(16, 0.02, top, damping=1.0)


def _butterworth_alpha(actuator: Actuator, gains: Gains, cutoff_hz: float) -> float:
    a = getattr(gains, "alpha", None)
    if isinstance(a, float) and math.isfinite(a):
        return a  # the α the (implemented) gains were tuned for
    r = alpha_max(actuator.without_delays(), gains, cutoff_hz)
    if r.alpha is None:
        raise InvalidParameter("gains", (gains.kp, gains.kd), "no passive Butterworth alpha")
    return float(r.alpha)


def synthesize_implemented(
    actuator: Actuator,
    gains: Gains,
    band: tuple[float, float],
    basis: SectionBasis,
    *,
    rate_hz: float,
    env_damping: float | None,
    d_filter_hz: float | None,
    dc_gain: float | None,
    margin: float,
    max_rounds: int,
    grid_points: int,
    solver: str,
    butterworth_hz: float,
    compare: bool,
    match_bandwidth: bool | tuple[float, float] = False,
) -> ImplementedSolution:
    """Synthesize Q on the loop that runs and certify it (see the module docstring).

    Parameters
    ----------
    actuator : Actuator
        The plant with its delays T_i, T_o (s).
    gains : Gains
        K_P, K_D (and the D filter ``d_filter_tau``, s, if ``d_filter_hz`` is None);
        a :class:`~sea_design.tuning.PDDesign` tuned on the implemented loop
        carries the α of its Butterworth DOB, used for the comparison.
    band : (float, float)
        Band of the objective, Hz.
    basis : SectionBasis
        Fixed-pole basis of Q (every pole below Nyquist).
    rate_hz : float
        Controller rate, Hz.
    env_damping : float or None
        B, N·m·s/rad (> 0); None: b* (certified upper end) of the Butterworth
        design at the same gains.
    d_filter_hz : float or None
        D-filter cutoff, Hz (default: the controller's).
    dc_gain : float or None
        Q(0) (None: free in [0, 1]).
    margin : float
        μ/B: the grid constraint is φ ≥ margin · B (4 margin · B + 10⁻³ B within
        ±5 % of a witness frequency after a failed certificate).
    max_rounds : int
        Convex rounds per pass (6 passes at most: refinements after the dense
        float check, 12 000 points, and after a failed certificate).
    grid_points : int
        Size of the θ-grid (:func:`~sea_design.passivity.sampled.theta_grid`).
    solver : str
        cvxpy solver.
    butterworth_hz : float
        Cutoff of the Butterworth comparison, Hz.
    compare : bool
        Measure PD alone and the Butterworth design (needed when ``env_damping`` is
        None or ``match_bandwidth``).
    match_bandwidth : bool or (float, float)
        Constrain the torque response of the loop that runs to the Butterworth
        design's (True), or to a given (bandwidth Hz, peak dB): |H| ≥ 1/√2 up to
        0.97 × the −3 dB bandwidth, |H| ≤ 1/√2 there, and |H| ≤ the peak
        everywhere below 0.8 Nyquist (on grids; the achieved values are measured
        afterwards and reported).
    """
    rate = positive("rate_hz", rate_hz)
    mu_rel = finite("margin", margin)
    if not 0.0 <= mu_rel < 1.0:
        raise InvalidParameter("margin", margin, "must lie in [0, 1) (a fraction of B)")
    if max(basis.poles) >= math.pi * rate:
        raise InvalidParameter(
            "basis", max(basis.poles) / TWO_PI, f"a pole (Hz) is not below Nyquist {rate / 2:g} Hz"
        )
    t0 = time.perf_counter()
    notes: list[str] = []
    pd_alone = discretize(actuator, gains, 0.0, DobFilter(butterworth_hz), rate, d_filter_hz)
    comparison: tuple[ImplementedMetrics, ...] = ()
    alpha_b = math.nan
    source = "given"
    if compare or env_damping is None or match_bandwidth is True:
        alpha_b = _butterworth_alpha(actuator, gains, butterworth_hz)
        bw = discretize(actuator, gains, alpha_b, DobFilter(butterworth_hz), rate, d_filter_hz)
        comparison = (
            implemented_metrics("PD only (alpha = 0)", pd_alone, actuator, band),
            implemented_metrics(
                f"Butterworth {butterworth_hz:g} Hz, alpha = {alpha_b:.6g}", bw, actuator, band
            ),
        )
    if env_damping is None:
        env = comparison[1].b_star_upper
        if not (comparison[1].b_star_certified and math.isfinite(env)):
            raise CertificationError("b* of the Butterworth design could not be certified")
        source = "b* (certified upper end) of the Butterworth design at the same gains"
    else:
        env = positive("env_damping", env_damping)
    op = SampledOperator(actuator_port(pd_alone, actuator))
    wb = TWO_PI * np.geomspace(band[0], band[1], 201)
    bterms = loop_terms(op, actuator, gains, pd_alone, basis, wb, env)
    track = None
    if match_bandwidth is not False:
        if match_bandwidth is True:
            f_bw, peak_db = comparison[1].bandwidth_hz, comparison[1].peak_db
        else:
            f_bw, peak_db = (finite("match_bandwidth", v) for v in match_bandwidth)
            if f_bw <= band[0] or f_bw >= 0.4 * rate:
                raise InvalidParameter("match_bandwidth", f_bw, "must lie in (band lo, 0.4 rate)")
        peak = 10.0 ** (peak_db / 20.0)
        if not math.isfinite(f_bw):
            raise CertificationError("the Butterworth design has no -3 dB bandwidth to match")
        fp = np.geomspace(band[0], f_bw * _BW_FLOOR, 60)  # bandwidth in [0.97, 1] f_bw
        fk = np.geomspace(band[0], 0.8 * 0.5 * rate, 400)
        ft = np.concatenate([fp, [f_bw], fk])
        low = np.concatenate([np.full(fp.size, 1 / math.sqrt(2)), [0.0], np.zeros(fk.size)])
        inf = np.full(fp.size, math.inf)
        high = np.concatenate([inf, [1 / math.sqrt(2)], np.full(fk.size, peak)])
        tterms = loop_terms(op, actuator, gains, pd_alone, basis, TWO_PI * ft, env)
        track = Tracking(tterms, low, high)
        notes.append(
            f"torque response matched: -3 dB in [{_BW_FLOOR:g}, 1] x {f_bw:.4g} Hz, "
            f"peak <= {peak_db:+.3g} dB"
        )
    grid = theta_grid(op, grid_points)
    grid = grid[grid > 0]
    # below the estimation grid's start (1e-4 pi/T): down to 1 % of the lowest basis pole
    low = np.geomspace(1e-2 * min(basis.poles), grid[0], 60)
    grid = np.unique(np.concatenate([low, grid]))
    extra = np.zeros(0)
    boost = np.zeros(0)
    theta = np.zeros(basis.size)
    rounds = passes = 0
    chk = None
    design = None
    num = den = np.zeros(1)
    # the dense float check between the solves (the split-form criterion, as the
    # certificate evaluates it): cheaper than a failed proof
    top = math.pi * rate
    dense = np.unique(
        np.concatenate([np.geomspace(low[0], top, 8000), np.linspace(1.0, top, 4000)])
    )
    dterms = loop_terms(op, actuator, gains, pd_alone, basis, dense, env)
    refined = 0
    for passes in range(1, _MAX_PASSES + 1):
        w = np.unique(np.concatenate([grid, extra, wb]))
        mu = mu_rel * env * np.ones(w.size)
        for wc in boost:  # a larger margin near every witness so far
            mu = np.where(np.abs(w / wc - 1.0) < 0.05, 4.0 * mu_rel * env + 1e-3 * env, mu)
        terms = loop_terms(op, actuator, gains, pd_alone, basis, w, env)
        prog = LoopProgram(terms, bterms, mu, solver, track)
        theta, n, why, feasible = convex_rounds(prog, theta, mu, dc_gain, max_rounds)
        rounds += n
        notes += [f"pass {passes}: {x}" for x in why]
        if dc_gain is not None:  # Q(0) exactly: the lowest section takes the solver's residue
            theta = theta.copy()
            theta[int(np.argmin(basis.poles))] += dc_gain - float(np.sum(theta))
        dphi = dterms.criterion(dterms.q(theta))
        bad = dense[dphi < 0.5 * mu_rel * env]
        if feasible and bad.size and refined < _MAX_PASSES - 2 and passes < _MAX_PASSES:
            refined += 1
            worst = float(dense[int(np.argmin(dphi))])
            notes.append(
                f"pass {passes}: dense float check: criterion < margin/2 at {bad.size} of "
                f"{dense.size} points (min {float(np.min(dphi)):.3g} N·m·s/rad at {worst:.6g} "
                "rad/s): grid refined there"
            )
            extra = np.concatenate([extra, bad, bad * (1 - 2e-3), bad * (1 + 2e-3)])
            extra = extra[(extra > 0) & (extra <= top)]
            continue
        den = basis.denominator()
        num = basis.numerator(theta)
        if dc_gain is not None:
            num[-1] = den[-1] * dc_gain
        design = discretize(actuator, gains, 1.0, sos_factor(basis, num), rate, d_filter_hz)
        last = passes == _MAX_PASSES
        chk = check_sampled(
            actuator_port(design, actuator), env, budget=200_000 if last else 40_000
        )
        if (chk.passive and chk.certified) or not feasible:
            break
        wit = chk.witness
        if wit is None or not math.isfinite(wit.omega) or wit.omega <= 0:
            if chk.certified or last:  # proven unstable, or the last pass: report as is
                notes.append(f"pass {passes}: not certified ({chk.statement})")
                break
            mu_rel = min(2.0 * mu_rel + 0.005, 0.5)  # undecided: the proof needs room
            notes.append(
                f"pass {passes}: not certified ({chk.statement}); margin raised to {mu_rel:g} B"
            )
            continue
        wo = min(wit.omega, top)
        notes.append(
            f"pass {passes}: not certified ({wit.kind} witness at {wo:.6g} rad/s): "
            "grid refined and margin raised there"
        )
        extra = np.concatenate([extra, wo * (1.0 + np.linspace(-0.05, 0.05, 41))])
        extra = extra[(extra > 0) & (extra <= top)]
        boost = np.append(boost, wo)
    assert chk is not None and design is not None
    phi = terms.criterion(terms.q(theta))
    metrics = implemented_metrics("synthesized Q", design, actuator, band)
    wit = chk.witness
    check = ImplementedCheck(
        certified=bool(chk.passive and chk.certified),
        passive=bool(chk.passive),
        verdict_certified=bool(chk.certified),
        env_damping=float(env),
        env_damping_source=source,
        statement=chk.statement,
        witness=None if wit is None else wit.to_dict(),
        method=IMPLEMENTED_METHOD,
        model=IMPLEMENTED_MODEL,
        rate_hz=rate,
        d_filter_hz=float(design.d_filter_hz),
        total_delay_s=float(actuator.total_delay),
        margin=float(mu_rel * env),
        grid_points=int(w.size),
        min_criterion_grid=float(np.min(phi)),
        grid_feasible=bool(np.all(phi >= 0.0)),
        rounds=rounds,
        certificate_rounds=passes,
        design=metrics,
        comparison=comparison,
        butterworth_alpha=float(alpha_b),
        notes=tuple(notes),
    )
    value = float(np.max(np.abs(bterms.impedance(bterms.q(theta)))))
    return ImplementedSolution(theta, num, den, design, check, value, time.perf_counter() - t0)


def deployed_gains(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    *,
    rate_hz: float,
    d_filter_hz: float | None = None,
    peak_db: float | None = None,
) -> Any:
    """The gains ``sea-design design`` deploys for a demand, which a Q synthesized on the
    loop that runs is built for and compared with: tuned on that loop
    (``tune_pd(method="implemented")``) with the 10 Hz Butterworth DOB at its certified
    α fixed point.

    Parameters
    ----------
    actuator : Actuator
    bandwidth_hz, damping : float
        The demand, Hz and –.
    rate_hz : float
        Controller rate, Hz.
    d_filter_hz, peak_db : float, optional
        As :func:`~sea_design.tuning.tune_pd` (``method="implemented"``).

    Returns
    -------
    PDDesign
    """
    return tune_pd(
        actuator,
        bandwidth_hz,
        damping,
        method="implemented",
        rate_hz=rate_hz,
        alpha="max",
        q=DobFilter(10.0),
        d_filter_hz=d_filter_hz,
        peak_db=peak_db,
    )
