"""The exported C of implemented designs, on an independent plant simulation with the delays.

The C (strict C99, no fused multiply-adds) is driven through ctypes by the RK4
simulation of ``reference_models.simulate_locked_rk4`` (eq. 1 with the output
locked, the hold and T_i, T_o as switch instants, fractional delays
included); the DTFT of its impulse response must show the demanded
bandwidth and the target peak.
"""

from __future__ import annotations

import ctypes
import json
import re
import subprocess

import numpy as np
import pytest
from c_controller import CController, probe_source
from reference_models import impulse_metrics, simulate_locked_rk4
from tolerances import TOL

from sea_design import Actuator
from sea_design.export import design_export, render_export, write_export
from sea_design.export.render import model_damping
from sea_design.tuning import target_peak_db

try:
    from c_build import CompilerNotFound, compile_executable, compile_shared, find_cc
except ImportError:  # pragma: no cover - the shared helper is part of the suite
    pytest.skip("tests/c_build.py missing", allow_module_level=True)

TABLE_I = Actuator.symbitron()


@pytest.fixture(scope="module")
def cc() -> str:
    try:
        return find_cc()
    except CompilerNotFound as exc:
        pytest.skip(f"no C compiler: {exc}")


@pytest.mark.parametrize(
    "wd, zd, alpha, rate",
    [(30.0, 1.0, None, 1000.0), (30.0, 0.9, 0.7, 1500.0)],  # 1500 Hz: T_i = 1.5 samples
)
def test_exported_c_of_an_implemented_design_meets_the_demand(cc, tmp_path, wd, zd, alpha, rate):
    bundle = design_export(TABLE_I, wd, zd, 10.0, rate_hz=rate, alpha=alpha, method="implemented")
    assert bundle.provenance["gains"]["method"] == "implemented"
    prefix = "impl"
    out = tmp_path / "c"
    write_export(out, render_export(bundle, prefix, "double"), force=True)
    lib_path = compile_shared(
        [out / f"{prefix}.c", out / f"{prefix}_design.c", probe_source(out, [prefix])],
        tmp_path / "lib",
        ("-ffp-contract=off",),
        include_dirs=[out],
        cc=cc,
    )
    ctl = CController(ctypes.CDLL(str(lib_path)), prefix, bundle.design)
    n = int(3.0 * rate)
    imp = np.zeros(n)
    imp[0] = 1.0
    tk, u = simulate_locked_rk4(TABLE_I, ctl, imp, rate, substeps=10)
    assert np.max(np.abs(u)) < TABLE_I.tau_max  # linear: the limit is never reached
    bw, peak = impulse_metrics(tk, rate)
    target = target_peak_db(TABLE_I, wd, zd)
    # the acceptance target of the issue, and the tuner's own measurement, tightly
    assert bw == pytest.approx(wd, rel=TOL.implemented_bandwidth_rel)
    assert peak == pytest.approx(target, abs=TOL.implemented_peak_db_abs)
    assert bw == pytest.approx(bundle.pd.bandwidth_hz_achieved, rel=TOL.implemented_reference_rel)
    assert peak == pytest.approx(bundle.pd.peak_db_achieved, abs=TOL.implemented_reference_db_abs)
    assert bundle.design.alpha == bundle.pd.alpha


@pytest.fixture(scope="module")
def implemented_bundle():
    """The default of ``sea-design design``: Table I, 30 Hz, zeta_d = 1, 1 kHz, implemented."""
    return design_export(TABLE_I, 30.0, 1.0, 10.0, rate_hz=1000.0, method="implemented")


_GAINS_LINE = re.compile(r"^exported gains .*: K_P = (\S+), K_D = (\S+) s$", re.M)
_RETUNE_LINE = re.compile(
    r"^retune at their delay-free equivalent demand \((\S+) Hz, damping (\S+)\): "
    r"status (\d+), K_P = (\S+), K_D = (\S+) s$",
    re.M,
)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_example_of_an_implemented_export_prints_the_exported_gains(
    cc, tmp_path, implemented_bundle, precision
):
    """Issue 21: the example's gains (and its online retune) are those of design.json."""
    prefix = "impl"
    out = tmp_path / "c"
    write_export(out, render_export(implemented_bundle, prefix, precision), force=True)
    meta = json.loads((out / "design.json").read_text())
    assert meta["gains"]["method"] == "implemented"
    kp, kd = meta["gains"]["kp"], meta["gains"]["kd"]
    exe = compile_executable(
        [out / "example_main.c", out / f"{prefix}.c", out / f"{prefix}_design.c"],
        tmp_path / "example",
        ("-ffp-contract=off",),
        include_dirs=[out],
        cc=cc,
    )
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    ((p_kp, p_kd),) = _GAINS_LINE.findall(run.stdout)
    assert float(p_kp) == kp and float(p_kd) == kd  # printed with %.17g: exact
    ((bw, zeta, status, r_kp, r_kd),) = _RETUNE_LINE.findall(run.stdout)
    assert int(status) == 0
    assert float(r_kp) == pytest.approx(kp, rel=1e-12)
    assert float(r_kd) == pytest.approx(kd, rel=1e-12)
    assert float(bw) == pytest.approx(meta["discretization"]["prewarp_hz"], rel=1e-9)
    assert float(zeta) == pytest.approx(model_damping(implemented_bundle.design), rel=1e-9)
    assert "reproduces the exported gains" in run.stdout
    # the corrected gains of the demand are not the deployed ones (the 0.3173)
    corrected = design_export(TABLE_I, 30.0, 1.0, 10.0, rate_hz=1000.0).design
    assert abs(corrected.kp - kp) > 0.1 * kp


def test_summary_names_the_method_the_rate_and_the_prewarp_frequency(implemented_bundle):
    files = render_export(implemented_bundle, "impl", "double")
    meta = json.loads(files["design.json"])
    g, prewarp = meta["gains"], meta["discretization"]["prewarp_hz"]
    for name in ("impl.h", "impl.c"):
        text = " ".join(ln.lstrip(" *") for ln in files[name].splitlines())
        text = re.sub(r"\s+", " ", text)
        assert f'gains: method "implemented", tuned at {g["rate_hz"]:g} Hz on the loop' in text
        assert f"for {g['bandwidth_hz']:g} Hz, zeta_d = {g['damping']:g}" in text
        assert (
            f"Tustin prewarped at {prewarp:.10g} Hz, the delay-free continuous -3 dB "
            "bandwidth of H_n with these gains" in text
        )
        assert f"the loop that runs reaches {g['bandwidth_hz_achieved']:.4g} Hz" in text
    assert prewarp == pytest.approx(17.39, abs=0.01) and g["rate_hz"] == 1000.0
    header = files["impl.h"]
    assert f"#define IMPL_KP {g['kp']!r}" in header and f"#define IMPL_KD {g['kd']!r}" in header
    corrected = render_export(design_export(TABLE_I, 30.0, 1.0, 10.0, rate_hz=1000.0), "c")
    assert 'gains: method "corrected", the corrected bandwidth equation (13)' in corrected["c.h"]
    assert "(no sample rate)" in corrected["c.h"]
