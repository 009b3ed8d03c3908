"""The band criterion of many designs in one pass: :func:`criterion_boxes`.

A map's b* proofs evaluate, design after design, a few hundred θ-intervals each; one
:meth:`~.sampled_operator.SampledOperator.criterion_box` call costs about 17 ms of numpy
call overhead whatever its size (13 µs an interval beyond). :class:`StackedOperator`
evaluates the intervals of every design of one structure (the same controller and plant
orders, rate and delay; :func:`stack_key`) together: the designs' constants — controller
stages, port polynomials, the poles and residues of P_d and of the Gram sums at each
design's own damping B — are gathered per interval (:mod:`.harmonic_stack`), and the
unchanged :meth:`~.sampled_operator.SampledOperator.criterion` runs on the stack. Every
operation is elementwise the design's own, so every enclosure is rigorous and its own
call's up to rounding (:mod:`.harmonic_stack`); designs of a structure met once are
evaluated by their own operator.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..numerics.balls import ball, quiet
from .harmonic_stack import Columns, stack_coeffs, stack_sums, sum_structure
from .sampled_operator import GramSums, SampledOperator, theta_cells
from .sampled_port import DobKy, StackedKy, controller_structure, stack_controllers

__all__ = [
    "StackedOperator",
    "criterion_boxes",
    "criterion_points",
    "first_harmonic_points",
    "stack_key",
]


def stack_key(op: SampledOperator, damping: float | None, high: bool) -> tuple | None:
    """What must agree for designs to share a :class:`StackedOperator` of one form
    (``high``: the rational one) at their dampings (None: without Gram sums, the loop
    alone); None: the design is evaluated alone. Computed once per operator, damping and
    form (every round of a band proof asks)."""
    memo = op._stack_keys
    hit = memo.get((damping, high), memo)
    if hit is memo:
        hit = memo[(damping, high)] = _stack_key(op, damping, high)
    return hit


def _stack_key(op: SampledOperator, damping: float | None, high: bool) -> tuple | None:
    ky = controller_structure(op.port.controller)
    if ky is None or op.variable_delay is not None:
        return None
    sums: tuple = (op.pd,) if op.pd is not None else ()
    if damping is not None:
        gs = op.gram(damping)
        sums = (gs.aa, gs.bb, gs.ab) + sums
    ids = [id(g) for hs in sums for g, _ in hs.groups]
    sharing = tuple(ids.index(i) for i in ids)  # which sums share a pole group
    return (
        op.t,
        op.td,
        op.self_measured,
        op.m_is_zp,
        ky,
        tuple(p.mid.shape for p in op._port_polys),
        op.pd is None,
        tuple(sum_structure(hs, high) for hs in sums),
        sharing,
    )


class StackedOperator(SampledOperator):
    """The operators ``ops`` at ``dampings``, θ-ball i evaluated as ``ops[idx[i]]``'s.

    Only the ball evaluations of one form (``high``: the rational one) are defined:
    :meth:`theta_parts`, :meth:`kappa_split`, :meth:`criterion` (at :attr:`damping`
    with :attr:`stacked_gram` unless given), and, with ``dampings=None``
    (no Gram sums), the loop's: :meth:`first_harmonic` (``product=False``). The designs
    must share one :func:`stack_key`.
    """

    def __init__(
        self,
        ops: Sequence[SampledOperator],
        dampings: Sequence[float] | None,
        idx: np.ndarray,
        high: bool,
    ) -> None:
        op0 = ops[0]
        cols = Columns(idx, len(ops))
        self.T, self.t, self.td, self.variable_delay = op0.T, op0.t, op0.td, None
        self.self_measured, self.m_is_zp = op0.self_measured, op0.m_is_zp
        self._port_polys = [
            stack_coeffs([op._port_polys[j] for op in ops], cols)
            for j in range(len(op0._port_polys))
        ]
        groups: dict = {}  # stacked pole groups, shared as each design shares its own
        self.pd = None
        if op0.pd is not None:
            self.pd = stack_sums([op.pd for op in ops if op.pd is not None], cols, high, groups)
        self.stacked_gram: GramSums | None = None
        self.damping: np.ndarray | None = None
        if dampings is not None:
            grams = [op.gram(b) for op, b in zip(ops, dampings)]
            self.stacked_gram = GramSums(
                math.nan,
                *(
                    stack_sums([getattr(g, name) for g in grams], cols, high, groups)
                    for name in ("aa", "bb", "ab")
                ),
            )
            self.damping = cols(np.asarray(dampings, dtype=float))
        kys = [op.port.controller for op in ops]
        assert all(isinstance(k, DobKy) for k in kys)  # stack_key: only DOB controllers
        self._ky = stack_controllers([k for k in kys if isinstance(k, DobKy)], cols)

    @property
    def controller(self) -> StackedKy:
        return self._ky

    def gram(self, damping: float) -> GramSums:
        raise TypeError("a stacked operator has its designs' Gram sums: stacked_gram")

    def criterion(self, theta, damping=None, high: bool = False, parts=None, gram=None):
        """:meth:`~.sampled_operator.SampledOperator.criterion` of the stacked designs,
        by default at their dampings with their Gram sums (:attr:`damping`,
        :attr:`stacked_gram`)."""
        if self.stacked_gram is None or self.damping is None:
            raise TypeError("a stack without Gram sums (dampings=None) has no criterion")
        return super().criterion(
            theta,
            self.damping if damping is None else damping,
            high=high,
            parts=parts,
            gram=self.stacked_gram if gram is None else gram,
        )


def criterion_boxes(
    ops: Sequence[SampledOperator],
    dampings: Sequence[float],
    a: np.ndarray,
    b: np.ndarray,
    owner: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`~.sampled_operator.SampledOperator.criterion_box` of interval i of design
        ``owner[i]`` (``ops[owner[i]]`` at damping ``dampings[owner[i]]``), the same enclosures
    up to rounding,
        for every design in one pass per structure and form.

        Returns
        -------
        (lower bound of f on [a_i, b_i], upper bound of f at the centres)
    """
    designs = np.unique(owner)
    if designs.size == 1:
        k = int(designs[0])
        return ops[k].criterion_box(a, b, dampings[k])
    lo, hi = np.empty(a.shape), np.empty(a.shape)
    sw = np.full(len(ops), math.inf)
    for k in designs:
        sw[k] = ops[k].switch_frequency(dampings[k])
    high = a >= sw[owner]
    # designs by structure (of the forms their intervals need); a structure met once alone
    by_key: dict = {}
    for k in designs:
        mine = owner == k
        key = tuple(
            stack_key(ops[k], dampings[k], h) if np.any(mine & (high == h)) else "-"
            for h in (False, True)
        )
        by_key.setdefault(None if None in key else key, []).append(int(k))
    alone = by_key.pop(None, [])
    for members in list(by_key.values()):
        if len(members) == 1:
            alone += members
            continue
        local = np.full(len(ops), -1)
        local[members] = np.arange(len(members))
        sub_ops = [ops[k] for k in members]
        sub_b = [dampings[k] for k in members]
        with quiet():
            for h in (False, True):
                sel = (local[owner] >= 0) & (high == h)
                if not np.any(sel):
                    continue
                stack = StackedOperator(sub_ops, sub_b, local[owner[sel]], h)
                f = stack.criterion(theta_cells(a[sel], b[sel]), high=h)
                lo[sel], hi[sel] = f.real_lo, f.v.real_hi
    for k in alone:
        sel = owner == k
        lo[sel], hi[sel] = ops[k].criterion_box(a[sel], b[sel], dampings[k])
    return lo, hi


def criterion_points(
    ops: Sequence[SampledOperator], dampings: Sequence[float], thetas: Sequence[float]
) -> np.ndarray:
    """Rigorous upper bounds of :meth:`~.sampled_operator.SampledOperator.criterion` of
    ``ops[i]`` at damping ``dampings[i]`` and the frequency ``thetas[i]`` (rad/s; the
    direct form, as ``op.criterion(ball([θ], 0), B)``), designs of one structure in one
    pass: the same enclosures up to rounding."""
    return _point_bounds(ops, dampings, thetas, lambda op, th, d: op.criterion(th, d))


def first_harmonic_points(ops: Sequence[SampledOperator], thetas: Sequence[float]) -> np.ndarray:
    """Rigorous upper bounds of Re Ĝ_00 of ``ops[i]`` at ``thetas[i]`` (rad/s; the direct
    form, as ``op.first_harmonic(ball([θ], 0), product=False)``), designs of one structure
    in one pass: the loop's sums stack elementwise, so each bound is the design's own, bit
    for bit (``tests/test_sampled_stack.py``)."""
    return _point_bounds(ops, None, thetas, lambda op, th, d: op.first_harmonic(th, product=False))


def _point_bounds(ops, dampings, thetas, value) -> np.ndarray:
    """Upper bounds of the real part of ``value(op, θ-ball, damping)`` at one frequency a
    design: the designs of one :func:`stack_key` as one :class:`StackedOperator` (with
    their Gram sums at ``dampings``; None: without), a structure met once by its own
    operator."""
    out = np.empty(len(ops))
    damp = [None] * len(ops) if dampings is None else list(dampings)
    by_key: dict = {}
    for i, (op, d) in enumerate(zip(ops, damp)):
        by_key.setdefault(stack_key(op, d, False), []).append(i)
    alone = by_key.pop(None, [])
    with quiet():
        for members in by_key.values():
            if len(members) == 1:
                alone += members
                continue
            stack = StackedOperator(
                [ops[i] for i in members],
                None if dampings is None else [damp[i] for i in members],
                np.arange(len(members)),
                False,
            )
            theta = ball(np.array([thetas[i] for i in members], dtype=float), 0.0)
            out[members] = value(stack, theta, stack.damping).real_hi
        for i in alone:
            th = ball(np.array([thetas[i]], dtype=float), 0.0)
            out[i] = value(ops[i], th, damp[i]).real_hi[0]
    return out
