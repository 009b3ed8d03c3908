"""Proofs of a lower bound by subdivision: :func:`adaptive_lower_bound` (one function)
and :func:`adaptive_lower_bounds` (several in lockstep, one enclosure call a round).

The enclosures are the caller's (e.g. ball arithmetic, :mod:`.balls`); this module
only partitions, splits and decides.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["LowerBoundResult", "adaptive_lower_bound", "adaptive_lower_bounds"]


@dataclass(frozen=True)
class LowerBoundResult:
    """Outcome of :func:`adaptive_lower_bound`.

    Attributes
    ----------
    status : str
        ``"proven"`` (g ≥ threshold on the whole interval), ``"counterexample"``
        (g < threshold proven at a point) or ``"budget"`` (undecided).
    x_cex : float or None
        The point with g(x) < threshold proven.
    value_cex : float or None
        A rigorous upper bound of g(x_cex).
    evaluated : int
        Enclosures computed.
    pieces : int
        Intervals of the final partition.
    """

    status: str
    x_cex: float | None
    value_cex: float | None
    evaluated: int
    pieces: int


def adaptive_lower_bound(
    enclose,
    lo: float,
    hi: float,
    *,
    threshold: float = 0.0,
    n0: int = 64,
    max_evaluated: int = 200_000,
    min_rel_width: float = 2.0**-40,
    edges: np.ndarray | None = None,
    max_split: int = 64,
) -> LowerBoundResult:
    """Prove g(x) ≥ threshold on [lo, hi] by subdivision, or find a proven counterexample.

    ``enclose(a, b)`` returns ``(lower, point_upper)``: for each interval
    [a_i, b_i] a rigorous lower bound of g over the interval, and a rigorous
    upper bound of g at the centre (a_i + b_i)/2. An interval whose lower
    bound is ≥ threshold is done; a centre whose upper bound is below the
    threshold is a counterexample; every other interval is split into
    k ∈ [2, ``max_split``] equal parts, k from the shortfall (a first-order
    enclosure shrinks linearly with the width), so that few rounds suffice.
    """
    if edges is None:
        edges = np.linspace(lo, hi, n0 + 1)
        edges[0], edges[-1] = lo, hi
    return adaptive_lower_bounds(
        lambda a, b, owner: enclose(a, b),
        [(lo, hi, edges)],
        threshold=threshold,
        max_evaluated=max_evaluated,
        min_rel_width=min_rel_width,
        max_split=max_split,
    )[0]


def adaptive_lower_bounds(
    enclose,
    problems: Sequence[tuple[float, float, np.ndarray]],
    *,
    threshold: float = 0.0,
    max_evaluated: int = 200_000,
    min_rel_width: float = 2.0**-40,
    max_split: int = 64,
) -> list[LowerBoundResult]:
    """:func:`adaptive_lower_bound` of several functions in lockstep: each round, the open
    intervals of every undecided problem in one ``enclose(a, b, owner)`` call (``owner[i]``:
    the problem of interval i, an index into ``problems``, each ``(lo, hi, edges)``).

    Problem by problem the same rounds, splits, budget (``max_evaluated`` each) and result
    as its own :func:`adaptive_lower_bound`; only the enclosure calls are shared.
    """
    n = len(problems)
    out: list[LowerBoundResult | None] = [None] * n
    open_: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    evaluated, done = [0] * n, [0] * n
    floors = []
    for i, (lo, hi, edges) in enumerate(problems):
        open_[i] = (edges[:-1].copy(), edges[1:].copy())
        floors.append(min_rel_width * max(abs(hi), abs(lo), 1e-300))
    while open_:
        keys = list(open_)
        a = np.concatenate([open_[i][0] for i in keys])
        b = np.concatenate([open_[i][1] for i in keys])
        owner = np.repeat(np.array(keys), [open_[i][0].size for i in keys])
        low_all, up_all = enclose(a, b, owner)
        start = 0
        for i in keys:
            ai, bi = open_.pop(i)
            stop = start + ai.size
            low, up_c = low_all[start:stop], up_all[start:stop]
            start = stop
            evaluated[i] += ai.size
            res = _refine(ai, bi, low, up_c, threshold, floors[i], max_split)
            if res[0] == "counterexample":
                _, x, v = res
                out[i] = LowerBoundResult("counterexample", x, v, evaluated[i], done[i])
                continue
            n_ok, na, nb = res
            done[i] += n_ok
            if na is None:  # an interval below the width floor
                out[i] = LowerBoundResult("budget", None, None, evaluated[i], done[i])
            elif na.size == 0:
                out[i] = LowerBoundResult("proven", None, None, evaluated[i], done[i])
            elif evaluated[i] + na.size > max_evaluated:
                out[i] = LowerBoundResult("budget", None, None, evaluated[i], done[i])
            else:
                open_[i] = (na, nb)
    assert all(r is not None for r in out)
    return [r for r in out if r is not None]


def _refine(a, b, low, up_c, threshold: float, floor: float, max_split: int):
    """One round of :func:`adaptive_lower_bounds` for one problem: ("counterexample", x,
    upper bound at x), or (intervals proven, the split open intervals' a, b; None, None
    when an open interval is below the width floor)."""
    cex = up_c < threshold
    if np.any(cex):
        i = int(np.argmin(np.where(cex, up_c, np.inf)))
        return ("counterexample", float(0.5 * (a[i] + b[i])), float(up_c[i]))
    ok = low >= threshold
    n_ok = int(np.count_nonzero(ok))
    keep = ~ok
    a, b, low, up_c = a[keep], b[keep], low[keep], up_c[keep]
    if a.size and np.any(b - a < floor):
        return n_ok, None, None
    margin = up_c - threshold
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        need = 2.0 * (up_c - low) / margin
    need = np.where(np.isfinite(low) & np.isfinite(up_c) & (margin > 0), need, 1.0)
    need = np.where(np.isfinite(up_c) & ~np.isfinite(low), float(max_split) ** 2, need)
    k = np.clip(np.ceil(np.sqrt(need)) + 1, 2, max_split).astype(int)
    idx = np.repeat(np.arange(a.size), k)
    pos = np.concatenate([np.arange(m) for m in k]) if a.size else np.zeros(0, dtype=int)
    kk = k[idx].astype(float)
    w = (b - a)[idx]
    na = a[idx] + w * (pos / kk)
    nb = np.where(pos + 1 == k[idx], b[idx], a[idx] + w * ((pos + 1) / kk))
    return n_ok, na, nb
