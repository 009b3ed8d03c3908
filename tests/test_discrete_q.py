"""The general-Q (second-order sections) controller, its C export and ``export-c --q-synth``.

References are computed differently from the code under test:

* the Butterworth Q of eq. (15) given as one section against the existing
  :class:`sea_design.discrete.DiscreteController` (one third-order Q H_n^-1);
* the Tustin cascades against the continuous Q from the synthesis's own
  polynomial coefficients (``QSynthesis.num/den``) at the prewarped frequency;
* the steady-state disturbance error against the formula (1 - alpha Q(0)) d/(1 + K_P);
* the compiled C against the Python reference in a closed loop on the bench
  (:func:`sea_design.bench.simulation.simulate`) with delays and saturation.
"""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
from c_controller import CController, probe_source
from test_discrete import simulate_locked
from tolerances import TOL

from sea_design import Actuator, DobFilter, PDGains, alpha_max, tune_pd
from sea_design.bench.simulation import simulate
from sea_design.cli import main
from sea_design.discrete import (
    FLOAT_MAX_ERROR,
    DiscreteController,
    GeneralDiscreteController,
    butterworth_sos,
    discretize,
    discretize_general,
    float_coefficient_error,
    float_precision_report,
    pair_sections,
    sos_response,
)
from sea_design.errors import InvalidParameter
from sea_design.export import render_all_sos, write_export
from sea_design.model.transfer import nominal_plant
from sea_design.synthesis import synthesize_q
from sea_design.synthesis.basis import polyval_jw

try:
    from c_build import (
        STRICT_WARNINGS,
        CompilerNotFound,
        compile_executable,
        compile_shared,
        find_cc,
    )
except ImportError:  # pragma: no cover
    pytest.skip("tests/c_build.py missing", allow_module_level=True)

ACT = Actuator.symbitron()  # with T_i = 1 ms, T_o = 2 ms, tau_max = 225 N m
RATE = 1000.0
NOFMA = ("-ffp-contract=off",)
#: Butterworth-as-SOS vs DiscreteController: the cascade (2nd + 1st order)
#: rounds differently from the one 3rd-order Q H_n^-1 (measured ~2e-11).
EQUIV_REL = 1e-9


@pytest.fixture(scope="module")
def pd():
    return tune_pd(ACT, 30.0, 1.0)


@pytest.fixture(scope="module")
def syn(pd):
    return synthesize_q(ACT, PDGains(pd.kp, pd.kd), compare=False)


@pytest.fixture(scope="module")
def d_syn(pd, syn):
    return discretize_general(ACT, pd, 1.0, syn.q_sos(), RATE)


# -- Python reference ----------------------------------------------------------------------


def test_butterworth_as_one_section_reproduces_discrete_controller(pd):
    q = DobFilter(10.0)
    am = alpha_max(ACT.without_delays(), pd, 10.0).alpha
    ref_d = discretize(ACT, pd, am, q, RATE)
    gen_d = discretize_general(ACT, pd, am, butterworth_sos(q), RATE)
    assert gen_d.q_sections[0][:3] == ref_d.q_b and gen_d.q_sections[0][4:] == ref_d.q_a[1:]
    assert len(gen_d.qhinv_sections) == 2  # 3rd order = one 2nd + one 1st order section
    n = int(1.2 * RATE)
    td = np.where(np.arange(n) > 10, 200.0, 0.0) * (np.arange(n) < 0.5 * RATE)  # saturates
    r_ref = simulate(ACT, DiscreteController(ref_d), td, RATE)
    r_gen = simulate(ACT, GeneralDiscreteController(gen_d), td, RATE)
    scale = np.max(np.abs(r_ref.tau_command))
    assert np.max(np.abs(r_gen.tau_command - r_ref.tau_command)) <= EQUIV_REL * scale
    assert np.max(np.abs(r_gen.tau_spring - r_ref.tau_spring)) <= EQUIV_REL * scale
    assert r_ref.saturated.sum() > 20
    rng = np.random.default_rng(3)  # open loop, random inputs: also dhat
    a, b = GeneralDiscreteController(gen_d), DiscreteController(ref_d)
    for x, y in rng.normal(scale=50.0, size=(2000, 2)):
        ua, ub = a.step(x, y), b.step(x, y)
        assert ua == pytest.approx(ub, rel=EQUIV_REL, abs=EQUIV_REL * 50.0)
        assert a.dhat == pytest.approx(b.dhat, rel=EQUIV_REL, abs=EQUIV_REL * 50.0)


def test_cascades_are_tustin_of_the_synthesized_polynomials(pd, syn, d_syn):
    """Q(z) and Q H_n^-1(z) on the unit circle = the continuous ones at w_c = c tan(wT/2)."""
    f = np.geomspace(0.01, 0.45 * RATE, 400)
    zinv = np.exp(-2j * np.pi * f / RATE)
    wc = d_syn.tustin_c * np.tan(np.pi * f / RATE)
    q_ref = polyval_jw(syn.num, wc) / polyval_jw(syn.den, wc)
    qh_ref = q_ref / nominal_plant(ACT, pd, wc)
    for rows, ref in ((d_syn.q_sections, q_ref), (d_syn.qhinv_sections, qh_ref)):
        h = np.ones_like(zinv)
        for b0, b1, b2, _, a1, a2 in rows:
            h = h * (b0 + b1 * zinv + b2 * zinv**2) / (1 + a1 * zinv + a2 * zinv**2)
        assert np.max(np.abs(h - ref) / np.abs(ref)) < 1e-7
    assert d_syn.q_dc == pytest.approx(syn.num[-1] / syn.den[-1], rel=1e-12)
    assert d_syn.q_feedthrough == pytest.approx(
        float(np.polyval(syn.num, d_syn.tustin_c) / np.polyval(syn.den, d_syn.tustin_c)), rel=1e-9
    )  # G0 = Q(s = c)


def test_pairing_is_proper_and_keeps_the_product():
    # all zeros crowded into the first section, a first-order and a constant section
    num = [[1.0, 3.0, 2.0], [0.0, 0.0, 5.0], [0.0, 2.0, 7.0], [0.0, 0.0, 3.0]]
    den = [[1.0, 0.2, 0.04], [1.0, 30.0, 900.0], [0.0, 1.0, 4.0], [1.0, 300.0, 9e4]]
    out = pair_sections(num, den)
    w = np.geomspace(1e-2, 1e4, 300)
    ref = np.prod([np.polyval(n, 1j * w) / np.polyval(d, 1j * w) for n, d in zip(num, den)], 0)
    np.testing.assert_allclose(sos_response(out, w), ref, rtol=1e-12)
    for row in out:
        nb = np.trim_zeros(row[:3], "f").size
        na = np.trim_zeros(row[3:], "f").size
        assert nb <= na  # every section proper
    poles = [np.sqrt(r[5] / r[3]) if r[3] else r[5] / r[4] for r in out]
    assert poles == sorted(poles)
    with pytest.raises(ValueError, match="improper"):
        pair_sections([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [[1.0, 1.0, 1.0], [0.0, 1.0, 1.0]])


@pytest.mark.parametrize(
    "kw, fragment",
    [
        (dict(q_sos=[[0.0, 1.0, 1.0, 1.0, 1.0, 1.0]]), "relative degree"),
        (dict(q_sos=[[0.0, 0.0, 1.0, 1.0, -1.0, 1.0]]), "stable"),
        (dict(q_sos=[[0.0, 0.0, 1e8, 1.0, 2e4, 1e8]]), "Nyquist"),
        (dict(rate_hz=200.0), ">= 10"),
        (dict(alpha=1.5), "alpha"),
    ],
)
def test_refusals(pd, kw, fragment):
    args = dict(alpha=0.5, q_sos=butterworth_sos(DobFilter(10.0)), rate_hz=RATE)
    args.update(kw)
    with pytest.raises(InvalidParameter, match=fragment):
        discretize_general(ACT, pd, args["alpha"], args["q_sos"], args["rate_hz"])


@pytest.mark.parametrize("which, alpha", [("synth", 1.0), ("synth", 0.5), ("butter", 0.6485)])
def test_steady_state_disturbance_rejection(pd, syn, which, alpha):
    """Constant motor-side offset d: tau_d - tau_k -> -(1 - alpha Q(0)) d/(1 + K_P)."""
    if which == "synth":
        sos, q0, n = syn.q_sos(), syn.num[-1] / syn.den[-1], 60000  # 0.05 Hz poles: slow
    else:
        sos, q0, n = butterworth_sos(DobFilter(10.0)), 1.0, 3000
    d = discretize_general(ACT.without_delays(), pd, alpha, sos, RATE)
    dist, td = 4.0, 5.0
    ys, us = simulate_locked(
        GeneralDiscreteController(d).step,
        ACT.without_delays(),
        RATE,
        np.full(n, td),
        disturbance=dist,
    )
    expected = -(1.0 - alpha * q0) * dist / (1.0 + pd.kp)
    assert td - ys[-1] == pytest.approx(expected, abs=1e-6)
    assert abs(ys[-1] - ys[-100]) < 1e-6
    assert us[-1] == pytest.approx(ys[-1] - dist, abs=1e-6)


# -- C export --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cc():
    try:
        return find_cc()
    except CompilerNotFound as exc:
        pytest.skip(f"no C compiler: {exc}")


def _export(tmp, design, prefix, precision="double"):
    out = tmp / f"{prefix}_{precision}"
    write_export(out, render_all_sos(design, prefix, precision), force=True)
    return out


def _probe(dir_, prefix):
    return probe_source(dir_, [prefix])


def CSos(lib, prefix, d, real=ctypes.c_double):
    return CController(lib, prefix, d, "double" if real is ctypes.c_double else "float")


@pytest.fixture(scope="module")
def c_syn(cc, d_syn, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sos")
    out = _export(tmp, d_syn, "qsyn")
    lib = compile_shared(
        [out / "qsyn.c", out / "qsyn_design.c", _probe(out, "qsyn")],
        tmp,
        NOFMA,
        name="libqsyn",
        include_dirs=[out],
        cc=cc,
    )  # -Werror -pedantic
    return out, ctypes.CDLL(str(lib))


def _saturating(n_s=1.5):
    t = np.arange(int(n_s * RATE)) / RATE
    return np.where(t > 0.01, 200.0, 0.0) * (t < 0.5) + 5.0 * np.sin(2 * np.pi * 3.0 * t)


def test_c_double_matches_python_closed_loop_with_saturation(c_syn, d_syn):
    _, lib = c_syn
    c_ctl, py = CSos(lib, "qsyn", d_syn), GeneralDiscreteController(d_syn)
    td = _saturating()
    r_c = simulate(ACT, c_ctl, td, RATE)
    r_p = simulate(ACT, py, td, RATE)
    assert np.max(np.abs(r_c.tau_command - r_p.tau_command)) <= TOL.c_double_abs
    assert np.max(np.abs(r_c.tau_spring - r_p.tau_spring)) <= TOL.c_double_abs
    assert r_p.saturated.sum() > 20 and not r_p.diverged
    st = py.state
    np.testing.assert_allclose(
        np.ravel(c_ctl.c.q), np.ravel(st["q"]), rtol=0, atol=TOL.c_double_abs
    )
    np.testing.assert_allclose(
        np.ravel(c_ctl.c.qhinv), np.ravel(st["qhinv"]), rtol=0, atol=TOL.c_double_abs
    )
    assert c_ctl.c.dhat == pytest.approx(st["dhat"], abs=TOL.c_double_abs)
    c_ctl.reset()
    assert np.all(np.ravel(c_ctl.c.q) == 0.0) and c_ctl.c.dhat == 0.0


def test_sanitized_replay_agrees(cc, c_syn, d_syn, tmp_path):
    out, _ = c_syn
    ref = GeneralDiscreteController(d_syn)
    seen = []

    class Rec:
        def reset(self):
            ref.reset()

        def step(self, a, b):
            seen.append((float(a), float(b)))
            return ref.step(a, b)

    r = simulate(ACT, Rec(), _saturating(1.0), RATE)
    data = tmp_path / "in.txt"
    data.write_text("".join(f"{a!r} {b!r}\n" for a, b in seen))
    main_c = tmp_path / "replay.c"
    main_c.write_text("""#include <stdio.h>
#include "qsyn.h"
int main(int argc, char **argv)
{
    qsyn_t c;
    double td, y;
    FILE *f = fopen(argv[argc - 1], "r");
    if (!f) return 2;
    qsyn_init(&c);
    while (fscanf(f, "%lf %lf", &td, &y) == 2) printf("%.17g\\n", qsyn_step(&c, td, y));
    fclose(f);
    return 0;
}
""")
    exe = compile_executable(
        [main_c, out / "qsyn.c"],
        tmp_path / "replay",
        NOFMA,
        include_dirs=[out],
        sanitizers=("address", "undefined"),
        cc=cc,
    )
    env = dict(
        os.environ,
        ASAN_OPTIONS="detect_leaks=0:abort_on_error=1",
        UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1",
    )
    run = subprocess.run([str(exe), str(data)], capture_output=True, text=True, env=env, timeout=60)
    assert run.returncode == 0, run.stderr
    u_c = np.array([float(v) for v in run.stdout.split()])
    assert u_c.size == r.tau_command.size
    assert np.max(np.abs(u_c - r.tau_command)) <= TOL.c_double_abs
    assert np.any(r.saturated)


def test_symbols_comments_and_no_mutable_globals(cc, c_syn, tmp_path):
    out, _ = c_syn
    nm = shutil.which("nm")
    obj = tmp_path / "qsyn.o"
    subprocess.run(
        [
            cc,
            "-std=c99",
            "-O0",
            *STRICT_WARNINGS,
            "-c",
            str(out / "qsyn.c"),
            "-I",
            str(out),
            "-o",
            str(obj),
        ],
        check=True,
    )
    if nm is not None:
        for line in subprocess.run(
            [nm, str(obj)], capture_output=True, text=True, check=True
        ).stdout.splitlines():
            kind, name = line.split()[-2:]
            assert kind not in "DdBb", f"mutable global {name}"
            if kind in "TR":
                assert name.startswith("qsyn_"), name
    src = (out / "qsyn.c").read_text()
    assert set(re.findall(r"#include\s*(\S+)", src)) == {'"qsyn.h"'}
    assert "malloc" not in src
    lines = src.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("static const"):
            assert lines[i - 1].strip().endswith("*/"), line
    rows = [ln for ln in lines if ln.startswith("    {") and "poles at" in ln]
    assert len(rows) == 21  # 10 + 11 sections, each commented


def test_float_runs_the_synthesized_q_in_increment_form(pd, d_syn, cc, tmp_path):
    """The degree-20 synthesized Q cannot be represented in float as polynomials in
    z^-1 (what 0.2 refused), but its increment-form sections can: the float C is
    bit-identical to the float32 reference and close to the double one."""
    rep = float_precision_report(d_syn)
    assert rep["z_form_coefficient_error"] > FLOAT_MAX_ERROR  # the old realization
    assert rep["ok"] and float_coefficient_error(d_syn) < 1e-6
    d_b = discretize_general(ACT, pd, 0.6, butterworth_sos(DobFilter(10.0)), RATE)
    assert float_coefficient_error(d_b) < FLOAT_MAX_ERROR
    for d, name in ((d_syn, "qsf"), (d_b, "qbf")):
        out = _export(tmp_path, d, name, "float")
        lib = ctypes.CDLL(
            str(
                compile_shared(
                    [out / f"{name}.c", _probe(out, name)],
                    tmp_path,
                    NOFMA,
                    name=f"lib{name}",
                    include_dirs=[out],
                    cc=cc,
                )
            )
        )
        c_ctl = CSos(lib, name, d, ctypes.c_float)
        t = np.arange(600) / RATE
        td = 10.0 * np.sin(2 * np.pi * 5.0 * t)
        r_c = simulate(ACT, c_ctl, td, RATE)
        r_f = simulate(ACT, GeneralDiscreteController(d, "float"), td, RATE)
        r_p = simulate(ACT, GeneralDiscreteController(d), td, RATE)
        assert np.array_equal(r_c.tau_command, r_f.tau_command)  # the float32 reference
        err = np.max(np.abs(r_c.tau_command - r_p.tau_command))
        assert 0.0 < err <= 2e-4 * np.max(np.abs(r_p.tau_command))  # really float, still close


# -- CLI ---------------------------------------------------------------------------------------


def test_cli_export_q_synth(tmp_path, capsys, pd):
    # the export designs Q for the sampled loop at its rate (same defaults)
    syn = synthesize_q(ACT, PDGains(pd.kp, pd.kd), compare=False, sample_rate_hz=1000.0)
    out = tmp_path / "ex"
    rc = main(
        [
            "export-c",
            "--q-synth",
            "--wd",
            "30",
            "--zd",
            "1",
            "--rate",
            "1000",
            "--ti",
            "0.001",
            "--to",
            "0.002",
            "--name",
            "knee",
            "-o",
            str(out),
        ]
    )
    assert rc == 0
    assert {p.name for p in out.iterdir()} == {
        "knee.h",
        "knee.c",
        "knee_design.h",
        "knee_design.c",
        "Makefile",
        "example_main.c",
        "design.json",
    }
    meta = json.loads((out / "design.json").read_text())
    qs = meta["q_synthesis"]
    assert qs["certified"] is True and qs["certificate"]["passive"] is True
    np.testing.assert_allclose(qs["num"], syn.num, rtol=1e-9)
    np.testing.assert_allclose(qs["den"], syn.den, rtol=1e-12)
    assert qs["sampled"]["margin_ok"] is True
    assert np.array(qs["sos"]).shape == (10, 6)
    assert meta["alpha"]["value"] == 1.0 and meta["alpha"]["q_dc"] == pytest.approx(1.0)
    assert meta["discretization"]["alpha"] == 1.0
    assert "delay-free" in meta["passivity"]["certified_model"]
    assert len(meta["discretization"]["q_sections"]) == 10
    assert "#define KNEE_Q_STAGES 10" in (out / "knee.h").read_text()
    assert "synthesized" in capsys.readouterr().out


@pytest.mark.parametrize(
    "extra, fragment",
    [
        # (--float is no longer refused here: the increment-form sections represent
        # the synthesized Q in single precision, see test_float_runs_the_synthesized_q_...)
        (["--alpha", "1.5"], "[0, 1]"),
    ],
)
def test_cli_q_synth_refusals(tmp_path, capsys, extra, fragment):
    out = tmp_path / "ex"
    rc = main(
        [
            "export-c",
            "--q-synth",
            "--wd",
            "30",
            "--zd",
            "1",
            "--rate",
            "1000",
            *extra,
            "-o",
            str(out),
        ]
    )
    assert rc == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1


def test_cli_without_q_synth_still_requires_wq(tmp_path, capsys):
    assert (
        main(["export-c", "--wd", "30", "--zd", "1", "--rate", "1000", "-o", str(tmp_path / "x")])
        == 2
    )
    assert "--wq" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
