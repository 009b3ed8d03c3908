"""The batched certified kernel: many designs' band criterion and b* in one pass.

References, each computed another way than the batch:

* the per-column polynomials against one 1-D Horner call per column (bit for bit);
* the stacked criterion enclosures against each design's own ``criterion_box`` (equal
  within rounding), and against float values of f sampled inside every interval (each
  enclosure contains them);
* the stacked first-harmonic bounds against each design's own ball evaluation (bit for
  bit) and against float values (each bound above its value);
* the lockstep subdivision against one ``adaptive_lower_bound`` per problem (the same
  results and counts), on functions with known minima;
* every b* bracket of ``env_damping_brackets`` against ``env_damping_bracket`` alone, on
  a seeded random subset of the benchmark grid of ``benchmarks/bench_sampled_map.py``.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from tolerances import TOL

import sea_design as sd
from sea_design.errors import CertificationError
from sea_design.numerics.balls import CBall, CJet, ball, polyval_rows
from sea_design.numerics.subdivision import adaptive_lower_bound, adaptive_lower_bounds
from sea_design.passivity import harmonic, harmonic_poly
from sea_design.passivity.harmonic_stack import Columns
from sea_design.passivity.sampled import (
    band_edges,
    env_damping_bracket,
    env_damping_brackets,
    env_damping_brackets_or_none,
)
from sea_design.passivity.sampled_band import focus_edges, theta_grid
from sea_design.passivity.sampled_operator import SampledOperator
from sea_design.passivity.sampled_port import actuator_port, virtual_wall_port
from sea_design.passivity.sampled_stack import criterion_boxes, first_harmonic_points, stack_key

RATE = 1000.0
Q = sd.DobFilter(10.0)


def _port(jm_bm: float, wd: float, zd: float, rate: float = RATE):
    """The map's design at a grid point: corrected gains at the delay-free alpha_max."""
    base = sd.Actuator.symbitron()
    act = sd.Actuator(jm_bm * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
    free = act.without_delays()
    pd = sd.tune_pd(free, wd, zd)
    alpha = sd.alpha_max(free, pd, Q.cutoff_hz).alpha
    return actuator_port(sd.discretize(act, pd, alpha, Q, rate), act)


@pytest.fixture(scope="module")
def designs():
    """Six designs of one structure, one at another rate (a structure of its own) and a
    virtual wall (a controller that is not stacked), each with its b*."""
    ports = [_port(t, w, 0.9) for t in (0.5, 1.0, 5.0) for w in (30.0, 45.0)]
    ports.append(_port(1.0, 30.0, 1.0, rate=2000.0))
    ports.append(virtual_wall_port(2000.0, 1.0, RATE))
    ops = [SampledOperator(p) for p in ports]
    dampings = [env_damping_bracket(p, operator=op).upper for p, op in zip(ports, ops)]
    return ops, dampings


def test_per_column_polynomials_are_the_1d_polynomials_bit_for_bit():
    rng = np.random.default_rng(7)
    n = 9
    polys = [
        CBall(
            rng.normal(size=(d + 1, n)) + 1j * rng.normal(size=(d + 1, n)),
            np.abs(rng.normal(size=(d + 1, n))) * 1e-12,
        )
        for d in (4, 0, 2, 6)
    ]
    x = CJet.variable(rng.uniform(0.0, 3.0, n), rng.uniform(0.0, 1e-2, n))
    got = polyval_rows(polys, x)
    for j in range(n):
        ref = polyval_rows([CBall(p.mid[:, j], p.rad[:, j]) for p in polys], x[j : j + 1])
        for g, r in zip(got, ref):
            assert g.v.mid[j] == r.v.mid[0] and g.v.rad[j] == r.v.rad[0]
            assert g.range().rad[j] == r.range().rad[0]


@pytest.mark.parametrize("idx", [[0, 0, 1, 3, 3, 3], [2, 0, 1, 0], [1, 1], [3], []])
def test_columns_gather_is_fancy_indexing(idx):
    """The stack's gather (np.repeat when the balls come design by design) against fancy
    indexing, on 2-D (coefficients, poles) and 1-D (scalars) per-design arrays."""
    rng = np.random.default_rng(5)
    a = rng.normal(size=(3, 4)) + 1j * rng.normal(size=(3, 4))
    ix = np.array(idx, dtype=int)
    cols = Columns(ix, 4)
    assert np.array_equal(cols(a), a[:, ix])
    assert np.array_equal(cols(a[1].real), a[1].real[ix])


def _gram_arrays(gs) -> list[np.ndarray]:
    """Every number of the Gram sums' closed forms: poles, residues, Laurent coefficients,
    the direct form's polynomials (mid and rad)."""
    out = []
    for hs in (gs.aa, gs.bb, gs.ab):
        balls = [x for g, r in hs.groups for x in (g.poles, r)] + [hs.c1, hs.c2]
        balls += list(hs.direct[:2]) if hs.direct is not None else []
        out += [x for b in balls for x in (b.mid, b.rad)]
    return out


def test_gram_sums_do_not_depend_on_what_was_computed_before():
    """The B-independent parts of the Gram sums are prepared once per object
    (``harmonic_poly.by_identity``, the phase cache of ``harmonic``): the sums at a damping
    computed after other dampings and another design are bit for bit the ones computed
    with every cache empty."""
    p1, p2 = _port(1.0, 30.0, 0.9), _port(5.0, 45.0, 1.0)
    for cache in (
        harmonic_poly._FACTORS,
        harmonic_poly._NUMERATORS,
        harmonic._NUM_BALLS,
        harmonic._PHASES,
        harmonic._GROUPS,
    ):
        cache.clear()
    cold = _gram_arrays(SampledOperator(p1).gram(0.3))
    op1, op2 = SampledOperator(p1), SampledOperator(p2)
    for b in (0.1, 0.7):
        op1.gram(b)
        op2.gram(b)
    warm = _gram_arrays(op1.gram(0.3))
    assert len(cold) == len(warm) > 0
    assert all(np.array_equal(c, w) for c, w in zip(cold, warm))
    other = _gram_arrays(op1.gram(0.7))  # and a damping's own sums are not another's
    assert not all(np.array_equal(c, o) for c, o in zip(cold, other))


def test_focus_edges_and_grids_are_the_same_cold_and_cached():
    """An operator that has answered before gives the focus edges and the grid (kept per
    operator, read-only) a fresh one gives, and each lightly damped resonance ω_n of the
    port has its halving bands' outer edges ω_n (1 ± 0.15 · 2^−j), j = 0 … 5."""
    port = _port(1.0, 30.0, 0.9)
    op = SampledOperator(port)
    focus_edges(op, 200.0, 900.0)
    theta_grid(op, 600)
    fresh = SampledOperator(port)
    assert np.array_equal(focus_edges(op, 50.0, 700.0), focus_edges(fresh, 50.0, 700.0))
    grid = theta_grid(op, 600)
    assert not grid.flags.writeable and np.array_equal(grid, theta_grid(fresh, 600))
    edges = focus_edges(op, None, None)
    d = np.array([float(c) for c in port.d.coeffs()])[::-1]
    lo, top = op.band
    resonances = [abs(p) for p in np.roots(d) if p.imag > 0 and -p.real < 0.3 * abs(p)]
    assert resonances
    for wn in resonances:
        for j in range(6):
            for side in (1.0, -1.0):
                x = wn * (1.0 + side * 0.15 * 2.0**-j)
                assert not lo < x < top or np.any(edges == x)


def _band_intervals(ops, n: int):
    """Every design's initial band partition (n intervals each): a, b and the owners."""
    parts = []
    for k, op in enumerate(ops):
        e = band_edges(op, n)
        parts.append((e[:-1], e[1:], np.full(e.size - 1, k)))
    return tuple(np.concatenate(x) for x in zip(*parts))


def test_stacked_enclosures_are_each_designs_own(designs):
    ops, dampings = designs
    assert stack_key(ops[0], dampings[0], False) == stack_key(ops[1], dampings[1], False)
    assert stack_key(ops[0], dampings[0], False) != stack_key(ops[6], dampings[6], False)
    assert stack_key(ops[7], dampings[7], False) is None  # not a DOB controller
    a, b, owner = _band_intervals(ops, 96)
    lo, hi = criterion_boxes(ops, dampings, a, b, owner)
    sw = np.array([op.switch_frequency(d) for op, d in zip(ops, dampings)])
    assert np.any(a >= sw[owner]) and np.any(a < sw[owner])  # both forms stacked
    for k, op in enumerate(ops):
        sel = owner == k
        ref_lo, ref_hi = op.criterion_box(a[sel], b[sel], dampings[k])
        assert np.array_equal(np.isfinite(lo[sel]), np.isfinite(ref_lo))
        fin = np.isfinite(ref_lo)
        tol = TOL.stacked_enclosure_rel * np.maximum(np.abs(ref_lo[fin]), dampings[k])
        assert np.all(lo[sel][fin] >= ref_lo[fin] - tol)  # not looser beyond rounding
        assert np.all(lo[sel][fin] - ref_lo[fin] <= tol)
        tol_c = TOL.stacked_enclosure_rel * np.maximum(np.abs(ref_hi), dampings[k])
        assert np.all(np.abs(hi[sel] - ref_hi) <= tol_c)
        if k >= 6:  # a structure of its own: the design's own call
            assert np.array_equal(lo[sel], ref_lo)


def test_stacked_first_harmonic_bounds_are_each_designs_own_bit_for_bit(designs):
    ops, _ = designs
    assert stack_key(ops[0], None, False) == stack_key(ops[5], None, False)
    assert stack_key(ops[0], None, False) != stack_key(ops[6], None, False)
    rng = np.random.default_rng(22)
    for _ in range(3):
        thetas = rng.uniform(0.0, 1.0, len(ops)) * np.array([op.band[1] for op in ops])
        got = first_harmonic_points(ops, list(thetas))
        for op, th, up in zip(ops, thetas, got):
            own = op.first_harmonic(ball(np.array([th]), 0.0), product=False).real_hi[0]
            assert up == own  # the loop's sums stack elementwise: the same operations
            assert op.first_harmonic_float(np.array([th])).real[0] <= up


def test_stacked_enclosures_contain_f_inside_every_interval(designs):
    ops, dampings = designs
    ops, dampings = ops[:6], dampings[:6]
    rng = np.random.default_rng(11)
    a, b, owner = _band_intervals(ops, 64)
    lo, _ = criterion_boxes(ops, dampings, a, b, owner)
    for k, op in enumerate(ops):
        sel = np.flatnonzero(owner == k)
        u = rng.uniform(size=(sel.size, 5))
        theta = (a[sel, None] + u * (b[sel] - a[sel])[:, None]).ravel()
        f = op.criterion_float(theta, dampings[k], op.kappa_float(theta)).reshape(-1, 5)
        # f (the float 2x2 determinant) is 2/d_0 times the criterion phi the boxes bound:
        # compare signs and scale-free, where the enclosure is finite
        fin = np.isfinite(lo[sel])
        d0 = 2.0 * (op.port_values(CBall.exact(theta))[0].mid.real + dampings[k])
        phi = (0.5 * d0 * f.ravel()).reshape(-1, 5)
        tol = TOL.grid_rel * np.maximum(np.abs(phi), dampings[k])
        assert np.all(phi[fin] >= lo[sel][fin, None] - tol[fin])


def _toy(shift: float):
    """g(x) = sin(x) + shift on [0, 6] with its Lipschitz enclosure (|g'| <= 1)."""

    def enclose(a, b):
        c = 0.5 * (a + b)
        v = np.sin(c) + shift
        return v - 0.5 * (b - a) - 1e-12, v + 1e-12

    return enclose


@pytest.mark.parametrize("budget", [200_000, 300])
def test_lockstep_subdivision_is_each_problems_own(budget):
    # proven (min 0.02 > 0), counterexample (min < 0), and a touching minimum that runs
    # into the budget or the width floor
    shifts = [1.02, 0.7, 1.0]
    probs = [(0.0, 6.0, np.linspace(0.0, 6.0, 9 + 2 * i)) for i in range(len(shifts))]
    refs = [
        adaptive_lower_bound(_toy(s), lo, hi, edges=e, max_evaluated=budget)
        for s, (lo, hi, e) in zip(shifts, probs)
    ]

    def enclose(a, b, owner):
        lo, up = np.empty(a.shape), np.empty(a.shape)
        for k, s in enumerate(shifts):
            m = owner == k
            lo[m], up[m] = _toy(s)(a[m], b[m])
        return lo, up

    got = adaptive_lower_bounds(enclose, probs, max_evaluated=budget)
    assert got == refs
    assert {r.status for r in refs} >= {"proven", "counterexample"}


def test_batched_brackets_are_the_per_point_brackets_on_a_random_subset():
    """A seeded random subset of the benchmark grid, the gains ``design`` deploys."""
    rng = random.Random(22)
    grid = [
        (t, w, z)
        for t in np.geomspace(0.2, 5.0, 3)
        for w in np.linspace(20.0, 50.0, 4)
        for z in np.linspace(0.7, 1.1, 3)
    ]
    base = sd.Actuator.symbitron()
    ports = []
    for t, w, z in rng.sample(grid, 10):
        act = sd.Actuator(t * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
        try:
            pd = sd.tune_pd(act, w, z, method="implemented", rate_hz=RATE, q=Q)
        except sd.InfeasibleDesign:
            continue
        ports.append(actuator_port(sd.discretize(act, pd, pd.alpha, Q, RATE), act))
    assert len(ports) >= 5
    got = env_damping_brackets(ports)
    for port, br in zip(ports, got):
        ref = env_damping_bracket(port)
        assert br == ref  # the same search, proofs and witness: identical brackets
        assert br.certified and math.isfinite(br.upper) and br.lower < br.upper


def test_a_failing_design_leaves_the_others_their_brackets(designs, monkeypatch):
    """env_damping_brackets_or_none: one design's certificate raises; the others get the
    brackets they get alone, the failing one None (a map records it as not certified)."""
    ops, _ = designs
    ops = [SampledOperator(op.port) for op in ops[:3]]  # fresh: nothing cached
    bad = ops[1]
    real = SampledOperator.stability

    def stability(self, radius: bool = True):
        if self is bad:
            raise CertificationError("injected: the certificate of this design fails")
        return real(self, radius)

    monkeypatch.setattr(SampledOperator, "stability", stability)
    with pytest.raises(CertificationError):
        env_damping_brackets([op.port for op in ops], operators=ops)
    got = env_damping_brackets_or_none([op.port for op in ops], operators=ops)
    assert got[1] is None
    for k in (0, 2):
        assert got[k] == env_damping_bracket(ops[k].port)
