"""CLI and sweep of the implemented tuning (issue 12): gains, export-c, sweep --map implemented,
and one actuator default (Table I with its delays) on every command."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
from tolerances import TOL

import sea_design as sd
from sea_design.cli import _parser, main
from sea_design.cli._common import actuator_from_args
from sea_design.discrete import discretize
from sea_design.model.gains import DobFilter, PDGains
from sea_design.model.sampled import sampled_loop
from sea_design.sweeps import implemented_map

TABLE_I = sd.Actuator.symbitron()


def test_gains_implemented_json_is_the_api(capsys):
    argv = ["gains", "--wd", "30", "--zd", "1", "--method", "implemented", "--rate", "1000"]
    assert main([*argv, "--alpha", "0.7", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    d = sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.7)
    assert out["feasible"] is True and out["method"] == "implemented"
    assert out["kp"] == d.kp and out["kd"] == d.kd
    assert out["bandwidth_hz_achieved"] == pytest.approx(30.0, rel=TOL.bandwidth_rel)
    assert out["stability"]["stable"] is True
    assert out["actuator"]["ti"] == 1e-3 and out["actuator"]["to"] == 2e-3
    assert out["rate_hz"] == 1000.0 and out["d_filter_hz"] == pytest.approx(250.0)
    # text output names the actuator with its delays
    assert main([*argv, "--alpha", "0.7", "--d-filter-hz", "200"]) == 0
    text = capsys.readouterr().out
    assert "T_i=1 ms, T_o=2 ms" in text and "implemented loop" in text


def test_gains_implemented_refusal_is_one_line_and_json(capsys):
    argv = ["gains", "--wd", "30", "--zd", "1.3", "--method", "implemented", "--rate", "1000"]
    assert main([*argv, "--alpha", "0.7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lowest peak reachable" in err[0]
    assert main([*argv, "--alpha", "0.7", "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] is False and out["constraint"] == "peak"
    # the named nearest demand is met
    peak = f"{out['lowest_peak_db'] + 0.001:.4f}"
    assert main([*argv, "--alpha", "0.7", "--peak-db", peak, "--json"]) == 0
    ok = json.loads(capsys.readouterr().out)
    assert ok["peak_db_achieved"] == pytest.approx(float(peak), abs=1e-6)


@pytest.mark.parametrize(
    "extra",
    [
        ["--rate", "1000"],  # --rate without --method implemented
        ["--method", "implemented"],  # no --rate
        ["--method", "implemented", "--rate", "1000", "--alpha", "1.2"],
        ["--method", "implemented", "--rate", "1000", "--d-filter-hz", "-3"],
    ],
)
def test_gains_bad_combinations_exit_2(extra, capsys):
    assert main(["gains", "--wd", "30", "--zd", "1", *extra]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_export_c_implemented_records_the_method(tmp_path, capsys):
    out = tmp_path / "c"
    argv = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000"]
    assert main([*argv, "--method", "implemented", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "implemented loop" in text and "T_i=1 ms" in text
    prov = json.loads((out / "design.json").read_text())
    assert prov["demands"]["method"] == "implemented"
    g = prov["gains"]
    d = sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha="max")
    assert g["kp"] == d.kp and g["alpha"] == d.alpha
    assert prov["alpha"]["value"] == d.alpha
    assert prov["discretization"]["d_filter_hz"] == pytest.approx(d.d_filter_hz, rel=1e-14)
    # the recorded coefficients are discretize's for the returned gains
    ref = discretize(TABLE_I, d, d.alpha, DobFilter(10.0), 1000.0)
    assert prov["discretization"]["pd_b"] == list(ref.pd_b)
    assert prov["discretization"]["qhinv_b"] == list(ref.qhinv_b)


def test_export_c_implemented_refuses_q_synth(tmp_path):
    argv = ["export-c", "--wd", "30", "--zd", "1", "--rate", "1000", "--q-synth"]
    assert main([*argv, "--method", "implemented", "-o", str(tmp_path / "x")]) == 2


_MINIMAL = {
    "gains": ["--wd", "30", "--zd", "1"],
    "alpha-max": ["--wd", "30", "--zd", "1", "--wq", "10"],
    "check": ["--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "0.5"],
    "export-c": ["--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000", "-o", "x"],
    "design": [],
    "synthesize-q": ["--wd", "30", "--zd", "1"],
}


@pytest.mark.parametrize(
    "cmd",
    [*_MINIMAL, "plot gains", "plot bode", "plot step", "plot identification", "plot coupling"],
)
def test_actuator_defaults_are_the_same_on_every_command(cmd):
    words = cmd.split()
    base = [*words, *_MINIMAL.get(cmd, []), *(["-o", "x.png"] if words[0] == "plot" else [])]
    p = _parser()
    assert actuator_from_args(p.parse_args(base)) == TABLE_I  # Table I with T_i, T_o
    free = actuator_from_args(p.parse_args([*base, "--no-delays"]))
    assert free == TABLE_I.without_delays()
    own = actuator_from_args(p.parse_args([*base, "--no-delays", "--ti", "0.002"]))
    assert (own.ti, own.to) == (0.002, 0.0)


def test_implemented_map_agrees_with_the_sampled_loop_and_the_tuner():
    ds = implemented_map(
        [1000.0, 1500.0], [0.0, 3e-3], [30.0, 50.0], [0.7, 1.0], alpha=0.7, tune=True
    )
    assert dict(ds.sizes) == {"rate_hz": 2, "delay_s": 2, "wd_hz": 2, "zd": 2}
    for rate in (1000.0, 1500.0):
        for delay in (0.0, 3e-3):
            act = sd.Actuator(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, delay / 3, 2 * delay / 3)
            for wd in (30.0, 50.0):
                for zd in (0.7, 1.0):
                    pt = ds.sel(rate_hz=rate, delay_s=delay, wd_hz=wd, zd=zd)
                    g = sd.tune_pd(TABLE_I, wd, zd)
                    loop = sampled_loop(
                        discretize(act, PDGains(g.kp, g.kd), 0.7, DobFilter(), rate), act
                    )
                    assert float(pt.paper_bandwidth_hz) == pytest.approx(
                        loop.bandwidth_hz(), rel=1e-7
                    )
                    assert float(pt.paper_peak_db) == pytest.approx(loop.peak_db(), abs=1e-4)
                    assert float(pt.paper_bandwidth_error) == pytest.approx(
                        loop.bandwidth_hz() / wd - 1.0, abs=1e-7
                    )
                    try:
                        d = sd.tune_pd(act, wd, zd, method="implemented", rate_hz=rate, alpha=0.7)
                    except sd.InfeasibleDesign as exc:
                        assert float(pt.implemented_feasible) == 0.0
                        assert float(pt.lowest_peak_db) == exc.details["lowest_peak_db"]
                        continue
                    assert float(pt.implemented_feasible) == 1.0
                    assert float(pt.implemented_kp) == pytest.approx(d.kp, rel=1e-9)
    # the delay-free 1 kHz loop: the paper's 30 Hz design reaches about 37 Hz (issue 12)
    free = ds.sel(rate_hz=1000.0, delay_s=0.0, wd_hz=30.0, zd=1.0)
    assert 0.1 < float(free.paper_bandwidth_error) < 0.4


def test_sweep_cli_writes_the_implemented_map(tmp_path, capsys):
    out = tmp_path / "m.nc"
    argv = ["sweep", "--map", "implemented", "--rate", "1000:2000:2", "--delay-ms", "0:3:2"]
    assert main([*argv, "--wd", "30", "--zd", "1", "--alpha", "0.7", "-o", str(out)]) == 0
    assert "median bandwidth error" in capsys.readouterr().out
    ds = xr.load_dataset(out)
    assert ds["paper_bandwidth_hz"].shape == (2, 2, 1, 1)
    assert np.all(np.isfinite(ds["paper_bandwidth_hz"].values))
    bad = ["sweep", "--map", "implemented", "--delay-ms", "-1:2", "-o", str(tmp_path / "b.nc")]
    assert main(bad) == 2
