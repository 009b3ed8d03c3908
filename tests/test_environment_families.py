"""Coupled stability over environment families: every verdict names a member or a band.

Families the zero exclusion could not exclude used to come back "undecided ... near nan
rad/s" although unstable members were there. Now ``coupled_stability`` searches the
members that resonate with −Ĝ_00 in the band (and in the intervals the exclusion left
open) and confirms one with the closed-loop eigenvalues, or names the open band. Checked:

* no statement says "nan"; an "undecided" verdict names a finite open band inside
  [0, π/T], in its statement and in ``open_band``;
* an "unstable" member lies in its family and really is unstable: on the virtual bench
  (:func:`sea_design.bench.simulation.simulate`, a separate simulation of the coupled
  ZOH plant, controller and delays) its oscillation grows, at about the rate its
  spectral radius says.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sea_design import Actuator, DobFilter, tune_pd
from sea_design.bench.coupling import envelope_growth_rate
from sea_design.bench.simulation import simulate
from sea_design.discrete import DiscreteController, discretize
from sea_design.model.plant import Environment
from sea_design.passivity.environments import (
    HUMAN_CONTACT,
    EnvironmentFamily,
    coupled_stability,
)
from sea_design.passivity.sampled import env_damping_bracket
from sea_design.passivity.sampled_operator import SampledOperator
from sea_design.passivity.sampled_port import actuator_port

FREE = Actuator.symbitron(delays=False)
TABLE_I = Actuator.symbitron()

_DESIGNS: dict = {}


def _setup(wd, zd, alpha, rate, act):
    key = (wd, zd, alpha, rate, act is TABLE_I)
    if key not in _DESIGNS:
        des = discretize(act, tune_pd(FREE, wd, zd), alpha, DobFilter(10.0), rate)
        port = actuator_port(des, act)
        op = SampledOperator(port)
        _DESIGNS[key] = (des, port, op, env_damping_bracket(port, operator=op))
    return _DESIGNS[key]


# (design, family): the first five came back "undecided ... near nan rad/s" before
CASES = [
    pytest.param((30.0, 1.0, 0.6485, 1000.0), "m=0:0.002,b=0.2:2,k=0:1e5", id="30Hz-light"),
    pytest.param((30.0, 1.0, 0.6485, 1000.0), "m=0.001:0.01,b=0.05:0.5,k=100:1e4", id="30Hz-soft"),
    pytest.param((30.0, 1.0, 0.6485, 1000.0), "m=0:1,b=0.01:0.1,k=0:10", id="30Hz-undamped"),
    pytest.param((50.0, 0.7, 0.3912, 1000.0), "m=0.01:0.02,b=0.5:0.6,k=0:3000", id="50Hz-narrow"),
    pytest.param((50.0, 0.7, 0.3912, 1000.0), "m=0.1:0.5,b=0.5:1,k=0:1e3", id="50Hz-heavy"),
    pytest.param((20.0, 0.7, 0.6, 2000.0), "m=0:0.002,b=0.2:2,k=0:1e5", id="20Hz-2kHz-light"),
    pytest.param((30.0, 1.0, 0.6485, 1000.0), "human", id="30Hz-human"),
    pytest.param((30.0, 1.0, 0.6485, 1000.0), "m=0.1:0.5,b=0.5:1,k=0:1e3", id="30Hz-stable"),
]


def _family(text):
    if text == "human":
        return HUMAN_CONTACT
    m, b, k = (tuple(float(x) for x in p.split("=")[1].split(":")) for p in text.split(","))
    return EnvironmentFamily(m, b, k, text)


def _bench_growth(des, member, seconds=4.0):
    env = Environment(member["mass"], member["damping"], member["stiffness"], velocity0=1e-4)
    n = int(seconds * des.rate_hz)
    res = simulate(TABLE_I, DiscreteController(des), np.zeros(n), des.rate_hz, env)
    # the linear growth, before the oscillation reaches its (nonlinear) limit cycle
    amp = np.abs(res.tau_spring)
    big = np.nonzero(amp > 0.3 * amp.max())[0]
    t_end = float(res.t[big[0]]) if big.size and res.t[big[0]] > 0.15 else None
    return envelope_growth_rate(res.t, res.tau_spring, 0.02, t_end).rate, res


@pytest.mark.parametrize("spec, fam_text", CASES)
def test_every_verdict_names_a_band_or_a_member(spec, fam_text):
    des, port, op, br = _setup(*spec, TABLE_I)
    fam = _family(fam_text)
    cs = coupled_stability(port, fam, bracket=br, operator=op, actuator=TABLE_I, design=des)
    assert cs.verdict in ("stable", "unstable", "undecided")
    assert "nan" not in cs.statement.lower(), cs.statement
    top = math.pi * des.rate_hz
    if cs.verdict == "undecided":
        lo, hi = cs.details["open_band"]
        assert math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi <= top * (1 + 1e-12)
        assert f"{lo:.4g}" in cs.statement and f"{hi:.4g}" in cs.statement
        assert cs.omega is not None and lo <= cs.omega <= hi
    if cs.verdict == "unstable":
        mb = cs.member
        assert mb is not None
        assert fam.mass[0] <= mb["mass"] <= max(fam.mass[1], 1e-6)
        assert fam.damping[0] <= mb["damping"] <= fam.damping[1]
        assert fam.stiffness[0] <= mb["stiffness"] <= fam.stiffness[1]
        assert mb["spectral_radius"] > 1.0
        # independently: the coupled bench oscillation grows
        sigma, _ = _bench_growth(des, mb)
        expect = math.log(mb["spectral_radius"]) * des.rate_hz
        assert sigma > 0.05 and sigma > 0.3 * expect, (sigma, expect, mb)
    if cs.verdict == "stable":
        assert cs.certified


def test_the_previously_undecided_families_are_now_decided():
    des, port, op, br = _setup(30.0, 1.0, 0.6485, 1000.0, TABLE_I)
    for text in ("m=0:0.002,b=0.2:2,k=0:1e5", "m=0:1,b=0.01:0.1,k=0:10"):
        cs = coupled_stability(
            port, _family(text), bracket=br, operator=op, actuator=TABLE_I, design=des
        )
        assert cs.verdict == "unstable", cs.statement


def test_without_the_actuator_the_open_band_is_named():
    """No closed-loop model to confirm a member: undecided, with the open band."""
    _, port, op, br = _setup(30.0, 1.0, 0.6485, 1000.0, TABLE_I)
    cs = coupled_stability(port, _family("m=0:0.002,b=0.2:2,k=0:1e5"), bracket=br, operator=op)
    assert cs.verdict == "undecided"
    lo, hi = cs.details["open_band"]
    assert math.isfinite(lo) and math.isfinite(hi) and "nan" not in cs.statement
    assert cs.member is not None  # the candidate it could not confirm
