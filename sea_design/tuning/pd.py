"""Inner-loop PD tuning, the public entry :func:`tune_pd`: the paper's equations
(:mod:`sea_design.tuning.paper`) or the gain problem on the implemented loop
(:mod:`sea_design.tuning.implemented`).
"""

from __future__ import annotations

from typing import Any

from .._validate import instance
from ..errors import InvalidParameter
from ..model.actuator import Actuator
from .implemented import tune_implemented
from .paper import (
    TWO_PI,
    Method,
    PDDesign,
    Solver,
    gains_from_omega_c,
    lowest_bandwidth,
    measured_bandwidth,
    tune_paper,
)

__all__ = [
    "PDDesign",
    "Method",
    "Solver",
    "tune_pd",
    "gains_from_omega_c",
    "measured_bandwidth",
    "lowest_bandwidth",
    "TWO_PI",
]


def tune_pd(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    method: Method = "corrected",
    solver: Solver = "root",
    *,
    d_filter_tau: float = 0.0,
    **implemented: Any,
) -> PDDesign:
    """Tune K_P, K_D for a demanded bandwidth and damping ratio.

    Parameters
    ----------
    actuator : Actuator
    bandwidth_hz : float
        Demanded −3 dB bandwidth ω_d/2π of H_c (T = 0), Hz; for
        ``"implemented"`` of the loop that runs.
    damping : float
        Demanded damping ratio ζ_d (> 0).
    method : {"corrected", "naive", "implemented"}
        ``"corrected"``: eqs. (10), (11), (13), (14); ``"naive"``: eqs. (9)–(11);
        ``"implemented"``: the gain problem on the implemented loop (ZOH plant
        at ``rate_hz`` with the actuator's delays, the exported controller),
        solved by IPOPT: see :func:`sea_design.tuning.implemented.tune_implemented`,
        which takes the keywords ``implemented`` (``rate_hz`` required,
        ``alpha``, ``q``, ``d_filter_hz``, ``peak_db``, ``kp_max``, ``kd_max``;
        with ``uncertainty`` and/or ``delay_s`` the gains are tuned for a box
        of true plants and delays, ``bandwidth_band`` (default 0.05) and
        ``peak_tol_db`` (0.1 dB): see :mod:`sea_design.tuning.robust`).
    solver : {"root", "casadi"}
        ``"root"``: bracketed 1-D root in ω_c; ``"casadi"``: the gain problem
        as a constrained NLP solved by IPOPT (see :mod:`sea_design.tuning.nlp`).
        ``"implemented"`` always uses IPOPT.
    d_filter_tau : float
        Time constant of a first-order D filter recorded with the gains, s
        (it is not part of the tuning model, eq. (4) has none; ``implemented``
        records the filter it tuned for instead).

    Returns
    -------
    PDDesign

    Raises
    ------
    InfeasibleDesign
        When the demand needs K_P ≤ 0 or K_D < 0; the message gives the
        lowest reachable bandwidth at that damping. ``implemented``: see
        :func:`~sea_design.tuning.implemented.tune_implemented`.

    Examples
    --------
    Table I of the paper at 30 Hz and ζ_d = 1:

    >>> import sea_design as sd
    >>> d = sd.tune_pd(sd.Actuator.symbitron(), 30.0, 1.0)
    >>> round(d.kp, 4), round(d.kd, 5)
    (2.8272, 0.09787)
    >>> round(d.bandwidth_hz_achieved, 9)
    30.0

    A demand below the lowest bandwidth of a damping ratio is infeasible:

    >>> sd.tune_pd(sd.Actuator.symbitron(), 20.0, 1.5)
    Traceback (most recent call last):
    ...
    sea_design.errors.InfeasibleDesign: 20 Hz at damping 1.5 needs K_P <= 0 ...
    """
    instance("actuator", actuator, Actuator, "an Actuator")
    if method == "implemented":
        if "rate_hz" not in implemented:
            raise InvalidParameter("rate_hz", None, "method='implemented' needs the control rate")
        return tune_implemented(actuator, bandwidth_hz, damping, **implemented)
    if implemented:
        raise InvalidParameter(
            "keywords", sorted(implemented), "only method='implemented' takes them"
        )
    if method not in ("corrected", "naive"):
        raise InvalidParameter("method", method, "must be 'corrected', 'naive' or 'implemented'")
    return tune_paper(actuator, bandwidth_hz, damping, method, solver, d_filter_tau=d_filter_tau)
