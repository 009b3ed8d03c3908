"""Several designs' harmonic sums as one: every per-design constant gathered per θ-ball.

A map certifies many designs of one structure (the same controller and plant orders,
rate and delay). Their closed forms (:mod:`.harmonic`) differ only in numbers — poles,
residues, Laurent and polynomial coefficients — so the sums of all their θ-intervals can
be evaluated in one pass, each constant gathered into an array with one column per
θ-ball. Every operation is elementwise the one the design's own sum performs, so each
enclosure is rigorous and the one the per-design evaluation gives, up to rounding (where
a constant that is one ball per design meets a Taylor model, the stack's array takes the
exact sum rule; measured ≤ 1.5e-13 relative, never looser); only the numpy call overhead
is shared.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..numerics.balls import CBall
from .harmonic import HarmonicSum, PoleGroup

__all__ = ["Columns", "stack_coeffs", "stack_sums", "sum_structure"]


class Columns:
    """The gather of a stack: column i of every stacked array is design ``idx[i]``'s.

    A band proof's θ-balls come design by design (``idx`` non-decreasing); then each
    design's column is repeated (``np.repeat``: the same values, 3–5 times faster than
    fancy indexing on a round's 5,000 balls); otherwise, fancy indexing.
    """

    __slots__ = ("_counts", "idx")

    def __init__(self, idx: np.ndarray, n_designs: int) -> None:
        self.idx = np.asarray(idx)
        ordered = self.idx.size > 0 and bool(np.all(self.idx[1:] >= self.idx[:-1]))
        self._counts = np.bincount(self.idx, minlength=n_designs) if ordered else None

    def __call__(self, a: np.ndarray) -> np.ndarray:
        """``a[..., idx]``: the last axis of ``a`` is the design."""
        if self._counts is None:
            return a[..., self.idx]
        return np.repeat(a, self._counts, axis=-1)


def stack_coeffs(polys: Sequence[CBall], cols: Columns) -> CBall:
    """(degree + 1, N) coefficient balls whose column i is ``polys[idx[i]]`` (1-D, one
    degree): per-element polynomials for :func:`~sea_design.numerics.balls.polyval_rows`."""
    return CBall(
        cols(np.stack([p.mid for p in polys], axis=1)),
        cols(np.stack([p.rad for p in polys], axis=1)),
    )


def _stack_columns(balls: Sequence[CBall], cols: Columns) -> CBall:
    """(n, N) balls whose column i is ``balls[idx[i]]`` (each (n, 1): poles, residues)."""
    return CBall(
        cols(np.concatenate([b.mid for b in balls], axis=1)),
        cols(np.concatenate([b.rad for b in balls], axis=1)),
    )


def _stack_scalars(balls: Sequence[CBall], cols: Columns) -> CBall:
    """(N,) balls, element i ``balls[idx[i]]`` (each one ball: c1, c2)."""
    mid = np.concatenate([np.ravel(b.mid) for b in balls])
    return CBall(cols(mid), cols(np.concatenate([np.ravel(b.rad) for b in balls])))


def _same_ball(b: CBall | None) -> tuple | None:
    return None if b is None else (b.mid.tobytes(), b.rad.tobytes(), b.mid.shape)


def sum_structure(hs: HarmonicSum, high: bool) -> tuple:
    """What must agree between sums stacked by :func:`stack_sums` (hashable): the pole
    groups' sizes and sides, the forms' degrees, and the shared constants (T, φ, the
    delay, the E_φ coefficients); ``high``: of the rational form (built if not yet)."""
    direct = hs.direct
    key: tuple = (
        hs.period,
        hs.order0,
        hs.shift,
        hs.pref,
        tuple((g.poles.mid.shape[0], g.upper) for g, _ in hs.groups),
        _same_ball(hs.phi),
        _same_ball(hs.ecoef),
        None
        if direct is None
        else (direct[0].mid.shape[0], direct[1].mid.shape[0], _same_ball(direct[2])),
    )
    if high and hs.rational is not None:
        e, nb, db = hs.rational_parts
        key += (e, nb.mid.shape[0], db.mid.shape[0])
    return key


def stack_sums(sums: Sequence[HarmonicSum], cols: Columns, high: bool, groups: dict) -> HarmonicSum:
    """The sum whose value at θ-ball i is ``sums[idx[i]]``'s, elementwise the same
    operations (one :func:`sum_structure`): poles, residues, Laurent coefficients and the
    polynomials of the direct (and, ``high``, the rational) form gathered per θ-ball.

    ``groups``: the stacked pole groups already made for these designs (shared by every
    sum with the same per-design groups, as :func:`_group` shares them in one design).
    """
    s0 = sums[0]
    stacked = []
    for j, (g0, _) in enumerate(s0.groups):
        key = tuple(id(hs.groups[j][0]) for hs in sums)
        g = groups.get(key)
        if g is None:
            poles = _stack_columns([hs.groups[j][0].poles for hs in sums], cols)
            g = groups[key] = (
                PoleGroup(poles, g0.upper, g0.period),
                [hs.groups[j][0] for hs in sums],
            )
        stacked.append((g[0], _stack_columns([hs.groups[j][1] for hs in sums], cols)))
    direct = None
    if s0.direct is not None:
        direct = (
            stack_coeffs([hs.direct[0] for hs in sums if hs.direct is not None], cols),
            stack_coeffs([hs.direct[1] for hs in sums if hs.direct is not None], cols),
            s0.direct[2],
        )
    rational = None
    if high and s0.rational is not None:
        parts = [hs.rational_parts for hs in sums]
        rational = (
            parts[0][0],
            stack_coeffs([x[1] for x in parts], cols),
            stack_coeffs([x[2] for x in parts], cols),
        )
    return HarmonicSum(
        s0.period,
        tuple(stacked),
        _stack_scalars([hs.c1 for hs in sums], cols),
        _stack_scalars([hs.c2 for hs in sums], cols),
        s0.order0,
        s0.shift,
        s0.phi,
        s0.pref,
        rational,
        direct,
        s0.ecoef,
    )
