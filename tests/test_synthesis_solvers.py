"""The synthesis rounds' solver fallbacks (``synthesis.loop.solve_with_fallbacks``).

A small second-order cone program with a known optimum, solved through the fallback chain
while chosen attempts are made to fail (the solver call replaced by one that raises for
them): the next settings and solvers are tried in the documented order, the optimum is the
known one, and when every attempt fails the error names each of them.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from tolerances import TOL

from sea_design.errors import CertificationError
from sea_design.synthesis import loop
from sea_design.synthesis.loop import FALLBACK_SOLVERS, SOLVER_SETTINGS, solve_with_fallbacks


def _program():
    # min x1 + x2  s.t.  ||(x1, x2) - (3, 4)|| <= 1: the optimum 7 - sqrt(2)
    x = cp.Variable(2)
    return cp.Problem(cp.Minimize(cp.sum(x)), [cp.norm(x - np.array([3.0, 4.0]), 2) <= 1.0]), x


def _attempts():
    settings = dict(SOLVER_SETTINGS)
    out = []
    for name in FALLBACK_SOLVERS:
        for opts in settings.get(name, ((),)):
            out.append((name, dict(opts)))
    return out


def _failing(monkeypatch, fail: int) -> list:
    """Make the first ``fail`` attempts raise; record every attempt."""
    calls: list = []
    real = cp.Problem.solve

    def solve(self, *args, **kwargs):
        calls.append((kwargs.get("solver"), {k: v for k, v in kwargs.items() if k != "solver"}))
        if len(calls) <= fail:
            raise cp.error.SolverError("injected breakdown")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(cp.Problem, "solve", solve)
    return calls


def test_the_settings_are_tried_in_order_until_one_solves(monkeypatch):
    expected = _attempts()
    assert expected[0] == ("CLARABEL", {}) and expected[-1][0] == "SCS"
    assert expected[-1][1].get("max_iters", 0) > 0  # SCS, the last resort, is bounded
    for fail in range(len(expected)):
        prob, x = _program()
        calls = _failing(monkeypatch, fail)
        used = solve_with_fallbacks(prob, "CLARABEL")
        assert calls == expected[: fail + 1]
        assert used.split()[0] == expected[fail][0]
        assert prob.value == pytest.approx(7.0 - np.sqrt(2.0), rel=TOL.solver_fallback_rel)
        assert np.linalg.norm(x.value - [3.0, 4.0]) <= 1.0 + TOL.solver_fallback_rel


def test_every_attempt_failing_is_one_error_naming_each(monkeypatch):
    prob, _ = _program()
    n = len(_attempts())
    calls = _failing(monkeypatch, 10 * n)
    with pytest.raises(CertificationError) as err:
        solve_with_fallbacks(prob, "CLARABEL")
    assert len(calls) == n
    msg = str(err.value)
    assert msg.count("injected breakdown") == n
    assert "equilibrate_enable=False" in msg and "max_iters=" in msg


def test_a_chosen_solver_goes_first(monkeypatch):
    prob, _ = _program()
    calls = _failing(monkeypatch, 1)
    solve_with_fallbacks(prob, "SCS")
    scs = dict(loop.SOLVER_SETTINGS)["SCS"][0]
    assert calls[:2] == [("SCS", dict(scs)), ("CLARABEL", {})]
