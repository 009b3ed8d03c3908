"""Hostile inputs to the exported controller, PREFIX_tune at extreme scales, float at high rates.

Issue 16, items 13-15. References:

* hold semantics: a second controller fed the *cleaned* sequence (every
  invalid sample replaced by the previous valid one, written in the test)
  must produce the same commands; the latch is checked against the state
  before it;
* the C harness (ASan + UBSan) replays NaN/inf/huge inputs; its outputs are
  compared bit for bit with the Python reference and checked finite and clipped;
* PREFIX_tune: every OK result is checked finite and feasible, and against an
  independent bisection of the bandwidth residual written here;
* float at 30 kHz and 1 MHz: the float C in closed loop against the double
  Python reference, and bit for bit against the float32 reference.
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import subprocess

import numpy as np
import pytest
from c_controller import CController, probe_source
from test_discrete import simulate_locked
from tolerances import TOL

from sea_design import Actuator, DobFilter, PDGains, tune_pd
from sea_design._generated import formulas as gen
from sea_design.bench.simulation import filtered_step
from sea_design.cli import main
from sea_design.discrete import (
    FAULT_DESIRED,
    FAULT_LATCHED,
    FAULT_MEASURED,
    FAULT_NUMERIC,
    FAULT_VELOCITY,
    DiscreteController,
    discretize,
    float_precision_report,
)
from sea_design.export import render_all, render_design_header, render_design_source

try:
    from c_build import CompilerNotFound, compile_executable, compile_shared, find_cc
except ImportError:  # pragma: no cover
    pytest.skip("tests/c_build.py missing", allow_module_level=True)

NOFMA = ("-ffp-contract=off",)
ACT = Actuator.symbitron()
GAINS = PDGains(2.8272, 0.09787)
Q10 = DobFilter(10.0)


@pytest.fixture(scope="module")
def cc() -> str:
    try:
        return find_cc()
    except CompilerNotFound as exc:
        pytest.skip(f"no C compiler: {exc}")


def _design(rate: float = 1000.0, **kw):
    return discretize(ACT, GAINS, 0.6485, Q10, rate, **kw)


def _write(tmp, design, prefix, precision="double"):
    out = tmp / f"{prefix}_{precision}"
    out.mkdir(parents=True, exist_ok=True)
    for name, text in render_all(design, prefix, precision).items():
        (out / name).write_text(text)
    return out


def _lib(cc, out, prefix, tag=""):
    return ctypes.CDLL(
        str(
            compile_shared(
                [out / f"{prefix}.c", probe_source(out, [prefix])],
                out,
                NOFMA,
                name=f"lib{prefix}{tag}",
                cc=cc,
            )
        )
    )


def _hostile(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs with isolated and clustered NaN, +-inf, 1e308, -1e308 and just-out-of-range values."""
    rng = np.random.default_rng(seed)
    td = 60.0 * np.sin(np.arange(n) * 0.02) + rng.normal(size=n)
    y = 40.0 * np.sin(np.arange(n) * 0.02 + 0.4) + rng.normal(size=n)
    w = rng.normal(size=n)
    bad = [math.nan, math.inf, -math.inf, 1e308, -1e308, 2250.0001, -3e38]
    for i, k in enumerate(range(50, n - 50, 37)):
        (td, y, w)[i % 3][k] = bad[i % len(bad)]
    return td, y, w


def _cleaned(x: np.ndarray, limit: float) -> np.ndarray:
    out, held = x.copy(), 0.0
    for i, v in enumerate(x):
        if -limit <= v <= limit:
            held = v
        else:
            out[i] = held
    return out


# -- item 13, Python semantics --------------------------------------------------------------


def test_invalid_inputs_hold_the_last_valid_value():
    d = _design()
    td, y, _ = _hostile(1500, 1)
    a, b = DiscreteController(d), DiscreteController(d)
    u_dirty, flags = [], []
    for x1, x2 in zip(td, y):
        u_dirty.append(a.step(x1, x2))
        flags.append(a.fault)
    u_clean = b.run(_cleaned(td, d.input_limit), _cleaned(y, d.input_limit))
    assert np.array_equal(np.array(u_dirty), u_clean)  # same arithmetic on the held values
    assert np.all(np.isfinite(u_dirty)) and np.max(np.abs(u_dirty)) <= d.tau_max
    bad_td = ~((td >= -d.input_limit) & (td <= d.input_limit))
    bad_y = ~((y >= -d.input_limit) & (y <= d.input_limit))
    assert [bool(f & FAULT_DESIRED) for f in flags] == list(bad_td)
    assert [bool(f & FAULT_MEASURED) for f in flags] == list(bad_y)
    assert a.fault_count == int(np.sum(bad_td | bad_y)) and not a.latched


def test_a_long_run_of_invalid_samples_latches_zero_until_reset():
    d = _design()
    c = DiscreteController(d)
    for _ in range(30):
        c.step(20.0, 5.0)
    before = c.state
    outs = [c.step(20.0, math.nan) for _ in range(d.fault_hold_samples)]
    assert not c.latched and all(math.isfinite(u) for u in outs)
    assert c.step(20.0, math.nan) == 0.0 and c.latched and c.fault & FAULT_LATCHED
    frozen = c.state
    assert c.step(20.0, 5.0) == 0.0  # valid again: still latched
    assert c.state["q"] == frozen["q"] and c.state["pd"] == frozen["pd"]
    assert frozen["qhinv"] != before["qhinv"]  # the held samples did run
    c.reset()
    assert c.fault == 0 and c.fault_count == 0 and c.step(0.0, 0.0) == 0.0
    assert c.step(20.0, 5.0) != 0.0


def test_a_state_that_leaves_the_finite_range_is_zeroed_and_latched():
    c = DiscreteController(_design())
    x = c.state_vector()
    x[0] = 1e300
    c.set_state_vector(x)
    assert c.step(1.0, 1.0) == 0.0
    assert c.fault & FAULT_NUMERIC and c.latched
    assert not np.any(c.state_vector())


# -- item 13, the C under ASan/UBSan ----------------------------------------------------------


def _harness(p: str, real: str, layer: bool) -> str:
    fmt = "%.17g"  # the exact double value (of the float, too)
    call = f"{p}_step_pc(&c, td, y, w)" if layer else f"{p}_step(&c, td, y)"
    return f"""#include <stdio.h>
#include <stdlib.h>
#include "{p}.h"
int main(int argc, char **argv)
{{
    {p}_t c;
    char a[64], b[64], e[64];
    FILE *f = fopen(argv[argc - 1], "r");
    if (!f) return 2;
    {p}_init(&c);
    while (fscanf(f, "%63s %63s %63s", a, b, e) == 3) {{
        {real} td = ({real})strtod(a, 0), y = ({real})strtod(b, 0), w = ({real})strtod(e, 0);
        {real} u = {call};
        (void)w;
        printf("{fmt} %d %ld\\n", (double)u, c.fault, c.fault_count);
    }}
    fclose(f);
    return 0;
}}
"""


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("layer", [False, True])
def test_c_harness_survives_hostile_inputs_under_sanitizers(cc, tmp_path, precision, layer):
    d = _design(passivity_layer=True if layer else None)
    p = "hostile"
    out = _write(tmp_path, d, p, precision)
    td, y, w = _hostile(1200, 7)
    w[300:320] = math.nan  # a run of bad velocities
    y[600 : 600 + d.fault_hold_samples + 3] = math.inf  # a run that latches
    data = tmp_path / "in.txt"
    data.write_text(
        "".join(f"{float(a)!r} {float(b)!r} {float(c)!r}\n" for a, b, c in zip(td, y, w))
    )
    src = tmp_path / "h.c"
    src.write_text(_harness(p, precision, layer))
    exe = compile_executable(
        [src, out / f"{p}.c"],
        tmp_path / "h",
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
    rows = [ln.split() for ln in run.stdout.splitlines()]
    u_c = np.array([float(r[0]) for r in rows])
    faults = [int(r[1]) for r in rows]
    assert len(u_c) == len(td)
    assert np.all(np.isfinite(u_c)) and np.max(np.abs(u_c)) <= d.tau_max
    ref = DiscreteController(d, precision)
    step = ref.step_pc if layer else (lambda a, b, _w: ref.step(a, b))
    u_p, f_p = [], []
    for a, b, c in zip(td, y, w):
        u_p.append(step(a, b, c))
        f_p.append(ref.fault)
    assert np.array_equal(u_c, np.array(u_p)) and faults == f_p  # bit for bit, same faults
    assert faults[-1] & FAULT_LATCHED and np.all(u_c[600 + d.fault_hold_samples :] == 0.0)
    assert any(f & FAULT_VELOCITY for f in faults) == layer


# -- item 14 ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tune(cc, tmp_path_factory):
    out = tmp_path_factory.mktemp("tune")
    (out / "t_design.c").write_text(render_design_source("t"))
    (out / "t_design.h").write_text(render_design_header("t"))
    lib = ctypes.CDLL(str(compile_shared([out / "t_design.c"], out, cc=cc)))
    f = lib.t_tune
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_double] * 5 + [ctypes.POINTER(ctypes.c_double)] * 2

    def call(*args):
        kp, kd = ctypes.c_double(-7.0), ctypes.c_double(-7.0)
        rc = f(*args, ctypes.byref(kp), ctypes.byref(kd))
        return rc, kp.value, kd.value

    return call


@pytest.mark.parametrize(
    "jm, bm, k, wd, zd",
    [
        (0.9851, 1.9702, 1534.0, 1e-308, 1.0),
        (0.9851, 1.9702, 1534.0, 1e100, 1.0),
        (0.9851, 1.9702, 1534.0, 2 * math.pi * 30, 1e308),
        (1e-300, 1.9702, 1534.0, 2 * math.pi * 30, 1.0),
        (0.9851, 1e300, 1534.0, 100.0, 1.0),
        (0.9851, 1.9702, 1534.0, 1e300, 1e-300),
    ],
)
def test_tune_refuses_results_that_are_not_finite(tune, jm, bm, k, wd, zd):
    rc, kp, kd = tune(jm, bm, k, wd, zd)
    assert rc != 0 and kp == -7.0 and kd == -7.0


def _bisect_omega_c(wd: float, zd: float, sigma: float, lo: float) -> float:
    """omega_c with residual 0 by plain bisection (the residual rises in omega_c)."""
    hi = 2.0 * max(wd, lo)
    for _ in range(2100):
        if gen.bandwidth_residual(hi, wd, zd, sigma) > 0.0:
            break
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gen.bandwidth_residual(mid, wd, zd, sigma) <= 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def test_tune_ok_is_always_finite_and_feasible(tune):
    rng = np.random.default_rng(16)
    n_ok = 0
    for _ in range(400):
        jm, bm, k = 10 ** rng.uniform(-6, 3), 10 ** rng.uniform(-4, 3), 10 ** rng.uniform(0, 6)
        wd, zd = 10 ** rng.uniform(-2, 5), 10 ** rng.uniform(-1.5, 1.5)
        rc, kp, kd = tune(jm, bm, k, wd, zd)
        if rc != 0:
            assert kp == -7.0 and kd == -7.0
            continue
        n_ok += 1
        assert math.isfinite(kp) and math.isfinite(kd) and kp > 0 and kd >= 0
        sigma, wn = bm / (2 * jm), math.sqrt(k / jm)
        wc = _bisect_omega_c(wd, zd, sigma, max(sigma / zd, wn))
        assert kp == pytest.approx(wc * wc * jm / k - 1.0, rel=1e-9, abs=1e-12)
    assert n_ok > 100


# -- item 15 ----------------------------------------------------------------------------------


@pytest.mark.parametrize("rate", [30e3, 1e6])
def test_float_at_high_rates_tracks_the_double_reference(cc, tmp_path, rate):
    act = ACT.without_delays()
    pd = tune_pd(act, 30.0, 1.0)
    d = discretize(act, pd, 0.6485, Q10, rate)
    rep = float_precision_report(d)
    assert rep["ok"] and rep["z_form_coefficient_error"] > rep["limit"]  # 0.2 would fail
    out = _write(tmp_path, d, "fast", "float")
    c_ctl = CController(_lib(cc, out, "fast"), "fast", d, "float")
    n = int(0.12 * rate)
    td = filtered_step(np.arange(n) / rate, 10.0, 20.0, 0.005)
    y_c, u_c = simulate_locked(c_ctl.step, act, rate, td)
    y_p, _ = simulate_locked(DiscreteController(d).step, act, rate, td)
    assert np.max(np.abs(y_c - y_p)) <= TOL.float_loop_rel * 10.0
    assert abs(y_p[-1] - 10.0) < 0.05 and not np.any(np.abs(u_c) >= d.tau_max)
    m = min(n, 4000)  # bit for bit against the (slow) float32 reference on a prefix
    c_ctl.reset()
    _, u_c2 = simulate_locked(c_ctl.step, act, rate, td[:m])
    _, u_f = simulate_locked(DiscreteController(d, "float").step, act, rate, td[:m])
    assert np.array_equal(u_c2, u_f)


def test_float_is_refused_with_the_reason_where_it_cannot_work(tmp_path, capsys):
    d = discretize(ACT.without_delays(), tune_pd(ACT, 30.0, 1.0), 0.6485, Q10, 1e8)
    rep = float_precision_report(d)
    assert not rep["ok"] and "arithmetic" in rep["reason"]
    with pytest.raises(ValueError, match="single precision"):
        render_all(d, "k", "float")
    args = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1e8", "--float"]
    assert main(args + ["-o", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "single precision" in err and err.count("\n") == 1


def test_float_example_at_30_khz_runs_without_saturating(tmp_path):
    make = shutil.which("make")
    if make is None or shutil.which("cc") is None:
        pytest.skip("no make/cc to run the exported Makefile")
    out = tmp_path / "ex"
    args = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "30000", "--float"]
    assert main(args + ["-o", str(out)]) == 0
    flags = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off"
    run = subprocess.run([make, "-s", f"CFLAGS={flags}"], cwd=out, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    ex = subprocess.run([str(out / "example")], capture_output=True, text=True, timeout=60)
    assert ex.returncode == 0 and "nan" not in ex.stdout.lower()
    rows = [ln for ln in ex.stdout.splitlines() if ln.startswith("t =")]
    late = [ln for ln in rows if float(ln.split()[2]) >= 0.02]
    assert late and not any("saturated" in ln for ln in late)  # only the step's D kick clips
    tau_k = float(rows[-1].split("tau_k =")[1].split()[0])
    assert abs(tau_k - 22.5) < 0.15 * 22.5  # the 0.1 tau_max step, settling


# -- issue 25 item 13: the counters saturate ---------------------------------------------------


def _counter_harness(p: str, real: str) -> str:
    P = p.upper()
    return f"""#include <limits.h>
#include <stdio.h>
#include "{p}.h"
int main(void)
{{
    /* one below the cap, and the largest long (what a 32-bit long holds at the cap) */
    const long presets[3] = {{{P}_COUNT_MAX - 3L, {P}_COUNT_MAX, LONG_MAX}};
    {p}_t c;
    int i, j;
    for (j = 0; j < 3; ++j) {{
        {p}_init(&c);
        c.fault_count = presets[j];
        c.hold_count = presets[j];
        for (i = 0; i < 6; ++i) {{
            /* beyond the input limit: invalid, so both counters count */
            {real} u = {p}_step(&c, ({real})1e30, ({real})5);
            printf("%d %ld %ld %d %.17g\\n", j, c.fault_count, c.hold_count, c.fault, (double)u);
        }}
    }}
    {p}_reset(&c);
    printf("reset %ld %ld %d\\n", c.fault_count, c.hold_count, c.fault);
    return 0;
}}
"""


@pytest.mark.parametrize("precision", ["double", "float"])
def test_fault_and_hold_counts_saturate_instead_of_overflowing(cc, tmp_path, precision):
    """Counters preset at their cap (and at LONG_MAX) under UBSan: no signed overflow."""
    d = _design()
    p = "cnt"
    out = _write(tmp_path, d, p, precision)
    header = (out / f"{p}.h").read_text()
    assert "#define CNT_COUNT_MAX 2147483647L" in header
    src = tmp_path / "cnt_main.c"
    src.write_text(_counter_harness(p, precision))
    exe = compile_executable(
        [src, out / f"{p}.c"],
        tmp_path / "cnt",
        NOFMA,
        include_dirs=[out],
        sanitizers=("undefined",),  # signed overflow included; no recover: it aborts
        cc=cc,
    )
    env = dict(os.environ, UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1")
    run = subprocess.run([str(exe)], capture_output=True, text=True, env=env, timeout=60)
    assert run.returncode == 0 and "runtime error" not in run.stderr, run.stderr
    lines = run.stdout.splitlines()
    rows = [tuple(int(v) for v in ln.split()[:4]) + (float(ln.split()[4]),) for ln in lines[:-1]]
    cap = 2**31 - 1
    long_max = rows[-1][1]  # the platform's LONG_MAX, where the third preset stays
    assert long_max >= cap
    for j, start in enumerate([cap - 3, cap, long_max]):
        got = [r for r in rows if r[0] == j]
        assert len(got) == 6
        want = [start if start >= cap else min(start + i + 1, cap) for i in range(6)]
        assert [r[1] for r in got] == want  # fault_count
        assert [r[2] for r in got] == want  # hold_count, the same run of invalid samples
        # the long run is latched: command 0, fault word latched + desired invalid
        assert all(r[3] == FAULT_LATCHED | FAULT_DESIRED and r[4] == 0.0 for r in got)
    assert lines[-1] == "reset 0 0 0"
