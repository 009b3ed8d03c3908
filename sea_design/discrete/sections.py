"""The DOB filter Q and Q H_n^-1 as continuous second-order sections.

A general Q (e.g. :func:`sea_design.synthesis.synthesize_q`, degree 18/20)
cannot be realized as one polynomial in z: expanded, its coefficients lose
all accuracy. It is kept as a cascade of second-order sections (SOS), each
discretized on its own (:func:`sea_design.discrete.discretize` with
``realization="sections"``).

Sections (:func:`pair_sections`): the poles of Q (its section denominators,
kept as given) plus the pole -(1 + K_P)/K_D of H_n^-1 are the *bins*; the
zeros (each section numerator split into real factors, plus the two zeros of
H_n^-1) are assigned to them so that every section stays proper (numerator
degree <= denominator degree) and each zero sits with the poles nearest to it
in log frequency: complex zero pairs first (each needs a whole second-order
section), then real zeros by an optimal assignment
(``scipy.optimize.linear_sum_assignment`` on |ln w_zero - ln w_pole|). First-order
poles are merged pairwise (nearest first) so that at most one first-order
section remains, which makes the assignment always feasible when Q has
relative degree >= 2. Every section gets unit DC gain (unit gain at its pole
frequency when it has a zero or pole at s = 0); the remaining overall gain
goes into the first section. Sections run in order of increasing pole
frequency.

Rows are ``[b0, b1, b2, a0, a1, a2]`` (s in rad/s, highest power first).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .._types import RealSequence
from ..errors import InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from .bilinear import trimmed_polynomial

__all__ = [
    "pair_sections",
    "butterworth_sos",
    "qhinv_factors",
    "sos_response",
    "check_q_sos",
    "section_pole_hz",
]


def _freq(monic: np.ndarray) -> float:
    """Natural frequency of a monic factor [1, a] or [1, a1, a2], rad/s."""
    if monic.size == 2:
        return abs(float(monic[1]))
    if monic.size == 3:
        w = math.sqrt(abs(float(monic[2])))
        return w if w > 0 else abs(float(monic[1]))
    return 0.0


def _split_numerator(num: np.ndarray) -> tuple[float, list[np.ndarray]]:
    """gain, monic real factors (linear for real roots, quadratic for a complex pair)."""
    num = trimmed_polynomial(num)
    lead = float(num[0])
    if num.size == 1:
        return lead, []
    if num.size == 2:
        return lead, [np.array([1.0, num[1] / lead])]
    if num.size != 3:
        raise InvalidParameter("num", list(num), "section numerators must have degree <= 2")
    b, c = num[1] / lead, num[2] / lead
    disc = b * b - 4.0 * c
    if disc < 0.0:
        return lead, [np.array([1.0, b, c])]
    # real roots, computed without cancellation
    qv = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    if qv == 0.0:  # b = c = 0: double zero at the origin
        return lead, [np.array([1.0, 0.0]), np.array([1.0, 0.0])]
    r1, r2 = qv, c / qv
    return lead, [np.array([1.0, -r1]), np.array([1.0, -r2])]


def qhinv_factors(actuator: Actuator, gains: Gains) -> tuple[np.ndarray, np.ndarray]:
    """H_n^-1 as (numerator, denominator), highest power first, s in rad/s.

    H_n^-1 = (j_m s^2 + (b_m + k K_D) s + k (1 + K_P)) / (k K_D s + k (1 + K_P)),
    both divided by k (coefficients O(1)).
    """
    jm, bm, k = actuator.jm, actuator.bm, actuator.k
    return (
        np.array([jm / k, bm / k + gains.kd, 1.0 + gains.kp]),
        trimmed_polynomial([gains.kd, 1.0 + gains.kp]),
    )


def pair_sections(
    num_factors: Sequence[Sequence[float]],
    den_factors: Sequence[Sequence[float]],
    gain: float = 1.0,
) -> np.ndarray:
    """Distribute zeros onto poles: proper second-order sections with unit DC gain.

    Parameters
    ----------
    num_factors, den_factors : sequence of polynomial
        Real polynomials of degree <= 2 (highest power first, s in rad/s);
        the transfer function is ``gain * prod(num) / prod(den)``. Numerators
        are split into real factors; denominators are kept as given (two
        first-order ones may be merged).
    gain : float
        Extra constant factor.

    Returns
    -------
    ndarray, shape (n, 6)
        Rows ``[b0, b1, b2, a0, a1, a2]`` (a0 = 0 for a first-order section),
        ordered by increasing pole frequency; their product is the input.

    Raises
    ------
    ValueError
        The product is improper, or a factor has degree > 2 or is zero.
    """
    g = float(gain)
    zeros: list[np.ndarray] = []
    for f in num_factors:
        lead, facs = _split_numerator(np.asarray(f, dtype=float))
        g *= lead
        zeros += facs
    bins: list[np.ndarray] = []
    for f in den_factors:
        d = trimmed_polynomial(f)
        if d.size > 3 or d[0] == 0.0:
            raise InvalidParameter(
                "den", list(d), "section denominators must be nonzero with degree <= 2"
            )
        g /= float(d[0])
        if d.size > 1:
            bins.append(d / d[0])
    if g == 0.0:  # Q = 0: one section with a zero numerator
        zeros = []
    first = sorted((b for b in bins if b.size == 2), key=_freq)
    bins = [b for b in bins if b.size == 3]
    while len(first) > 1:  # merge first-order poles pairwise, nearest first
        bins.append(np.polymul(first.pop(0), first.pop(0)))
    bins += first
    if not bins:
        if zeros:
            raise InvalidParameter("num_factors", len(zeros), "improper: zeros without poles")
        return np.array([[0.0, 0.0, g, 0.0, 0.0, 1.0]])
    n_zero = sum(z.size - 1 for z in zeros)
    n_pole = sum(b.size - 1 for b in bins)
    if n_zero > n_pole:
        raise InvalidParameter("num_factors", n_zero, f"improper: {n_zero} zeros, {n_pole} poles")
    lw = [math.log(max(_freq(b), 1e-300)) for b in bins]
    free = [b.size - 1 for b in bins]
    assigned: list[list[np.ndarray]] = [[] for _ in bins]
    quads = sorted((z for z in zeros if z.size == 3), key=_freq)
    lins = [z for z in zeros if z.size == 2]
    for z in quads:
        lz = math.log(max(_freq(z), 1e-300))
        cand = [i for i in range(len(bins)) if free[i] == 2]
        i = min(cand, key=lambda j: abs(lw[j] - lz))
        assigned[i].append(z)
        free[i] = 0
    if lins:
        from scipy.optimize import linear_sum_assignment

        slots = [i for i in range(len(bins)) for _ in range(free[i])]
        cost = np.array(
            [[abs(lw[i] - math.log(max(_freq(z), 1e-300))) for i in slots] for z in lins]
        )
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols):
            assigned[slots[c]].append(lins[r])
    order = sorted(range(len(bins)), key=lambda j: _freq(bins[j]))
    out = []
    for j in order:
        num = np.array([1.0])
        for z in assigned[j]:
            num = np.polymul(num, z)
        den = bins[j]
        n0, d0 = float(num[-1]), float(den[-1])
        if n0 != 0.0 and d0 != 0.0:
            scale = d0 / n0
        else:  # unit gain at the pole frequency
            w = _freq(den) or 1.0
            scale = float(abs(np.polyval(den, 1j * w)) / abs(np.polyval(num, 1j * w)))
        num = num * scale
        g /= scale
        row = np.zeros(6)
        row[3 - num.size : 3] = num
        row[6 - den.size : 6] = den
        out.append(row)
    res = np.array(out)
    res[0, :3] *= g
    return res


def butterworth_sos(q: DobFilter) -> np.ndarray:
    """Q of eq. (15) as one section ``[[0, 0, q0, 1, q1, q0]]``."""
    return np.array([[0.0, 0.0, q.q0, 1.0, q.q1, q.q0]])


def sos_response(sos: np.ndarray, omega: np.ndarray | float) -> np.ndarray:
    """Product of continuous sections at s = jω (ω in rad/s)."""
    s = 1j * np.atleast_1d(np.asarray(omega, dtype=float))
    h = np.ones_like(s)
    for b0, b1, b2, a0, a1, a2 in np.asarray(sos, dtype=float):
        h = h * ((b0 * s + b1) * s + b2) / ((a0 * s + a1) * s + a2)
    return h


def check_q_sos(q_sos: np.ndarray) -> np.ndarray:
    sos = np.atleast_2d(np.asarray(q_sos, dtype=float))
    if sos.ndim != 2 or sos.shape[1] != 6 or sos.shape[0] < 1:
        raise InvalidParameter("q_sos", sos.shape, "need rows [b0, b1, b2, a0, a1, a2]")
    if not np.all(np.isfinite(sos)):
        raise InvalidParameter("q_sos", "non-finite", "coefficients must be finite")
    rel: float = 0
    for i, row in enumerate(sos):
        num, den = trimmed_polynomial(row[:3]), trimmed_polynomial(row[3:])
        if den.size == 1 and den[0] == 0.0:
            raise InvalidParameter("q_sos", i, f"section {i} has a zero denominator")
        dn = den / den[0]
        if den.size > 1 and not np.all(dn > 0.0):
            raise InvalidParameter("q_sos", i, f"section {i} is not stable (Hurwitz)")
        rel += (den.size - 1) - (num.size - 1 if np.any(num) else -math.inf)
    if rel < 2:
        raise InvalidParameter(
            "q_sos", rel, "Q must have relative degree >= 2 (Q H_n^-1 must be proper with K_D > 0)"
        )
    return sos


def section_pole_hz(row: RealSequence) -> float:
    """Natural frequency of a section's denominator, Hz."""
    den = trimmed_polynomial(row[3:])
    return _freq(den / den[0]) / (2.0 * math.pi)
