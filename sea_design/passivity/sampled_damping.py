"""b*, the least environment damping that makes the sampled port passive: its bracket.

:func:`env_damping_bracket` brackets b* for one port; :func:`env_damping_brackets` for
many (a map's chunk) with the same result design by design, their band proofs run in
lockstep (:func:`~sea_design.numerics.subdivision.adaptive_lower_bounds`) so that the
intervals of all designs of one structure are enclosed in one pass
(:func:`.sampled_stack.criterion_boxes`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SeaDesignError
from ..numerics.balls import quiet
from ..numerics.subdivision import adaptive_lower_bounds
from .sampled_band import (
    band_problem,
    first_harmonic_of,
    first_harmonics_of,
    focus_edges,
    theta_grid,
)
from .sampled_estimate import CriterionGrid
from .sampled_operator import SampledOperator
from .sampled_port import SampledPort
from .sampled_stack import criterion_boxes, criterion_points

__all__ = [
    "DampingBracket",
    "env_damping_bracket",
    "env_damping_brackets",
    "env_damping_brackets_or_none",
]

#: Band proofs per design: the first, and re-estimates after counterexamples.
MAX_PROOFS = 6
#: Relative tolerances of the b* estimate: on the band's grid, then on the local grid
#: around the critical frequency (where the local grid does not bracket the sign change,
#: the estimate is the first one's).
SEARCH_REL, REFINE_REL = 1e-4, 1e-6


@dataclass(frozen=True)
class DampingBracket:
    """b*, the least environment damping for a passive port: lower < b* ≤ upper.

    Attributes
    ----------
    lower, upper : float
        N·m·s/rad. ``upper``: passivity proven with B = upper on the whole band;
        ``lower``: not passive, proven by a witness at ``omega``.
    omega : float
        rad/s, where the lower bound is witnessed (the critical frequency).
    certified : bool
        Both ends proven.
    first_harmonic : float
        max(0, −min Re Ĝ_00): the damping a single sinusoid needs (≤ b*).
    evaluated : int
        Ball enclosures of the upper-bound proof.
    note : str
    """

    lower: float
    upper: float
    omega: float
    certified: bool
    first_harmonic: float
    evaluated: int = 0
    note: str = ""

    @property
    def tight(self) -> bool:
        """upper ≤ 1.01 · lower (or both 0)."""
        return self.upper <= 1.01 * self.lower or self.upper == 0.0

    def to_dict(self) -> dict:
        return {
            "lower": self.lower,
            "upper": self.upper,
            "omega": self.omega,
            "certified": self.certified,
            "tight": self.tight,
            "first_harmonic": self.first_harmonic,
            "evaluated": self.evaluated,
            "note": self.note,
        }


def _illinois(fun, lo: float, f_lo: float, hi: float, f_hi: float, rel: float):
    """Bracket [lo, hi] of the sign change of a continuous increasing-sign function
    (regula falsi, Illinois variant); bisection where a value is infinite."""
    side = 0
    for _ in range(60):
        if hi - lo <= rel * hi:
            break
        if math.isfinite(f_lo) and math.isfinite(f_hi) and f_hi > f_lo:
            x = hi - f_hi * (hi - lo) / (f_hi - f_lo)
            x = min(max(x, lo + 1e-3 * (hi - lo)), hi - 1e-3 * (hi - lo))
        else:
            x = 0.5 * (lo + hi)
        fx = fun(x)
        if fx >= 0:
            hi, f_hi = x, fx
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            lo, f_lo = x, fx
            if side == -1:
                f_hi *= 0.5
            side = -1
    return lo, hi


def env_damping_bracket(
    port: SampledPort,
    *,
    operator: SampledOperator | None = None,
    rel: float = 2e-3,
    budget: int = 200_000,
) -> DampingBracket:
    """Bracket b*, the least damping B for which port + damper is passive (certified).

    A float search (bisection in B on a θ grid, refined around the critical
    frequency; f from the split criterion of :mod:`.sampled_estimate`) gives b_est;
    then f(·; B = b_est (1 + rel)) ≥ 0 is proven on the whole band (upper) and
    f(θ*; b_est (1 − rel)) < 0 at the critical frequency (lower). A counterexample of
    the band proof raises the estimate and repeats.

    Parameters
    ----------
    port : SampledPort
    operator : SampledOperator, optional
    rel : float
        Relative half-width of the bracket around the estimate.
    budget : int
        Ball enclosures per band proof.

    Returns
    -------
    DampingBracket
        ``upper = inf`` when the closed loop is not stable.
    """
    with quiet():
        return _brackets([operator or SampledOperator(port)], rel, budget)[0]


def env_damping_brackets(
    ports: Sequence[SampledPort],
    *,
    operators: Sequence[SampledOperator] | None = None,
    rel: float = 2e-3,
    budget: int = 200_000,
) -> list[DampingBracket]:
    """:func:`env_damping_bracket` of every port (a map's designs), design by design the
    same search, proofs and bracket; the band proofs of all designs run in lockstep, the
    intervals of designs of one structure enclosed together
    (:func:`.sampled_stack.criterion_boxes`: the same enclosures up to rounding),
    which shares the numpy call overhead that dominates one design's proof.

    Parameters
    ----------
    ports : sequence of SampledPort
    operators : sequence of SampledOperator, optional
        Prepared operators of ``ports`` (the same order).
    rel, budget
        As :func:`env_damping_bracket`.
    """
    ops = list(operators) if operators is not None else [SampledOperator(p) for p in ports]
    if operators is not None and len(ops) != len(ports):
        raise ValueError("operators: one per port")
    with quiet():
        return _brackets(ops, rel, budget)


def env_damping_brackets_or_none(
    ports: Sequence[SampledPort], *, operators: Sequence[SampledOperator] | None = None
) -> list[DampingBracket | None]:
    """:func:`env_damping_brackets` for a map's points: where one design's certificate
    raises (a :class:`~sea_design.errors.SeaDesignError`), every design alone, None for
    those that raise (a map records them as not certified)."""
    ops = list(operators) if operators is not None else [SampledOperator(p) for p in ports]
    if not ops:
        return []
    try:
        return list(env_damping_brackets(ports, operators=ops))
    except SeaDesignError:
        out: list[DampingBracket | None] = []
        for op in ops:
            try:
                out.append(env_damping_bracket(op.port, operator=op))
            except SeaDesignError:
                out.append(None)
        return out


class _Search:
    """One design's b* search: the float estimate, the upper bound's proofs, the witness."""

    def __init__(self, op: SampledOperator, rel: float) -> None:
        self.op, self.rel = op, rel
        self.evaluated, self.note, self.upper = 0, "", math.inf
        self.proofs = 0
        self.done: DampingBracket | None = None
        st = op.stability(radius=False)  # b* needs the verdict only
        _, self.w_worst, self.up = first_harmonic_of(op)
        self.b1 = max(0.0, -self.up)  # proven: Re G00 + B < 0 at w_worst for every B < -up
        self.lower, self.w_low = self.b1, self.w_worst  # the witness so far
        if st.stable is not True:
            self.done = DampingBracket(
                0.0, math.inf, math.nan, False, self.b1, 0, "closed loop not stable"
            )
            return
        self._estimate()

    def grid(
        self, theta: np.ndarray, damping_floor: float, like: CriterionGrid | None = None
    ) -> CriterionGrid:
        """f(·; B) estimates on the grid ``theta`` for dampings ≥ ``damping_floor``
        (``like``: a grid spanning this one whose reference closed forms and decay bounds
        to reuse)."""
        kappa = self.op.kappa_float(theta)
        if like is None:
            return CriterionGrid(self.op, theta, kappa, damping_floor)
        return CriterionGrid(
            self.op, theta, kappa, damping_floor, like.reference, like.decay_bounds
        )

    def _estimate(self) -> None:
        op, b1 = self.op, self.b1
        theta = theta_grid(op, 600)
        lo = b1 if b1 > 0 else 0.0
        # b* is typically 1-2 % above the first harmonic's b1: a first step of 5 %,
        # growing fourfold, brackets it tightly (fewer regula falsi steps than a doubling)
        step = 0.05 * lo if lo > 0 else 1e-6
        hi = lo + step
        f = self.grid(theta, lo if lo > 0 else hi)
        f_lo = float(np.min(f(lo))) if lo > 0 else -math.inf
        for _ in range(40):  # up to 4^40 ~ 1e24 times the first step
            f_hi = float(np.min(f(hi)))
            if f_hi >= 0:
                break
            step *= 4.0
            lo, f_lo, hi = hi, f_hi, hi + step
        else:
            self.done = DampingBracket(
                lo, math.inf, math.nan, False, b1, 0, "no passive damping found"
            )
            return
        # the min over the frequencies negative at lo only: above b* the min over the whole
        # grid sits where f hardly depends on B, a kink that stalls regula falsi (f grows
        # with B: the rest stay ≥ 0)
        crit = np.isfinite(f(lo)) & (f(lo) < 0) if lo > 0 else np.ones(theta.size, bool)
        if not np.any(crit):  # no finite negative value at lo: the whole grid
            crit[:] = True
        f_hi = float(np.min(f(hi)[crit]))
        lo, hi = _illinois(lambda b: float(np.min(f(b)[crit])), lo, f_lo, hi, f_hi, SEARCH_REL)
        i = int(np.argmin(f(hi)))
        # refine: a local grid around the critical frequency
        loc = np.linspace(theta[max(i - 2, 0)], theta[min(i + 2, theta.size - 1)], 201)
        lo = lo * (1 - 1e-3)
        fl = self.grid(loc, lo, like=f)
        f_lo, f_hi = (float(np.min(fl(b))) for b in (lo, hi))
        if f_lo < 0 <= f_hi:
            lo, hi = _illinois(lambda b: float(np.min(fl(b))), lo, f_lo, hi, f_hi, REFINE_REL)
        self.b_est = hi
        self.w_star = float(loc[int(np.argmin(fl(hi)))])

    def problem(self) -> tuple[float, float, np.ndarray]:
        """The next band proof: at b_hi = b_est (1 + rel), focused on w_star."""
        self.b_hi = self.b_est * (1.0 + self.rel)
        focus = focus_edges(self.op, self.w_star, self.op.switch_frequency(self.b_hi))
        return band_problem(self.op, self.b_hi, focus)  # one round, typically

    def proved(self, res) -> bool:
        """Take a band proof's result; True when the design needs another proof."""
        self.evaluated += res.evaluated
        self.proofs += 1
        if res.status == "proven":
            self.upper = self.b_hi
            return False
        if res.status != "counterexample" or res.x_cex is None:
            self.note = "band proof of the upper bound ran out of budget"
            return False
        # the estimate missed a peak: re-estimate near the counterexample
        loc = np.linspace(res.x_cex * (1 - 1e-3), res.x_cex * (1 + 1e-3), 101)
        lo, hi = self.b_hi, 2 * self.b_hi
        fl = self.grid(loc, lo)
        while np.min(fl(hi)) < 0:
            hi *= 2
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if np.min(fl(mid)) >= 0:
                hi = mid
            else:
                lo = mid
        self.b_est = hi
        self.w_star = float(loc[int(np.argmin(fl(hi)))])
        return self.proofs < MAX_PROOFS

    def bracket(self) -> DampingBracket:
        """The bracket: the proven upper bound, and the witness below it."""
        if self.done is not None:
            return self.done
        first_ok = self.b1 == 0.0 or self.up < 0
        certified = math.isfinite(self.upper) and first_ok
        return DampingBracket(
            self.lower, self.upper, self.w_low, certified, self.b1, self.evaluated, self.note
        )


def _brackets(ops: list[SampledOperator], rel: float, budget: int) -> list[DampingBracket]:
    """:func:`env_damping_brackets` of prepared operators."""
    first_harmonics_of(ops)  # the first harmonic's proofs stacked (each design's own)
    searches = [_Search(op, rel) for op in ops]
    pending = [s for s in searches if s.done is None]
    while pending:
        problems = [s.problem() for s in pending]
        dampings = [s.b_hi for s in pending]
        members = [s.op for s in pending]

        def enclose(
            a: np.ndarray, b: np.ndarray, owner: np.ndarray, members=members, dampings=dampings
        ):
            return criterion_boxes(members, dampings, a, b, owner)

        results = adaptive_lower_bounds(enclose, problems, max_evaluated=budget)
        pending = [s for s, res in zip(pending, results) if s.proved(res)]
    # the lower bound: f < 0 proven at the critical frequency just below the estimate,
    # each design's candidates in turn (the first proven is its witness)
    asking = [s for s in searches if s.done is None]
    for fac in (1.0 - rel, 1.0 - 2.5 * rel, 1.0 - 10 * rel):
        asks = [(s, s.b_est * fac) for s in asking if s.b_est * fac > s.lower]
        if not asks:
            break
        hi = criterion_points(
            [s.op for s, _ in asks], [c for _, c in asks], [s.w_star for s, _ in asks]
        )
        asking = []
        for (s, cand), v in zip(asks, hi):
            if v < 0:
                s.lower, s.w_low = cand, s.w_star
            else:
                asking.append(s)
    return [s.bracket() for s in searches]
