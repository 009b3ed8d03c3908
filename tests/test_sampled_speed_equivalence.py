"""The fast sampled-data certificate gives the verdicts and b* brackets of the reference code.

The reference is the certificate as it was before the speed work (issue 22): the eight
modules of the enclosure (``sampled*.py``, ``harmonic*.py``, ``numerics/balls.py``,
``numerics/interval.py``) read from git at :data:`REF` into a copy of the package
(``sea_design_ref``), imported next to ``sea_design`` in the same process. Every value
compared is computed here, at run time, by both.

* verdicts (passive, certified, witness kind) identical, at B = 0 and at dampings on
  both sides of b* (the band proof and its counterexamples);
* witness bounds equal or tighter (a rigorous upper bound < 0: smaller is tighter) at the
  same frequency; since the band's first partition is coarser, another interval may fail
  first and give the witness elsewhere: then both bounds negative (both proofs);
* b* brackets: both certified alike, and, both being proofs, they intersect (each
  contains b*); each end within :data:`ESTIMATE_REL` of the other's. (Until the b* search
  took its float estimates from the split criterion of ``sampled_estimate``, the new
  bracket was inside the old one. The estimates now differ by rounding, ~1e-10, and by
  the search's path: since its regula falsi runs on the frequencies negative at its lower
  end, it takes other steps and stops elsewhere inside its tolerance, ``SEARCH_REL`` where
  the local grid does not bracket the sign change; the brackets, placed around the
  estimates, move with them.)
"""

from __future__ import annotations

import math
import random
import shutil
import subprocess

import pytest
from reference_certificate import REF, ROOT, reference_package

import sea_design as sd
from sea_design.passivity.sampled import check_sampled, env_damping_bracket
from sea_design.passivity.sampled_damping import SEARCH_REL
from sea_design.passivity.sampled_port import actuator_port, virtual_wall_port

#: Relative agreement of the bracket ends: the two b* searches' stopping tolerance (two
#: searches of one root, each stopped within it of the root).
ESTIMATE_REL = SEARCH_REL


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("the reference implementation is read from git (no git checkout here)")
    probe = subprocess.run(
        ["git", "-C", str(ROOT), "cat-file", "-e", f"{REF}^{{commit}}"], capture_output=True
    )
    if probe.returncode != 0:
        pytest.skip(f"reference commit {REF[:10]} not in this clone")
    return reference_package(tmp_path_factory.mktemp("ref"))


def _design(wd: float, zd: float, delays: bool, rate: float):
    act = sd.Actuator.symbitron()
    act = act if delays else act.without_delays()
    free = act.without_delays()
    pd = sd.tune_pd(free, wd, zd)
    alpha = sd.alpha_max(free, pd, 10.0).alpha
    return sd.discretize(act, pd, alpha, sd.DobFilter(10.0), rate), act


def _cases(n: int, seed: int):
    rng = random.Random(seed)
    out = [(30.0, 1.0, True, 1000.0), (30.0, 1.0, False, 1000.0)]
    while len(out) < n:
        out.append(
            (
                rng.choice([20.0, 30.0, 40.0, 50.0]),
                rng.choice([0.7, 0.9, 1.1, 1.3]),
                rng.random() < 0.5,
                rng.choice([1000.0, 2000.0]),
            )
        )
    return out[:n]


def _same_verdict(new, old) -> None:
    assert new.passive == old.passive
    assert new.certified == old.certified
    assert new.stable == old.stable
    assert (new.witness is None) == (old.witness is None)
    if new.witness is not None:
        assert new.witness.kind == old.witness.kind
        assert new.witness.harmonic == old.witness.harmonic
        if new.witness.omega == pytest.approx(old.witness.omega, rel=1e-9):
            # a rigorous upper bound of a negative quantity: equal or tighter (smaller)
            assert new.witness.bound <= old.witness.bound + 1e-9 * abs(old.witness.bound)
        else:  # the band's partition is coarser now: another interval fails first, and
            # its centre is the witness; both are proofs (negative upper bounds)
            assert new.witness.kind == "aliased"
            assert new.witness.bound < 0 and old.witness.bound < 0
    assert new.min_re == old.min_re
    assert new.omega_worst == old.omega_worst


def _agree(new, old) -> None:
    assert new.certified == old.certified
    if new.certified:  # two proofs: each bracket contains b*, so they intersect
        assert max(new.lower, old.lower) < min(new.upper, old.upper)
    assert new.lower == pytest.approx(old.lower, rel=ESTIMATE_REL)
    assert new.upper == pytest.approx(old.upper, rel=ESTIMATE_REL)
    assert new.lower < new.upper
    assert new.first_harmonic == pytest.approx(old.first_harmonic, rel=1e-9)


def _compare(ref, wd, zd, delays, rate) -> None:
    _, rp = ref
    design, act = _design(wd, zd, delays, rate)
    _compare_ports(ref, actuator_port(design, act), rp.actuator_port(design, act))


def _compare_ports(ref, port, rport) -> None:
    rs, _ = ref
    _same_verdict(check_sampled(port, 0.0), rs.check_sampled(rport, 0.0))
    br, rbr = env_damping_bracket(port), rs.env_damping_bracket(rport)
    _agree(br, rbr)
    if not math.isfinite(rbr.upper):
        return
    # the band proof: proven passive above b*, a counterexample or witness below
    for b in (1.02 * rbr.upper, 0.5 * (rbr.lower + rbr.first_harmonic) or 0.9 * rbr.lower):
        _same_verdict(check_sampled(port, b), rs.check_sampled(rport, b))


def test_deployed_design_matches_reference(ref):
    """The Table I deployed design (implemented tuning, 1 kHz, measured delays)."""
    rs, rp = ref
    act = sd.Actuator.symbitron()
    d = sd.tune_pd(act, 30.0, 1.0, method="implemented", rate_hz=1000.0)
    des = sd.discretize(act, d, d.alpha, sd.DobFilter(10.0), 1000.0)
    for prec in ("double", "float"):
        port, rport = actuator_port(des, act, prec), rp.actuator_port(des, act, prec)
        _same_verdict(check_sampled(port, 0.0), rs.check_sampled(rport, 0.0))
        _agree(env_damping_bracket(port), rs.env_damping_bracket(rport))


@pytest.mark.parametrize("case", _cases(3, seed=22))
def test_designs_match_reference(ref, case):
    _compare(ref, *case)


@pytest.mark.slow
@pytest.mark.parametrize("case", _cases(20, seed=2022)[2:])
def test_random_designs_match_reference(ref, case):
    """A seeded random set: Table I conditions, with and without delays, 1 and 2 kHz."""
    _compare(ref, *case)


@pytest.mark.parametrize("ti, to, rate", [(0.7e-3, 1.1e-3, 1000.0), (0.25e-3, 0.4e-3, 2000.0)])
def test_fractional_delays_match_reference(ref, ti, to, rate):
    """Delays that are not whole samples: the harmonic sums' phases φ differ (the E_φ
    kernels are batched per phase)."""
    _, rp = ref
    base = sd.Actuator.symbitron()
    act = sd.Actuator(base.jm, base.bm, base.k, ti, to)
    free = act.without_delays()
    pd = sd.tune_pd(free, 30.0, 1.0)
    design = sd.discretize(act, pd, sd.alpha_max(free, pd, 10.0).alpha, sd.DobFilter(10.0), rate)
    _compare_ports(ref, actuator_port(design, act), rp.actuator_port(design, act))


def test_virtual_wall_matches_reference(ref):
    """Colgate's virtual wall: no self-measured product form, a position sampler."""
    _, rp = ref
    kw = {"mass": 0.5, "device_damping": 0.1}
    _compare_ports(
        ref,
        virtual_wall_port(3000.0, 2.0, 1000.0, **kw),
        rp.virtual_wall_port(3000.0, 2.0, 1000.0, **kw),
    )
