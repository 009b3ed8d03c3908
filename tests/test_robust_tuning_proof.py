"""The robust implemented tuning proven over the box (issue 23), against SampledLoop.

References: :class:`sea_design.model.sampled.SampledLoop` (the exact ZOH state-space
discretization of each plant with its delays, the controller's realization) at plants
drawn from the box — a different computation from the alias sums and Taylor models of
the proof.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from tolerances import TOL

import sea_design as sd
from sea_design.discrete.design import discretize
from sea_design.model.sampled import SampledLoop, controller_state_space, zoh_plant
from sea_design.passivity.robust_box import UncertaintyBox
from sea_design.passivity.sampled_box import BoxKernel, Cells
from sea_design.passivity.sampled_port import dob_controller
from sea_design.tuning.robust_proof import prove_tuning

ACT = sd.Actuator.symbitron()
FRAC = ACT.ti / ACT.total_delay
SMALL = {"jm": 0.02, "bm": 0.05, "k": 0.03}
SMALL_DELAY = (2.9e-3, 3.1e-3)
BAND = 0.10


def _loop(design, jm, bm, k, td) -> SampledLoop:
    a = sd.Actuator(jm, bm, k, td * FRAC, td * (1 - FRAC), 225.0)
    rate = design.rate_hz
    return SampledLoop(
        rate, zoh_plant(a, rate, a.ti), zoh_plant(a, rate, a.total_delay),
        controller_state_space(design),
    )  # fmt: skip


def _draw(box: UncertaintyBox, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.array([box.jm[0], box.bm[0], box.k[0], box.delay[0]])
    hi = np.array([box.jm[1], box.bm[1], box.k[1], box.delay[1]])
    return lo + (hi - lo) * rng.uniform(size=(n, 4))


@pytest.fixture(scope="module")
def robust():
    pd = sd.tune_pd(
        ACT, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.6, q=sd.DobFilter(10.0),
        uncertainty=SMALL, delay_s=SMALL_DELAY, bandwidth_band=BAND,
    )  # fmt: skip
    design = discretize(ACT, sd.PDGains(pd.kp, pd.kd), 0.6, sd.DobFilter(10.0), 1000.0)
    return pd, design


def test_transfer_enclosure_matches_the_state_space_loop(robust):
    _, design = robust
    ker = BoxKernel(dob_controller(design), 1000.0)
    th = 2 * math.pi * np.array([0.5, 5.0, 20.0, 27.0, 30.0, 33.0, 60.0, 250.0, 499.0])
    for jm, bm, k, td in _draw(UncertaintyBox.from_spec(ACT, {**SMALL, "delay": SMALL_DELAY}),
                               5, seed=11):  # fmt: skip
        n = th.size
        lo = np.array([th, *(np.full(n, x) for x in (jm, bm, k, td))])
        cb = ker.transfer_bounds(Cells(lo, lo.copy(), np.ones_like(lo)), FRAC, 0.0, "above")
        loop = _loop(design, jm, bm, k, td)
        ref = np.abs(loop.torque_response(th)) ** 2 / abs(loop.torque_response(1e-9)) ** 2
        slack = TOL.box_transfer_rel * np.maximum(ref, 1e-2)
        assert np.all(cb.lower <= ref + slack) and np.all(cb.centre_upper >= ref - slack)
        assert np.all(cb.centre_upper - cb.lower < slack)


def test_proven_tuning_holds_on_plants_drawn_from_the_box(robust):
    pd, design = robust
    rec = pd.robust
    assert rec.proof is not None and rec.proof.proven, rec.guarantee
    assert "proven for every plant" in rec.guarantee
    box = rec.box
    limit = rec.peak_target_db + rec.peak_tol_db
    for jm, bm, k, td in _draw(box, 40, seed=12):
        loop = _loop(design, jm, bm, k, td)
        assert loop.spectral_radius() < 1.0
        assert abs(loop.bandwidth_hz() / 30.0 - 1.0) <= BAND
        assert loop.peak_db() <= limit


def test_the_nominal_gains_are_not_proven_for_the_issues_box():
    """The nominal implemented gains miss ±5 % over ±10/30/5 % and 2.8-3.2 ms: the proof must
    not hold, and where it names a plant, that plant's own loop shows the failure."""
    pd = sd.tune_pd(
        ACT, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.6, q=sd.DobFilter(10.0)
    )
    design = discretize(ACT, sd.PDGains(pd.kp, pd.kd), 0.6, sd.DobFilter(10.0), 1000.0)
    box = UncertaintyBox.from_spec(
        ACT, {"jm": 0.10, "bm": 0.30, "k": 0.05, "delay": (2.8e-3, 3.2e-3)}
    )
    limit = pd.peak_db + 0.1
    proof = prove_tuning(design, box, FRAC, 30.0, 0.05, limit)
    assert not proof.proven
    c = proof.counterexample
    assert proof.status == "refuted" and c is not None
    loop = _loop(design, c.jm, c.bm, c.k, c.delay_s)
    if proof.failed == "bandwidth low":
        assert loop.bandwidth_hz() < 30.0 * 0.95
    elif proof.failed == "bandwidth high":
        w = 2 * math.pi * 30.0 * 1.05
        ratio = abs(loop.torque_response(w)) ** 2 / abs(loop.torque_response(1e-9)) ** 2
        assert ratio >= 0.5
    else:
        assert proof.failed == "peak" and loop.peak_db() > limit
