"""``--uncertainty`` on alpha-max, check and sweep (issue 14, part 1).

References: the API (a thin CLI must print what it returns) and, for the sweep,
the scalar robust α_max of the same physical design.
"""

from __future__ import annotations

import json
import math

import pytest
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main

TABLE_I = sd.Actuator.symbitron(delays=False)
SPEC = "jm=10%,bm=30%,k=5%"
BOX = {"jm": 0.10, "bm": 0.30, "k": 0.05}


def test_alpha_max_uncertainty_json_matches_api(capsys):
    rc = main(
        [
            "alpha-max",
            "--no-delays",
            "--wd",
            "30",
            "--zd",
            "1",
            "--wq",
            "10",
            "--uncertainty",
            SPEC,
            "--json",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    ref = sd.alpha_max(TABLE_I, sd.tune_pd(TABLE_I, 30.0, 1.0), 10.0, uncertainty=BOX)
    assert out["alpha_max"] == ref.alpha and out["certified"] is True
    assert out["worst_params"] == ref.worst_params
    assert out["nominal_alpha_max"] == ref.nominal_alpha
    assert out["uncertainty"]["jm"] == list(ref.uncertainty.jm)


def test_alpha_max_uncertainty_table(capsys):
    rc = main(
        ["alpha-max", "--no-delays", "--wd", "30", "--zd", "1", "--wq", "10", "--uncertainty", SPEC]
    )
    text = capsys.readouterr().out
    assert rc == 0
    assert "robust alpha_max" in text and "worst plant" in text and "sampled estimate" in text


def test_absolute_interval_on_the_cli(capsys):
    rc = main(
        [
            "alpha-max",
            "--no-delays",
            "--wd",
            "30",
            "--zd",
            "1",
            "--wq",
            "10",
            "--json",
            "--uncertainty",
            "jm=0.9:1.1,bm=1.5:2.5",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    ref = sd.alpha_max(
        TABLE_I,
        sd.tune_pd(TABLE_I, 30.0, 1.0),
        10.0,
        uncertainty={"jm": (0.9, 1.1), "bm": (1.5, 2.5)},
    )
    assert rc == 0 and out["alpha_max"] == ref.alpha


def test_check_uncertainty_verdicts(capsys):
    base = ["check", "--no-delays", "--wd", "30", "--zd", "1", "--wq", "10", "--json"]
    rc = main([*base, "--alpha", "0.64"])
    assert rc == 0 and json.loads(capsys.readouterr().out)["passive"] is True
    rc = main([*base, "--alpha", "0.64", "--uncertainty", SPEC])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1 and out["passive"] is False and out["certified"] is True
    assert out["worst_params"]["bm"] == pytest.approx(TABLE_I.bm * 0.7, rel=TOL.double_rel)
    rc = main([*base, "--alpha", "0.6", "--uncertainty", SPEC])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["passive"] is True and out["certified"] is True


@pytest.mark.parametrize(
    "spec",
    ["jm=10", "jm=abc%", "mass=10%", "jm=10%,jm=20%", "jm=-5%", "jm=1:x", "jm", ",", "jm=100%"],
)
def test_bad_uncertainty_exits_2_one_line(spec, capsys):
    rc = main(
        ["alpha-max", "--no-delays", "--wd", "30", "--zd", "1", "--wq", "10", "--uncertainty", spec]
    )
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_default_delays_with_uncertainty_exit_2(capsys):
    # the default actuator is Table I with its measured delays: the robust map refuses it
    rc = main(["alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--uncertainty", SPEC])
    err = capsys.readouterr().err
    assert rc == 2 and "--no-delays" in err and len(err.strip().splitlines()) == 1


def test_delays_with_uncertainty_exit_2(capsys):
    rc = main(
        [
            "alpha-max",
            "--wd",
            "30",
            "--zd",
            "1",
            "--wq",
            "10",
            "--ti",
            "0.001",
            "--uncertainty",
            SPEC,
        ]
    )
    err = capsys.readouterr().err
    assert rc == 2 and "delay-free" in err and len(err.strip().splitlines()) == 1


def test_robust_sweep_map(tmp_path, capsys):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "robust.nc"
    tau = TABLE_I.jm / TABLE_I.bm
    rc = main(
        [
            "sweep",
            "--jm-bm",
            f"{tau!r}",
            "--wd",
            "30:40:2",
            "--zd",
            "0.7:1:2",
            "-o",
            str(out),
            "--no-plot",
            "--quiet",
            "--uncertainty",
            SPEC,
        ]
    )
    assert rc == 0
    ds = xr.open_dataset(out)
    assert "alpha_nominal" in ds and bool((ds.alpha_max <= ds.alpha_nominal).all())
    assert bool(ds.certified.all())
    for wd in (30.0, 40.0):
        for zd in (0.7, 1.0):
            ref = sd.alpha_max(TABLE_I, sd.tune_pd(TABLE_I, wd, zd), 10.0, uncertainty=BOX)
            got = float(ds.alpha_max.sel(jm_bm=tau, wd_hz=wd, zd=zd))
            assert abs(got - ref.alpha) <= TOL.alpha_abs
            nominal = float(ds.alpha_nominal.sel(jm_bm=tau, wd_hz=wd, zd=zd))
            assert abs(nominal - ref.nominal_alpha) <= TOL.alpha_abs
            assert not math.isnan(float(ds.omega_critical.sel(jm_bm=tau, wd_hz=wd, zd=zd)))


@pytest.mark.parametrize("spec", ["jm=0.9:1.1", "delay=10%"])
def test_robust_sweep_needs_relative_widths(spec, tmp_path, capsys):
    rc = main(
        [
            "sweep",
            "--jm-bm",
            "0.5",
            "--wd",
            "30",
            "--zd",
            "1",
            "-o",
            str(tmp_path / "x.nc"),
            "--no-plot",
            "--quiet",
            "--uncertainty",
            spec,
        ]
    )
    assert rc == 2 and len(capsys.readouterr().err.strip().splitlines()) == 1
