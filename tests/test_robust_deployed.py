"""The deployed controller certified over a box of plants and a delay interval, against references.

The box certificate (:mod:`sea_design.passivity.sampled_box`,
:mod:`~sea_design.passivity.robust_sampled`,
:mod:`~sea_design.passivity.deployed_robust`) bounds the sampled-data criterion φ
with Taylor models in (θ, j_m, b_m, k, T_d), truncated alias sums and analytic
tail bounds. Its references here are computed another way:

* the per-plant certificate (:mod:`sea_design.passivity.sampled`,
  :class:`~sea_design.passivity.sampled_operator.SampledOperator`): the alias
  sums in closed form from exact polynomials, one plant and one delay at a time;
* an exact sub-sample simulation written here (the plant and a mass–spring–damper
  environment discretized with ``expm``, the fractional delay split into two
  hold intervals per sample) driven by the exported C compiled with ``cc``.

Claims checked (the issue of the robust deployed certificate):

* on thin cells the box kernel's enclosure overlaps the closed form's and agrees
  with it to ``TOL.box_kernel_rel``; on wide cells its lower bound is below the
  closed-form value at every plant, delay and frequency sampled inside;
* the alias tail bounds are honest: 8 and 96 aliases enclose the same number;
* Table I ±10 % j_m, ±30 % b_m, ±5 % k, T_d ∈ [2.8, 3.2] ms: the robust b* is
  certified, above the b* of every one of 2,040 sampled plants (corners, edges,
  faces, interior), and within 2 % of the largest of them; its witness is one of
  the box's plants, whose own certificate gives the robust lower end;
* in time, against the witness plant: an environment tuned to the witness
  frequency with 0.97 × the robust b* oscillates with a growing envelope, with
  1.1 × the robust b* it decays;
* the robust delay margin: its upper plant is not passive at its delay, and
  plants of the box at delays up to its lower end are.
"""

from __future__ import annotations

import ctypes
import itertools
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from c_controller import CController, probe_source
from scipy.linalg import expm
from test_sampled_passivity import _hold, _kappa_ref, _plant
from tolerances import TOL

from sea_design import Actuator
from sea_design.bench.coupling import envelope_growth_rate
from sea_design.bench.simulation import Environment, simulate
from sea_design.discrete import DiscreteController
from sea_design.export import design_export, render_export, write_export
from sea_design.numerics.balls import ball
from sea_design.passivity.deployed_robust import robust_delay_margin, robust_env_damping
from sea_design.passivity.robust_box import UncertaintyBox
from sea_design.passivity.sampled import check_sampled, env_damping_bracket
from sea_design.passivity.sampled_box import BoxKernel, Cells
from sea_design.passivity.sampled_operator import SampledOperator
from sea_design.passivity.sampled_port import actuator_port, dob_controller

try:
    from c_build import CompilerNotFound, compile_shared, find_cc
except ImportError:  # pragma: no cover - the shared helper is part of the suite
    pytest.skip("tests/c_build.py missing", allow_module_level=True)

TABLE_I = Actuator.symbitron()
RATE = 1000.0
T = 1.0 / RATE
TOP = math.pi * RATE  # π/T, rad/s
#: The deployed controller: the default of ``sea-design design`` (Table I, 30 Hz, ζ_d = 1,
#: 10 Hz Butterworth DOB, 1 kHz, implemented tuning).
BUNDLE = design_export(TABLE_I, 30.0, 1.0, 10.0, rate_hz=RATE, method="implemented")
DES = BUNDLE.design
ISSUE_BOX = {"jm": 0.10, "bm": 0.30, "k": 0.05, "delay": (0.0028, 0.0032)}
SMALL_BOX = {"jm": 0.02, "bm": 0.05, "k": 0.03, "delay": (0.0029, 0.0031)}


def _plant_actuator(jm: float, bm: float, k: float, delay_s: float) -> Actuator:
    return Actuator(jm, bm, k, 0.0, delay_s, TABLE_I.tau_max)


def _closed_form(jm, bm, k, delay_s, theta, damping) -> tuple[np.ndarray, np.ndarray]:
    """The per-plant closed-form enclosure [lo, hi] of φ at the points ``theta``.

    The rational forms are used above the operator's switch frequency (as its band
    proof does); both forms are enclosures.
    """
    op = SampledOperator(actuator_port(DES, _plant_actuator(jm, bm, k, delay_s)))
    theta = np.asarray(theta, dtype=float)
    lo, hi = np.empty(theta.size), np.empty(theta.size)
    high = theta >= op.switch_frequency(damping)
    for sel, h in ((~high, False), (high, True)):
        if np.any(sel):
            f = op.criterion(ball(theta[sel], 0.0), damping, high=h)
            lo[sel], hi[sel] = f.real_lo, f.real_hi
    return lo, hi


def _cells(theta_lo, theta_hi, jm, bm, k, delay_s) -> Cells:
    """Cells with the θ intervals given and the plant and delay intervals (lo, hi) given."""
    n = np.asarray(theta_lo).size
    lo = np.array([theta_lo, *[np.full(n, v[0]) for v in (jm, bm, k, delay_s)]], dtype=float)
    hi = np.array([theta_hi, *[np.full(n, v[1]) for v in (jm, bm, k, delay_s)]], dtype=float)
    return Cells(lo, hi, np.maximum(hi - lo, 1.0))


def _seeded_plants(n: int, seed: int) -> list[tuple[float, float, float, float]]:
    """Plants in and around Table I (±15 % j_m, ±40 % b_m, ±8 % k) and delays 2.8–3.2 ms."""
    rng = np.random.default_rng(seed)
    out = [(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, TABLE_I.total_delay)]
    for _ in range(n - 1):
        out.append(
            (
                TABLE_I.jm * (1 + rng.uniform(-0.15, 0.15)),
                TABLE_I.bm * (1 + rng.uniform(-0.40, 0.40)),
                TABLE_I.k * (1 + rng.uniform(-0.08, 0.08)),
                rng.uniform(2.8e-3, 3.2e-3),
            )
        )
    return out


#: θ points: 0, a geometric sweep of the band, and a dense patch around the critical
#: frequencies of the deployed loop (420–520 rad/s, where φ comes nearest to 0 near b*).
THETA = np.unique(
    np.concatenate([[0.0, TOP], np.geomspace(0.5, TOP, 48), np.linspace(420.0, 520.0, 21)])
)
#: Dampings: below the robust b* (φ < 0 near the critical frequency), at it, well above.
DAMPINGS = (0.3, 0.57, 2.0)


@pytest.fixture(scope="module")
def kernel() -> BoxKernel:
    return BoxKernel(dob_controller(DES), RATE)


def _scale(phi: np.ndarray, damping: float) -> np.ndarray:
    """What a relative agreement of φ is measured against: max(|φ|, B) (φ crosses 0)."""
    return np.maximum(np.abs(phi), damping)


@pytest.mark.parametrize("plant", _seeded_plants(6, seed=20261223))
def test_thin_cells_enclose_the_closed_form(kernel, plant):
    jm, bm, k, td = plant
    for b in DAMPINGS:
        c_lo, c_hi = _closed_form(jm, bm, k, td, THETA, b)
        pt = [(v, v) for v in plant]
        cb = kernel.evaluate(_cells(THETA, THETA, *pt), b)
        assert np.all(np.isfinite(cb.lower)) and np.all(cb.den_excluded)
        # both are rigorous enclosures of the same φ(θ): they must intersect
        assert np.all(cb.lower <= c_hi), (b, THETA[cb.lower > c_hi])
        assert np.all(cb.centre_upper >= c_lo), (b, THETA[cb.centre_upper < c_lo])
        mid = 0.5 * (c_lo + c_hi)
        sc = _scale(mid, b)
        assert np.all(np.abs(cb.lower - mid) <= TOL.box_kernel_rel * sc)
        assert np.all(np.abs(cb.centre_upper - mid) <= TOL.box_kernel_rel * sc)
        # θ intervals of ±0.05 rad/s (the plant a point): the lower bound is below the
        # closed form at both ends and the centre, the centre's upper bound above it there
        th = np.clip(THETA, 0.05, TOP - 0.05)
        cb = kernel.evaluate(_cells(th - 0.05, th + 0.05, *pt), b)
        vals = [_closed_form(jm, bm, k, td, x, b) for x in (th - 0.05, th, th + 0.05)]
        for _, v_hi in vals:
            assert np.all(cb.lower <= v_hi)
        assert np.all(cb.centre_upper >= vals[1][0])
        # and the bound is tight: a first-order range over so short an interval is near
        # the least of its end values
        least = np.minimum.reduce([v_lo for v_lo, _ in vals])
        assert np.all(cb.lower >= least - TOL.box_theta_cell_rel * _scale(least, b))


#: Wide cells (relative half-widths j_m 1 %, b_m 3 %, k 1 %, T_d ±20 µs, θ ±0.5 rad/s)
#: around a few plants and frequencies (the critical band, the DOB's region, the top).
WIDE_CENTRES = [
    (p, th) for p, th in itertools.product(_seeded_plants(3, seed=7), (60.0, 300.0, 469.0, 1500.0))
]


@pytest.mark.parametrize("damping", [0.5, 2.0])
def test_a_wide_cell_bounds_the_plants_inside_it(kernel, damping):
    rng = np.random.default_rng(11)
    for (jm, bm, k, td), th in WIDE_CENTRES:
        box = [
            (jm * 0.99, jm * 1.01),
            (bm * 0.97, bm * 1.03),
            (k * 0.99, k * 1.01),
            (td - 2e-5, td + 2e-5),
        ]
        cb = kernel.evaluate(_cells([th - 0.5], [th + 0.5], *box), damping)
        lower = float(cb.lower[0])
        assert math.isfinite(lower)
        vals = []
        for _ in range(8):  # plants, delays and frequencies drawn inside the cell
            p = [rng.uniform(a, b) for a, b in box]
            x = np.array([th + rng.uniform(-0.5, 0.5)])
            c_lo, c_hi = _closed_form(*p, x, damping)
            assert lower <= c_hi[0], (p, x, lower, c_lo[0])
            vals.append(c_lo[0])
        # and the bound is informative: not far below the least sampled value
        least = min(vals)
        assert least - lower <= TOL.box_cell_rel * max(abs(least), damping), (least, lower)


@pytest.mark.parametrize("plant", _seeded_plants(3, seed=3))
def test_alias_tails_are_honest(plant):
    """K = 8 and K = 96: the rest over |k| > K is enclosed analytically, so both enclose φ."""
    few, many = BoxKernel(dob_controller(DES), RATE, 8), BoxKernel(dob_controller(DES), RATE, 96)
    pt = [(v, v) for v in plant]
    for b in DAMPINGS:
        a = few.evaluate(_cells(THETA, THETA, *pt), b)
        z = many.evaluate(_cells(THETA, THETA, *pt), b)
        assert np.all(np.isfinite(a.lower)) and np.all(np.isfinite(z.lower))
        assert np.all(a.lower <= z.centre_upper) and np.all(z.lower <= a.centre_upper)
        # and each on its own still overlaps the closed form
        c_lo, c_hi = _closed_form(*plant, THETA, b)
        assert np.all(a.lower <= c_hi) and np.all(a.centre_upper >= c_lo)


# -- the acceptance study: 2,040 plants of the issue's box --------------------------------


def _bracket_worker(p: tuple[float, float, float, float]) -> tuple[float, float, bool]:
    """The per-plant b* bracket (module level: run in a worker process)."""
    br = env_damping_bracket(actuator_port(DES, _plant_actuator(*p)))
    return br.lower, br.upper, br.certified


def _box_samples(box: UncertaintyBox, seed: int) -> np.ndarray:
    """(n, 4) plants (j_m, b_m, k, T_d): the 16 corners, 12 points on each of the 32 edges,
    20 on each of the 24 two-faces, 20 on each of the 8 three-faces, 1,000 inside."""
    rng = np.random.default_rng(seed)
    lo = np.array([box.jm[0], box.bm[0], box.k[0], box.delay[0]])
    hi = np.array([box.jm[1], box.bm[1], box.k[1], box.delay[1]])
    units = [np.array(c, dtype=float) for c in itertools.product((0.0, 1.0), repeat=4)]
    for free, n in ((1, 12), (2, 20), (3, 20)):
        for dims in itertools.combinations(range(4), free):
            fixed = [d for d in range(4) if d not in dims]
            for ends in itertools.product((0.0, 1.0), repeat=len(fixed)):
                u = rng.random((n, 4))
                u[:, fixed] = ends
                units.extend(u)
    units.extend(rng.random((1000, 4)))
    return lo + (hi - lo) * np.array(units)


@pytest.fixture(scope="module")
def issue_box() -> UncertaintyBox:
    return UncertaintyBox.from_spec(TABLE_I, ISSUE_BOX)


@pytest.fixture(scope="module")
def robust_issue(issue_box):
    return robust_env_damping(DES, issue_box)


@pytest.mark.slow
def test_robust_b_star_covers_two_thousand_sampled_plants(issue_box, robust_issue):
    rb = robust_issue
    assert rb.certified and math.isfinite(rb.upper) and rb.lower < rb.upper
    pts = _box_samples(issue_box, seed=2026)
    assert pts.shape == (2040, 4)
    with ProcessPoolExecutor(max_workers=2) as pool:
        res = np.array(list(pool.map(_bracket_worker, map(tuple, pts), chunksize=32)))
    lower, upper, certified = res[:, 0], res[:, 1], res[:, 2].astype(bool)
    assert np.all(certified)
    # the robust b* is never below a sampled plant's b* (lower < b*_plant)
    worst = int(np.argmax(lower))
    assert np.all(lower < rb.upper), (pts[worst], lower[worst], rb.upper)
    # and it is not loose: within 2 % of the worst sampled plant
    assert rb.upper <= 1.02 * float(np.max(upper)), (rb.upper, float(np.max(upper)))
    # the witness is a plant of the box whose own certificate gives the robust lower end
    w = rb.witness
    for (a, b), v in zip(
        (issue_box.jm, issue_box.bm, issue_box.k, issue_box.delay), w.to_dict().values()
    ):
        assert a <= v <= b
    wb = env_damping_bracket(actuator_port(DES, _plant_actuator(w.jm, w.bm, w.k, w.delay_s)))
    assert wb.certified
    assert wb.lower == pytest.approx(rb.lower, rel=TOL.double_rel)
    assert wb.upper <= rb.upper


# -- in time: the witness plant coupled to an environment tuned to the witness frequency ---


def _simulate_coupled(ctl, plant, env, seconds: float, velocity0: float = 0.01):
    """Spring torque τ_k[n] of the SEA (eq. 1) coupled to m ω̇_l = τ_k − b ω_l − k_e θ_l.

    Exact sub-sample integration (``expm``), written independently of the bench: the
    whole loop delay T_d = N T + δ is on the command side, so over [t_n, t_n + δ) the
    motor applies u[n − N − 1] and over [t_n + δ, t_{n+1}) u[n − N] (a fractional
    delay exactly). The controller reads τ_k(t_n).
    """
    jm, bm, k, td = plant
    me, be, ke = env
    # x = (deflection θ_m − θ_l, ω_m, θ_l, ω_l)
    a = np.array(
        [[0, 1, 0, -1], [-k / jm, -bm / jm, 0, 0], [0, 0, 0, 1], [k / me, 0, -ke / me, -be / me]]
    )
    bu = np.array([0.0, 1.0 / jm, 0.0, 0.0])

    def hold(h):
        m = np.zeros((5, 5))
        m[:4, :4], m[:4, 4] = a * h, bu * h
        e = expm(m)
        return e[:4, :4], e[:4, 4]

    nd = math.floor(td / T + 1e-9)
    frac = td - nd * T
    a1, b1 = hold(frac)
    a2, b2 = hold(T - frac)
    n = round(seconds * RATE)
    x = np.array([0.0, 0.0, 0.0, velocity0])
    u, tk = np.zeros(n), np.empty(n)
    ctl.reset()
    for i in range(n):
        tk[i] = k * x[0]
        u[i] = ctl.step(0.0, tk[i])
        x = a1 @ x + b1 * (u[i - nd - 1] if i > nd else 0.0)
        x = a2 @ x + b2 * (u[i - nd] if i >= nd else 0.0)
    return np.arange(n) * T, tk


@pytest.fixture(scope="module")
def exported_c(tmp_path_factory):
    """The exported C (double) of the deployed controller, compiled, behind ctypes."""
    try:
        cc = find_cc()
    except CompilerNotFound as exc:
        pytest.skip(f"no C compiler: {exc}")
    tmp = tmp_path_factory.mktemp("robust_c")
    out = tmp / "c"
    write_export(out, render_export(BUNDLE, "rob", "double"), force=True)
    lib = compile_shared(
        [out / "rob.c", out / "rob_design.c", probe_source(out, ["rob"])],
        tmp / "lib",
        ("-ffp-contract=off",),
        include_dirs=[out],
        cc=cc,
    )
    return CController(ctypes.CDLL(str(lib)), "rob", DES)


def test_the_coupled_simulation_matches_the_bench(exported_c):
    """The simulation above against the bench's (whole-sample delay, on the sensor side
    there: with the loop at rest at t = 0 the spring torque is the same sequence)."""
    plant = (0.9, 1.5, 1600.0, 3e-3)
    env = (0.01, 0.5, 300.0)
    t, tk = _simulate_coupled(exported_c, plant, env, 1.0)
    act = Actuator(plant[0], plant[1], plant[2], 0.0, plant[3], None)
    ref = simulate(act, DiscreteController(DES), np.zeros(t.size), RATE,
                   Environment(*env, velocity0=0.01))  # fmt: skip
    assert np.max(np.abs(tk)) > 1e-3
    assert np.allclose(tk, ref.tau_spring, rtol=0, atol=TOL.layer_sim_abs * np.max(np.abs(tk)))


@pytest.mark.slow
def test_the_witness_plant_oscillates_just_below_the_robust_b_star(exported_c, robust_issue):
    """0.97 × robust b*: a growing envelope at the witness frequency; 1.1 ×: decay.

    The environment is the mass–spring–damper whose coupled resonance with the
    actuator is at ``witness_omega``: Im(Z_e + Ĝ_00) = 0 there, with Ĝ_00 from the
    state-space reference of ``test_sampled_passivity`` (not the certificate's sums).
    The environment is passive (its damper only dissipates), so a growing oscillation
    is energy drawn from the actuator's port. The controller is the exported C.
    """
    rb = robust_issue
    w, theta = rb.witness, rb.witness_omega
    plant = (w.jm, w.bm, w.k, w.delay_s)
    act = _plant_actuator(*plant)
    om = np.array([theta])
    zp, p = _plant(act, om)
    kap = _kappa_ref(DES, act, om)[0]
    g00 = zp[0] - kap * p[0] * _hold(om, T)[0] * zp[0] * np.exp(-1j * theta * w.delay_s) / T
    mass = 0.01
    stiff = (mass * theta + g00.imag) * theta
    assert stiff > 0
    # the time-domain threshold of this member is −Re Ĝ_00(θ): inside [0.97, 1.1] × upper
    assert 0.97 * rb.upper < -g00.real < 1.1 * rb.upper
    t, tk = _simulate_coupled(exported_c, plant, (mass, 0.97 * rb.upper, stiff), 6.0)
    grow = envelope_growth_rate(t, tk, 0.2, None).rate
    assert grow > 0.05  # oscillates (the bench's instability threshold, 1/s)
    # at the witness frequency: the period of the last second's zero crossings
    last = tk[t >= t[-1] - 1.0]
    crossings = np.count_nonzero(np.diff(np.signbit(last)))
    assert crossings / 2 == pytest.approx(theta / (2 * math.pi), rel=0.02)
    t, tk = _simulate_coupled(exported_c, plant, (mass, 1.1 * rb.upper, stiff), 6.0)
    keep = envelope_growth_rate(t, tk, 0.2, None).rate
    assert keep < 0


# -- the robust delay margin ----------------------------------------------------------------


@pytest.mark.slow
def test_robust_delay_margin_is_bracketed_by_plant_certificates():
    box = UncertaintyBox.from_spec(TABLE_I, SMALL_BOX)
    mg = robust_delay_margin(DES, box, 0.5)
    assert mg.certified and mg.lower is not None and mg.upper is not None
    assert box.delay[0] <= mg.lower < mg.upper
    up = mg.upper_plant
    assert up is not None and up.delay_s == mg.upper
    for (a, b), v in zip((box.jm, box.bm, box.k), (up.jm, up.bm, up.k)):
        assert a <= v <= b
    chk = check_sampled(actuator_port(DES, _plant_actuator(up.jm, up.bm, up.k, up.delay_s)), 0.5)
    assert chk.certified and not chk.passive
    rng = np.random.default_rng(5)
    plants = [tuple(c) for c in box.corners()] + [tuple(p) for p in box.sample(4, seed=9)]
    for i, (jm, bm, k) in enumerate(plants):
        td = mg.lower if i % 2 == 0 else rng.uniform(box.delay[0], mg.lower)
        chk = check_sampled(actuator_port(DES, _plant_actuator(jm, bm, k, td)), 0.5)
        assert chk.certified and chk.passive, (jm, bm, k, td, chk.statement)
