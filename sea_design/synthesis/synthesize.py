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

import math
import time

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
)
from .implemented import (
    DEFAULT_IMPLEMENTED_MARGIN,
    ImplementedCheck,
    SynthesisModel,
    implemented_basis,
    synthesize_implemented,
)
from .program import (
    coefficients,
    log_weights,
    passivity_margin,
    pick_solver,
    refine_frequencies,
    solve_program,
)
from .result import Objective, QSynthesis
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
    # re-exported from synthesis.implemented
    "SynthesisModel",
    "ImplementedCheck",
    "DEFAULT_IMPLEMENTED_MARGIN",
]

#: (bandwidth Hz, damping) pairs of the comparison table: (30, 1) and the paper's grid.
PAPER_CONDITIONS: tuple[tuple[float, float], ...] = ((30.0, 1.0),) + tuple(
    (wd, zd) for wd in (20.0, 30.0, 40.0, 50.0) for zd in (0.7, 1.1)
)

#: Default basis: 10 double real poles log-spaced over 0.05–200 Hz.
DEFAULT_BASIS = SectionBasis.log_spaced(10, 0.05, 200.0, damping=1.0)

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
    model: SynthesisModel = "continuous",
    rate_hz: float | None = None,
    env_damping: float | None = None,
    implemented_margin: float = DEFAULT_IMPLEMENTED_MARGIN,
    match_bandwidth: bool | tuple[float, float] | None = None,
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
        0.05–200 Hz; Q then has degree 18/20; with ``model="implemented"``
        :func:`~sea_design.synthesis.implemented.implemented_basis`, 16 poles).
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
    model : {"continuous", "implemented"}
        ``"continuous"`` (default): everything above, bit for bit.
        ``"implemented"``: the passivity constraint is the sampled-data criterion
        of the exported controller on the loop that runs (its Tustin sections,
        ZOH plant, the actuator's delays, all aliases) with environment damping
        B, posed exactly per frequency in q = Q(s_w) and convexified round by
        round; the objective is the worst first-harmonic ``|Z|`` of that loop over
        ``band_hz``; the result is certified afterwards by
        :func:`~sea_design.passivity.sampled.check_sampled` with the same B
        (:mod:`sea_design.synthesis.implemented`). ``robustness`` and the
        ``sampled_*`` options are not used; ``gains`` may carry a D filter.
    rate_hz : float, optional
        ``"implemented"``: the controller rate, Hz (``sample_rate_hz`` is accepted
        as the same).
    env_damping : float, optional
        ``"implemented"``: B, N·m·s/rad; default b* (certified upper end) of the
        Butterworth design (``butterworth_hz``, the gains' α, else the delay-free
        α_max) at the same gains and rate.
    implemented_margin : float
        ``"implemented"``: the grid margin φ ≥ margin · B, a fraction of B in [0, 1).
    match_bandwidth : bool or (float, float), optional
        ``"implemented"``: constrain the torque response of the loop that runs to
        the Butterworth design's −3 dB bandwidth and peak (True, the default: the
        comparison is at the same bandwidth), to a given (bandwidth Hz, peak dB),
        or not at all (False).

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
    if model not in ("continuous", "implemented"):
        raise InvalidParameter("model", model, "must be 'continuous' or 'implemented'")
    if model == "implemented":
        return _implemented(
            actuator,
            gains,
            band,
            robustness,
            objective,
            dc_gain,
            basis,
            rate_hz if rate_hz is not None else sample_rate_hz,
            env_damping,
            d_filter_hz,
            implemented_margin,
            max_rounds,
            grid_points,
            solver,
            compare,
            butterworth_hz,
            sampled_max_hz,
            True if match_bandwidth is None else match_bandwidth,
        )
    if rate_hz is not None or env_damping is not None or match_bandwidth is not None:
        raise InvalidParameter(
            "model", model, "rate_hz / env_damping need model='implemented' (use sample_rate_hz)"
        )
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
            passivity_margin(wg, band),
            solver,
            samp,
        )
        num, den = coefficients(basis, theta, dc_gain)
        cert = certify_q(nd, gains, num, den)
        rob = robustness_check(actuator, gains, num, den, r)
        chk = sampled_check(sm, num, den) if sm is not None else None
        s_ok = chk is None or chk.margin_ok
        if cert.passive and rob.ok and s_ok:
            break
        add = refine_frequencies(cert, rob)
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
            num, den = coefficients(basis, theta, dc_gain, scale)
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


def _implemented(
    actuator: Actuator,
    gains: Gains,
    band: tuple[float, float],
    robustness: float,
    objective: Objective,
    dc_gain: float | None,
    basis: SectionBasis | None,
    rate_hz: float | None,
    env_damping: float | None,
    d_filter_hz: float | None,
    margin: float,
    max_rounds: int,
    grid_points: int,
    solver: str | None,
    compare: bool,
    butterworth_hz: float,
    sampled_max_hz: float | None,
    match_bandwidth: bool | tuple[float, float],
) -> QSynthesis:
    """:func:`synthesize_q` with ``model="implemented"`` (see there)."""
    if rate_hz is None:
        raise InvalidParameter("rate_hz", rate_hz, "model='implemented' needs the controller rate")
    if objective != "worst":
        raise InvalidParameter("objective", objective, "model='implemented' minimises 'worst'")
    if sampled_max_hz is not None:
        raise InvalidParameter("sampled_max_hz", sampled_max_hz, "not used by 'implemented'")
    if dc_gain is not None and not 0.0 <= finite("dc_gain", dc_gain) <= 1.0:
        raise InvalidParameter("dc_gain", dc_gain, "must lie in [0, 1] or be None")
    if int(max_rounds) != max_rounds or max_rounds < 1:
        raise InvalidParameter("max_rounds", max_rounds, "must be an integer >= 1")
    r = positive("robustness", robustness)
    basis = basis or implemented_basis(rate_hz)
    sol = synthesize_implemented(
        actuator,
        gains,
        band,
        basis,
        rate_hz=rate_hz,
        env_damping=env_damping,
        d_filter_hz=d_filter_hz,
        dc_gain=dc_gain,
        margin=margin,
        max_rounds=8 * int(max_rounds),
        grid_points=grid_points,
        solver=pick_solver(solver),
        butterworth_hz=butterworth_hz,
        compare=compare,
        match_bandwidth=match_bandwidth,
    )
    nd = actuator.without_delays()
    num, den = sol.num, sol.den
    wchk = np.geomspace(*GRID, 4001)
    q_par = basis.response(wchk) @ sol.theta
    q_poly = polyval_jw(num, wchk) / polyval_jw(den, wchk)
    rep_err = float(np.max(np.abs(q_poly - q_par)) / max(np.max(np.abs(q_par)), 1e-300))
    chk = sol.check
    return QSynthesis(
        actuator,
        float(gains.kp),
        float(gains.kd),
        band,
        r,
        objective,
        tuple(map(float, num)),
        tuple(map(float, den)),
        basis,
        tuple(map(float, sol.theta)),
        1.0,
        float(num[-1] / den[-1]),
        dc_gain,
        certify_q(nd, gains, num, den),
        robustness_check(actuator, gains, num, den, r),
        chk.certified,
        chk.rounds,
        sol.value,
        pick_solver(solver),
        sol.seconds,
        rep_err,
        (),
        None if math.isnan(chk.butterworth_alpha) else chk.butterworth_alpha,
        chk.notes,
        None,
        "implemented",
        chk,
    )
