"""Inner-loop PD tuning: eqs. (9)-(14) by root or CasADi NLP, vectorized for sweeps, and on the
implemented loop (ZOH plant with delays, exported controller) by CasADi/IPOPT."""

from __future__ import annotations

from .implemented import compare_methods, paper_on_implemented_loop, tune_implemented
from .implemented_nlp import implemented_gain_problem, target_peak_db
from .loop_model import LoopModel, delay_free_peak_db, hn_bandwidth
from .nlp import GainProblem, gain_problem, solve_gains_nlp
from .pd import (
    TWO_PI,
    Method,
    PDDesign,
    Solver,
    gains_from_omega_c,
    lowest_bandwidth,
    measured_bandwidth,
    tune_pd,
)
from .stability import LoopStability, certify_loop_stability, closed_loop_polynomial
from .vectorized import PDDesignArrays, corrected_omega_c, tune_pd_arrays

__all__ = [
    "PDDesign",
    "Method",
    "Solver",
    "tune_pd",
    "gains_from_omega_c",
    "measured_bandwidth",
    "lowest_bandwidth",
    "TWO_PI",
    "GainProblem",
    "gain_problem",
    "solve_gains_nlp",
    "PDDesignArrays",
    "corrected_omega_c",
    "tune_pd_arrays",
    "tune_implemented",
    "compare_methods",
    "paper_on_implemented_loop",
    "implemented_gain_problem",
    "target_peak_db",
    "LoopModel",
    "delay_free_peak_db",
    "hn_bandwidth",
    "LoopStability",
    "certify_loop_stability",
    "closed_loop_polynomial",
]
