"""The band of the sampled-data criterion: its partitions, estimation grids and proof.

The pieces every certificate of :mod:`.sampled` and :mod:`.sampled_damping` shares:
the initial partition of [0, π/T] (:func:`band_edges`), dense float grids
(:func:`theta_grid`), the first harmonic's minimum, the extra edges a proof needs near
resonances and the critical frequency (:func:`focus_edges`), and the proof of f ≥ 0 on
the band (:func:`band_problem`, :func:`prove_band`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..numerics.subdivision import adaptive_lower_bound
from .sampled_operator import SampledOperator
from .sampled_stack import first_harmonic_points

__all__ = [
    "band_edges",
    "band_problem",
    "first_harmonic_min",
    "first_harmonic_of",
    "first_harmonics_of",
    "focus_edges",
    "prove_band",
    "theta_grid",
]


def band_edges(op: SampledOperator, n: int = 128) -> np.ndarray:
    """Initial partition of the band (``op.band``): its start, then geometric (rad/s)."""
    lo, top = op.band
    first = max(1e-3 * top, lo)
    e = (
        np.concatenate([[lo], np.geomspace(first, top, n)])
        if lo < first
        else np.geomspace(lo, top, n + 1)
    )
    e[0], e[-1] = lo, top
    return np.unique(e)


def theta_grid(op: SampledOperator, n: int = 1200) -> np.ndarray:
    """A dense estimation grid of the band: geometric plus uniform, rad/s (read-only: one
    array per operator and ``n``, shared by the estimates that ask for it)."""
    grids = op.__dict__.setdefault("_theta_grids", {})
    g = grids.get(n)
    if g is None:
        lo, top = op.band
        g = np.concatenate(
            [np.geomspace(max(1e-4 * top, lo), top, n), np.linspace(lo, top, n // 4)]
        )
        g = np.unique(g[g >= lo])
        g[-1] = top
        g.flags.writeable = False
        grids[n] = g
    return g


def first_harmonic_min(op: SampledOperator) -> tuple[float, float, float]:
    """(min Re Ĝ_00, ω, rigorous upper bound of Re Ĝ_00(ω)) over [0, π/T].

    A dense float grid, two rounds of local refinement (41 points each), then
    one ball evaluation at the minimizer (the proof of the witness).
    """
    v, x = _first_harmonic_estimate(op)
    return v, x, float(first_harmonic_points([op], [x])[0])


def _first_harmonic_estimate(op: SampledOperator) -> tuple[float, float]:
    """(min Re Ĝ_00, ω) in float64: :func:`first_harmonic_min` without its proof."""
    g = theta_grid(op, 600)
    re = op.first_harmonic_float(g).real
    i = int(np.argmin(re))
    lo, hi = g[max(i - 1, 0)], g[min(i + 1, g.size - 1)]
    x, v = float(g[i]), float(re[i])
    for _ in range(2):
        loc = np.linspace(lo, hi, 41)
        rl = op.first_harmonic_float(loc).real
        j = int(np.argmin(rl))
        if rl[j] < v:
            x, v = float(loc[j]), float(rl[j])
        lo, hi = loc[max(j - 1, 0)], loc[min(j + 1, loc.size - 1)]
    return v, x


def first_harmonic_of(op: SampledOperator) -> tuple[float, float, float]:
    """:func:`first_harmonic_min` of an operator, computed once (it does not depend on B)."""
    return first_harmonics_of([op])[0]


def first_harmonics_of(ops: Sequence[SampledOperator]) -> list[tuple[float, float, float]]:
    """:func:`first_harmonic_of` of each operator, the proofs of those not yet known in one
    pass per structure (:func:`~.sampled_stack.first_harmonic_points`: each design's own)."""
    todo = [op for op in dict.fromkeys(ops) if "_first_harmonic" not in op.__dict__]
    if todo:
        est = [_first_harmonic_estimate(op) for op in todo]
        ups = first_harmonic_points(todo, [x for _, x in est])
        for op, (v, x), up in zip(todo, est, ups):
            op.__dict__["_first_harmonic"] = (v, x, float(up))
    return [op.__dict__["_first_harmonic"] for op in ops]


def focus_edges(
    op: SampledOperator, critical: float | None = None, switch: float | None = None
) -> np.ndarray:
    """Extra edges where the band proof needs short intervals (a float heuristic: any
    partition is sound; it decides how many intervals the first round encloses and how
    many the second splits). Around each lightly damped resonance of the port's plant
    (ζ < 0.3: Z_p varies fast there) bands of halving width from ±15 %; over 0.7–1.45 ×
    ``critical`` (where f is smallest, e.g. b*'s critical frequency); below ``switch``
    (the split form's conditioning degrades toward it); geometric ones down to 10⁻⁶ π/T.

    The counts are measured: on the 171 corrected and 16 deployed designs of the map
    benchmark and the 38 of the certificate benchmark, these (6 resonance bands, 7 + 5
    switch edges, 8 low ones) enclose 7–15 % fewer intervals than 8 bands, 21 + 17 and 20,
    with the same brackets and subdivision passes; fewer than 41 critical edges cost some
    designs a third pass.
    """
    lo, top = op.band
    d = np.array([float(c) for c in op.port.d.coeffs()])[::-1]
    parts = [np.geomspace(max(1e-6 * top, lo, 1e-300), 1e-3 * top, 8)]
    for p in np.roots(d) if d.size > 2 else ():
        wn = abs(p)
        if p.imag > 0 and wn > 0 and -p.real < 0.3 * wn:
            parts.append(wn * _RESONANCE_BANDS)
    if critical is not None and math.isfinite(critical) and critical > 0:
        parts.append(np.geomspace(0.7 * critical, 1.45 * critical, 41))
    if switch is not None and math.isfinite(switch):
        parts.append(np.linspace(0.85 * switch, 0.97 * switch, 7))
        parts.append(np.linspace(0.97 * switch, switch, 5))
    e = np.concatenate(parts)
    return e[(e > lo) & (e < top)]


#: The halving bands of :func:`focus_edges` around a resonance ω_n, relative to ω_n:
#: 1 ± (h/2 … h, 5 edges) at h = 0.15 · 2^−j, j = 0 … 5.
_RESONANCE_BANDS = np.concatenate(
    [
        np.concatenate([1.0 + band, 1.0 - band])
        for band in (np.linspace(h / 2, h, 5) for h in (0.15 * 2.0**-j for j in range(6)))
    ]
)


def band_problem(
    op: SampledOperator, damping: float, extra: np.ndarray | None = None
) -> tuple[float, float, np.ndarray]:
    """(lo, top, initial edges) of the band proof at damping B: :func:`band_edges`, an
    edge at the switch of forms (no interval needs both), and ``extra`` edges."""
    lo, top = op.band
    edges = band_edges(op)
    sw = op.switch_frequency(damping)
    add: list[np.ndarray] = [edges]
    if lo < sw < top:  # an edge at the switch of forms: no interval needs both
        add.append(np.array([sw]))
    if extra is not None:
        add.append(extra)
    if len(add) > 1:
        edges = np.unique(np.concatenate(add))
    return lo, top, edges


def prove_band(op: SampledOperator, damping: float, budget: int, extra: np.ndarray | None = None):
    """f(θ; B) ≥ 0 on the band, proven by subdivision (an
    :class:`~sea_design.numerics.subdivision.LowerBoundResult`)."""
    lo, top, edges = band_problem(op, damping, extra)

    def enclose(a: np.ndarray, b: np.ndarray):
        return op.criterion_box(a, b, damping)

    return adaptive_lower_bound(enclose, lo, top, edges=edges, max_evaluated=budget)
