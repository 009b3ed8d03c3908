"""The paper discrepancies recorded in ``derivations/README.md``, and which apply to a design.

Each :class:`Discrepancy` names the equation or the quoted number, what the
paper prints, what the model gives (from ``derivations/README.md``, where each
line is a test of ``tests/test_derivations.py``), and a predicate on the
design result saying whether it applies. Equation errata apply to every design
that uses the equation; a quoted number applies at its design point, and the
report then puts this design's own certified value next to the paper's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..design_result import DesignResult

__all__ = ["Discrepancy", "DISCREPANCIES", "applicable_discrepancies", "is_table_one"]

#: Table I of the paper (j_m, b_m, k), compared to 4 significant digits.
TABLE_ONE = {"jm": 0.9851, "bm": 1.9702, "k": 1534.0}
#: The measured delays of Section III-A, s.
TABLE_ONE_DELAYS = {"ti": 1e-3, "to": 2e-3}


def _close(a: Any, b: float, rel: float = 5e-4) -> bool:
    return isinstance(a, (int, float)) and math.isclose(float(a), b, rel_tol=rel, abs_tol=1e-12)


def is_table_one(actuator: Mapping[str, Any], *, delays: bool = False) -> bool:
    """Whether the actuator is the paper's (Table I; with its measured delays if ``delays``)."""
    ok = all(_close(actuator.get(k), v) for k, v in TABLE_ONE.items())
    if delays:
        ok = ok and all(_close(actuator.get(k), v) for k, v in TABLE_ONE_DELAYS.items())
    return ok


def _at(wd: float, zd: float, wq: float) -> Callable[[DesignResult], bool]:
    def applies(r: DesignResult) -> bool:
        d = r.demands
        return (
            is_table_one(r.actuator.to_dict())
            and _close(d.wd_hz, wd)
            and _close(d.zd, zd)
            and _close(d.wq_hz, wq)
            and _close(d.zq, 1 / math.sqrt(2))
        )

    return applies


def _always(r: DesignResult) -> bool:
    return True


def _corrected(r: DesignResult) -> bool:
    return r.demands.method != "naive"


def _delays(r: DesignResult) -> bool:
    return is_table_one(r.actuator.to_dict(), delays=True)


def _alpha_max(r: DesignResult) -> str:
    """The certified delay-free α_max of the paper's gains (the quantity the paper quotes)."""
    pa = r.certificates.paper_delay_free
    a = None if pa is None else pa.alpha
    text = f"{a:.4f} for the paper's corrected gains" if a is not None else "—"
    if r.deployed.method != "corrected":
        dep = r.certificates.delay_free.alpha
        if dep is not None:
            text += (
                f" (the deployed {r.deployed.method} gains are other gains, with their own "
                f"α_max = {dep:.4f})"
            )
    return text


@dataclass(frozen=True)
class Discrepancy:
    """One difference between the paper and the model.

    Attributes
    ----------
    where : str
        The equation or the figure/section.
    paper : str
        What the paper prints or quotes.
    model : str
        What the derivation or the certified model gives (may contain
        ``{alpha_max}``: this design's certified α_max).
    consequence : str
        What it means for this design.
    applies : callable
        ``applies(result) -> bool`` of a :class:`~sea_design.design_result.DesignResult`.
    specific : bool
        A number at a design point (True) or an equation erratum (False).
    """

    where: str
    paper: str
    model: str
    consequence: str
    applies: Callable[[DesignResult], bool]
    specific: bool = False


DISCREPANCIES: tuple[Discrepancy, ...] = (
    Discrepancy(
        "Fig. 5, (ω_d, ζ_d, ω_q) = (30 Hz, 1, 10 Hz), Table I",
        "α = 0.702 is passive (quoted α_max)",
        "certified α_max = {alpha_max} (0.6485 in derivations/README.md, confirmed by a "
        "10⁶-point grid and mpmath); α = 0.702 has min Re Z = −0.208 N·m·s/rad at 3.19 Hz",
        "This design uses the certified value, not the quoted one; α = 0.702 would not be passive.",
        _at(30.0, 1.0, 10.0),
        True,
    ),
    Discrepancy(
        "Section III, (50 Hz, ζ_d = 0.7, 10 Hz), Table I",
        "α = 0.58 is called passive",
        "certified α_max = {alpha_max} (0.391 in derivations/README.md)",
        "α = 0.58 is not passive for this design point.",
        _at(50.0, 0.7, 10.0),
        True,
    ),
    Discrepancy(
        "Fig. 8, (30 Hz, ζ_d = 0.7, 10 Hz), Table I",
        "α = 0.7 'should theoretically have been passive'",
        "certified α_max = {alpha_max} (0.516 in derivations/README.md)",
        "α = 0.7 is beyond α_max already in the model; no modelling uncertainty is needed "
        "to explain the measured phase above 90°.",
        _at(30.0, 0.7, 10.0),
        True,
    ),
    Discrepancy(
        "Section III-A, measured delays T_i = 1 ms, T_o = 2 ms",
        "the DOB design promises a passive apparent impedance",
        "with the delays (eq. 7) the Symbitron is not passive for any α on [0, Nyquist], not "
        "even with the DOB off (Re Z < 0 near 100–120 Hz; docs/passivity_delays.md)",
        "Passivity holds for the delay-free model only; see the delayed certificate.",
        _delays,
        True,
    ),
    Discrepancy(
        "eq. (23)",
        "2ω_c²ω_d(…)",
        "2ω_c²ω_d²(…): the corrected form equals the derived half-power polynomial",
        "The corrected tuning solves the derived polynomial (eq. 13), not the printed (23).",
        _corrected,
    ),
    Discrepancy(
        "eq. (19), first line",
        "the square root covers −b_m/j_m",
        "k K_D/j_m = 2ζ_d√(k(1+K_P)/j_m) − b_m/j_m",
        "K_D is computed from the derived form (eq. 11).",
        _always,
    ),
    Discrepancy(
        "eq. (29), denominator",
        "(1 + ω̂²)(δ + ω̃²(1−δ))",
        "(1 − ω̂²)(δ + ω̃²(1−δ)); the printed formula is conservative (0.5611 at Fig. 5)",
        "α_max is certified from the exact Re Z numerator (eq. 28), not from (29).",
        _always,
    ),
    Discrepancy(
        "eq. (8)",
        "τ_k = H_DOB τ_d + Z_DOB ω_l",
        "τ_k = H_DOB τ_d − Z_DOB ω_l with Z = τ_k/(−ω_l) (eqs. 3, 5, 7)",
        "The impedance figures use Z = τ_k/(−ω_l); its phase within ±90° means passive.",
        _always,
    ),
)


def applicable_discrepancies(result: DesignResult) -> list[dict[str, Any]]:
    """The discrepancies that apply to the design, specific ones first, as template data."""
    values = {"alpha_max": _alpha_max(result)}
    out = []
    for d in DISCREPANCIES:
        if d.applies(result):
            out.append(
                {
                    "where": d.where,
                    "paper": d.paper,
                    "model": d.model.format(**values),
                    "consequence": d.consequence,
                    "specific": d.specific,
                }
            )
    return sorted(out, key=lambda x: not x["specific"])
