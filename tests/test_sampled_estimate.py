"""The b* search's float criterion on a grid: explicit aliases plus a rescaled remainder.

References, each computed another way:

* a direct alias sum: the Gram sums over |k| ≤ 20,000 term by term, each sum's rest
  from its fitted asymptote C/ω_k² summed exactly by the trigamma function;
* the closed forms at each damping (``SampledOperator.criterion_float``: partial fractions
  of R_B afresh for every B), to their own accuracy: their float partial fractions lose
  digits (4.5e-7 of f at j_m/b_m = 5, B = 3e-3, where the split form is within 7e-9 of
  the direct sum).

The split form must agree with them where it is used, and must hand every damping it
cannot serve to the closed forms unchanged.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from tolerances import TOL

import sea_design as sd
from sea_design.passivity.sampled_band import theta_grid
from sea_design.passivity.sampled_estimate import TAIL_TOL, CriterionGrid
from sea_design.passivity.sampled_operator import SampledOperator
from sea_design.passivity.sampled_port import actuator_port, virtual_wall_port

Q = sd.DobFilter(10.0)


def _sea(jm_bm: float, wd: float, zd: float, rate: float = 1000.0) -> SampledOperator:
    base = sd.Actuator.symbitron()
    act = sd.Actuator(jm_bm * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
    free = act.without_delays()
    pd = sd.tune_pd(free, wd, zd)
    alpha = sd.alpha_max(free, pd, Q.cutoff_hz).alpha
    return SampledOperator(actuator_port(sd.discretize(act, pd, alpha, Q, rate), act))


CASES = {
    "sea jm/bm 0.2": lambda: _sea(0.2, 30.0, 0.9),
    "sea jm/bm 1": lambda: _sea(1.0, 45.0, 1.1),
    "sea jm/bm 5": lambda: _sea(5.0, 20.0, 0.7),
    "sea 2 kHz": lambda: _sea(1.0, 30.0, 1.0, rate=2000.0),
    # Re Z_p = 0 at every alias (a lossless device): the remainder scales exactly as 1/B
    "virtual wall": lambda: SampledOperator(virtual_wall_port(2000.0, 1.0, 1000.0)),
}


def _direct(op: SampledOperator, theta: float, kap: complex, b: float, n: int = 20_000):
    """f(θ; B) from the alias sums term by term (|k| ≤ n), each sum's rest beyond ±n from
    its asymptote C/ω_k² (fitted to the last term; an overestimate, negligible, for the
    terms that decay faster) summed exactly: Σ_{m > n} 1/(θ ± m ω_s)² = ψ'(n + 1 ± θ/ω_s)/ω_s²."""
    p, t = op.port, op.t
    ws = 2.0 * np.pi / t
    om = theta + ws * np.arange(-n, n + 1)
    s = 1j * om
    d = op.poly_float(p.d, s)
    zp = op.poly_float(p.n_z, s) / d
    safe = np.where(om == 0.0, 1.0, om)
    a = (
        op.poly_float(p.n_p, s)
        / d
        * np.where(om == 0.0, t, (1.0 - np.exp(-1j * om * t)) / (1j * safe))
    )
    bb = op.poly_float(p.n_m, s) / op.poly_float(p.d_y, s) * np.exp(-1j * om * p.total_delay) / t
    den = 2.0 * (zp.real + b)
    rests = [float(mpmath.psi(1, n + 1 + sign * theta / ws)) / ws**2 for sign in (-1.0, 1.0)]
    sums = []
    for terms in (np.abs(a) ** 2 / den, np.abs(bb) ** 2 / den, np.conj(a * bb) / den):
        sums.append(
            np.sum(terms)
            + terms[0] * om[0] ** 2 * rests[0]  # the aliases below −n
            + terms[-1] * om[-1] ** 2 * rests[1]
        )
    gaa, gbb, gab = sums
    return abs(1.0 - kap * np.conj(gab)) ** 2 - abs(kap) ** 2 * gaa.real * gbb.real


@pytest.mark.parametrize("reference", [None, 0.9e-3, 3.0])
@pytest.mark.parametrize("name", sorted(CASES))
def test_split_form_matches_a_direct_alias_sum_and_the_closed_forms(name, reference):
    """``reference``: B_0 from another grid's closed forms at that damping (as the b*
    search's local grid reuses its band grid's), else the first damping asked (1e-3):
    a reference above twice it is not used (its remainder would be rescaled 3000-fold)."""
    op = CASES[name]()
    theta = theta_grid(op, 600)
    kap = op.kappa_float(theta)
    ref_gs = None
    if reference is not None:
        other = CriterionGrid(op, theta[::7], kap[::7], 1e-3)
        other(reference)
        ref_gs = other.reference
        assert ref_gs is not None and ref_gs.damping == reference
    grid = CriterionGrid(op, theta, kap, 1e-3, reference=ref_gs)
    assert grid.order > 0
    picks = np.unique(np.linspace(1, theta.size - 1, 5).astype(int))
    for b in np.geomspace(1e-3, 10.0, 9):
        assert grid.rescaled(b), (name, b)  # the split form is what is compared
        gs = op.gram_float(b)
        ref = op.criterion_float(theta, b, kap, gs)
        est = grid(b)
        # f is the difference of |1 − κ ḡ_ab|² and |κ|² g_aa g_bb: rounding is relative to
        # them (near θ = 0 of the wall, whose sensor integrates, both are ~1e10 and f ~ 1)
        term = np.abs(kap) ** 2 * gs.aa.values(theta).real * gs.bb.values(theta).real
        scale = np.maximum(np.abs(ref), np.abs(term))
        for i in picks:
            direct = _direct(op, float(theta[i]), complex(kap[i]), float(b))
            assert abs(est[i] - direct) <= TOL.alias_split_rel * scale[i], (name, b, i)
        assert np.all(np.abs(est - ref) <= TOL.alias_closed_rel * scale), (name, b)
    assert grid.reference is not None
    assert grid.reference.damping == (0.9e-3 if reference == 0.9e-3 else 1e-3)


def test_a_damping_below_the_tail_bound_is_the_closed_form_bit_for_bit():
    op = _sea(0.2, 30.0, 0.9)
    theta = theta_grid(op, 600)
    kap = op.kappa_float(theta)
    grid = CriterionGrid(op, theta, kap, 1e-3)
    tiny = 0.5 * grid.decay / TAIL_TOL
    assert not grid.rescaled(tiny)
    assert np.array_equal(grid(tiny), op.criterion_float(theta, tiny, kap))
    assert grid.rescaled(1.0)  # larger dampings on the same grid still split


def test_a_port_whose_re_zp_does_not_decay_uses_the_closed_forms():
    # the device's own damping: Re Z_p = 0.5 at every alias, never below TAIL_TOL * B
    op = SampledOperator(virtual_wall_port(2000.0, 1.0, 1000.0, device_damping=0.5))
    theta = theta_grid(op, 600)
    kap = op.kappa_float(theta)
    grid = CriterionGrid(op, theta, kap, 1e-3)
    for b in (1e-3, 0.1, 10.0):
        assert not grid.rescaled(b)
        assert np.array_equal(grid(b), op.criterion_float(theta, b, kap))
