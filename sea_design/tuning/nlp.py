"""The PD gain problem as a constrained NLP in CasADi (IPOPT).

Unknowns K_P, K_D; equalities: the bandwidth condition (the generated residual
of eq. (13), or eq. (9) for the naive method) and the damping condition
eq. (11); inequalities K_P ≥ 0, K_D ≥ 0 as bounds. :func:`gain_problem`
returns the problem so that later constraints (gain limits, filters) can be
added to the same NLP.

``method="implemented"`` poses the problem on the loop that runs (ZOH plant
with the delays, the exported controller); its NLP is built by
:mod:`sea_design.tuning.implemented` on this same class, with the numbers of
a demand as CasADi *parameters* so that one solver serves every demand of the
same structure (:meth:`GainProblem.solve_x`).
"""

from __future__ import annotations

from ..model.actuator import Actuator
from .implemented_nlp import implemented_gain_problem
from .problem import GainProblem, paper_gain_problem, solve_gains_nlp

__all__ = ["GainProblem", "gain_problem", "solve_gains_nlp"]


def gain_problem(
    act: Actuator, omega_d: float, zeta_d: float, method: str, **implemented: object
) -> GainProblem:
    """Build the gain NLP for demand (ω_d rad/s, ζ_d).

    Both equalities are written dimensionless so that IPOPT's tolerances mean
    relative accuracy: the bandwidth residual r(ω_c) is already dimensionless,
    the damping condition is divided by 2 ζ_d ω_d j_m
    (:func:`~sea_design.tuning.problem.paper_gain_problem`).

    ``method="implemented"``: the NLP on the implemented loop, see
    :func:`sea_design.tuning.implemented_nlp.implemented_gain_problem` (which takes
    the keywords ``implemented``: ``rate_hz``, ``alpha``, ``q``,
    ``d_filter_hz``, ``peak_db``, ...); the returned problem carries its
    parameter values and a start.
    """
    if method == "implemented":
        return implemented_gain_problem(act, omega_d, zeta_d, **implemented)  # type: ignore[arg-type]
    return paper_gain_problem(act, omega_d, zeta_d, method)
