"""The C export (sea_design.export.render / export_files / cli.export): compile, run, compare.

The C controller is compiled (strict C99; with ASan+UBSan) and driven through
ctypes in the same closed loop as the Python reference
:class:`sea_design.discrete.DiscreteController`; both must agree sample by
sample. Tests that need a C compiler skip (with the reason) if there is none.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from c_controller import CController, probe_source
from test_discrete import simulate_locked
from tolerances import TOL

from sea_design import Actuator, InfeasibleDesign, tune_pd
from sea_design._generated import formulas as gen
from sea_design.cli import main
from sea_design.discrete import DiscreteController
from sea_design.export import design_export, render_export, write_export

try:
    from c_build import (
        STRICT_WARNINGS,
        CompilerNotFound,
        compile_executable,
        compile_shared,
        find_cc,
    )
except ImportError:  # pragma: no cover - the shared helper is part of the suite
    pytest.skip("tests/c_build.py missing", allow_module_level=True)

#: C float against the Python double reference: float rounding (6e-8
#: relative) amplified by the filters' gains (the PD's b0 is ~90), relative to
#: the largest command of the run.
FLOAT_REL = 2e-4
#: ... and for the spring torque through a long bang-bang saturation (measured 7.5e-4).
FLOAT_SAT_REL = 3e-3
#: Keep the compiler from fusing multiply-adds, so C == Python to rounding.
NOFMA = ("-ffp-contract=off",)

SYMBITRON = Actuator.symbitron()  # with the measured delays T_i = 1 ms, T_o = 2 ms


@pytest.fixture(scope="module")
def cc() -> str:
    try:
        return find_cc()
    except CompilerNotFound as exc:
        pytest.skip(f"no C compiler: {exc}")


@pytest.fixture(scope="module")
def bundles():
    """Two different designs: (Symbitron with delays, 30 Hz, alpha_max, 1 kHz) and
    (20 Hz, zeta 0.9, Q 8 Hz, alpha 0.5, 2 kHz)."""
    a = design_export(SYMBITRON, 30.0, 1.0, 10.0, rate_hz=1000.0)
    b = design_export(SYMBITRON.without_delays(), 20.0, 0.9, 8.0, rate_hz=2000.0, alpha=0.5)
    return {"ctl_a": a, "ctl_b": b}


def _export(tmp: Path, bundle, prefix: str, precision: str = "double") -> Path:
    out = tmp / f"{prefix}_{precision}"
    write_export(out, render_export(bundle, prefix, precision), force=True)
    return out


@pytest.fixture(scope="module")
def exports(tmp_path_factory, bundles):
    tmp = tmp_path_factory.mktemp("export")
    return {
        (p, prec): _export(tmp, bundles[p], p, prec)
        for p in bundles
        for prec in ("double", "float")
    }


_probe = probe_source


def _lib(cc, dirs: list[Path], prefixes: list[str], out: Path, **kw) -> ctypes.CDLL:
    srcs = []
    for d, p in zip(dirs, prefixes):
        srcs += [d / f"{p}.c", d / f"{p}_design.c"]
    srcs.append(_probe(out, prefixes))
    lib = compile_shared(
        srcs,
        out,
        NOFMA,
        name="lib" + "_".join(prefixes) + kw.pop("tag", ""),
        include_dirs=dirs,
        cc=cc,
        **kw,
    )
    return ctypes.CDLL(str(lib))


@pytest.fixture(scope="module")
def libs(cc, exports, tmp_path_factory):
    out = tmp_path_factory.mktemp("lib")
    return {key: _lib(cc, [dir_], [key[0]], out, tag=key[1]) for key, dir_ in exports.items()}


def _scenario(name: str, rate: float) -> np.ndarray:
    t = np.arange(int((1.0 if name == "saturating" else 0.6) * rate)) / rate
    if name == "step":
        return np.where(t > 0.01, 20.0, 0.0)
    if name == "chirp":  # 1 -> 60 Hz, small enough never to saturate
        return 2.0 * np.sin(2 * np.pi * (1.0 * t + 0.5 * (59.0 / t[-1]) * t * t))
    # "saturating": at the limit on the way up and down (with the delays, the
    # release rings bang-bang for ~0.3 s before it settles)
    return np.where(t > 0.01, 200.0, 0.0) * (t < 0.4)


# -- compile -----------------------------------------------------------------------------


def test_strict_c99_compiles_both_precisions(exports, libs):
    for (prefix, prec), dir_ in exports.items():
        text = (dir_ / f"{prefix}.h").read_text()
        assert (
            f"{prec} {prefix}_step({prefix}_t *c, {prec} tau_desired, {prec} tau_measured)" in text
        )
    assert len(libs) == 4  # every export compiled with -std=c99 -Wall -Wextra -Werror -pedantic


def test_sanitized_executable_agrees(cc, exports, bundles, tmp_path):
    """ASan + UBSan build of the controller replays a saturating closed-loop run."""
    p = "ctl_a"
    d = bundles[p].design
    ref = DiscreteController(d)
    inputs = []

    def step(td, y):
        inputs.append((td, y))
        return ref.step(td, y)

    _, u_py = simulate_locked(step, SYMBITRON, d.rate_hz, _scenario("saturating", d.rate_hz))
    data = tmp_path / "in.txt"
    data.write_text("".join(f"{a!r} {b!r}\n" for a, b in inputs))
    main_c = tmp_path / "replay.c"
    main_c.write_text(f"""#include <stdio.h>
#include "{p}.h"
int main(int argc, char **argv)
{{
    {p}_t c;
    double td, y;
    FILE *f = fopen(argv[argc - 1], "r");
    if (!f) return 2;
    {p}_init(&c);
    while (fscanf(f, "%lf %lf", &td, &y) == 2) printf("%.17g\\n", {p}_step(&c, td, y));
    fclose(f);
    return 0;
}}
""")
    exe = compile_executable(
        [main_c, exports[(p, "double")] / f"{p}.c"],
        tmp_path / "replay",
        NOFMA,
        include_dirs=[exports[(p, "double")]],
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
    assert len(u_c) == len(u_py)
    assert np.max(np.abs(u_c - u_py)) <= TOL.c_double_abs
    assert np.any(np.abs(u_py) == d.tau_max)  # the replay did exercise the saturation


# -- sample-by-sample agreement ----------------------------------------------------------


def _both(lib, prefix, d, scenario, precision="double", act=SYMBITRON):
    c_ctl = CController(lib, prefix, d, precision)
    py = DiscreteController(d)
    td = _scenario(scenario, d.rate_hz)
    y_c, u_c = simulate_locked(c_ctl.step, act, d.rate_hz, td)
    y_p, u_p = simulate_locked(py.step, act, d.rate_hz, td)
    return (y_c, u_c, c_ctl), (y_p, u_p, py)


@pytest.mark.parametrize("scenario", ["step", "chirp", "saturating"])
def test_c_double_matches_python_closed_loop(libs, bundles, scenario):
    p = "ctl_a"
    d = bundles[p].design
    (y_c, u_c, c_ctl), (y_p, u_p, py) = _both(libs[(p, "double")], p, d, scenario)
    assert np.max(np.abs(u_c - u_p)) <= TOL.c_double_abs
    assert np.max(np.abs(y_c - y_p)) <= TOL.c_double_abs
    st = py.state
    cs = c_ctl.states()
    np.testing.assert_allclose(
        cs["qhinv"] + cs["q"] + cs["pd"],
        st["qhinv"] + st["q"] + st["pd"],
        rtol=0,
        atol=TOL.c_double_abs,
    )
    assert c_ctl.c.dhat == pytest.approx(st["dhat"], abs=TOL.c_double_abs)
    n_sat = int(np.sum(np.abs(u_p) >= d.tau_max))
    if scenario == "chirp":
        assert n_sat == 0
    if scenario == "saturating":
        assert n_sat > 50
    # the loop is stable with the Symbitron's delays: the run ends at rest
    assert abs(y_p[-1] - _scenario(scenario, d.rate_hz)[-1]) < 2.0 or scenario == "chirp"


@pytest.mark.parametrize("scenario", ["step", "chirp"])
def test_c_float_matches_python_closed_loop(libs, bundles, scenario):
    """Float C against the double reference; the step saturates during its D kick."""
    p = "ctl_a"
    d = bundles[p].design
    (y_c, u_c, _), (y_p, u_p, _) = _both(libs[(p, "float")], p, d, scenario, "float")
    scale = np.max(np.abs(u_p))
    assert np.max(np.abs(u_c - u_p)) <= FLOAT_REL * scale
    assert np.max(np.abs(y_c - y_p)) <= FLOAT_REL * scale
    assert np.max(np.abs(u_c - u_p)) > 0.0  # really single precision
    assert (np.sum(np.abs(u_p) >= d.tau_max) > 0) == (scenario == "step")


def test_c_float_long_saturation_tracks_python(libs, bundles):
    """In long bang-bang saturation a float rounding can flip single samples
    between clipped and unclipped, and the PD's gain (b0 ~ 90) then amplifies
    the tiny torque differences in u; so here only the spring torque is
    compared, within FLOAT_SAT_REL of the largest command (delay-free plant)."""
    p = "ctl_a"
    d = bundles[p].design
    (y_c, u_c, _), (y_p, u_p, _) = _both(
        libs[(p, "float")], p, d, "saturating", "float", act=SYMBITRON.without_delays()
    )
    scale = np.max(np.abs(u_p))
    assert np.max(np.abs(y_c - y_p)) <= FLOAT_SAT_REL * scale
    n_c, n_p = np.sum(np.abs(u_c) >= d.tau_max), np.sum(np.abs(u_p) >= d.tau_max)
    assert n_p > 100 and abs(int(n_c) - int(n_p)) <= 0.05 * n_p


def test_edge_designs_compile_and_agree(cc, tmp_path):
    """No torque limit (no saturation code) and K_D = 0 (second-order Q H_n^-1)."""
    from sea_design import DobFilter, PDGains
    from sea_design.discrete import discretize

    act = Actuator(0.9851, 1.9702, 1534.0, tau_max=None)
    d = discretize(act, PDGains(5.0, 0.0), 0.4, DobFilter(10.0), 1000.0, d_filter_hz=100.0)
    assert len(d.qhinv_a) == 3
    bundle = type("B", (), {"design": d, "provenance": {}})()
    out = _export(tmp_path, bundle, "edge")
    assert "tau_max" not in (out / "edge.c").read_text()
    lib = _lib(cc, [out], ["edge"], tmp_path)
    rng = np.random.default_rng(5)
    td, y = rng.normal(size=300) * 500, rng.normal(size=300) * 500
    c = CController(lib, "edge", d)
    u_c = np.array([c.step(a, b) for a, b in zip(td, y)])
    assert np.max(np.abs(u_c - DiscreteController(d).run(td, y))) <= TOL.c_double_abs
    assert np.max(np.abs(u_c)) > 1000.0  # nothing clipped


def test_reset_restarts(libs, bundles):
    p = "ctl_a"
    c = CController(libs[(p, "double")], p, bundles[p].design)
    first = [c.step(5.0, 1.0) for _ in range(10)]
    c.reset()
    assert c.states()["q"] == [0.0, 0.0] and c.c.dhat == 0.0
    assert [c.step(5.0, 1.0) for _ in range(10)] == first


def test_two_prefixes_link_into_one_library(cc, exports, bundles, tmp_path):
    lib = _lib(
        cc,
        [exports[("ctl_a", "double")], exports[("ctl_b", "double")]],
        ["ctl_a", "ctl_b"],
        tmp_path,
    )
    rng = np.random.default_rng(11)
    td, y = rng.normal(size=400) * 30, rng.normal(size=400) * 30
    outs = {}
    for p in ("ctl_a", "ctl_b"):
        d = bundles[p].design
        c = CController(lib, p, d)
        u_c = np.array([c.step(a, b) for a, b in zip(td, y)])
        u_p = DiscreteController(d).run(td, y)
        assert np.max(np.abs(u_c - u_p)) <= TOL.c_double_abs
        outs[p] = u_c
    assert np.max(np.abs(outs["ctl_a"] - outs["ctl_b"])) > 1.0  # two different controllers


def _nm(obj: Path) -> list[tuple[str, str]]:
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("no nm to list symbols")
    out = subprocess.run([nm, str(obj)], capture_output=True, text=True, check=True).stdout
    return [(ln.split()[-2], ln.split()[-1]) for ln in out.splitlines() if len(ln.split()) >= 2]


def test_symbols_prefixed_no_mutable_globals_no_malloc(cc, exports, tmp_path):
    for p in ("ctl_a", "ctl_b"):
        dir_ = exports[(p, "double")]
        for src in (f"{p}.c", f"{p}_design.c"):
            obj = tmp_path / (src + ".o")
            subprocess.run(
                [
                    cc,
                    "-std=c99",
                    "-O0",
                    *STRICT_WARNINGS,
                    "-c",
                    str(dir_ / src),
                    "-I",
                    str(dir_),
                    "-o",
                    str(obj),
                ],
                check=True,
            )
            for kind, name in _nm(obj):
                if kind in "TDBRC" and kind.isupper():  # defined, external
                    assert name.startswith(p + "_"), name
                assert kind not in "DdBb", f"mutable global {name} in {src}"  # .data / .bss
                assert "malloc" not in name and "free" != name
        text = (dir_ / f"{p}.c").read_text() + (dir_ / f"{p}_design.c").read_text()
        incs = set(re.findall(r"#include\s*(\S+)", text))
        assert incs <= {"<math.h>", f'"{p}.h"', f'"{p}_design.h"'}, incs
        src = (dir_ / f"{p}.c").read_text().splitlines()
        for i, line in enumerate(src):  # every coefficient carries a comment
            if line.startswith("static const"):
                assert src[i - 1].strip().startswith("/*"), line
        h = (dir_ / f"{p}.h").read_text()
        assert f"#ifndef {p.upper()}_H" in h and f"#define {p.upper()}_H" in h


# -- design formulas ---------------------------------------------------------------------


def _tune_fn(lib, p):
    f = getattr(lib, f"{p}_tune")
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_double] * 5 + [ctypes.POINTER(ctypes.c_double)] * 2
    return f


@pytest.mark.parametrize(
    "act, wd, zd",
    [
        (Actuator.symbitron(delays=False), 30.0, 1.0),
        (Actuator.symbitron(delays=False), 50.0, 0.7),
        (Actuator.symbitron(delays=False), 20.0, 1.3),
        (Actuator(0.01, 0.5, 300.0), 60.0, 1.0),
    ],
)
def test_tune_matches_python(libs, act, wd, zd):
    tune = _tune_fn(libs[("ctl_a", "double")], "ctl_a")
    kp, kd = ctypes.c_double(), ctypes.c_double()
    rc = tune(act.jm, act.bm, act.k, 2 * math.pi * wd, zd, ctypes.byref(kp), ctypes.byref(kd))
    assert rc == 0
    ref = tune_pd(act, wd, zd)
    assert kp.value == pytest.approx(ref.kp, rel=TOL.solver_rel)
    assert kd.value == pytest.approx(ref.kd, rel=TOL.solver_rel)


@pytest.mark.parametrize(
    "act, wd, zd",
    [
        (Actuator.symbitron(delays=False), 5.0, 1.5),  # needs K_P <= 0
        (Actuator(1.0, 200.0, 100.0), 3.0, 0.3),  # needs K_D < 0
    ],
)
def test_tune_infeasible_codes(libs, act, wd, zd):
    tune = _tune_fn(libs[("ctl_a", "double")], "ctl_a")
    kp, kd = ctypes.c_double(-7.0), ctypes.c_double(-7.0)
    rc = tune(act.jm, act.bm, act.k, 2 * math.pi * wd, zd, ctypes.byref(kp), ctypes.byref(kd))
    with pytest.raises(InfeasibleDesign) as exc:
        tune_pd(act, wd, zd)
    assert rc == {"kp > 0": 3, "kd >= 0": 2}[exc.value.constraint]
    assert kp.value == -7.0 and kd.value == -7.0
    assert tune(-1.0, act.bm, act.k, 1.0, 1.0, ctypes.byref(kp), ctypes.byref(kd)) == 1


def test_generated_formulas_are_reprefixed_copies(libs, exports):
    lib = libs[("ctl_b", "double")]
    f = lib.ctl_b_alpha_bound
    f.restype = ctypes.c_double
    f.argtypes = [ctypes.c_double] * 6
    args = (17.0, 2.0, 6000.0, 150.0, 3948.0, 88.9)
    assert f(*args) == pytest.approx(float(gen.alpha_bound(*args)), rel=TOL.double_rel)
    h = (exports[("ctl_b", "double")] / "ctl_b_design.h").read_text()
    assert "sea_" not in re.sub(r"sea_design|/\*.*?\*/", "", h, flags=re.S)


def test_makefile_builds_and_runs_example(exports, tmp_path):
    make = shutil.which("make")
    if make is None or shutil.which("cc") is None:
        pytest.skip("no make/cc to run the exported Makefile")
    dir_ = shutil.copytree(exports[("ctl_a", "float")], tmp_path / "mk")
    flags = "-std=c99 -O2 " + " ".join(STRICT_WARNINGS) + " -ffp-contract=off"
    run = subprocess.run(
        [make, "-s", f"CFLAGS={flags}"], cwd=dir_, capture_output=True, text=True, timeout=60
    )
    assert run.returncode == 0, run.stderr
    ex = subprocess.run([str(dir_ / "example")], capture_output=True, text=True, timeout=30)
    assert ex.returncode == 0 and "status 0" in ex.stdout


# -- CLI ---------------------------------------------------------------------------------

BASE = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000"]


def test_cli_writes_the_export(tmp_path, capsys):
    out = tmp_path / "ex"
    assert main(BASE + ["--ti", "0.001", "--to", "0.002", "--name", "hip", "-o", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {
        "hip.h",
        "hip.c",
        "hip_design.h",
        "hip_design.c",
        "Makefile",
        "example_main.c",
        "design.json",
    }
    meta = json.loads((out / "design.json").read_text())
    assert {
        "tool",
        "actuator",
        "demands",
        "gains",
        "alpha",
        "passivity",
        "discretization",
        "export",
    } <= set(meta)
    from sea_design import __version__

    assert meta["tool"]["version"] == __version__
    assert meta["actuator"]["ti"] == 0.001 and meta["passivity"]["actuator_has_delays"]
    assert meta["passivity"]["actuator_certified"]["ti"] == 0.0
    assert "delay-free" in meta["passivity"]["certified_model"]
    assert meta["passivity"]["certificate"]["model"] == "eq. (28) delay-free"
    assert meta["alpha"]["value"] == meta["alpha"]["alpha_max"]["alpha_max"]
    assert meta["alpha"]["passive"] is True
    assert meta["export"]["precision"] == "double"
    assert "hip" in capsys.readouterr().out


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--rate", "200"], "rate >= 10 x wd"),  # rate rule
        (["--wd", "5", "--zd", "1.5"], "K_P"),  # infeasible
        (["--alpha", "0.9"], "not passive"),  # non-passive alpha
        (["--name", "2bad"], "C identifier"),  # bad prefix
        (["--d-filter-hz", "600"], "Nyquist"),  # D filter above Nyquist
    ],
)
def test_cli_refusals(tmp_path, capsys, extra, fragment):
    out = tmp_path / "ex"
    assert main(BASE + extra + ["-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1
    assert not out.exists()


def test_cli_nonempty_folder_and_force(tmp_path, capsys):
    out = tmp_path / "ex"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(BASE + ["-o", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert main(BASE + ["--force", "-o", str(out)]) == 0
    assert (out / "sea_controller.c").exists() and (out / "keep.txt").exists()


def test_cli_allow_nonpassive_records_verdict(tmp_path):
    out = tmp_path / "ex"
    assert main(BASE + ["--alpha", "0.9", "--allow-nonpassive", "--float", "-o", str(out)]) == 0
    meta = json.loads((out / "design.json").read_text())
    assert meta["alpha"]["value"] == 0.9 and meta["alpha"]["passive"] is False
    assert meta["alpha"]["source"].startswith("user")
    assert meta["passivity"]["verdict"]["passive"] is False
    assert "float sea_controller_step(" in (out / "sea_controller.h").read_text()


@pytest.mark.slow
def test_cli_subprocess(tmp_path):
    out = tmp_path / "ex"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    run = subprocess.run(
        [sys.executable, "-m", "sea_design", *BASE, "--alpha", "0.5", "-o", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert json.loads((out / "design.json").read_text())["alpha"]["value"] == 0.5
    again = subprocess.run(
        [sys.executable, "-m", "sea_design", *BASE, "-o", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert again.returncode == 2 and again.stderr.count("\n") == 1


# -- issue 25 item 10: every number written into the C fits its type ----------------------


def _layer_args(tol, cap, gmax, vel):
    return [
        "--passivity-layer",
        "--pc-energy-tolerance",
        repr(tol),
        "--pc-energy-capacity",
        repr(cap),
        "--pc-max-attenuation",
        repr(gmax),
        "--pc-velocity-limit",
        repr(vel),
    ]


#: the extremes each type holds: tolerances whose reciprocal is just finite, normal minima
EXTREME_IN_RANGE = {
    # tau_max: the smallest of its physical range (docs/input_ranges.md), which both types hold
    "float": ["--float", "--tau-max", "1e-06", *_layer_args(3e-39, 1.2e-38, 1.2e-38, 1.2e-38)],
    "double": ["--tau-max", "1e-06", *_layer_args(1e-308, 2.3e-308, 2.3e-308, 2.3e-308)],
}


@pytest.mark.parametrize("precision", ["double", "float"])
def test_extreme_in_range_options_compile_strictly_with_their_values(cc, tmp_path, precision):
    out = tmp_path / "ex"
    assert main(BASE + EXTREME_IN_RANGE[precision] + ["--name", "x", "-o", str(out)]) == 0
    src = (out / "x.c").read_text()
    assert not re.search(r"[=,{(]\s*-?(inf|nan)\b", src.lower())  # no "inf.0" literal
    meta = json.loads((out / "design.json").read_text())
    lay = meta["passivity_layer"]
    suffix = "f" if precision == "float" else ""
    for name, value in [
        ("tau_max", meta["actuator"]["tau_max"]),
        ("pc_inv_tolerance", lay["inv_tolerance"]),
        ("pc_capacity", lay["parameters"]["energy_capacity"]),
        ("pc_max_attenuation", lay["parameters"]["max_attenuation"]),
        ("pc_velocity_limit", lay["parameters"]["velocity_limit"]),
    ]:
        lit = re.search(rf"x_{name} = (\S+);", src).group(1)
        assert lit == repr(float(value)) + suffix
        number = float(lit.rstrip("f"))
        if precision == "float":  # a normal, finite float: nothing became 0 or inf
            f32 = np.float32(number)
            assert np.isfinite(f32) and abs(f32) >= np.finfo(np.float32).tiny
    # -Wall -Wextra -Werror -pedantic: an overflowing or underflowing literal fails here
    exe = compile_executable(
        [out / "example_main.c", out / "x.c", out / "x_design.c"],
        tmp_path / "example",
        (*NOFMA, "-Werror=overflow"),
        include_dirs=[out],
        cc=cc,
    )
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "nan" not in run.stdout.lower(), run.stdout + run.stderr


@pytest.mark.parametrize(
    "extra, field, value",
    [
        # double: the reciprocal of the tolerance overflows; subnormal numbers
        (["--passivity-layer", "--pc-energy-tolerance", "1e-320"], "energy_tolerance", "1e-320"),
        (["--passivity-layer", "--pc-energy-tolerance", "5e-309"], "energy_tolerance", "5e-309"),
        (["--passivity-layer", "--pc-energy-capacity", "2.2e-308"], "energy_capacity", "2.2e-308"),
        # float: beyond the float range (reciprocals), below its normal range
        (["--float", "--passivity-layer", "--pc-energy-tolerance", "2.9e-39"],
         "energy_tolerance", "2.9e-39"),
        (["--float", "--passivity-layer", "--pc-energy-tolerance", "1e-300"],
         "energy_tolerance", "1e-300"),
        (["--float", "--passivity-layer", "--pc-energy-capacity", "1.1e-38"],
         "energy_capacity", "1.1e-38"),
        (["--float", "--passivity-layer", "--pc-max-attenuation", "1e-300"],
         "max_attenuation", "1e-300"),
        (["--float", "--passivity-layer", "--pc-velocity-limit", "1e-39"],
         "velocity_limit", "1e-39"),
        (["--float", "--alpha", "1e-300"], "alpha", "1e-300"),
    ],
)  # fmt: skip
def test_numbers_the_c_type_cannot_hold_are_refused(tmp_path, capsys, extra, field, value):
    out = tmp_path / "ex"
    assert main(BASE + extra + ["-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{field}={float(value)!r}" in err, err
    assert ("float" if "--float" in extra else "double") in err
    assert not out.exists()


@pytest.mark.parametrize("extra", [["--tau-max", "1e-310"], ["--float", "--tau-max", "1e-39"]])
def test_a_torque_limit_below_its_physical_range_is_refused(tmp_path, capsys, extra):
    """Below 1e-6 N m no torque limit is physical (and the C could not hold some): refused first."""
    out = tmp_path / "ex"
    assert main(BASE + extra + ["-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--tau-max" in err and "physical range" in err, err
    assert not out.exists()


def test_the_api_refuses_what_the_c_cannot_hold():
    """The same check where the files are rendered (sea-design design, the robot library)."""
    from sea_design.discrete import PassivityLayer
    from sea_design.errors import InvalidParameter

    b = design_export(
        SYMBITRON, 30.0, 1.0, 10.0, rate_hz=1000.0, passivity_layer=PassivityLayer(1e-39)
    )
    render_export(b, "ok", "double")  # 1e39 is a double
    with pytest.raises(InvalidParameter, match="1/energy_tolerance") as exc:
        render_export(b, "no", "float")
    assert exc.value.field == "energy_tolerance"
    with pytest.raises(InvalidParameter, match="not a finite double"):
        design_export(
            SYMBITRON, 30.0, 1.0, 10.0, rate_hz=1000.0, passivity_layer={"energy_tolerance": 1e-320}
        )
