"""The convex rounds of the Q synthesis on the loop that runs (:mod:`.implemented`).

:class:`LoopTerms` holds, per baseband frequency, the loop that runs as Möbius
functions of q = Q(s_w); :class:`LoopProgram` poses one convex round
(cvxpy), :func:`convex_rounds` runs them (feasibility, DC gain, Dinkelbach).
The formulas are derived in :mod:`.implemented`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..discrete.design import DiscreteControllerDesign
from ..discrete.sections import qhinv_factors
from ..errors import CertificationError
from ..model.actuator import Actuator
from ..model.gains import Gains
from ..model.sampled import zoh_plant
from ..numerics.balls import ball, quiet
from ..passivity.harmonic import prefill_polyvals
from ..passivity.harmonic_kernels import prefill_e_kernels
from ..passivity.sampled_operator import SampledOperator
from .basis import SectionBasis

__all__ = [
    "LoopTerms",
    "loop_terms",
    "Tracking",
    "LoopProgram",
    "convex_rounds",
    "TRUST_REGION",
    "FALLBACK_SOLVERS",
    "SOLVER_SETTINGS",
    "solve_with_fallbacks",
]

#: The settings each solver is tried with, in order, before the next solver. Clarabel's
#: defaults, then without equilibration, then with stronger static regularization and
#: 1e-7 tolerances: a round of the implemented synthesis (17 variables, 3,259 cones) ends
#: in Clarabel's NumericalError at the defaults and is solved by either retry to a point
#: feasible to 1e-14, where SCS with its default 100,000 iterations took 165 s to return
#: "optimal_inaccurate" with its constraints violated by 4.5e-3. SCS, the last resort, is
#: bounded. Every point a round returns is checked on the grid and certified afterwards:
#: a looser round costs quality, never a guarantee.
SOLVER_SETTINGS: tuple[tuple[str, tuple[tuple[tuple[str, float], ...], ...]], ...] = (
    (
        "CLARABEL",
        (
            (),
            (("equilibrate_enable", False),),
            (
                ("static_regularization_constant", 1e-7),
                ("tol_gap_abs", 1e-7),
                ("tol_gap_rel", 1e-7),
                ("tol_feas", 1e-7),
            ),
        ),
    ),
    ("SCS", ((("max_iters", 10_000),),)),
)
#: Solvers tried, in this order, when the chosen one breaks down on a round.
FALLBACK_SOLVERS = tuple(name for name, _ in SOLVER_SETTINGS)
#: ρ of the trust region |q − q_ref| ≤ ρ |d_ref|/|d_1| (Rouché: < 1).
TRUST_REGION = 0.9
_STALL = 0.99  # feasibility rounds stop when the slack is not lowered by 1 %
_STOP = 1e-4  # relative decrease of the worst |G00| below which the rounds stop


@dataclass(frozen=True)
class LoopTerms:
    """The loop that runs at real frequencies θ, as functions of q = Q(s_w) (float64).

    ``den0 + q den1`` is the closed loop's characteristic function D + N P_d,
    ``num0 + q num1`` the numerator of Ĝ_00 (so Ĝ_00 = (num0 + q num1)/(den0 + q den1)),
    ``n0 + q n1`` the controller numerator N (κ = N/(D + N P_d)); ``basis`` holds
    B_i(s_w). ``re_zp``, ``w``, ``beta``: the criterion's fixed parts
    (module docstring), N·m·s/rad. All arrays are per θ (rad/s).
    """

    omega: np.ndarray
    basis: np.ndarray
    den0: np.ndarray
    den1: np.ndarray
    num0: np.ndarray
    num1: np.ndarray
    n0: np.ndarray
    n1: np.ndarray
    re_zp: np.ndarray
    w: np.ndarray
    beta: np.ndarray
    damping: float
    tracking: np.ndarray

    def torque_response(self, q: np.ndarray) -> np.ndarray:
        """τ_k/τ_d of the loop that runs, P_i (1 + C)/(D + N P_d) (complex)."""
        return self.tracking / (self.den0 + q * self.den1)

    def q(self, theta: np.ndarray) -> np.ndarray:
        """Q(s_w) of basis weights θ."""
        return self.basis @ np.asarray(theta, dtype=float)

    def impedance(self, q: np.ndarray) -> np.ndarray:
        """Ĝ_00(θ), the first-harmonic apparent impedance, N·m·s/rad."""
        return (self.num0 + q * self.num1) / (self.den0 + q * self.den1)

    def criterion(self, q: np.ndarray) -> np.ndarray:
        """φ(θ) = (d_0/2) f(θ), N·m·s/rad (float estimate; ≥ 0 ⇔ M(θ) ⪰ 0)."""
        kap = (self.n0 + q * self.n1) / (self.den0 + q * self.den1)
        return self.re_zp + self.damping - (kap * self.w).real - self.beta * np.abs(kap) ** 2

    def criterion_form(self, margin: np.ndarray | float) -> tuple[np.ndarray, ...]:
        """(a, g, e), normalised per θ: φ − μ ≥ 0 ⇔ a|q|² + 2 Re(g q) + e ≥ 0."""
        c = self.re_zp + self.damping - margin
        d0, d1, n0, n1, w, b = self.den0, self.den1, self.n0, self.n1, self.w, self.beta
        a = c * np.abs(d1) ** 2 - (n1 * w * np.conj(d1)).real - b * np.abs(n1) ** 2
        g = 0.5 * (
            2 * c * d1 * np.conj(d0) - n1 * w * np.conj(d0) - np.conj(n0 * w) * d1
        ) - b * n1 * np.conj(n0)
        e = c * np.abs(d0) ** 2 - (n0 * w * np.conj(d0)).real - b * np.abs(n0) ** 2
        s = np.abs(a) + np.abs(g) + np.abs(e)
        return a / s, g / s, e / s


def loop_terms(
    op: SampledOperator,
    actuator: Actuator,
    gains: Gains,
    template: DiscreteControllerDesign,
    basis: SectionBasis,
    omega: np.ndarray,
    damping: float,
) -> LoopTerms:
    """:class:`LoopTerms` at ``omega`` (rad/s, in [0, π/T]) with environment damping B.

    ``op`` is the operator of ``template`` on ``actuator`` (only its plant sums are
    used: they do not depend on the controller); ``template`` supplies the
    rate, the Tustin constant and the D filter of the exported controller.
    """
    th = np.asarray(omega, dtype=float)
    t = template.period_s
    s = 1j * th
    sw = 1j * template.tustin_c * np.tan(0.5 * th * t)
    jm, bm, k = actuator.jm, actuator.bm, actuator.k
    dp = jm * s * s + bm * s + k
    zp = k * (jm * s + bm) / dp
    pdv, pr, a0, b0, gaa_r, gbb_r, gab_r = _alias_parts(op, th, damping)
    tf = template.d_filter_tau
    c = template.kp + template.kd * sw / (tf * sw + 1.0)
    hn, hd = qhinv_factors(actuator, gains)
    e = (1.0 + c) * np.polyval(hn, sw) / np.polyval(hd, sw) - c
    d0 = 2.0 * (zp.real + damping)
    det_r = gaa_r * gbb_r - np.abs(gab_r) ** 2
    bracket = (
        np.abs(a0) ** 2 * gbb_r
        + np.abs(b0) ** 2 * gaa_r
        - 2.0 * (gab_r * a0 * b0).real
        + d0 * det_r
    )
    p_in = zoh_plant(actuator, template.rate_hz, actuator.ti).response(th, template.rate_hz)
    return LoopTerms(
        omega=th,
        basis=basis.response_at(sw),
        den0=1.0 + c * pdv,
        den1=e * pdv - 1.0,
        num0=zp * (1.0 + c * pr),
        num1=zp * (e * pr - 1.0),
        n0=c,
        n1=e,
        re_zp=zp.real,
        w=a0 * b0 + d0 * np.conj(gab_r),
        beta=np.maximum(0.5 * bracket, 0.0),
        damping=float(damping),
        tracking=p_in * (1.0 + c),
    )


def _alias_parts(op: SampledOperator, th: np.ndarray, damping: float) -> tuple[np.ndarray, ...]:
    """(P_d, P_d − its k = 0 term, a_0, b_0, g_aa,r, g_bb,r, g_ab,r) at real θ.

    The sums over k ≠ 0 are evaluated as the certificate evaluates them (their
    own kernels, :meth:`~sea_design.passivity.harmonic.HarmonicSum.rest`, in ball
    arithmetic on point balls; midpoints returned): total − (k = 0 term) in
    floats cancels at low θ, where the k = 0 term dominates.
    """
    gs = op.gram(damping)
    sw = op.switch_frequency(damping)
    out = [np.zeros(th.shape, dtype=complex) for _ in range(7)]
    with quiet():
        for sel, high in ((th < sw, False), (th >= sw, True)):
            if not np.any(sel):
                continue
            t = ball(th[sel], 0.0)
            parts = op.theta_parts(t)
            w = parts[0]
            cache: dict = {"w": w, "z": w.conj()}
            if high:
                sums = (gs.aa, gs.bb, gs.ab)
                prefill_polyvals(cache, t, sums, (*sums, op.pd))
            else:
                prefill_e_kernels((gs.aa, gs.bb, gs.ab, op.pd), t, op.t, cache)

            def rest(hs, t=t, cache=cache, high=high):
                if high:
                    return hs.rational_at(t, cache) - hs.term0(t, cache)
                return hs.rest(t, cache)

            _, _, _, pdr, _ = op.kappa_split(t, high, parts, cache)
            p0 = parts[6]
            vals = (p0 + pdr, pdr, parts[4], parts[5], rest(gs.aa), rest(gs.bb), rest(gs.ab))
            for o, v in zip(out, vals):
                o[sel] = v.mid
    pdv, pr, a0, b0, gaa, gbb, gab = out
    return pdv, pr, a0, b0, gaa.real, gbb.real, gab


@dataclass(frozen=True)
class Tracking:
    """Torque-tracking constraints: |H| ≥ ``low`` on ``terms`` where ``low`` > 0, and
    |H| ≤ ``high`` where ``high`` is finite (H = :meth:`LoopTerms.torque_response`)."""

    terms: LoopTerms
    low: np.ndarray
    high: np.ndarray


class LoopProgram:
    """The convex rounds on one grid (see the module docstring)."""

    def __init__(
        self,
        grid: LoopTerms,
        band: LoopTerms,
        margin: np.ndarray,
        solver: str,
        track: Tracking | None = None,
    ):
        self.grid, self.band, self.solver, self.track = grid, band, solver, track
        self.form = grid.criterion_form(margin)

    def solve(self, ref: np.ndarray, phase: str, t_ref: float, dc_gain: float | None):
        import cvxpy as cp

        g, b = self.grid, self.band
        th = cp.Variable(ref.size)
        qre, qim = g.basis.real @ th, g.basis.imag @ th
        qr = g.q(ref)
        a, gg, e = self.form
        cons = []
        slack = cp.Variable() if phase == "feasibility" else None
        lhs_cvx = np.flatnonzero(a <= 0)
        lhs_lin = np.flatnonzero(a > 0)
        s = 0.0 if slack is None else slack
        if slack is not None:  # feasibility needs s <= 0 only; a floor keeps it well posed
            cons.append(slack >= -1e-2)

        def re_gq(idx):
            return cp.multiply(gg.real[idx], qre[idx]) - cp.multiply(gg.imag[idx], qim[idx])

        if lhs_cvx.size:
            i = lhs_cvx
            quad = cp.multiply(-a[i], cp.square(qre[i]) + cp.square(qim[i]))
            cons.append(quad - 2 * re_gq(i) - e[i] <= s)
        if lhs_lin.size:
            j = lhs_lin
            tang = 2 * (cp.multiply(qr.real[j], qre[j]) + cp.multiply(qr.imag[j], qim[j]))
            cons.append(cp.multiply(a[j], tang - np.abs(qr[j]) ** 2) + 2 * re_gq(j) + e[j] >= -s)
        if self.track is not None:
            cons += _tracking_rows(self, th, ref, s)
        rad = TRUST_REGION * np.abs(g.den0 + qr * g.den1) / np.maximum(np.abs(g.den1), 1e-300)
        cons.append(cp.norm(cp.vstack([qre - qr.real, qim - qr.imag]), 2, axis=0) <= rad)
        if phase == "dc":
            assert dc_gain is not None
            cons.append(cp.sum(th) <= dc_gain)
            goal = -cp.sum(th)
        else:
            if dc_gain is None:
                cons += [cp.sum(th) >= 0.0, cp.sum(th) <= 1.0]
            elif phase == "objective":
                cons.append(cp.sum(th) == dc_gain)
            else:  # feasibility: keep the DC gain reached
                cons.append(cp.sum(th) == float(np.sum(ref)))
            if phase == "feasibility":
                assert slack is not None
                goal = slack
            else:
                bq = b.basis @ ref
                dref = b.den0 + bq * b.den1
                sc = 1.0 / np.abs(dref)
                bre, bim = b.basis.real @ th, b.basis.imag @ th

                def caff(c0, c1):
                    c0, c1 = c0 * sc, c1 * sc
                    return (
                        cp.multiply(c1.real, bre) - cp.multiply(c1.imag, bim) + c0.real,
                        cp.multiply(c1.real, bim) + cp.multiply(c1.imag, bre) + c0.imag,
                    )

                nr, ni = caff(b.num0, b.num1)
                dr, di = caff(b.den0, b.den1)
                u = dref * sc
                ell = cp.multiply(u.real, dr) + cp.multiply(u.imag, di)
                z = cp.Variable()
                cons.append(cp.norm(cp.vstack([nr, ni]), 2, axis=0) - t_ref * ell <= z)
                goal = z
        prob = cp.Problem(cp.Minimize(goal), cons)
        solve_with_fallbacks(prob, self.solver)
        if prob.status not in ("optimal", "optimal_inaccurate") or th.value is None:
            return None, math.nan
        return np.asarray(th.value, dtype=float), float(prob.value)


def solve_with_fallbacks(prob: Any, solver: str) -> str:
    """Solve the cvxpy problem ``prob`` with ``solver``, then :data:`FALLBACK_SOLVERS`, each
    with its :data:`SOLVER_SETTINGS` in turn, until one does not raise; returns what
    solved it ("NAME" or "NAME key=value ..."). Raises CertificationError naming every
    attempt when none does."""
    import cvxpy as cp

    settings = dict(SOLVER_SETTINGS)
    installed = cp.installed_solvers()
    tried = []
    for name in dict.fromkeys([solver, *FALLBACK_SOLVERS]):
        if name not in installed:
            continue
        for opts in settings.get(name, ((),)):
            label = " ".join([name, *(f"{k}={v}" for k, v in opts)])
            try:
                with warnings.catch_warnings():  # "inaccurate": the caller checks every point
                    warnings.simplefilter("ignore", UserWarning)
                    prob.solve(solver=name, **dict(opts))
                return label
            except cp.error.SolverError as exc:
                tried.append(f"{label}: {str(exc).splitlines()[0]}")
    raise CertificationError("cvxpy could not solve the program (" + "; ".join(tried) + ")")


def _tracking_rows(prog: LoopProgram, th: Any, ref: np.ndarray, s: Any) -> list:
    import cvxpy as cp

    assert prog.track is not None
    tr = prog.track
    t = tr.terms
    dref = t.den0 + t.q(ref) * t.den1
    sc = 1.0 / np.abs(dref)
    d0, d1 = t.den0 * sc, t.den1[:, None] * t.basis * sc[:, None]
    dr = d0.real + d1.real @ th
    di = d0.imag + d1.imag @ th
    h = np.abs(t.tracking) * sc
    out = []
    lo = np.flatnonzero(tr.low > 0)
    if lo.size:  # |H| >= low  <=>  |den| <= |tracking|/low (convex)
        out.append(cp.norm(cp.vstack([dr[lo], di[lo]]), 2, axis=0) - h[lo] / tr.low[lo] <= s)
    hi = np.flatnonzero(np.isfinite(tr.high))
    if hi.size:  # |H| <= high  <=>  |den| >= |tracking|/high: the tangent of |den| (restriction)
        u = (dref * sc)[hi]
        ell = cp.multiply(u.real, dr[hi]) + cp.multiply(u.imag, di[hi])
        out.append(ell - h[hi] / tr.high[hi] >= -s)
    return out


def convex_rounds(
    prog: LoopProgram, theta: np.ndarray, margin: np.ndarray, dc_gain: float | None, max_rounds: int
) -> tuple[np.ndarray, int, list[str], bool]:
    """Feasibility (if needed), then the DC gain, then Dinkelbach rounds, from ``theta``.

    Returns (θ, rounds, notes, feasible): ``feasible`` False when the feasibility
    rounds stall (slack not lowered by 1 % in a round) before the grid
    constraints hold; θ is then the last point, not feasible on the grid.

    A round the solver cannot solve ends its phase (the previous point is kept,
    with a note): every kept point is checked on the grid, and certified later.
    """
    g, b = prog.grid, prog.band
    notes: list[str] = []
    n = 0

    def solve(ref: np.ndarray, phase: str, t_ref: float) -> tuple[np.ndarray | None, float]:
        try:
            return prog.solve(ref, phase, t_ref, dc_gain)
        except CertificationError as exc:
            notes.append(f"round {n} ({phase}): {exc}")
            return None, math.nan

    def feasible(th: np.ndarray) -> bool:
        ok = bool(np.all(g.criterion(g.q(th)) >= margin * (1.0 - 1e-6)))
        tr = prog.track
        if tr is not None and ok:
            h = np.abs(tr.terms.torque_response(tr.terms.q(th)))
            ok = bool(np.all(h >= tr.low * (1 - 1e-6)) and np.all(h <= tr.high * (1 + 1e-6)))
        return ok

    last = math.inf
    while not feasible(theta):
        n += 1
        new, val = solve(theta, "feasibility", 0.0)
        if new is not None:
            theta = new
        if feasible(theta):
            break
        if new is None or n >= max_rounds or val > _STALL * last:
            notes.append(f"round {n}: no feasible Q found on the grid (slack {val:.3g})")
            return theta, n, notes, False
        last = val
    while dc_gain is not None and abs(np.sum(theta) - dc_gain) > 1e-7 and n < max_rounds:
        n += 1
        new, _ = solve(theta, "dc", 0.0)
        if new is None or np.sum(new) <= np.sum(theta) + 1e-9 * max(dc_gain, 1e-300):
            notes.append(f"round {n}: Q(0) stalls at {np.sum(theta):.6g} < {dc_gain:g}")
            break
        theta = new
    worst = float(np.max(np.abs(b.impedance(b.q(theta)))))
    while n < max_rounds:
        n += 1
        new, _ = solve(theta, "objective", worst)
        if new is None:
            notes.append(f"round {n}: the solver returned no point; kept the previous Q")
            break
        nw = float(np.max(np.abs(b.impedance(b.q(new)))))
        if not nw < worst:
            break
        theta, stop = new, nw > worst * (1.0 - _STOP)
        worst = nw
        if stop:
            break
    return theta, n, notes, True
