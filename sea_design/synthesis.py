"""Passivity-constrained synthesis of the DOB filter Q by convex optimisation (beyond the paper).

The paper (Section IV) leaves open whether the passivity limit on the apparent
impedance is physical or can be removed by designing Q. Here Q is a free
filter over a fixed-pole basis (:class:`~sea_design.synthesis_basis.SectionBasis`),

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

The float solution is then certified exactly (:func:`~sea_design.synthesis_basis.certify_q`):
if Re Z dips below zero between grid points, the sign-change frequencies are
added to the grid and the problem re-solved; after ``max_rounds`` the filter
is scaled, Q → cQ, until certified (reported in ``scale``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal, Sequence

import numpy as np

from ._validate import finite, positive
from .actuator import Actuator
from .gains import DobFilter, Gains, PDGains
from .synthesis_basis import (GRID, DesignMetrics, QCertificate, RobustnessCheck, SectionBasis,
                              certify_q, comparison_rows, design_metrics, polyval_jw,
                              robustness_check, sos_factor)
from .transfer import controlled_impedance, dob_impedance, model_error

__all__ = ["Objective", "QSynthesis", "synthesize_q", "markdown_table", "markdown_report",
           "limit_study", "parse_band", "PAPER_CONDITIONS", "DEFAULT_BASIS",
           # re-exported from synthesis_basis
           "SectionBasis", "QCertificate", "RobustnessCheck", "DesignMetrics", "certify_q",
           "robustness_check", "design_metrics", "comparison_rows"]

Objective = Literal["worst", "integral"]

#: (bandwidth Hz, damping) pairs of the comparison table: (30, 1) and the paper's grid.
PAPER_CONDITIONS: tuple[tuple[float, float], ...] = ((30.0, 1.0),) + tuple(
    (wd, zd) for wd in (20.0, 30.0, 40.0, 50.0) for zd in (0.7, 1.1))

#: Default basis: 10 double real poles log-spaced over 0.05–200 Hz.
DEFAULT_BASIS = SectionBasis.log_spaced(10, 0.05, 200.0, damping=1.0)

_TWO_PI = 2.0 * math.pi
_MARGIN = 1e-5  # relative passivity margin of the optimisation (not of the certificate)


def parse_band(text: str) -> tuple[float, float]:
    """``"0.1:10"`` → (0.1, 10.0) Hz; raises ``ValueError`` unless 0 < lo < hi < ∞."""
    parts = str(text).split(":")
    if len(parts) != 2:
        raise ValueError(f"band {text!r}: expected LO:HI in Hz, e.g. 0.1:10")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"band {text!r}: LO and HI must be numbers") from None
    return _check_band((lo, hi))


def _check_band(band: Sequence[float]) -> tuple[float, float]:
    lo, hi = (finite("band_hz", v) for v in band)
    if not 0.0 < lo < hi:
        raise ValueError(f"band_hz=({lo!r}, {hi!r}): need 0 < lo < hi (Hz)")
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
        The bound r on |Q Δ_H|.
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
        Dense-grid check of |Q Δ_H| ≤ robustness.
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
        max |Q_coefficients(jω) − Q_basis(jω)| / max |Q| on a log grid: how
        well the exported coefficients represent the optimiser's θ.
    comparison : tuple of DesignMetrics
        PD only, Butterworth at α_max, synthesised (independent evaluation),
        empty when ``compare=False``.
    butterworth_alpha : float or None
        Certified α_max of the Butterworth Q (ω_q = 10 Hz), delay-free.
    notes : tuple of str
        What happened (refinements, scaling, limits).
    """

    actuator: Actuator
    kp: float
    kd: float
    band_hz: tuple[float, float]
    robustness: float
    objective: str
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

        See :func:`~sea_design.synthesis_basis.sos_factor`; the product of the
        sections equals Q up to the root-finding error of the numerator.
        """
        return sos_factor(self.basis, self.num)

    @property
    def improvement(self) -> float | None:
        """Butterworth worst |Z| / synthesised worst |Z| (independent evaluation)."""
        if len(self.comparison) < 3:
            return None
        return self.comparison[1].worst_abs_z / self.comparison[2].worst_abs_z

    def to_dict(self) -> dict:
        return {"kp": self.kp, "kd": self.kd, "band_hz": list(self.band_hz),
                "robustness": self.robustness, "objective": self.objective,
                "num": list(self.num), "den": list(self.den),
                "basis_poles_rad_s": list(self.basis.poles), "basis_damping": self.basis.damping,
                "theta": list(self.theta), "scale": self.scale, "q_dc": self.q_dc,
                "dc_gain": self.dc_gain, "certified": self.certified,
                "certificate": self.certificate.to_dict(), "robust": self.robust.to_dict(),
                "rounds": self.rounds, "objective_value": self.objective_value,
                "solver": self.solver, "solve_time_s": self.solve_time_s,
                "representation_error": self.representation_error,
                "butterworth_alpha": self.butterworth_alpha, "improvement": self.improvement,
                "comparison": [m.to_dict() for m in self.comparison], "notes": list(self.notes),
                "sos": self.q_sos().tolist()}


def _pick_solver(solver: str | None) -> str:
    import cvxpy as cp

    have = cp.installed_solvers()
    if solver is not None:
        if solver not in have:
            raise ValueError(f"solver={solver!r} is not installed (have {', '.join(have)})")
        return solver
    for s in ("CLARABEL", "ECOS", "SCS"):
        if s in have:
            return s
    raise RuntimeError("no SOCP solver (CLARABEL/ECOS/SCS) is installed for cvxpy")


def _log_weights(w: np.ndarray) -> np.ndarray:
    """Trapezoid weights of ∫ f d(ln ω), normalised to sum 1."""
    lw = np.log(w)
    d = np.diff(lw)
    wt = np.zeros_like(w)
    wt[:-1] += d / 2
    wt[1:] += d / 2
    return wt / wt.sum()


def _solve(basis: SectionBasis, zc_g: np.ndarray, dh_g: np.ndarray, zc_b: np.ndarray,
           wt_b: np.ndarray, objective: str, dc_gain: float | None, r: float, tie_break: float,
           bg: np.ndarray, bb: np.ndarray, margin: np.ndarray,
           solver: str) -> tuple[np.ndarray, float]:
    import cvxpy as cp

    n = basis.size
    th = cp.Variable(n)
    scale = np.abs(zc_g)
    zb_g = zc_g[:, None] * bg
    cons = [(zc_g.real - zb_g.real @ th) / scale >= margin]
    qd = bg * dh_g[:, None]
    if np.any(dh_g != 0):
        cons.append(cp.norm(cp.vstack([qd.real @ th, qd.imag @ th]), 2, axis=0) <= r)
    if dc_gain is None:
        cons += [cp.sum(th) >= 0.0, cp.sum(th) <= 1.0]
    else:
        cons.append(cp.sum(th) == dc_gain)
    zb_b = zc_b[:, None] * bb
    mag = cp.norm(cp.vstack([zc_b.real - zb_b.real @ th, zc_b.imag - zb_b.imag @ th]), 2, axis=0)
    mean = wt_b @ mag
    if objective == "worst":
        t = cp.Variable()
        cons.append(mag <= t)
        goal = t + tie_break * mean
    else:
        goal = mean
    prob = cp.Problem(cp.Minimize(goal), cons)
    prob.solve(solver=solver)
    if prob.status not in ("optimal", "optimal_inaccurate") or th.value is None:
        raise RuntimeError(f"cvxpy/{solver} returned status {prob.status!r}")
    return np.asarray(th.value, dtype=float), float(prob.value)


def _margin(w: np.ndarray, band: tuple[float, float]) -> np.ndarray:
    """Safety margin of Re Z / |Z_c| on the grid: 1e-5 · ω²/(ω² + ω_lo²).

    Keeps the solution off Re Z = 0 between grid points (solver tolerances),
    while allowing Re Z → 0 as ω → 0 when Q(0) = 1.
    """
    w_lo = _TWO_PI * band[0]
    return _MARGIN * w * w / (w * w + w_lo * w_lo)


def _coefficients(basis: SectionBasis, theta: np.ndarray, dc_gain: float | None,
                  c: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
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
    for a, b in zip(roots[:-1], roots[1:]):
        new += list(np.geomspace(a, b, 7)[1:-1])
    new += list(rob.violations)
    return [w for w in new if w > 0]


def synthesize_q(actuator: Actuator, gains: Gains, band_hz: Sequence[float] = (0.1, 10.0),
                 robustness: float = 0.5, *, objective: Objective = "worst",
                 dc_gain: float | None = 1.0, basis: SectionBasis | None = None,
                 max_rounds: int = 6, grid_points: int = 800, tie_break: float = 0.01,
                 solver: str | None = None, compare: bool = True,
                 butterworth_hz: float = 10.0) -> QSynthesis:
    """Synthesise a passivity-certified DOB filter Q minimising the apparent impedance.

    Parameters
    ----------
    actuator : Actuator
        Its delays T_i, T_o define the model error Δ_H of the robustness
        constraint; passivity is imposed on the delay-free nominal model.
    gains : Gains
        Inner-loop PD gains (e.g. :func:`~sea_design.tune_pd`); no D filter.
    band_hz : (float, float)
        Gait band over which |Z| is minimised, Hz (0 < lo < hi).
    robustness : float
        Bound r on |Q(jω) Δ_H(jω)| (r < 1: small-gain stability of the DOB
        loop when H_c with delays is stable).
    objective : {"worst", "integral"}
        ``"worst"``: max |Z| over the band (+ ``tie_break`` × log-mean);
        ``"integral"``: ∫ |Z| d ln ω over the band, normalised (log-mean).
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

    Returns
    -------
    QSynthesis

    Raises
    ------
    ValueError
        Bad band, robustness, objective, dc_gain, or a D-filtered gains object.
    RuntimeError
        The solver failed.
    """
    band = _check_band(band_hz)
    r = positive("robustness", robustness)
    if objective not in ("worst", "integral"):
        raise ValueError(f"objective={objective!r}: must be 'worst' or 'integral'")
    if dc_gain is not None and not 0.0 <= finite("dc_gain", dc_gain) <= 1.0:
        raise ValueError(f"dc_gain={dc_gain!r}: must lie in [0, 1] or be None")
    if getattr(gains, "d_filter_tau", 0.0):
        raise ValueError("gains with a D filter: the nominal model eq. (5) has none")
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    if int(max_rounds) != max_rounds or max_rounds < 0:
        raise ValueError(f"max_rounds={max_rounds!r}: must be an integer >= 0")
    basis = basis or DEFAULT_BASIS
    solver = _pick_solver(solver)
    nd = actuator.without_delays()
    wb = np.geomspace(_TWO_PI * band[0], _TWO_PI * band[1], 201)
    zc_b, bb, wt_b = controlled_impedance(nd, gains, wb), basis.response(wb), _log_weights(wb)
    wg = np.unique(np.concatenate([np.geomspace(*GRID, grid_points), wb]))
    notes: list[str] = []
    t0 = time.perf_counter()
    rounds, value, theta = 0, math.nan, np.zeros(basis.size)
    cert = rob = None
    for rounds in range(1, max_rounds + 2):
        theta, value = _solve(basis, controlled_impedance(nd, gains, wg),
                              model_error(actuator, gains, wg), zc_b, wt_b, objective, dc_gain,
                              r * (1.0 - 2e-3), tie_break, basis.response(wg), bb,
                              _margin(wg, band), solver)
        num, den = _coefficients(basis, theta, dc_gain)
        cert = certify_q(nd, gains, num, den)
        rob = robustness_check(actuator, gains, num, den, r)
        if cert.passive and rob.ok:
            break
        add = _refine(cert, rob)
        notes.append(f"round {rounds}: " + ("; ".join(
            ([f"Re Z < 0 between grid points near w = "
              + ", ".join(f'{w:.4g}' for w in cert.sign_change_omegas) + " rad/s"]
             if not cert.re_nonnegative else [])
            + ([f"|Q dH| = {rob.max_grid:.4g} > {r:g} at w = {rob.omega_max:.4g} rad/s"]
               if not rob.ok else [])) or "not certified") + f"; {len(add)} grid points added")
        if not add:
            break
        wg = np.unique(np.concatenate([wg, add]))
    scale = 1.0
    if not (cert.passive and rob.ok):
        for scale in (0.999, 0.998, 0.995, 0.99, 0.98, 0.95, 0.9, 0.8, 0.7, 0.5, 0.3, 0.1, 0.0):
            num, den = _coefficients(basis, theta, dc_gain, scale)
            cert = certify_q(nd, gains, num, den)
            rob = robustness_check(actuator, gains, num, den, r)
            if cert.passive and rob.ok:
                break
        notes.append(f"not certified after {rounds} rounds: scaled Q -> {scale:g} Q"
                     + ("" if cert.passive and rob.ok else " (still not certified)"))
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
        comparison, alpha_b = comparison_rows(actuator, gains, band, num, den, certified,
                                              butterworth_hz)
    return QSynthesis(actuator, kp, kd, band, r, objective, tuple(map(float, num)),
                      tuple(map(float, den)), basis, tuple(map(float, theta)), scale, q_dc,
                      dc_gain, cert, rob, certified, rounds, value, solver, elapsed, rep_err,
                      comparison, alpha_b, tuple(notes))


def markdown_table(results: Sequence[QSynthesis], conditions: Sequence[tuple[float, float]]) -> str:
    """The comparison as a Markdown table (one block of three rows per condition)."""
    head = ("| wd (Hz) | zd | design | worst \\|Z\\| band (N·m·s/rad) | at (Hz) | \\|Z\\| 1 Hz | "
            "min Re Z (at Hz) | max \\|Q ΔH\\| | certified passive | worst \\|Z\\| delayed | "
            "min Re Z delayed | ratio |\n")
    head += "|" + "---|" * 12 + "\n"
    lines = []
    for res, (wd, zd) in zip(results, conditions):
        ratio = res.improvement
        for j, m in enumerate(res.comparison):
            rtxt = f"{ratio:.2f}x" if (j == 2 and ratio is not None) else ""
            lines.append(
                f"| {wd:g} | {zd:g} | {m.label} | {m.worst_abs_z:.4g} | {m.worst_freq_hz:.3g} | "
                f"{m.abs_z_1hz:.4g} | {m.min_re_z:.3g} ({m.min_re_z_hz:.3g}) | {m.max_q_dh:.3g} | "
                f"{'yes' if m.passive_certified else 'NO'} | {m.worst_abs_z_delayed:.4g} | "
                f"{m.min_re_z_delayed:.3g} | {rtxt} |")
    return head + "\n".join(lines) + "\n"


def limit_study(actuator: Actuator, gains: Gains, band_hz: Sequence[float] = (0.1, 10.0),
                robustness: Sequence[float] = (0.3, 0.5, 0.7, 0.9), *,
                objective: Objective = "worst") -> list[tuple[str, DesignMetrics, bool]]:
    """What limits the synthesised |Z|: re-solve with other robustness bounds and without delays.

    Returns (label, metrics of the synthesised Q, certified) per variant.
    """
    out = []
    variants = [(f"robustness r = {r:g}", actuator, r) for r in robustness]
    variants.append(("designed without delays (passivity only)", actuator.without_delays(), 0.5))
    for label, act, r in variants:
        res = synthesize_q(act, gains, band_hz, r, objective=objective, compare=False)
        num, den = np.asarray(res.num), np.asarray(res.den)
        m = design_metrics(label, actuator, gains,
                           lambda w: polyval_jw(num, w) / polyval_jw(den, w), band_hz,
                           res.certificate.passive)
        out.append((label, m, res.certified))
    return out


def _limits_text(study: list[tuple[str, DesignMetrics, bool]], res: QSynthesis) -> str:
    """The reading of the limits study, with its numbers."""
    *rob, free = study
    pd, bw, syn = res.comparison
    r_txt = ", ".join(f"{m.worst_abs_z:.3g} at {lab.split('= ')[1]}" for lab, m, _ in rob)
    return (
        "Reading: the delay-free passivity constraint is not what limits the impedance. "
        f"Designed without delays (passivity only), the same basis reaches a worst-case "
        f"|Z| of {free[1].worst_abs_z:.3g} N·m·s/rad (limited by the basis: it keeps falling "
        "as sections are added), but "
        f"then |Q ΔH| = {free[1].max_q_dh:.3g} > 1 with the real delays: the DOB loop is not "
        "robustly stable. The binding constraint is the robustness to the delays "
        f"(|Q ΔH| ≤ r): worst |Z| = {r_txt} N·m·s/rad. With r = {res.robustness:g} it is "
        f"{syn.worst_abs_z:.3g} vs {bw.worst_abs_z:.3g} for the Butterworth Q at α_max and "
        f"{pd.worst_abs_z:.3g} for PD only. Caveat (not certified, not constrained): with "
        "the delays in the loop (eq. 7) no design here is passive — PD only already has "
        f"min Re Z = {pd.min_re_z_delayed:.3g} at {pd.min_re_z_delayed_hz:.3g} Hz — and the "
        f"synthesised Q deepens the deficit to {syn.min_re_z_delayed:.3g} at "
        f"{syn.min_re_z_delayed_hz:.3g} Hz, growing with r. " + _near_band(res)
        + " Constraining the delayed passivity is non-convex in θ "
        "(Re of (1 − Q) Z_c / (1 + Q ΔH)) and left open.")


def _near_band(res: QSynthesis) -> str:
    """Delayed-model Re Z of the synthesised and the Butterworth design up to 2× the band edge."""
    act, g = res.actuator, PDGains(res.kp, res.kd)
    w = np.geomspace(_TWO_PI * res.band_hz[0], 2.0 * _TWO_PI * res.band_hz[1], 4001)
    qv = res.response(w)
    z = controlled_impedance(act, g, w) * (1.0 - qv) / (1.0 + qv * model_error(act, g, w))
    zb = dob_impedance(act, g, w, res.butterworth_alpha or 0.0, DobFilter())
    i, j = int(np.argmin(z.real)), int(np.argmin(zb.real))
    if z.real[i] >= 0:
        return (f"Up to {2 * res.band_hz[1]:g} Hz the delayed Re Z of the synthesised Q stays "
                f">= 0 (min {z.real[i]:.3g}).")
    first = w[z.real < 0].min() / _TWO_PI
    return (f"Up to {2 * res.band_hz[1]:g} Hz, the delayed Re Z of the synthesised Q is "
            f"negative from {first:.3g} Hz on (min {z.real[i]:.3g} at {w[i] / _TWO_PI:.3g} Hz), "
            f"the Butterworth design's min is {zb.real[j]:.3g} at {w[j] / _TWO_PI:.3g} Hz.")


def markdown_report(actuator: Actuator, results: Sequence[QSynthesis],
                    conditions: Sequence[tuple[float, float]], *, command: str = "",
                    limits: bool = True) -> str:
    """The Markdown document of ``docs/q_synthesis.md``: settings, table, limits, notes.

    Rows are sorted by (wd, zd); the limits study (:func:`limit_study`) is run
    at the first condition given.
    """
    r0, c0 = results[0], conditions[0]  # the limits study is run at the first condition
    order = sorted(range(len(results)), key=lambda i: conditions[i])
    results = [results[i] for i in order]
    conditions = [conditions[i] for i in order]
    lo, hi = r0.band_hz
    poles_hz = ", ".join(f"{p / _TWO_PI:.3g}" for p in r0.basis.poles)
    ratios = [r.improvement for r in results if r.improvement is not None]
    txt = [
        "# Passivity-constrained DOB filter synthesis (beyond the paper)", "",
        f"Generated by `{command or 'sea_design.synthesis.markdown_report'}`.", "",
        f"Actuator: j_m = {actuator.jm:g} kg·m², b_m = {actuator.bm:g} N·m·s/rad, "
        f"k = {actuator.k:g} N·m/rad, T_i = {actuator.ti * 1e3:g} ms, "
        f"T_o = {actuator.to * 1e3:g} ms.", "",
        f"Q(s) = Σ θ_i p_i²/(s² + 2ζ p_i s + p_i²), ζ = {r0.basis.damping:g}, "
        f"p_i/2π = {poles_hz} Hz (degree {len(r0.num) - 1}/{len(r0.den) - 1}, relative "
        "degree ≥ 2). cvxpy minimises the "
        + ("worst-case" if r0.objective == "worst" else "log-frequency mean")
        + f" |Z| = |Z_c (1 − Q)| over {lo:g}–{hi:g} Hz subject to Re Z ≥ 0 on a dense grid "
        f"(delay-free nominal model, eq. 5), |Q Δ_H| ≤ {r0.robustness:g} on a dense grid "
        "(Δ_H of eq. 7 with the delays) and "
        + ("Q(0) free in [0, 1]" if r0.dc_gain is None else f"Q(0) = {r0.dc_gain:g}")
        + ". The result is then certified exactly: Routh–Hurwitz on the denominators and Arb "
        "real-root isolation of the numerator of Re Z(jω) in x = ω², in rational arithmetic "
        "on the exported float coefficients (grid refined where Re Z dips; Q → cQ as last "
        "resort).", "",
        "All figures below are an independent complex128 evaluation of the exported "
        "coefficients (not the optimiser's objective). |Z| in N·m·s/rad; ‘delayed’ columns: "
        "eq. (7) with the delays (min Re over 0.01 rad/s – 1 kHz), for information — the "
        "passivity certificate is about the delay-free model, as in the paper. ‘ratio’: "
        "Butterworth worst |Z| / synthesised worst |Z|.", "",
        markdown_table(results, conditions),
    ]
    if ratios:
        txt.append(f"Improvement over the Butterworth design at α_max: {min(ratios):.2f}x – "
                   f"{max(ratios):.2f}x over the {len(ratios)} conditions; all synthesised "
                   "filters certified passive: "
                   + ("yes" if all(r.certified for r in results) else "NO") + ".\n")
    if limits:
        g = PDGains(r0.kp, r0.kd)
        study = limit_study(actuator, g, r0.band_hz, objective=r0.objective)
        txt += [f"## What limits it (wd = {c0[0]:g} Hz, zd = {c0[1]:g})",
                "", "| variant | worst \\|Z\\| band | \\|Z\\| 1 Hz | max \\|Q ΔH\\| | "
                "certified passive | min Re Z delayed |", "|---|---|---|---|---|---|"]
        for label, m, cert in study:
            txt.append(f"| {label} | {m.worst_abs_z:.4g} | {m.abs_z_1hz:.4g} | "
                       f"{m.max_q_dh:.3g} | {'yes' if cert else 'NO'} | "
                       f"{m.min_re_z_delayed:.3g} ({m.min_re_z_delayed_hz:.3g} Hz) |")
        txt += ["", _limits_text(study, results[[c for c in conditions].index(c0)]), ""]
    notes = [f"- wd = {wd:g}, zd = {zd:g}: {n}" for r, (wd, zd) in zip(results, conditions)
             for n in r.notes]
    if notes:
        txt += ["## Solver notes", ""] + notes + [""]
    return "\n".join(txt)
