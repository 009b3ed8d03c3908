"""The gain NLP container (:class:`GainProblem`, CasADi/IPOPT) and the paper's gain problem.

Unknowns K_P, K_D; equalities: the bandwidth condition (the generated residual
of eq. (13), or eq. (9) for the naive method) and the damping condition
eq. (11); inequalities K_P ≥ 0, K_D ≥ 0 as bounds. The problem on the
implemented loop is built on the same class by
:mod:`sea_design.tuning.implemented_nlp`; :func:`sea_design.tuning.nlp.gain_problem`
chooses between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .._generated import formulas as gen
from ..errors import InfeasibleDesign
from ..model.actuator import Actuator

__all__ = ["GainProblem", "paper_gain_problem", "solve_gains_nlp"]


@dataclass
class GainProblem:
    """A CasADi NLP over x = (K_P, K_D / K_D_scale, ...) with its bounds.

    Add rows to ``g``/``lbg``/``ubg`` (CasADi expressions of ``x``) before
    calling :meth:`solve` to impose further constraints. ``p`` (optional) is a
    CasADi parameter vector: its values, the bounds and the start are passed
    per solve (:meth:`solve_x`), and the IPOPT solver is built once and reused
    (it is the expensive part of a small NLP).
    """

    x: object
    g: list = field(default_factory=list)
    lbg: list = field(default_factory=list)
    ubg: list = field(default_factory=list)
    lbx: list = field(default_factory=list)
    ubx: list = field(default_factory=list)
    objective: object = 0.0
    kd_scale: float = 1.0
    x0: list = field(default_factory=list)
    p: object = None
    p_value: list = field(default_factory=list)
    options: dict = field(default_factory=dict)
    _solvers: dict = field(default_factory=dict, repr=False, compare=False)

    def solver(self, tol: float = 1e-14):
        """The IPOPT solver of this NLP (built on first use, then cached per tolerance)."""
        import casadi as ca

        if tol not in self._solvers:
            nlp = {"x": self.x, "f": self.objective, "g": ca.vertcat(*self.g)}
            if self.p is not None:
                nlp["p"] = self.p
            opts = {
                "ipopt.print_level": 0,
                "print_time": False,
                "ipopt.sb": "yes",
                "ipopt.tol": tol,
                "ipopt.constr_viol_tol": tol,
                "ipopt.max_iter": 200,
                # the parameters' multipliers are never read, and computing them after the
                # solve cost about a third of a small implemented NLP's solve
                "calc_lam_p": False,
                **self.options,
            }
            self._solvers[tol] = ca.nlpsol("sea_gains", "ipopt", nlp, opts)
        return self._solvers[tol]

    def solve_x(
        self,
        *,
        x0: list | None = None,
        p_value: list | None = None,
        lbx: list | None = None,
        ubx: list | None = None,
        lbg: list | None = None,
        ubg: list | None = None,
        tol: float = 1e-14,
    ) -> tuple[list[float], dict]:
        """Solve with the given start, parameters and bounds (default: the stored ones).

        Returns the whole solution vector x (scaled as posed) and IPOPT's stats.
        """
        solver = self.solver(tol)
        args = {
            "x0": self.x0 if x0 is None else x0,
            "lbx": self.lbx if lbx is None else lbx,
            "ubx": self.ubx if ubx is None else ubx,
            "lbg": self.lbg if lbg is None else lbg,
            "ubg": self.ubg if ubg is None else ubg,
        }
        if self.p is not None:
            args["p"] = self.p_value if p_value is None else p_value
        sol = solver(**args)
        return [float(v) for v in sol["x"].full().ravel()], dict(solver.stats())

    def newton_x(
        self,
        *,
        x0: list,
        p_value: list | None = None,
        lbx: list | None = None,
        ubx: list | None = None,
        tol: float = 1e-14,
        max_iter: int = 12,
        active: tuple[int, ...] = (),
    ) -> tuple[list[float], dict] | None:
        """Newton's method on the equality rows (``lbg == ubg``) from ``x0``, when they are
        as many as the unknowns: from a start near a solution (a contour scan's point, the
        solution at a nearby parameter), far cheaper than an IPOPT solve.

        Returns ``(x, stats)`` as :meth:`solve_x` when the equalities hold within ``tol``
        at a point inside the bounds where every inequality holds within ``tol`` (IPOPT's
        own acceptance, with a zero objective: a solution of the NLP), else None (the
        caller solves with IPOPT). Stops at the first step that does not shrink the
        residual (the point before it is the result).

        ``active``: unknowns held at a bound their start sits on; Newton's method runs on
        the others (when the equalities are then as many), and the point is accepted only
        where, in addition, the multipliers of those bounds have the sign of a minimum of
        the objective, strictly (the NLP's first-order conditions with those bounds
        active: a strict local minimum when no freedom is left); None when a start is off
        its bound.
        """
        import numpy as np

        lo = np.array(self.lbx if lbx is None else lbx, dtype=float)
        hi = np.array(self.ubx if ubx is None else ubx, dtype=float)
        x = np.array(x0, dtype=float)
        side = np.array([1.0 if x[i] == lo[i] else -1.0 if x[i] == hi[i] else 0.0 for i in active])
        if np.any(side == 0.0):
            return None
        system = self._newton_system(tuple(active))
        if system is None:
            return None
        fn, target, lbg, ubg = system
        p = [] if self.p is None else (self.p_value if p_value is None else p_value)
        n, n_x = target.size, x.size
        free = np.array([i for i in range(n_x) if i not in active], dtype=int)
        # CasADi's buffer interface: evaluated in place on these arrays (the DM conversions
        # of a call cost about four times the evaluation of this small system)
        pv = np.array(p, dtype=float)
        f, jac, g = np.empty(n), np.empty(n * n), np.empty(lbg.size)
        outs = [f, jac, g]
        if active:  # the objective's gradient and the equalities' full Jacobian: the KKT test
            grad, jac_x = np.empty(n_x), np.empty(n * n_x)
            outs += [grad, jac_x]
        buf, evaluate = fn.buffer()
        for i, a in enumerate((x, pv)):
            buf.set_arg(i, a.data)
        for i, a in enumerate(outs):
            buf.set_res(i, a.data)
        best, best_x, best_g, steps = math.inf, x.copy(), None, 0
        for step in range(max_iter + 1):
            evaluate()
            r = f - target
            size = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf
            if not size < best:
                break  # diverging, or at the rounding level
            best, best_x, best_g, steps = size, x.copy(), g.copy(), step
            if size <= 1e-2 * tol:
                break
            try:
                x[free] = x[free] - np.linalg.solve(jac.reshape(n, n, order="F"), r)
            except np.linalg.LinAlgError:
                break
        if best > tol or best_g is None:
            return None
        x_best, g = best_x, best_g
        if np.any(x_best < lo) or np.any(x_best > hi):
            return None
        if np.any(g < lbg - tol) or np.any(g > ubg + tol):
            return None
        if active:
            x[:] = x_best
            evaluate()
            # grad = J' mu + sum_j lam_j e_(active j); a minimum has lam_j > 0 at a lower
            # bound and < 0 at an upper one
            kkt = np.hstack([jac_x.reshape(n, n_x, order="F").T, np.eye(n_x)[:, list(active)]])
            try:
                lam = np.linalg.solve(kkt, grad)[n:]
            except np.linalg.LinAlgError:
                return None
            if not np.all(side * lam > 0.0):
                return None
        stats = {"success": True, "iter_count": steps, "return_status": "Newton"}
        return [float(v) for v in x_best], stats

    def _newton_system(self, active: tuple[int, ...] = ()) -> tuple | None:
        """(CasADi function x, p -> (equalities, their Jacobian in the unknowns not in
        ``active``, inequalities[, the objective's gradient, the equalities' Jacobian]),
        the equalities' values, the inequalities' lower and upper bounds), built once per
        ``active``; None when the equalities are not as many as those unknowns."""
        import casadi as ca
        import numpy as np

        key = ("newton", active)
        if key not in self._solvers:
            eq = np.array([a == b for a, b in zip(self.lbg, self.ubg)], dtype=bool)
            x: Any = self.x
            p: Any = self.p if self.p is not None else ca.SX.sym("p", 0)
            free = [i for i in range(x.numel()) if i not in active]
            system = None
            if int(eq.sum()) == len(free):
                f = ca.vertcat(*[g for g, e in zip(self.g, eq) if e])
                ineq = ca.vertcat(*[g for g, e in zip(self.g, eq) if not e])
                jac_x = ca.jacobian(f, x)
                outs = [f, jac_x[:, free], ineq]
                if active:
                    objective: Any = self.objective
                    outs += [ca.gradient(ca.SX(objective), x), jac_x]
                fn = ca.Function("sea_newton", [x, p], [ca.densify(v) for v in outs])
                lbg, ubg = np.array(self.lbg, dtype=float), np.array(self.ubg, dtype=float)
                system = (fn, lbg[eq], lbg[~eq], ubg[~eq])
            self._solvers[key] = system
        return self._solvers[key]

    def solve(self, *, tol: float = 1e-14) -> tuple[float, float, dict]:
        x, stats = self.solve_x(tol=tol)
        return x[0], x[1] * self.kd_scale, stats


def paper_gain_problem(act: Actuator, omega_d: float, zeta_d: float, method: str) -> GainProblem:
    """Build the gain NLP for demand (ω_d rad/s, ζ_d).

    Both equalities are written dimensionless so that IPOPT's tolerances mean
    relative accuracy: the bandwidth residual r(ω_c) is already dimensionless,
    the damping condition is divided by 2 ζ_d ω_d j_m.
    """
    import casadi as ca

    kd_scale = act.jm * omega_d / act.k  # K_D = O(j_m ω_d / k)
    x = ca.SX.sym("x", 2)
    kp, kd = x[0], x[1] * kd_scale
    omega_c = ca.sqrt(act.k * (1.0 + kp) / act.jm)
    if method == "naive":
        bw = omega_c * gen.bandwidth_naive(1.0, zeta_d) / omega_d - 1.0
    else:
        bw = gen.bandwidth_residual(omega_c, omega_d, zeta_d, act.sigma_n)
    damping = ((act.bm + act.k * kd) - 2.0 * zeta_d * ca.sqrt(act.jm * act.k * (1.0 + kp))) / (
        2.0 * zeta_d * omega_d * act.jm
    )
    # initial guess: the naive design (explicit), clipped into the bounds
    wc0 = omega_d / float(gen.bandwidth_naive(1.0, zeta_d))
    kp0 = max(wc0 * wc0 * act.jm / act.k - 1.0, 1e-3)
    kd0 = max((2 * zeta_d * math.sqrt(act.jm * act.k * (1 + kp0)) - act.bm) / act.k, 0.0)
    return GainProblem(
        x=x,
        g=[bw, damping],
        lbg=[0.0, 0.0],
        ubg=[0.0, 0.0],
        lbx=[0.0, 0.0],
        ubx=[math.inf, math.inf],
        kd_scale=kd_scale,
        x0=[kp0, kd0 / kd_scale],
    )


def solve_gains_nlp(
    act: Actuator, omega_d: float, zeta_d: float, method: str
) -> tuple[float, float]:
    """Solve the gain NLP; raise :class:`InfeasibleDesign` if IPOPT does not converge."""
    prob = paper_gain_problem(act, omega_d, zeta_d, method)
    kp, kd, stats = prob.solve()
    if not stats.get("success", False):
        raise InfeasibleDesign(
            f"IPOPT found no admissible gains ({stats.get('return_status')})", constraint="nlp"
        )
    return kp, kd
