"""Q synthesis on the loop that runs: ``synthesize_q(..., model="implemented")``.

The synthesis poses the sampled-data passivity criterion of the exported
controller (ZOH plant, the actuator's delays, all aliases) with environment
damping B and certifies its result with ``check_sampled``. Checked here with
code paths of the test's own:

* the certificate: the lifted frequency-response matrix M(θ) = Ĝ + Ĝ* + 2B I
  built from the test's formulas (the port of eq. 1, the ZOH hold, the delays),
  truncated to the harmonics |k| ≤ 40 (a principal submatrix: M ⪰ 0 implies it is
  ⪰ 0), with the controller read off the discrete stages and the sampled plant of
  :func:`sea_design.model.sampled.zoh_plant` (closed-form z-transform, not the
  harmonic sums of the certificate); the same matrix is shown indefinite at
  0.97 × the synthesized loop's own proven lower bound of b* (the check can fail);
* B: b* of the deployed Butterworth design from ``certify_deployed`` on
  ``design_export(..., method="implemented")``;
* the issue's target (worst |Z| over 0.1-10 Hz at least 2x below the Butterworth
  design's, on the loop that runs): first-harmonic responses from the same
  independent formulas, and the virtual bench (prescribed output motion);
* the torque bandwidth held at the Butterworth design's: python-control's
  frequency response of :func:`sea_design.model.control_interop.sampled_loop_control`;
* an outcome that is not certified is reported so (B far too small): the API's
  ``certified=False`` with a proven witness, the CLI's exit 2 with one line.

Run as a script to print the numbers of ``docs/q_synthesis_implemented.md``.
"""

from __future__ import annotations

import json
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

from tolerances import TOL

import sea_design as sd
from sea_design.bench.identify import identify_impedance, response_bandwidth_hz
from sea_design.cli import main
from sea_design.discrete import discretize
from sea_design.discrete.controller import DiscreteController
from sea_design.export import design_export
from sea_design.model.control_interop import sampled_loop_control
from sea_design.model.sampled import zoh_plant
from sea_design.passivity.deployed import certify_deployed
from sea_design.synthesis import synthesize_q

TWO_PI = 2.0 * math.pi
ACT = sd.Actuator.symbitron()
RATE = 1000.0
T = 1.0 / RATE
BAND_HZ = (0.1, 10.0)
HARMONICS = 40
ARGV = ["synthesize-q", "--wd", "30", "--zd", "1", "--model", "implemented", "--rate", "1000"]


def _gains():
    # the deployed design's gains: tuned on the loop that runs with the Butterworth DOB
    return sd.tune_pd(
        ACT, 30.0, 1.0, method="implemented", rate_hz=RATE, alpha="max", q=sd.DobFilter(10.0)
    )


@pytest.fixture(scope="module")
def deployed():
    """The deployed Butterworth design (design_export) and its certificate."""
    bundle = design_export(ACT, 30.0, 1.0, sd.DobFilter(10.0), rate_hz=RATE, method="implemented")
    return bundle.design, certify_deployed(bundle.design, ACT)


@pytest.fixture(scope="module")
def synthesized():
    g = _gains()
    res = synthesize_q(ACT, g, model="implemented", rate_hz=RATE)
    return res, discretize(ACT, g, 1.0, res.q_sos(), RATE)


# -- the test's own model of the loop that runs --------------------------------------
def _zp(s):
    return ACT.k * (ACT.jm * s + ACT.bm) / (ACT.jm * s * s + ACT.bm * s + ACT.k)


def _p(s):
    return ACT.k / (ACT.jm * s * s + ACT.bm * s + ACT.k)


def _ky(design, theta):
    """K_y(e^{jθT}) = C + (1 + C) α F / (1 − α Q) from the stage coefficients (u = −K_y y)."""
    w = np.exp(-1j * theta * T)

    def pv(c):
        return np.polyval(np.asarray(c, dtype=float)[::-1], w)

    c = pv(design.pd_b) / pv(design.pd_a)
    q = np.ones_like(w)
    f = np.ones_like(w)
    for st in design.q_stages:
        q = q * pv(st.b) / pv(st.a)
    for st in design.qhinv_stages:
        f = f * pv(st.b) / pv(st.a)
    return c + (1.0 + c) * design.alpha * f / (1.0 - design.alpha * q)


def _kappa(design, theta):
    ky = _ky(design, theta)
    pd = zoh_plant(ACT, RATE, ACT.ti + ACT.to).response(theta, RATE)
    return ky / (1.0 + pd * ky)


def _first_harmonic(design, theta):
    """Ĝ_00(θ) = Z_p (1 − κ P H e^{−jθT_d} / T) (what a single sinusoid sees), N·m·s/rad."""
    s = 1j * theta
    hold = (1.0 - np.exp(-s * T)) / s
    return _zp(s) * (1.0 - _kappa(design, theta) * _p(s) * hold * np.exp(-s * ACT.total_delay) / T)


def _min_eigenvalue(design, theta, damping):
    """λ_min of M(θ) = Ĝ + Ĝ* + 2B on the harmonics |k| ≤ HARMONICS, per θ."""
    kap = _kappa(design, theta)
    ks = np.arange(-HARMONICS, HARMONICS + 1)
    out = np.empty(theta.size)
    for i, th in enumerate(theta):
        om = th + ks * TWO_PI * RATE
        s = 1j * om
        hold = (1.0 - np.exp(-s * T)) / s
        a = _p(s) * hold * np.exp(-s * ACT.ti)
        b = _zp(s) * np.exp(-s * ACT.to) / T
        g = np.diag(_zp(s)) - kap[i] * np.outer(a, b)
        out[i] = np.linalg.eigvalsh(g + g.conj().T + 2.0 * damping * np.eye(ks.size))[0]
    return out


def _theta():
    top = math.pi * RATE
    return np.unique(
        np.concatenate([np.geomspace(1e-3, top, 1200), np.linspace(1.0, 0.9999 * top, 300)])
    )


def _worst(design):
    w = TWO_PI * np.geomspace(*BAND_HZ, 4001)
    return float(np.max(np.abs(_first_harmonic(design, w))))


# -- the certificate -------------------------------------------------------------------
def test_certified_with_the_deployed_b_star(synthesized, deployed):
    res, _ = synthesized
    _, cert = deployed
    chk = res.implemented
    assert res.model == "implemented" and chk is not None
    assert res.certified is True and chk.certified and chk.passive and chk.verdict_certified
    assert chk.witness is None
    # B is the deployed Butterworth design's b* (the certified upper end)
    assert chk.env_damping == pytest.approx(cert.b_star, rel=TOL.double_rel)
    assert "check_sampled" in res.method and "Schur-Cohn" in res.method
    d = res.to_dict()
    assert d["model"] == "implemented" and d["implemented"]["certified"] is True
    assert d["method"] == res.method and d["implemented"]["witness"] is None
    json.dumps(d)  # JSON-ready


def test_certificate_rechecked_on_the_truncated_lifted_matrix(synthesized):
    res, design = synthesized
    chk = res.implemented
    theta = _theta()
    eig = _min_eigenvalue(design, theta, chk.env_damping)
    assert eig.min() >= 0.0, f"M(theta) not >= 0 at {theta[np.argmin(eig)]:.6g} rad/s"
    # the same test fails below the synthesized loop's own proven lower bound of b*
    lower = chk.design.b_star_lower
    assert lower < chk.env_damping
    eig_low = _min_eigenvalue(design, theta, 0.97 * lower)
    assert eig_low.min() < 0.0


# -- the target: worst |Z| at least 2x lower, at the same bandwidth -------------
def test_target_two_times_lower_worst_impedance(synthesized, deployed):
    res, design = synthesized
    bw_design, _ = deployed
    worst_q, worst_bw = _worst(design), _worst(bw_design)
    assert worst_bw / worst_q >= 2.0
    # the library's numbers are those of the independent formulas
    assert res.improvement == pytest.approx(worst_bw / worst_q, rel=1e-6)
    assert res.implemented.design.worst_abs_z == pytest.approx(worst_q, rel=1e-6)


def test_torque_bandwidth_held(synthesized, deployed):
    import control

    _, design = synthesized
    bw_design, _ = deployed
    f = np.geomspace(0.1, 0.4 * RATE, 4000)
    bws = []
    for d in (design, bw_design):
        loop = sampled_loop_control(d, ACT)
        h = control.frequency_response(loop.torque, TWO_PI * f).complex.ravel()
        bws.append(response_bandwidth_hz(f, h))
    assert bws[0] == pytest.approx(bws[1], rel=TOL.implemented_bandwidth_rel)


def test_bench_impedance(synthesized, deployed):
    """Prescribed output motion on the virtual bench (delays in): |Z| as the model says."""
    _, design = synthesized
    bw_design, _ = deployed
    g = _gains()
    f = np.array([1.0, 5.0, 10.0])
    zq = identify_impedance(
        ACT, g, 1.0, sd.DobFilter(10.0), rate_hz=RATE, frequencies_hz=f,
        controller=DiscreteController(design),
    )  # fmt: skip
    zb = identify_impedance(
        ACT, g, bw_design.alpha, sd.DobFilter(10.0), rate_hz=RATE, frequencies_hz=f[-1:],
        controller=DiscreteController(bw_design),
    )  # fmt: skip
    model = np.abs(_first_harmonic(design, TWO_PI * f))
    assert np.allclose(20 * np.log10(np.abs(zq.response) / model), 0.0, atol=TOL.impedance_db_abs)
    # the Butterworth design's |Z| at 10 Hz (its worst) is more than twice the synthesized
    # design's largest identified |Z|
    assert abs(zb.response[0]) > 2.0 * np.max(np.abs(zq.response))


def test_bench_coupling_decays_with_b_and_grows_without(synthesized):
    """Mass-springs tuned to 561.5 rad/s (where the truncated matrix is tightest), hit at
    0.1 rad/s on the bench (delays in): they decay with damping B and grow without it."""
    from sea_design.bench.coupling import coupled_trial
    from sea_design.bench.simulation import Environment

    res, design = synthesized
    b_env = res.implemented.env_damping
    w = 561.5
    for m in (0.003, 0.01, 0.1):
        rates = []
        for b in (b_env, 0.0):
            env = Environment(m, b, m * w * w, 0.1)
            trial = coupled_trial(
                ACT, _gains(), 1.0, sd.DobFilter(10.0), env, rate_hz=RATE, duration=2.0,
                predict=False, controller=DiscreteController(design),
            )  # fmt: skip
            assert not trial.diverged
            rates.append(trial.growth_rate)
        assert rates[0] < 0.0 < rates[1], (m, rates)


# -- not certified is reported so -------------------------------------------------------
@pytest.fixture(scope="module")
def too_small():
    return synthesize_q(ACT, _gains(), model="implemented", rate_hz=RATE, env_damping=0.05)


def test_too_small_damping_not_certified(too_small):
    chk = too_small.implemented
    assert too_small.certified is False and chk.certified is False
    assert chk.grid_feasible is False and chk.passive is False
    assert chk.verdict_certified is True  # "not passive" is itself proven
    assert chk.witness is not None and chk.witness["bound"] < 0
    d = too_small.to_dict()["implemented"]
    assert d["certified"] is False and d["witness"]["kind"] in ("sinusoid", "two-tone", "aliased")


def test_cli_too_small_damping_exit_2_one_line(capsys):
    assert main([*ARGV, "--env-damping", "0.05"]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and "env-damping" in lines[0] and "Traceback" not in cap.err


@pytest.mark.parametrize(
    "argv",
    [
        ["synthesize-q", "--wd", "30", "--zd", "1", "--model", "implemented"],  # no --rate
        ["synthesize-q", "--wd", "30", "--zd", "1", "--env-damping", "0.5"],  # continuous
        ["synthesize-q", "--wd", "30", "--zd", "1", "--free-bandwidth"],
        ["synthesize-q", "--wd", "30", "--zd", "1", "--method", "implemented"],
        [*ARGV, "--env-damping", "-1"],
        [*ARGV, "--sampled-margin", "0.05"],
    ],
)
def test_cli_bad_input_exit_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1


def test_api_bad_input():
    g = _gains()
    with pytest.raises(ValueError, match="rate_hz"):
        synthesize_q(ACT, g, model="implemented")
    with pytest.raises(ValueError, match="objective"):
        synthesize_q(ACT, g, model="implemented", rate_hz=RATE, objective="integral")
    with pytest.raises(ValueError, match="model"):
        synthesize_q(ACT, g, model="sampled")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="model"):
        synthesize_q(ACT.without_delays(), sd.tune_pd(ACT, 30.0, 1.0), env_damping=0.5)


# -- the CLI -------------------------------------------------------------------------
def test_cli_json_one_object(capsys, synthesized):
    res, _ = synthesized
    assert main([*ARGV, "--json"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    doc = json.loads(out[0])
    assert doc["model"] == "implemented" and doc["rate_hz"] == RATE
    d = doc["designs"][0]
    assert d["model"] == "implemented" and d["certified"] is True
    assert d["implemented"]["certified"] is True and d["implemented"]["witness"] is None
    assert d["implemented"]["env_damping"] == pytest.approx(res.implemented.env_damping)
    assert d["implemented"]["improvement"] >= 2.0
    assert "check_sampled" in d["method"]


# -- export and bench ------------------------------------------------------------------
def test_export_c_recertified_from_design_json(tmp_path, capsys, synthesized):
    """``export-c --q-synth --model implemented``: design.json's controller, read back,
    is certified again with the same B, and runs on the bench as the model says."""
    from sea_design.discrete import DiscreteControllerDesign
    from sea_design.passivity.sampled import check_sampled
    from sea_design.passivity.sampled_port import actuator_port

    res, _ = synthesized
    out = tmp_path / "knee"
    argv = ["export-c", "--q-synth", "--model", "implemented", "--wd", "30", "--zd", "1"]
    assert main([*argv, "--rate", "1000", "--name", "knee", "-o", str(out)]) == 0
    assert "certified: True" in capsys.readouterr().out
    doc = json.loads((out / "design.json").read_text())
    imp = doc["q_synthesis"]["implemented"]
    assert imp["certified"] is True and doc["passivity"]["certified"] is True
    b_env = imp["env_damping"]
    assert b_env == pytest.approx(res.implemented.env_damping, rel=TOL.double_rel)
    design = DiscreteControllerDesign.from_dict(doc["discretization"])
    chk = check_sampled(actuator_port(design, ACT), b_env)
    assert chk.passive and chk.certified
    assert (out / "knee.c").read_text().count("knee_q_stages") >= 1
    zq = identify_impedance(
        ACT, _gains(), 1.0, sd.DobFilter(10.0), rate_hz=RATE, frequencies_hz=[10.0],
        controller=DiscreteController(design),
    )  # fmt: skip
    model = abs(_first_harmonic(design, np.array([TWO_PI * 10.0]))[0])
    assert 20 * math.log10(abs(zq.response[0]) / model) == pytest.approx(
        0.0, abs=TOL.impedance_db_abs
    )


def test_export_c_refusals(tmp_path, capsys):
    base = ["export-c", "--wd", "30", "--zd", "1", "--rate", "1000", "-o", str(tmp_path / "x")]
    for extra in (
        ["--q-synth", "--method", "implemented"],  # continuous synthesis: still refused
        ["--model", "implemented", "--wq", "10"],  # without --q-synth
        ["--q-synth", "--env-damping", "0.5"],  # continuous model
        ["--q-synth", "--model", "implemented", "--alpha", "0.5"],
    ):
        assert main([*base, *extra]) == 2, extra
        assert len(capsys.readouterr().err.strip().splitlines()) == 1


def _report() -> None:  # pragma: no cover - the numbers of the docs
    g = _gains()
    bundle = design_export(ACT, 30.0, 1.0, sd.DobFilter(10.0), rate_hz=RATE, method="implemented")
    cert = certify_deployed(bundle.design, ACT)
    print(f"Butterworth deployed: b* in ({cert.b_star_lower:.6g}, {cert.b_star:.6g}]")
    for label, kw in (("held bandwidth", {}), ("free bandwidth", {"match_bandwidth": False})):
        res = synthesize_q(ACT, g, model="implemented", rate_hz=RATE, **kw)
        des = discretize(ACT, g, 1.0, res.q_sos(), RATE)
        eig = _min_eigenvalue(des, _theta(), res.implemented.env_damping)
        print(
            f"{label}: certified {res.certified}, worst |Z| {_worst(des):.5g} vs "
            f"{_worst(bundle.design):.5g} -> {_worst(bundle.design) / _worst(des):.4g}x; "
            f"min eig (|k| <= {HARMONICS}) {eig.min():.3g}; {res.implemented.statement}"
        )


if __name__ == "__main__":  # pragma: no cover
    _report()
