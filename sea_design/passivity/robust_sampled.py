"""Branch and bound over a box of plants and delays: the deployed loop passive for all of them.

:func:`prove_box` decides, at an environment damping B, whether the port of
the fixed controller is passive for *every* plant (j_m, b_m, k) of a box and
every total delay T_d of an interval. It covers θ ∈ [0, π/T] × box × delay
interval with cells, bounds the criterion φ on each cell with the Taylor
models of :mod:`.sampled_box`, and halves a cell along the variable that
contributes most to its width until

* every cell has φ ≥ 0 and D_K + P_d N_K ≠ 0 (with one member of the box
  proven stable, no closed-loop pole can cross |z| = 1 anywhere in the
  connected box, so all are stable): **proven**; or
* the centre of a cell has φ < 0 proven: **refuted**, with that plant, delay
  and frequency as the counterexample; or
* the budget of cells runs out: **undecided**.

No corner or vertex assumption is made: the cells cover the whole box.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from ..model.actuator import Actuator
from .robust_box import UncertaintyBox
from .sampled_box import N_VARIABLES, VARIABLES, BoxKernel, CellBounds, Cells

__all__ = ["BOX_METHOD", "PlantPoint", "BoxPoint", "BoxProof", "prove_box", "cover_box"]

#: ``evaluate(cells) -> CellBounds``: bounds of the function a cover proves ≥ 0.
Evaluate = Callable[[Cells], CellBounds]

#: How a box proof covers the box, in words (reported in every certificate).
BOX_METHOD = (
    "branch and bound over theta in [0, pi/T] x (jm, bm, k) box x delay interval: first-order "
    "Taylor models in all five variables, aliases |k| <= K summed term by term and the rest "
    "enclosed analytically; every cell proven phi >= 0 with D_K + P_d N_K != 0 (no pole "
    "crosses |z| = 1), one member proven stable"
)

ProofStatus = Literal["proven", "refuted", "undecided"]


@dataclass(frozen=True)
class PlantPoint:
    """One true plant and total delay of a box.

    Attributes
    ----------
    jm, bm, k : float
        kg·m², N·m·s/rad, N·m/rad.
    delay_s : float
        Total loop delay T_d, s.
    """

    jm: float
    bm: float
    k: float
    delay_s: float

    @classmethod
    def centre(cls, box: UncertaintyBox) -> PlantPoint:
        """The box's centre plant and delay."""
        return cls(*(0.5 * (lo + hi) for lo, hi in (box.jm, box.bm, box.k, box.delay)))

    def actuator(self, tau_max: float | None = None, name: str = "") -> Actuator:
        """The plant as an :class:`Actuator` (the whole delay on the output side)."""
        return Actuator(self.jm, self.bm, self.k, 0.0, self.delay_s, tau_max, name)

    def text(self) -> str:
        """``j_m=…, b_m=…, k=…, T_d=… ms``: the plant as every message and surface writes it."""
        return (
            f"j_m={self.jm:.6g}, b_m={self.bm:.6g}, k={self.k:.6g}, T_d={self.delay_s * 1e3:.6g} ms"
        )

    def to_dict(self) -> dict[str, float]:
        return {"jm": self.jm, "bm": self.bm, "k": self.k, "delay_s": self.delay_s}


@dataclass(frozen=True)
class BoxPoint:
    """A plant and delay of a cell with a frequency (a counterexample's, or where a cover got
    stuck).

    Attributes
    ----------
    plant : PlantPoint
    omega : float
        Baseband frequency θ, rad/s.
    value : float
        An upper bound of φ there (< 0: not passive proven), N·m·s/rad.
    """

    plant: PlantPoint
    omega: float
    value: float

    def to_dict(self) -> dict:
        return {**self.plant.to_dict(), "omega": self.omega, "value": self.value}


@dataclass(frozen=True)
class BoxProof:
    """The outcome of :func:`prove_box`.

    Attributes
    ----------
    status : {"proven", "refuted", "undecided"}
    damping : float
        The environment damping B of the question, N·m·s/rad.
    cells : int
        Cells evaluated.
    counterexample : BoxPoint or None
        Where φ < 0 is proven (refuted); when undecided, the centre of the open
        cell with the least lower bound (where the cover got stuck); None when proven.
    min_width : dict
        Per variable, the smallest cell width used (how fine the cover became).
    aliases : int or None
        K: the aliases summed term by term (the rest enclosed), when known.
    """

    status: ProofStatus
    damping: float
    cells: int
    counterexample: BoxPoint | None
    min_width: dict
    aliases: int | None = None

    @property
    def proven(self) -> bool:
        return self.status == "proven"

    def to_dict(self) -> dict:
        return {
            "status": self.status,
            "damping": self.damping,
            "cells": self.cells,
            "counterexample": None
            if self.counterexample is None
            else self.counterexample.to_dict(),
            "min_width": dict(self.min_width),
            "aliases": self.aliases,
            "method": BOX_METHOD,
        }


def _initial_cells(
    evaluate: Evaluate, box: UncertaintyBox, band: tuple[float, float], scale: float, n_theta: int
) -> Cells:
    """θ cells of ``band`` on which the box's *centre* plant is bounded to within a few %
    (refined where the plant's resonance or the DOB make the function steep), each
    spanning the whole box."""
    a, top = band
    if a == top:
        edges = np.array([a, top])
    else:  # geometric from 1 rad/s: the DOB's dynamics live at low θ, where wide cells fail
        start = max(a, min(1.0, 0.5 * top))
        edges = np.unique(np.concatenate([[a], np.geomspace(start, top, n_theta)]))
        edges[-1] = top
    ranges = [getattr(box, key) for key in ("jm", "bm", "k", "delay")]
    mids = [0.5 * (lo + hi) for lo, hi in ranges]
    th_lo, th_hi = edges[:-1], edges[1:]
    keep_lo: list[np.ndarray] = []
    keep_hi: list[np.ndarray] = []
    for _ in range(40):
        n = th_lo.size
        if n == 0:
            break
        pts = np.array([th_lo, *[np.full(n, m) for m in mids]])
        pts_hi = np.array([th_hi, *[np.full(n, m) for m in mids]])
        cb = evaluate(Cells(pts, pts_hi, np.ones((N_VARIABLES, n))))
        tol = 0.02 * np.maximum(np.abs(cb.centre_upper), scale)
        fine = np.isfinite(cb.lower) & (cb.spread[0] <= tol) | (th_hi - th_lo <= 1e-6 * top)
        keep_lo.append(th_lo[fine])
        keep_hi.append(th_hi[fine])
        mid = 0.5 * (th_lo + th_hi)[~fine]
        th_lo = np.concatenate([th_lo[~fine], mid])
        th_hi = np.concatenate([mid, th_hi[~fine]])
    keep_lo.append(th_lo)
    keep_hi.append(th_hi)
    t_lo, t_hi = np.concatenate(keep_lo), np.concatenate(keep_hi)
    order = np.argsort(t_lo)
    t_lo, t_hi = t_lo[order], t_hi[order]
    n = t_lo.size
    lo = np.empty((N_VARIABLES, n))
    hi = np.empty((N_VARIABLES, n))
    lo[0], hi[0] = t_lo, t_hi
    for i, (r_lo, r_hi) in enumerate(ranges, start=1):
        lo[i], hi[i] = r_lo, r_hi
    return Cells(lo, hi, np.maximum(hi - lo, 1e-300))


def _point(cells: Cells, i: int, value: float) -> BoxPoint:
    c = cells.centre[:, i]
    plant = PlantPoint(float(c[1]), float(c[2]), float(c[3]), float(c[4]))
    return BoxPoint(plant, float(c[0]), float(value))


def prove_box(
    kernel: BoxKernel,
    box: UncertaintyBox,
    damping: float,
    *,
    budget: int = 60_000,
    batch: int = 512,
    n_theta: int = 64,
) -> BoxProof:
    """Is the port passive with damping ``damping`` for every plant and delay of ``box``?

    The caller proves one member stable (the per-plant certificate); this
    proof covers the rest (see the module docstring).

    Parameters
    ----------
    kernel : BoxKernel
        The fixed controller at its rate.
    box : UncertaintyBox
        (lo, hi) of j_m, b_m, k and the total delay (s).
    damping : float
        B > 0, N·m·s/rad.
    budget : int
        Most cells to evaluate.
    batch : int
        Cells per vectorized evaluation.
    n_theta : int
        Initial θ cells.
    """
    pr = cover_box(
        lambda cells: kernel.evaluate(cells, damping), box, kernel.band, damping,
        budget=budget, batch=batch, n_theta=n_theta,
    )  # fmt: skip
    return replace(pr, aliases=kernel.aliases)


def cover_box(
    evaluate: Evaluate,
    box: UncertaintyBox,
    band: tuple[float, float],
    scale: float,
    *,
    budget: int = 60_000,
    batch: int = 512,
    n_theta: int = 64,
) -> BoxProof:
    """g ≥ 0 (and the loop's denominator ≠ 0) on ``band`` × ``box``, by the cover of
    :func:`prove_box`, for any ``evaluate(cells) -> CellBounds`` of a function g.

    ``scale``: the size of g that a 2 % tolerance of the initial θ cells refers to
    (B for the criterion); reported as ``BoxProof.damping``.
    """
    damping = scale
    queue = [_initial_cells(evaluate, box, band, scale, n_theta)]
    done = 0
    widths = {v: math.inf for v in VARIABLES}
    worst: BoxPoint | None = None
    worst_lo = math.inf
    while queue:
        cells = Cells.concat(queue) if len(queue) > 1 else queue[0]
        queue = []
        if len(cells) > batch:
            queue.append(cells.take(np.arange(batch, len(cells))))
            cells = cells.take(np.arange(batch))
        if done + len(cells) > budget:
            return BoxProof("undecided", damping, done, worst, widths)
        cb = evaluate(cells)
        done += len(cells)
        w = cells.hi - cells.lo
        for i, v in enumerate(VARIABLES):
            widths[v] = min(widths[v], float(np.min(w[i])))
        bad = np.flatnonzero(cb.centre_upper < 0)
        if bad.size:
            i = int(bad[np.argmin(cb.centre_upper[bad])])
            return BoxProof("refuted", damping, done, _point(cells, i, cb.centre_upper[i]), widths)
        open_ = ~((cb.lower >= 0) & cb.den_excluded)
        if not np.any(open_):
            continue
        idx = np.flatnonzero(open_)
        j = int(idx[np.argmin(cb.lower[idx])])
        if cb.lower[j] < worst_lo:
            worst_lo, worst = float(cb.lower[j]), _point(cells, j, cb.centre_upper[j])
        sub = cells.take(idx)
        dims = np.argmax(cb.spread[:, idx], axis=0)
        # where the Taylor model failed (no finite spread): the widest variable relative
        # to the whole box
        lost = ~np.all(np.isfinite(cb.spread[:, idx]), axis=0)
        if np.any(lost):
            rel = (sub.hi - sub.lo)[:, lost] / sub.scale[:, lost]
            dims[lost] = np.argmax(rel, axis=0)
        # a variable of zero width cannot be split (a point box): the next one
        flat = (sub.hi - sub.lo)[dims, np.arange(idx.size)] <= 0
        if np.any(flat):
            sp = np.where((sub.hi - sub.lo) > 0, cb.spread[:, idx], -1.0)
            dims = np.where(flat, np.argmax(sp, axis=0), dims)
        queue.insert(0, sub.split(dims))
    return BoxProof("proven", damping, done, None, widths)
