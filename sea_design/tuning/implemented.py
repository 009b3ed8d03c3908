"""Tune K_P, K_D on the loop that runs: ZOH plant with the delays, the exported controller.

The paper tunes on the delay-free continuous model (eqs. 9–14). On Table I at
1 kHz with T_i = 1 ms, T_o = 2 ms those gains miss the demand by a factor of
two (30 Hz asked, 58.6 Hz delivered with a +3.9 dB peak). Here the demand is
posed on the implemented loop of :mod:`sea_design.tuning.loop_model` and
solved with CasADi (:class:`~sea_design.tuning.nlp.GainProblem`): Newton's method
on the three equalities from the start, accepted only where IPOPT would accept
it (bounds and every inequality met), else IPOPT:

unknowns
    K_P, K_D, the peak frequency ω_p (and the D-filter cutoff when free);
equalities
    |T(e^{jω_d T})|² = ½ (the −3 dB crossing, T(1) = 1 exactly with C_ff = 1);
    20 log10 |T(e^{jω_p T})| = P and ∂|T|/∂ω = 0 at ω_p (the resonant peak);
inequalities
    20 log10 |T| ≤ P at guard frequencies (other local maxima, found on a
    dense grid and added until the dense maximum is P: the peak is the global
    one); f_bw(H_n) ≤ rate/10 (the rate rule of ``discretize``);
    0 ≤ K_P ≤ kp_max, 0 ≤ K_D ≤ kd_max as bounds.

P is the peak of the paper's delay-free corrected design at the same
(ω_d, ζ_d) (:func:`target_peak_db`: what "damping" means to the user) unless
``peak_db`` is given. The start is a coarse scan of the bandwidth contour in
the (K_P, K_D) plane (NumPy, the same formula); it also says when the demand
is infeasible, and the nearest feasible demand is then the solution of a
second NLP on the same model (the lowest reachable peak at ω_d).

The DOB gain: a number, or ``"max"`` — the fixed point α = α_max(gains(α))
with α_max the certified delay-free value of eq. (28) (what ``design_export``
certifies), iterated as α_{i+1} = α_max(g(α_i)) − tol/2 until
0 ≤ α_max(g(α)) − α ≤ tol, so the gains are tuned for an α that their own
certificate covers.

Every PDDesign is re-measured independently of the NLP (``implemented_controller``,
for maps, returns the same controller without it): the gains are
discretized (:func:`~sea_design.discrete.discretize`, as exported) and the
loop's frequency response is read off the realization of the controller's
step (:class:`~sea_design.model.sampled.SampledLoop`); closed-loop stability is
decided exactly (:mod:`sea_design.tuning.stability`).
"""

from __future__ import annotations

import math
from typing import Any, Literal

from .._limits import check_implemented
from .._units import TWO_PI
from .._validate import in_range
from ..discrete.design import DiscreteControllerDesign, discretize
from ..errors import InfeasibleDesign, InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, PDGains
from ..model.sampled import sampled_loop
from ..passivity.certify import alpha_max
from ..passivity.rational import alpha_max_estimate, rational_model
from ..passivity.robust_box import UncertaintySpec
from .implemented_nlp import (
    ALPHA_TOL,
    Demand,
    DFilter,
    Solution,
    check_solution,
    make_demand,
    resolve_demand,
    solve_demand,
)
from .loop_model import delay_free_peak_db
from .paper import PDDesign
from .paper import tune_paper as tune_pd
from .robust import ROBUST_OPTIONS, box_with_delay, robust_design
from .stability import certify_loop_stability, loop_verdict

__all__ = [
    "tune_implemented",
    "implemented_controller",
    "paper_on_implemented_loop",
    "compare_methods",
]


def _alpha_max(dm: Demand, kp: float, kd: float) -> float:
    r = alpha_max(dm.actuator.without_delays(), PDGains(kp, kd), dm.q.cutoff_hz, dm.q.damping)
    if r.alpha is None:
        raise InfeasibleDesign(
            f"alpha='max': no DOB gain is passive with K_P={kp:.6g}, K_D={kd:.6g} ({r.status})",
            constraint="passivity",
        )
    return float(r.alpha)


def _alpha_max_estimate(dm: Demand, kp: float, kd: float) -> float:
    """:func:`_alpha_max` without its proofs where its estimate is the usual one
    (:func:`~sea_design.passivity.rational.alpha_max_estimate`: the same number when the
    proofs succeed); else the certified value."""
    a, q = dm.actuator, dm.q
    est = alpha_max_estimate(rational_model(a.jm, a.bm, a.k, kp, kd, q.omega_q, q.damping))
    return _alpha_max(dm, kp, kd) if est is None else est


def _alpha_fixed_point(
    dm: Demand, kp0: float, kd0: float, *, warm: bool = True
) -> tuple[Solution, float, float, int]:
    """α with 0 ≤ α_max(g(α)) − α ≤ ALPHA_TOL: secant steps on r(α) = α_max(g(α)) − α − tol/2.

    When the demand is infeasible at some α the nearest feasible design (the
    lowest reachable peak) stands in for g(α), so that the refusal is reported
    at the self-consistent α. ``warm``: after the first step the NLP starts from
    the previous step's gains (:func:`resolve_demand`: no start scan), an unconverged
    warm step falls back to the full :func:`solve_demand`, and no step's gains are
    checked for stability until they are accepted (the first step's are rarely the
    last); accepted gains that are unstable are solved again in full at that α, and from
    then on every full solve checks its gains (the first stable start, as with
    ``warm=False``, which always uses checked full solves: the reference of the tests).
    The steps take α_max's estimate (:func:`_alpha_max_estimate`, the certified number
    whenever its proofs succeed), and a step within the band is decided by the certified
    α_max.
    """
    a = _alpha_max_estimate(dm, kp0, kd0)  # a start: nothing rests on it
    hist: list[tuple[float, float]] = []
    prev: Solution | None = None
    check = not warm  # warm: the full solves' gains are checked when accepted, until one fails
    for it in range(1, 41):
        refusal: InfeasibleDesign | None = None
        sol = resolve_demand(dm, a, prev) if warm and prev is not None else None
        if sol is None:
            try:
                sol = solve_demand(dm, a, kp0, kd0, check=check)
            except InfeasibleDesign as exc:
                if "kp" not in exc.details:
                    raise
                refusal = exc
        if sol is None:  # refused at this α: the nearest feasible gains stand in
            assert refusal is not None
            kp, kd = refusal.details["kp"], refusal.details["kd"]
        else:
            kp, kd = sol.kp, sol.kd
        prev = sol
        # the steps go by the estimate; the α accepted is checked against the certified α_max
        a_max = _alpha_max_estimate(dm, kp, kd)
        r = a_max - a
        if 0.0 <= r <= ALPHA_TOL:
            a_max = _alpha_max(dm, kp, kd)
            r = a_max - a
        if 0.0 <= r <= ALPHA_TOL:
            if refusal is not None:
                raise refusal
            assert sol is not None
            if sol.checked is not None:
                return sol, a, a_max, it
            checked = check_solution(dm, a, sol)
            if checked is not None:
                return checked, a, a_max, it
            prev, check = None, True  # unstable: from now on every full solve checks its gains
            continue
        hist.append((a, r - 0.5 * ALPHA_TOL))
        nxt = a_max - 0.5 * ALPHA_TOL  # plain fixed-point step
        if len(hist) >= 2:
            (a1, r1), (a2, r2) = hist[-2], hist[-1]
            if r2 != r1:
                sec = a2 - r2 * (a2 - a1) / (r2 - r1)
                if 0.0 <= sec < 1.0 and abs(sec - a2) <= 2.0 * abs(nxt - a2) + ALPHA_TOL:
                    nxt = sec
        a = min(max(nxt, 0.0), 1.0 - 1e-9)
    raise InfeasibleDesign(
        f"the DOB gain fixed point alpha = alpha_max(gains(alpha)) did not settle "
        f"(last alpha {a:.6g}, alpha_max {a_max:.6g}); give alpha explicitly",
        constraint="alpha",
        alpha=a,
    )


def tune_implemented(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    *,
    rate_hz: float,
    alpha: float | Literal["max"] = "max",
    q: DobFilter | None = None,
    d_filter_hz: DFilter = None,
    peak_db: float | None = None,
    kp_max: float | None = None,
    kd_max: float | None = None,
    uncertainty: UncertaintySpec | None = None,
    delay_s: Any = None,
    **robust: Any,
):
    """Tune K_P, K_D on the implemented loop (see the module docstring).

    Parameters
    ----------
    actuator : Actuator
        The plant, with the delays T_i, T_o it really has (s).
    bandwidth_hz : float
        Demanded first −3 dB crossing of ``|τ_k/τ_d(e^{jωT})|``, Hz.
    damping : float
        ζ_d; defines the target peak (:func:`target_peak_db`) unless ``peak_db``.
    rate_hz : float
        Controller rate, Hz (≥ 10 × the demand).
    alpha : float or "max"
        DOB gain the gains are tuned for; ``"max"``: the certified fixed point.
    q : DobFilter, optional
        DOB filter (default 10 Hz Butterworth).
    d_filter_hz : float, "free" or None
        D-filter cutoff, Hz; None: the default rule of ``discretize`` (at the
        gains found); ``"free"``: an unknown, chosen to minimize the
        controller's high-frequency gain K_P + K_D/τ_f.
    peak_db : float, optional
        Resonant peak to reach, dB re DC (≥ 0).
    kp_max, kd_max : float, optional
        Gain limits (–, s).
    uncertainty : UncertaintyBox or mapping, optional
        A box of true plants (``jm``, ``bm``, ``k``: relative half-widths or
        (lo, hi) in SI, as :class:`~sea_design.passivity.robust_box.UncertaintyBox`);
        with it or ``delay_s`` the gains are tuned for the whole box
        (:mod:`sea_design.tuning.robust`; the D filter by the default rule).
    delay_s : (float, float) or float, optional
        Interval of the total delay T_i + T_o, s (or a relative half-width),
        split in the actuator's T_i : T_o ratio.
    **robust
        ``bandwidth_band`` (0.05), ``peak_tol_db`` (0.1 dB), ``n_random``,
        ``seed``, ``max_rounds``: see :func:`~sea_design.tuning.robust.robust_gains`.

    Returns
    -------
    PDDesign
        ``method="implemented"``; ``bandwidth_hz_achieved``/``peak_db_achieved``
        measured on :class:`~sea_design.model.sampled.SampledLoop` of the
        discretized design.

    Raises
    ------
    InfeasibleDesign
        ``constraint`` "peak" (with the lowest/highest reachable peak),
        "bandwidth", "stability", "alpha" (no fixed point) or "nlp"; with a box
        also "robust" (no gains meet the band and the peak on every plant: names
        the binding plant, see :func:`~sea_design.tuning.robust.robust_gains`).
    """
    if uncertainty is not None or delay_s is not None:
        unknown = sorted(set(robust) - set(ROBUST_OPTIONS))
        if unknown:
            raise InvalidParameter("keywords", unknown, f"robust options are {ROBUST_OPTIONS}")
        if d_filter_hz is not None:
            raise InvalidParameter(
                "d_filter_hz", d_filter_hz, "a robust tuning uses the default rule (None)"
            )
        box = box_with_delay(actuator, uncertainty, delay_s)
        qq = q if q is not None else DobFilter(10.0)

        def retune(a: float | Literal["max"]) -> PDDesign:
            return tune_implemented(
                actuator, bandwidth_hz, damping, rate_hz=rate_hz, alpha=a, q=qq,
                peak_db=peak_db, kp_max=kp_max, kd_max=kd_max,
            )  # fmt: skip

        return robust_design(
            retune, actuator, box, alpha, qq, kp_max=kp_max, kd_max=kd_max, **robust
        )
    if robust:
        raise InvalidParameter("keywords", sorted(robust), "only a robust tuning takes them")
    dm = make_demand(
        actuator, bandwidth_hz, damping, rate_hz, q, d_filter_hz, peak_db, kp_max, kd_max
    )
    return _finish(dm, *_tuned(dm, alpha))


def implemented_controller(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    *,
    rate_hz: float,
    alpha: float | Literal["max"] = "max",
    q: DobFilter | None = None,
) -> DiscreteControllerDesign:
    """The controller :func:`tune_implemented` tunes, discretized as exported, without the
    re-measurement of its bandwidth and peak (what a map of its certificate needs: the same
    gains, α and discretization, and the same refusals).

    Parameters
    ----------
    actuator, bandwidth_hz, damping, rate_hz, alpha, q
        As :func:`tune_implemented` (the D filter by the default rule, the target peak
        from ``damping``, no gain limits).

    Returns
    -------
    DiscreteControllerDesign
        ``kp``, ``kd``, ``alpha``: those of :func:`tune_implemented`'s PDDesign;
        closed-loop stability proven.
    """
    dm = make_demand(actuator, bandwidth_hz, damping, rate_hz, q, None, None, None, None)
    sol, a, *_ = _tuned(dm, alpha)
    return _checked(dm, sol, a)[0]


def _tuned(dm: Demand, alpha: float | Literal["max"]) -> tuple[Solution, float, str, float, int]:
    """(solution, α, α's source, α_max, fixed-point iterations) of the demand."""
    act = dm.actuator
    # the size guard, before any polynomial of (T_i + T_o)·rate coefficients exists
    check_implemented("rate_hz", dm.rate_hz, rate_hz=dm.rate_hz, delay_s=act.ti + act.to)
    paper = tune_pd(act.without_delays(), dm.bandwidth_hz, dm.damping)
    if alpha == "max":
        sol, a, a_max, it = _alpha_fixed_point(dm, paper.kp, paper.kd)
        return sol, a, "alpha_max fixed point (certified delay-free, eq. 28)", a_max, it
    a = in_range("alpha", alpha, 0.0, 1.0)
    if a >= 1.0:
        raise InvalidParameter("alpha", alpha, "must be < 1 (the loop has no DC gain at 1)")
    return solve_demand(dm, a, paper.kp, paper.kd), a, "user", math.nan, 0


def _checked(dm: Demand, sol: Solution, alpha: float) -> tuple:
    """(design as exported, its exact verdict (stable, degree)) of ``sol`` at ``alpha``;
    raises when the loop is unstable."""
    act = dm.actuator
    if sol.checked is not None and sol.checked[0].alpha == alpha:
        design, verdict = sol.checked
    else:
        tau_f = 1.0 / (TWO_PI * sol.d_filter_hz)
        design = discretize(act, PDGains(sol.kp, sol.kd, tau_f), alpha, dm.q, dm.rate_hz)
        verdict = loop_verdict(design, act)
    if not verdict[0]:
        rho = certify_loop_stability(design, act, verdict=verdict).spectral_radius
        raise InfeasibleDesign(
            f"{dm.where()}, the gains meeting {dm.bandwidth_hz:g} Hz with a {dm.peak_db:+.3f} dB "
            f"peak do not stabilize the loop (spectral radius {rho:.6f})",
            constraint="stability",
            spectral_radius=rho,
        )
    return design, verdict


def _finish(dm: Demand, sol: Solution, alpha: float, source: str, a_max: float, it: int):
    """Discretize as exported, re-measure on SampledLoop, prove stability: the PDDesign."""
    act = dm.actuator
    tau_f = 1.0 / (TWO_PI * sol.d_filter_hz)
    design, verdict = _checked(dm, sol, alpha)
    loop = sampled_loop(design, act)
    stab = certify_loop_stability(design, act, loop, verdict=verdict)
    return PDDesign(
        kp=sol.kp,
        kd=sol.kd,
        omega_c=math.sqrt(act.k * (1.0 + sol.kp) / act.jm),
        bandwidth_hz=dm.bandwidth_hz,
        bandwidth_hz_achieved=float(loop.bandwidth_hz()),
        damping=dm.damping,
        delta_zeta=math.nan,
        method="implemented",
        solver="casadi",
        actuator=act,
        d_filter_tau=tau_f,
        rate_hz=dm.rate_hz,
        ti=act.ti,
        to=act.to,
        d_filter_hz=design.d_filter_hz,
        alpha=alpha,
        alpha_source=source,
        alpha_max=a_max if math.isfinite(a_max) else None,
        q_cutoff_hz=dm.q.cutoff_hz,
        q_damping=dm.q.damping,
        peak_db=dm.peak_db,
        peak_db_achieved=float(loop.peak_db()),
        peak_hz=sol.peak_hz,
        stability=stab,
        iterations=sol.iterations,
        alpha_iterations=it,
    )


def paper_on_implemented_loop(
    actuator: Actuator,
    gains: Any,
    alpha: float,
    q: DobFilter,
    rate_hz: float,
    d_filter_hz: float | None = None,
) -> dict[str, Any]:
    """Any gains on the implemented loop: bandwidth (Hz), peak (dB), stability (proven).

    The gains are discretized as exported (:func:`~sea_design.discrete.discretize`)
    and measured on :class:`~sea_design.model.sampled.SampledLoop` with the
    actuator's delays; stability by :func:`~sea_design.tuning.stability.certify_loop_stability`.
    """
    design = discretize(actuator, gains, alpha, q, rate_hz, d_filter_hz)
    loop = sampled_loop(design, actuator)
    stab = certify_loop_stability(design, actuator, loop)
    return {
        "kp": float(gains.kp),
        "kd": float(gains.kd),
        "alpha": float(alpha),
        "d_filter_hz": design.d_filter_hz,
        "bandwidth_hz": float(loop.bandwidth_hz()),
        "peak_db": float(loop.peak_db()),
        "stable": stab.stable,
        "spectral_radius": stab.spectral_radius,
    }


def compare_methods(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    q: DobFilter,
    *,
    rate_hz: float,
    alpha: float | None = None,
    d_filter_hz: DFilter = None,
    peak_db: float | None = None,
    known: dict[str, Any] | None = None,
) -> dict[str, dict[str, Any]]:
    """The paper's corrected gains and the implemented ones, side by side on the implemented loop.

    Parameters
    ----------
    actuator, bandwidth_hz, damping, q, rate_hz, d_filter_hz, peak_db
        As :func:`tune_implemented` (Hz, –, dB).
    alpha : float, optional
        DOB gain of both; default: each method's own (the certified α_max of
        the corrected gains; the fixed point of the implemented ones).
    known : dict, optional
        ``{"corrected": PDDesign}`` / ``{"implemented": PDDesign}`` already tuned.

    Returns
    -------
    dict
        ``{"corrected": {...}, "implemented": {...}}``, each with the gains,
        α, the measured bandwidth/peak and the stability verdict, or
        ``feasible: False`` with the refusal.
    """
    known = known or {}
    out: dict[str, dict[str, Any]] = {}
    try:
        paper = known.get("corrected") or tune_pd(actuator, bandwidth_hz, damping)
        a_p = (
            alpha
            if alpha is not None
            else alpha_max(actuator.without_delays(), PDGains(paper.kp, paper.kd), q.cutoff_hz,
                           q.damping).alpha or 0.0  # no passive alpha: compared without DOB
        )  # fmt: skip
        fd = d_filter_hz if isinstance(d_filter_hz, float) else None
        out["corrected"] = {
            "feasible": True,
            **paper_on_implemented_loop(actuator, PDGains(paper.kp, paper.kd), a_p, q, rate_hz, fd),
            "delay_free_peak_db": delay_free_peak_db(actuator, paper.kp, paper.kd),
        }
    except InfeasibleDesign as exc:
        out["corrected"] = {"feasible": False, "reason": str(exc), "constraint": exc.constraint}
    try:
        d = known.get("implemented") or tune_implemented(
            actuator,
            bandwidth_hz,
            damping,
            rate_hz=rate_hz,
            alpha="max" if alpha is None else alpha,
            q=q,
            d_filter_hz=d_filter_hz,
            peak_db=peak_db,
        )
        out["implemented"] = {
            "feasible": True,
            "kp": d.kp,
            "kd": d.kd,
            "alpha": d.alpha,
            "d_filter_hz": d.d_filter_hz,
            "bandwidth_hz": d.bandwidth_hz_achieved,
            "peak_db": d.peak_db_achieved,
            "target_peak_db": d.peak_db,
            "stable": d.stability.stable,
            "spectral_radius": d.stability.spectral_radius,
        }
    except InfeasibleDesign as exc:
        out["implemented"] = {
            "feasible": False,
            "reason": str(exc),
            "constraint": exc.constraint,
            **exc.details,
        }
    return out
