"""The delay margin of the implemented loop is certified at every rate (1, 2 and 4 kHz).

``delay_margin_sampled`` bisects on rigorous verdicts (``check_sampled``); the float
pre-screen only proposes where to look. Checked here:

* the margin is ``certified``, both ends re-proven with ``check_sampled`` (passive at
  ``lower``, not passive at ``upper``) and ``upper − lower ≤ rel·upper``;
* an independent reference, computed a different way, agrees that the margin lies in
  the bracket within its own resolution: the truncated lifted operator
  M_K(θ) = Ĝ + Ĝ* + 2B built entry by entry in numpy (plant, hold and delays from their
  formulas, κ from the controller realization read off its step and the step-response
  modified z-transform), its smallest eigenvalue on a dense θ grid with local
  refinement, plus the closed-loop poles of that realization; the first loss of
  passivity bisected over the delay;
* a pre-screen that lies (always "passive" or always "not passive") changes the work,
  never the proven bracket.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sea_design import Actuator, DobFilter, tune_pd
from sea_design.discrete import discretize
from sea_design.model.sampled import controller_state_space, zoh_plant
from sea_design.passivity import implemented
from sea_design.passivity.implemented import delay_margin_sampled
from sea_design.passivity.sampled import check_sampled
from sea_design.passivity.sampled_port import actuator_port

FREE = Actuator.symbitron(delays=False)
TABLE_I = Actuator.symbitron()
B = 0.5  # the contact damping of the deployed certificate
REL = 2e-3  # delay_margin_sampled's default bracket width


def _design(act, wd, zd, alpha, rate):
    return discretize(act, tune_pd(FREE, wd, zd), alpha, DobFilter(10.0), rate)


# -- the independent reference ------------------------------------------------------------


def _kappa(design, act, td, theta):
    ss = controller_state_space(design)
    ky = -ss.response(theta, design.rate_hz)[:, 0, 1]
    pd = zoh_plant(act, design.rate_hz, td).response(theta, design.rate_hz)
    return ky / (1 + pd * ky)


def _stable(design, act, td) -> bool:
    """Closed-loop poles (port locked) of the controller realization on the ZOH plant."""
    pz = zoh_plant(act, design.rate_hz, td)
    n = max(len(pz.num), len(pz.den)) - 1
    num = np.pad(np.asarray(pz.num), (0, n + 1 - len(pz.num))) / pz.den[0]
    den = np.pad(np.asarray(pz.den), (0, n + 1 - len(pz.den))) / pz.den[0]
    assert abs(num[0]) < 1e-12  # the sampled plant is strictly proper
    # controllable canonical form in z^-1: w = u - sum d_i w[-i], y = sum n_i w[-i]
    ap = np.zeros((n, n))
    ap[0] = -den[1:]
    ap[1:, :-1] = np.eye(n - 1)
    bp = np.zeros((n, 1))
    bp[0, 0] = 1.0
    cp = num[1:][None, :]
    ss = controller_state_space(design)
    ac, bc, cc, dc = ss.a, ss.b[:, 1:2], ss.c[0:1], ss.d[0, 1]
    top = np.hstack([ap + dc * bp @ cp, bp @ cc])
    bot = np.hstack([bc @ cp, ac])
    return bool(np.max(np.abs(np.linalg.eigvals(np.vstack([top, bot])))) < 1.0)


def _lambda_min(design, act, td, theta, b, k_max=12):
    """Smallest eigenvalue of M_K(θ) on the harmonics |k| ≤ k_max, per θ (entry by entry)."""
    t = 1.0 / design.rate_hz
    k = np.arange(-k_max, k_max + 1)
    w = theta[:, None] + k[None, :] * (2 * math.pi / t)
    s = 1j * w
    d = act.jm * s * s + act.bm * s + act.k
    zp, p = act.k * (act.jm * s + act.bm) / d, act.k / d
    x = w * t
    hold = np.where(x == 0, t, (1 - np.exp(-1j * x)) / (1j * np.where(x == 0, 1.0, w)))
    a = p * hold
    bb = zp * np.exp(-1j * w * td) / t  # all of the delay on the output side
    kap = _kappa(design, act, td, theta)
    g = zp[:, :, None] * np.eye(k.size) - kap[:, None, None] * a[:, :, None] * bb[:, None, :]
    m = g + np.conj(np.transpose(g, (0, 2, 1))) + 2 * b * np.eye(k.size)
    return np.linalg.eigvalsh(m)[:, 0]


def _passive_ref(design, act, td, b) -> bool:
    if not _stable(design, act, td):
        return False
    top = math.pi * design.rate_hz
    th = np.unique(np.concatenate([np.geomspace(1e-3 * top, top, 1500), [0.0]]))
    lam = _lambda_min(design, act, td, th, b)
    i = int(np.argmin(lam))
    loc = np.linspace(th[max(i - 1, 0)], th[min(i + 1, th.size - 1)], 81)
    return bool(min(lam.min(), _lambda_min(design, act, td, loc, b).min()) >= 0.0)


def _reference_margin(design, act, lo, hi, b, res):
    """The first loss of passivity of the reference, bisected in [lo, hi] (lo passive,
    hi not) to the relative resolution ``res``."""
    assert _passive_ref(design, act, lo, b), "reference: not passive at the start"
    assert not _passive_ref(design, act, hi, b), "reference: passive at the end"
    while hi - lo > res * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _passive_ref(design, act, mid, b) else (lo, mid)
    return lo, hi


# -- the cases --------------------------------------------------------------------------

SLOW = pytest.mark.slow  # the fast tier keeps the paper's case (Table I delays, 1 kHz)
CASES = [
    # the issue's example: 50 Hz, zd 0.7, alpha 0, delay-free plant (the rate varies)
    pytest.param(FREE, 50.0, 0.7, 0.0, 4000.0, id="50Hz-alpha0-4kHz", marks=SLOW),
    pytest.param(FREE, 50.0, 0.7, 0.0, 2000.0, id="50Hz-alpha0-2kHz", marks=SLOW),
    pytest.param(FREE, 50.0, 0.7, 0.0, 1000.0, id="50Hz-alpha0-1kHz", marks=SLOW),
    pytest.param(FREE, 30.0, 1.0, 0.6, 4000.0, id="30Hz-alpha0.6-4kHz", marks=SLOW),
    pytest.param(FREE, 30.0, 1.0, 0.6, 2000.0, id="30Hz-alpha0.6-2kHz", marks=SLOW),
    pytest.param(TABLE_I, 30.0, 1.0, 0.6485, 1000.0, id="tableI-delays-1kHz"),
    pytest.param(TABLE_I, 20.0, 0.7, 0.6, 2000.0, id="tableI-20Hz-delays-2kHz", marks=SLOW),
]


@pytest.mark.parametrize("act, wd, zd, alpha, rate", CASES)
def test_margin_is_certified_and_agrees_with_the_lifted_reference(act, wd, zd, alpha, rate):
    des = _design(act, wd, zd, alpha, rate)
    port = actuator_port(des, act)
    mg = delay_margin_sampled(port, B)
    assert mg.certified, mg.note
    assert mg.lower is not None and mg.upper is not None, mg.note
    assert 0.0 < mg.lower < mg.upper
    assert mg.upper - mg.lower <= REL * mg.upper * (1 + 1e-12), mg.note
    # both ends re-proven
    c_lo = check_sampled(port.with_delay(mg.lower), B)
    c_hi = check_sampled(port.with_delay(mg.upper), B)
    assert c_lo.passive and c_lo.certified, c_lo.statement
    assert (not c_hi.passive) and c_hi.certified, c_hi.statement
    # the independent reference: its margin lies in the bracket within its resolution
    res = 1e-3
    r_lo, r_hi = _reference_margin(des, act, 0.9 * mg.lower, 1.1 * mg.upper, B, res)
    assert r_hi >= mg.lower * (1 - res), (r_lo, r_hi, mg)
    assert r_lo <= mg.upper * (1 + res), (r_lo, r_hi, mg)
    # and passive (reference) at the T/2 grid below the margin
    step = 0.5 / rate
    for td in np.arange(0.0, mg.lower, step):
        assert _passive_ref(des, act, float(td), B), td


def test_the_issue_example_is_no_longer_understated():
    """4 kHz, 50 Hz, zd 0.7, alpha 0, delay-free: was [2.2416, 2.2545] ms uncertified; the
    rigorous check is passive at 2.29 ms and not passive at 2.30 ms."""
    port = actuator_port(_design(FREE, 50.0, 0.7, 0.0, 4000.0), FREE)
    mg = delay_margin_sampled(port, B)
    assert mg.certified
    assert 2.28e-3 < mg.lower < 2.30e-3 and mg.upper < 2.30e-3


@pytest.mark.parametrize("lie", [True, False], ids=["always-passive", "never-passive"])
def test_a_lying_prescreen_changes_the_work_not_the_bracket(monkeypatch, lie):
    port = actuator_port(_design(FREE, 50.0, 0.7, 0.0, 1000.0), FREE)
    honest = delay_margin_sampled(port, B)
    monkeypatch.setattr(implemented, "_passive_float", lambda op, b: lie)
    mg = delay_margin_sampled(port, B)
    assert mg.certified, mg.note
    assert mg.lower is not None and mg.upper is not None
    # both are proven brackets of the same (locally unique) loss: they overlap
    assert mg.lower < honest.upper and honest.lower < mg.upper
    assert mg.upper - mg.lower <= REL * mg.upper * (1 + 1e-12)


def test_no_damping_and_no_margin():
    port = actuator_port(_design(FREE, 50.0, 0.7, 0.0, 2000.0), FREE)
    mg = delay_margin_sampled(port, 0.0)
    assert mg.lower is None and mg.upper == 0.0 and mg.certified
