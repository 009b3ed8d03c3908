"""The exported C of implemented designs, on an independent plant simulation with the delays.

The C (strict C99, no fused multiply-adds) is driven through ctypes by the RK4
simulation of ``reference_models.simulate_locked_rk4`` (eq. 1 with the output
locked, the hold and T_i, T_o as switch instants, fractional delays
included); the DTFT of its impulse response must show the demanded
bandwidth and the target peak.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from c_controller import CController, probe_source
from reference_models import impulse_metrics, simulate_locked_rk4
from tolerances import TOL

from sea_design import Actuator
from sea_design.export import design_export, render_export, write_export
from sea_design.tuning import target_peak_db

try:
    from c_build import CompilerNotFound, compile_shared, find_cc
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
