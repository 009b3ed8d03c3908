"""The convex program of the Q synthesis (a cvxpy SOCP), see :mod:`.synthesize`."""

from __future__ import annotations

import itertools

import numpy as np

from .._units import TWO_PI
from ..errors import CertificationError, InvalidParameter
from .basis import QCertificate, RobustnessCheck, SectionBasis

__all__ = [
    "pick_solver",
    "log_weights",
    "solve_program",
    "passivity_margin",
    "coefficients",
    "refine_frequencies",
]

_MARGIN = 1e-5  # relative passivity margin of the optimisation (not of the certificate)


def pick_solver(solver: str | None) -> str:
    import cvxpy as cp

    have = cp.installed_solvers()
    if solver is not None:
        if solver not in have:
            raise InvalidParameter("solver", solver, f"is not installed (have {', '.join(have)})")
        return solver
    for s in ("CLARABEL", "ECOS", "SCS"):
        if s in have:
            return s
    raise CertificationError("no SOCP solver (CLARABEL/ECOS/SCS) is installed for cvxpy")


def log_weights(w: np.ndarray) -> np.ndarray:
    """Trapezoid weights of ∫ f d(ln ω), normalised to sum 1."""
    lw = np.log(w)
    d = np.diff(lw)
    wt = np.zeros_like(w)
    wt[:-1] += d / 2
    wt[1:] += d / 2
    return wt / wt.sum()


def solve_program(
    basis: SectionBasis,
    zc_g: np.ndarray,
    dh_g: np.ndarray,
    zc_b: np.ndarray,
    wt_b: np.ndarray,
    objective: str,
    dc_gain: float | None,
    r: float,
    tie_break: float,
    bg: np.ndarray,
    bb: np.ndarray,
    margin: np.ndarray,
    solver: str,
    sampled: tuple[np.ndarray, ...] | None = None,
) -> tuple[np.ndarray, float]:
    """One SOCP; ``sampled`` = (W, B_i(s_w), μ) adds Re(W(1 − Bθ)) ≥ μ|W(1 − Bθ)|."""
    import cvxpy as cp

    n = basis.size
    th = cp.Variable(n)
    scale = np.abs(zc_g)
    zb_g = zc_g[:, None] * bg
    cons = [(zc_g.real - zb_g.real @ th) / scale >= margin]
    if sampled is not None:
        wf, bw, mu = sampled
        wf = wf / np.abs(wf)  # the cone is homogeneous: normalised for conditioning
        wb = wf[:, None] * bw
        re, im = wf.real - wb.real @ th, wf.imag - wb.imag @ th
        cons.append(cp.multiply(mu, cp.norm(cp.vstack([re, im]), 2, axis=0)) <= re)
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
    try:
        prob.solve(solver=solver)
    except cp.error.SolverError as exc:  # numerical breakdown (e.g. gains of a 10 kHz demand)
        raise CertificationError(
            f"cvxpy/{solver} could not solve the program ({str(exc).splitlines()[0]})"
        ) from None
    if prob.status not in ("optimal", "optimal_inaccurate") or th.value is None:
        raise CertificationError(f"cvxpy/{solver} returned status {prob.status!r}")
    return np.asarray(th.value, dtype=float), float(prob.value)


def passivity_margin(w: np.ndarray, band: tuple[float, float]) -> np.ndarray:
    """Safety margin of Re Z / ``|Z_c|`` on the grid: 1e-5 · ω²/(ω² + ω_lo²).

    Keeps the solution off Re Z = 0 between grid points (solver tolerances),
    while allowing Re Z → 0 as ω → 0 when Q(0) = 1.
    """
    w_lo = TWO_PI * band[0]
    return _MARGIN * w * w / (w * w + w_lo * w_lo)


def coefficients(
    basis: SectionBasis, theta: np.ndarray, dc_gain: float | None, c: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    den = basis.denominator()
    num = c * basis.numerator(theta)
    if dc_gain is not None:
        num[-1] = den[-1] * dc_gain if c == 1.0 else c * dc_gain * den[-1]
    else:  # keep 0 <= Q(0) <= c exactly despite solver tolerances
        num[-1] = min(max(num[-1], 0.0), c * den[-1])
    return num, den


def refine_frequencies(cert: QCertificate, rob: RobustnessCheck) -> list[float]:
    """Frequencies (rad/s) to add to the grid after a failed certificate."""
    new: list[float] = []
    roots = list(cert.sign_change_omegas)
    for w in roots:
        new += [w * (1.0 + k * 2e-3) for k in range(-4, 5)]
    for a, b in itertools.pairwise(roots):
        new += list(np.geomspace(a, b, 7)[1:-1])
    new += list(rob.violations)
    return [w for w in new if w > 0]
