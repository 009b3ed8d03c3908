"""Passivity-constrained synthesis of the DOB filter Q by convex optimisation (beyond the paper).

The paper (Section IV) leaves open whether the passivity limit on the apparent
impedance is physical or can be removed by designing Q. Here Q is a free
filter over a fixed-pole basis (:class:`~sea_design.synthesis.basis.SectionBasis`),

    Q(s) = Σ_i θ_i p_i² / (s² + 2ζ p_i s + p_i²),

so that, with the delay-free nominal impedance Z_c of eq. (5) and
Z = Z_c (1 − Q) (the DOB gain α is absorbed into Q, α = Q(0)):

* Re Z(jω) = Re Z_c − Σ θ_i Re(Z_c B_i) is affine in θ,
* |Z(jω)| is the norm of an affine function of θ,
* |Q(jω) Δ_H(jω)| (Δ_H of eq. 7 with the actuator's delays) is a norm too.

The problem (second-order cone program, solved with cvxpy)::

    minimise   max_{ω ∈ band} |Z(jω)|              (objective="worst"; + a small
               tie-break on the log-frequency mean)  or  mean_{log ω ∈ band} |Z|
    subject to Re Z(jω_k) ≥ μ_k |Z_c(jω_k)|  on a dense grid (delay-free, nominal;
                                            a tiny margin μ_k ≤ 1e-5 against solver
                                            tolerances, → 0 as ω → 0)
               |Q(jω_k) Δ_H(jω_k)| ≤ r      on a dense grid (robust DOB-loop stability)
               Q(0) = 1 (default; full DOB, Z(0) = 0)   or  0 ≤ Q(0) ≤ 1 (``dc_gain=None``)

The float solution is then certified exactly (:func:`~sea_design.synthesis.basis.certify_q`):
if Re Z dips below zero between grid points, the sign-change frequencies are
added to the grid and the problem re-solved; after ``max_rounds`` the filter
is scaled, Q → cQ, until certified (reported in ``scale``).

Sampled-data design margin (``sample_rate_hz``, :mod:`sea_design.synthesis.sampled`):
the certificate above is about the continuous delay-free model; the 1 kHz
controller (ZOH, Tustin, D filter) loses passivity where that model's margin is
tiny. The option adds, on a grid, Re Z_s ≥ μ |Z_s| for the first-harmonic model
Z_s of the sampled loop, affine in θ once the DOB denominator is frozen at the
previous round's Q (a fixed complex factor per frequency), and re-solves until
the unfrozen model passes a dense-grid check. What is *proven* is unchanged
(the exact delay-free certificate); the sampled-data margin is *designed and
float-checked* (:class:`~sea_design.synthesis.sampled.SampledCheck`).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .._types import RealSequence
from .._units import TWO_PI
from .._validate import finite, positive
from ..errors import InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import Gains
from ..model.transfer import controlled_impedance, model_error
from .basis import (
    GRID,
    DesignMetrics,
    QCertificate,
    RobustnessCheck,
    SectionBasis,
    certify_q,
    comparison_rows,
    design_metrics,
    polyval_jw,
    robustness_check,
    sos_factor,
)
from .program import log_weights, pick_solver, solve_program
from .sampled import (
    DEFAULT_SAMPLED_MARGIN,
    SampledCheck,
    SampledModel,
    sampled_check,
    sampled_model,
    sampled_violations,
)

__all__ = [
    "Objective",
    "QSynthesis",
    "synthesize_q",
    "parse_band",
    "PAPER_CONDITIONS",
    "DEFAULT_BASIS",
    # re-exported from synthesis_basis
    "SectionBasis",
    "QCertificate",
    "RobustnessCheck",
    "DesignMetrics",
    "certify_q",
    "robustness_check",
    "design_metrics",
    "comparison_rows",
    # re-exported from synthesis_sampled
    "SampledModel",
    "SampledCheck",
    "sampled_model",
    "sampled_check",
    "DEFAULT_SAMPLED_MARGIN",
]

Objective = Literal["worst", "integral"]

#: (bandwidth Hz, damping) pairs of the comparison table: (30, 1) and the paper's grid.
PAPER_CONDITIONS: tuple[tuple[float, float], ...] = ((30.0, 1.0),) + tuple(
    (wd, zd) for wd in (20.0, 30.0, 40.0, 50.0) for zd in (0.7, 1.1)
)

#: Default basis: 10 double real poles log-spaced over 0.05–200 Hz.
DEFAULT_BASIS = SectionBasis.log_spaced(10, 0.05, 200.0, damping=1.0)

_MARGIN = 1e-5  # relative passivity margin of the optimisation (not of the certificate)
#: the sampled-data margin is imposed 5 % larger than checked: room for the frozen
#: DOB denominator (linearisation) and for the grid
_SAMPLED_OVERSHOOT = 1.05


def parse_band(text: str) -> tuple[float, float]:
    """``"0.1:10"`` → (0.1, 10.0) Hz; raises ``ValueError`` unless 0 < lo < hi < ∞."""
    parts = str(text).split(":")
    if len(parts) != 2:
        raise InvalidParameter("band", text, "expected LO:HI in Hz, e.g. 0.1:10")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise InvalidParameter("band", text, "LO and HI must be numbers") from None
    return _check_band((lo, hi))


def _check_band(band: RealSequence) -> tuple[float, float]:
    lo, hi = (finite("band_hz", v) for v in band)
    if not 0.0 < lo < hi:
        raise InvalidParameter("band_hz", (lo, hi), "need 0 < lo < hi (Hz)")
    return lo, hi


@dataclass(frozen=True)
class QSynthesis:
    """A synthesised, exactly certified DOB filter Q(s) = N(s)/D(s).

    Attributes
    ----------
    actuator : Actuator
        As given (its delays define Δ_H).
    kp, kd : float
        The PD gains, K_P (–) and K_D (s).
    band_hz : (float, float)
        Band of the objective, Hz.
    robustness : float
        The bound r on ``|Q Δ_H|``.
    objective : str
        ``"worst"`` or ``"integral"``.
    num, den : tuple of float
        Q's numerator / denominator, continuous time, highest power first,
        s in rad/s (also as arrays: :attr:`numerator`, :attr:`denominator`).
        The certificate is about exactly these floats.
    basis : SectionBasis
    theta : tuple of float
        Basis weights of the optimiser's solution (before any scaling).
    scale : float
        1.0, or the factor c < 1 of the fallback Q → cQ.
    q_dc : float
        Q(0) of the certified filter (plays the role of the DOB gain α).
    dc_gain : float or None
        The requested Q(0) (None: free in [0, 1]).
    certificate : QCertificate
        Exact passivity certificate of Z = Z_c (1 − Q), delay-free.
    robust : RobustnessCheck
        Dense-grid check of ``|Q Δ_H|`` ≤ robustness.
    certified : bool
        ``certificate.passive and robust.ok``.
    rounds : int
        Optimisation rounds (grid refinements + 1).
    objective_value : float
        The optimiser's objective (N·m·s/rad); not used for the comparison.
    solver : str
        The cvxpy solver used.
    solve_time_s : float
        Wall time of optimisation and certification, s.
    representation_error : float
        max ``|Q_coefficients(jω) − Q_basis(jω)|`` / max ``|Q|`` on a log grid: how
        well the exported coefficients represent the optimiser's θ.
    comparison : tuple of DesignMetrics
        PD only, Butterworth at α_max, synthesised (independent evaluation),
        empty when ``compare=False``.
    butterworth_alpha : float or None
        Certified α_max of the Butterworth Q (ω_q = 10 Hz), delay-free.
    notes : tuple of str
        What happened (refinements, scaling, limits).
    sampled : SampledCheck or None
        With ``sample_rate_hz``: the dense-grid float check of the sampled-data
        design margin (:func:`~sea_design.synthesis.sampled.sampled_check`, not a
        proof); None otherwise. Not part of :attr:`certified`.
    """

    actuator: Actuator
    kp: float
    kd: float
    band_hz: tuple[float, float]
    robustness: float
    objective: Objective
    num: tuple[float, ...]
    den: tuple[float, ...]
    basis: SectionBasis
    theta: tuple[float, ...]
    scale: float
    q_dc: float
    dc_gain: float | None
    certificate: QCertificate
    robust: RobustnessCheck
    certified: bool
    rounds: int
    objective_value: float
    solver: str
    solve_time_s: float
    representation_error: float
    comparison: tuple[DesignMetrics, ...] = ()
    butterworth_alpha: float | None = None
    notes: tuple[str, ...] = field(default=())
    sampled: SampledCheck | None = None

    @property
    def numerator(self) -> np.ndarray:
        """N(s) coefficients, highest power first (a copy)."""
        return np.array(self.num)

    @property
    def denominator(self) -> np.ndarray:
        """D(s) coefficients, highest power first (a copy)."""
        return np.array(self.den)

    def response(self, omega: np.ndarray | float) -> np.ndarray:
        """Q(jω) from the coefficient arrays, ω in rad/s."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        return polyval_jw(self.num, w) / polyval_jw(self.den, w)

    def as_control(self):
        """Q as a ``control.TransferFunction`` (continuous time, s in rad/s)."""
        import control

        return control.tf(list(self.num), list(self.den))

    def q_sos(self) -> np.ndarray:
        """Q as cascaded second-order sections, rows ``[b0, b1, b2, a0, a1, a2]``.

        See :func:`~sea_design.synthesis.basis.sos_factor`; the product of the
        sections equals Q up to the root-finding error of the numerator.
        """
        return sos_factor(self.basis, self.num)

    @property
    def improvement(self) -> float | None:
        """Butterworth worst ``|Z|`` / synthesised worst ``|Z|`` (independent evaluation)."""
        if len(self.comparison) < 3:
            return None
        return self.comparison[1].worst_abs_z / self.comparison[2].worst_abs_z

    def to_dict(self) -> dict:
        out = self._base_dict()
        if self.sampled is not None:
            out["sampled"] = self.sampled.to_dict()
        return out

    def _base_dict(self) -> dict:
        return {
            "kp": self.kp,
            "kd": self.kd,
            "band_hz": list(self.band_hz),
            "robustness": self.robustness,
            "objective": self.objective,
            "num": list(self.num),
            "den": list(self.den),
            "basis_poles_rad_s": list(self.basis.poles),
            "basis_damping": self.basis.damping,
            "theta": list(self.theta),
            "scale": self.scale,
            "q_dc": self.q_dc,
            "dc_gain": self.dc_gain,
            "certified": self.certified,
            "certificate": self.certificate.to_dict(),
            "robust": self.robust.to_dict(),
            "rounds": self.rounds,
            "objective_value": self.objective_value,
            "solver": self.solver,
            "solve_time_s": self.solve_time_s,
            "representation_error": self.representation_error,
            "butterworth_alpha": self.butterworth_alpha,
            "improvement": self.improvement,
            "comparison": [m.to_dict() for m in self.comparison],
            "notes": list(self.notes),
            "sos": self.q_sos().tolist(),
        }


def _margin(w: np.ndarray, band: tuple[float, float]) -> np.ndarray:
    """Safety margin of Re Z / ``|Z_c|`` on the grid: 1e-5 · ω²/(ω² + ω_lo²).

    Keeps the solution off Re Z = 0 between grid points (solver tolerances),
    while allowing Re Z → 0 as ω → 0 when Q(0) = 1.
    """
    w_lo = TWO_PI * band[0]
    return _MARGIN * w * w / (w * w + w_lo * w_lo)


def _coefficients(
    basis: SectionBasis, theta: np.ndarray, dc_gain: float | None, c: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    den = basis.denominator()
    num = c * basis.numerator(theta)
    if dc_gain is not None:
        num[-1] = den[-1] * dc_gain if c == 1.0 else c * dc_gain * den[-1]
    else:  # keep 0 <= Q(0) <= c exactly despite solver tolerances
        num[-1] = min(max(num[-1], 0.0), c * den[-1])
    return num, den


def _refine(cert: QCertificate, rob: RobustnessCheck) -> list[float]:
    """Frequencies (rad/s) to add to the grid after a failed certificate."""
    new: list[float] = []
    roots = list(cert.sign_change_omegas)
    for w in roots:
        new += [w * (1.0 + k * 2e-3) for k in range(-4, 5)]
    for a, b in itertools.pairwise(roots):
        new += list(np.geomspace(a, b, 7)[1:-1])
    new += list(rob.violations)
    return [w for w in new if w > 0]


def synthesize_q(
    actuator: Actuator,
    gains: Gains,
    band_hz: RealSequence = (0.1, 10.0),
    robustness: float = 0.5,
    *,
    objective: Objective = "worst",
    dc_gain: float | None = 1.0,
    basis: SectionBasis | None = None,
    max_rounds: int = 6,
    grid_points: int = 800,
    tie_break: float = 0.01,
    solver: str | None = None,
    compare: bool = True,
    butterworth_hz: float = 10.0,
    sample_rate_hz: float | None = None,
    d_filter_hz: float | None = None,
    sampled_margin: float = DEFAULT_SAMPLED_MARGIN,
    sampled_max_hz: float | None = None,
) -> QSynthesis:
    """Synthesise a passivity-certified DOB filter Q minimising the apparent impedance.

    Parameters
    ----------
    actuator : Actuator
        Its delays T_i, T_o define the model error Δ_H of the robustness
        constraint; passivity is imposed on the delay-free nominal model.
    gains : Gains
        Inner-loop PD gains (e.g. :func:`~sea_design.tune_pd`); no D filter.
    band_hz : (float, float)
        Gait band over which ``|Z|`` is minimised, Hz (0 < lo < hi).
    robustness : float
        Bound r on ``|Q(jω) Δ_H(jω)|`` (r < 1: small-gain stability of the DOB
        loop when H_c with delays is stable).
    objective : {"worst", "integral"}
        ``"worst"``: max ``|Z|`` over the band (+ ``tie_break`` × log-mean);
        ``"integral"``: ∫ ``|Z|`` d ln ω over the band, normalised (log-mean).
    dc_gain : float or None
        Q(0) (1: full DOB, Z(0) = 0); None: free in [0, 1].
    basis : SectionBasis, optional
        Fixed-pole basis (default :data:`DEFAULT_BASIS`, 10 double real poles,
        0.05–200 Hz; Q then has degree 18/20).
    max_rounds : int
        Grid refinements before falling back to scaling Q → cQ.
    grid_points : int
        Log grid 0.01–10⁵ rad/s for the passivity and robustness constraints.
    tie_break : float
        Weight of the log-mean in the ``"worst"`` objective.
    solver : str, optional
        cvxpy solver (default: CLARABEL, else ECOS, else SCS).
    compare : bool
        Also evaluate PD only and the Butterworth design at its α_max.
    butterworth_hz : float
        Cutoff of the Butterworth comparison filter, Hz.
    sample_rate_hz : float, optional
        Rate of the discrete controller, Hz. Adds the sampled-data design margin
        Re Z_s(jω) ≥ μ(ω) ``|Z_s(jω)|`` on a grid up to ``sampled_max_hz``, where Z_s is
        the first-harmonic model of the sampled loop on the delay-free actuator
        (ZOH in the PD loop, Tustin controller blocks, D filter, the DOB's model
        mismatch; :class:`~sea_design.synthesis.sampled.SampledModel`). It is made
        affine in θ by freezing the DOB denominator 1 + Q Δ' at the previous
        round's Q; rounds repeat until the unfrozen model passes
        :func:`~sea_design.synthesis.sampled.sampled_check` (result in
        :attr:`QSynthesis.sampled`). A designed, float-checked margin, *not* part
        of the exact certificate, which is unchanged (and still required).
        None (default): the original problem, bit for bit.
    d_filter_hz : float, optional
        D-filter cutoff of the discrete controller, Hz (default: the controller's
        :func:`~sea_design.discrete.default_d_filter_hz`). Only with ``sample_rate_hz``.
    sampled_margin : float
        μ ∈ [0, 0.5] (default 0.02, ≈ 1.1° of phase), faded in above the band's
        lower edge (:func:`~sea_design.synthesis.sampled.sampled_margin_profile`);
        imposed 5 % larger than checked.
    sampled_max_hz : float, optional
        Upper end of the sampled-data constraint, Hz (default: 0.5 × the frequency
        where the sampled PD loop alone loses the margin, ≈ 100 Hz at 1 kHz for
        the Symbitron at 30 Hz; at most that frequency). Only with ``sample_rate_hz``.

    Returns
    -------
    QSynthesis

    Raises
    ------
    ValueError
        Bad band, robustness, objective, dc_gain, a D-filtered gains object, or
        (with ``sample_rate_hz``) a rate, D filter or basis pole that the
        discrete controller would refuse.
    RuntimeError
        The solver failed.
    """
    band = _check_band(band_hz)
    r = positive("robustness", robustness)
    if objective not in ("worst", "integral"):
        raise InvalidParameter("objective", objective, "must be 'worst' or 'integral'")
    if dc_gain is not None and not 0.0 <= finite("dc_gain", dc_gain) <= 1.0:
        raise InvalidParameter("dc_gain", dc_gain, "must lie in [0, 1] or be None")
    if gains.d_filter_tau:
        raise InvalidParameter(
            "gains.d_filter_tau", gains.d_filter_tau, "the nominal model eq. (5) has no D filter"
        )
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    if int(max_rounds) != max_rounds or max_rounds < 0:
        raise InvalidParameter("max_rounds", max_rounds, "must be an integer >= 0")
    basis = basis or DEFAULT_BASIS
    sm = None
    if sample_rate_hz is not None:
        sm = sampled_model(
            actuator,
            gains,
            sample_rate_hz,
            band_lo_hz=band[0],
            d_filter_hz=d_filter_hz,
            margin=sampled_margin,
            max_hz=sampled_max_hz,
        )
        if max(basis.poles) >= TWO_PI * sm.nyquist_hz:
            raise InvalidParameter(
                "basis",
                max(basis.poles) / TWO_PI,
                f"a pole (Hz) is not below Nyquist {sm.nyquist_hz:g} Hz: the discrete "
                "controller refuses it",
            )
    elif d_filter_hz is not None or sampled_max_hz is not None:
        raise InvalidParameter(
            "sample_rate_hz", sample_rate_hz, "is needed by d_filter_hz / sampled_max_hz"
        )
    solver = pick_solver(solver)
    nd = actuator.without_delays()
    wb = np.geomspace(TWO_PI * band[0], TWO_PI * band[1], 201)
    zc_b, bb, wt_b = controlled_impedance(nd, gains, wb), basis.response(wb), log_weights(wb)
    wg = np.unique(np.concatenate([np.geomspace(*GRID, grid_points), wb]))
    ws = sm.grid(grid_points, band) if sm is not None else None
    notes: list[str] = []
    t0 = time.perf_counter()
    rounds, value, theta = 0, math.nan, np.zeros(basis.size)
    cert = rob = chk = None
    for rounds in range(1, max_rounds + 2):
        samp = None
        if sm is not None:  # DOB denominator frozen at the previous round's Q (0 at first)
            assert ws is not None  # the sampled grid comes with the sampled model
            bs = sm.basis_response(basis, ws)
            q_ref = bs @ theta
            samp = (sm.factor(ws, q_ref), bs, _SAMPLED_OVERSHOOT * sm.mu(ws))
        theta, value = solve_program(
            basis,
            controlled_impedance(nd, gains, wg),
            model_error(actuator, gains, wg),
            zc_b,
            wt_b,
            objective,
            dc_gain,
            r * (1.0 - 2e-3),
            tie_break,
            basis.response(wg),
            bb,
            _margin(wg, band),
            solver,
            samp,
        )
        num, den = _coefficients(basis, theta, dc_gain)
        cert = certify_q(nd, gains, num, den)
        rob = robustness_check(actuator, gains, num, den, r)
        chk = sampled_check(sm, num, den) if sm is not None else None
        s_ok = chk is None or chk.margin_ok
        if cert.passive and rob.ok and s_ok:
            break
        add = _refine(cert, rob)
        why = (
            [
                "Re Z < 0 between grid points near w = "
                + ", ".join(f"{w:.4g}" for w in cert.sign_change_omegas)
                + " rad/s"
            ]
            if not cert.re_nonnegative
            else []
        )
        why += (
            [f"|Q dH| = {rob.max_grid:.4g} > {r:g} at w = {rob.omega_max:.4g} rad/s"]
            if not rob.ok
            else []
        )
        if not s_ok:
            assert chk is not None and sm is not None and ws is not None
            new = sampled_violations(chk, num, den)
            why.append(
                f"sampled Re Z_s / |Z_s| = {chk.min_ratio:.3g} < {sm.margin:g} "
                f"(min Re Z_s {chk.min_re:.3g} at {chk.min_re_hz:.3g} Hz): DOB "
                f"denominator re-frozen, {len(new)} sampled grid points added"
            )
            ws = np.unique(np.concatenate([ws, new]))
        notes.append(
            f"round {rounds}: "
            + ("; ".join(why) or "not certified")
            + f"; {len(add)} grid points added"
        )
        if not add and s_ok:
            break
        wg = np.unique(np.concatenate([wg, add])) if add else wg
    assert cert is not None and rob is not None  # the loop ran at least once
    scale = 1.0
    if not (cert.passive and rob.ok):
        for scale in (0.999, 0.998, 0.995, 0.99, 0.98, 0.95, 0.9, 0.8, 0.7, 0.5, 0.3, 0.1, 0.0):
            num, den = _coefficients(basis, theta, dc_gain, scale)
            cert = certify_q(nd, gains, num, den)
            rob = robustness_check(actuator, gains, num, den, r)
            if cert.passive and rob.ok:
                break
        notes.append(
            f"not certified after {rounds} rounds: scaled Q -> {scale:g} Q"
            + ("" if cert.passive and rob.ok else " (still not certified)")
        )
    if sm is not None:
        chk = sampled_check(sm, num, den)
        if not chk.margin_ok:
            notes.append("sampled-data margin not reached: " + chk.statement)
    elapsed = time.perf_counter() - t0
    wchk = np.geomspace(*GRID, 4001)
    q_par = scale * (basis.response(wchk) @ theta)
    q_poly = polyval_jw(num, wchk) / polyval_jw(den, wchk)
    rep_err = float(np.max(np.abs(q_poly - q_par)) / max(np.max(np.abs(q_par)), 1e-300))
    if not actuator.has_delays:
        notes.append("actuator without delays: Delta_H = 0, the robustness constraint is void")
    if r >= 1.0:
        notes.append(f"robustness {r:g} >= 1: no small-gain guarantee for the DOB loop")
    q_dc = float(num[-1] / den[-1])
    certified = bool(cert.passive and rob.ok)
    comparison: tuple[DesignMetrics, ...] = ()
    alpha_b = None
    if compare:
        comparison, alpha_b = comparison_rows(
            actuator, gains, band, num, den, certified, butterworth_hz
        )
    return QSynthesis(
        actuator,
        kp,
        kd,
        band,
        r,
        objective,
        tuple(map(float, num)),
        tuple(map(float, den)),
        basis,
        tuple(map(float, theta)),
        scale,
        q_dc,
        dc_gain,
        cert,
        rob,
        certified,
        rounds,
        value,
        solver,
        elapsed,
        rep_err,
        comparison,
        alpha_b,
        tuple(notes),
        chk,
    )
