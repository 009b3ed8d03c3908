"""Sweep engine (issue 5): certified maps, Dask, checkpoint/resume, CLI ranges."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main
from sea_design.passivity.rational import alpha_max_rational, normalized_model
from sea_design.sweeps.engine import sweep

JM_BM = np.geomspace(0.1, 10, 7)
WD = np.linspace(20, 50, 5)
ZD = np.linspace(0.7, 1.5, 4)


@pytest.fixture(scope="module")
def small_map():
    return sweep(JM_BM, WD, ZD, 10.0, chunk_size=37)


def test_dataset_layout_and_attributes(small_map):
    ds = small_map
    assert ds["alpha_max"].dims == ("jm_bm", "wd_hz", "zd")
    for v in ("alpha_max", "certified", "omega_critical", "omega_c", "feasible"):
        assert "long_name" in ds[v].attrs and "units" in ds[v].attrs
    assert ds["omega_critical"].attrs["units"] == "rad/s"
    assert bool(ds["certified"].where(ds["kd_feasible"], True).all())


def test_points_agree_with_scalar_api_on_table_i(small_map):
    """The sweep point at Table I's j_m/b_m equals sd.alpha_max on the tuned design."""
    act = sd.Actuator.symbitron(delays=False)
    ds = sweep([act.jm_bm], WD, ZD, 10.0)
    for w in WD:
        for z in ZD:
            a = float(ds["alpha_max"].sel(jm_bm=act.jm_bm, wd_hz=w, zd=z))
            try:
                d = sd.tune_pd(act, w, z)
            except sd.InfeasibleDesign:
                assert not bool(ds["feasible"].sel(jm_bm=act.jm_bm, wd_hz=w, zd=z))
                continue
            ref = sd.alpha_max(act, d, 10.0)
            # the two parametrize the same design with different float roundings
            assert a == pytest.approx(ref.alpha, abs=2 * TOL.alpha_abs)


def test_every_point_never_above_exact_and_within_tolerance(small_map):
    ds = small_map
    rng = np.random.default_rng(5)
    idx = [tuple(rng.integers(0, n) for n in ds["alpha_max"].shape) for _ in range(40)]
    for i, j, k in idx:
        wc = float(ds["omega_c"][i, j, k])
        if not np.isfinite(wc):
            continue
        r = alpha_max_rational(
            normalized_model(JM_BM[i], wc, ZD[k], 2 * math.pi * 10.0, 1 / math.sqrt(2))
        )
        a = float(ds["alpha_max"][i, j, k])
        true_upper = 1.0 if r.alpha_upper is None else r.alpha_upper
        assert a <= true_upper
        assert abs(a - r.alpha) <= TOL.alpha_abs


def test_against_dense_frequency_grid(small_map):
    ds = small_map
    w = np.geomspace(1e-2, 1e4, 400_000)
    s = 1j * w
    wq = 2 * math.pi * 10.0
    q = wq**2 / (s * s + math.sqrt(2) * wq * s + wq**2)
    for i in (0, 3, 6):
        for k in (0, 3):
            wc = float(ds["omega_c"][i, 2, k])
            zc = (s + 1 / JM_BM[i]) / (s * s + 2 * ZD[k] * wc * s + wc * wc)
            den = (q * zc).real
            m = den > 0
            grid = min(1.0, float((zc.real[m] / den[m]).min()))
            a = float(ds["alpha_max"][i, 2, k])
            assert a <= grid * (1 + 1e-12)
            assert grid - a < 1e-6  # the grid's own error near a smooth minimum


def test_kd_infeasible_points_are_nan():
    # very low bandwidth at high damping on a lightly damped motor needs K_D < 0
    ds = sweep([0.001], [1.0], [3.0], 10.0, omega_n=1.0)
    assert not bool(ds["kd_feasible"].item())
    assert math.isnan(float(ds["alpha_max"].item()))


def test_dask_local_cluster_identical_to_in_process(small_map):
    from dask.distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        ds = sweep(JM_BM, WD, ZD, 10.0, chunk_size=37, scheduler=client)
    xr.testing.assert_identical(ds, small_map)


def test_local_workers_identical_to_in_process(small_map):
    ds = sweep(JM_BM, WD, ZD, 10.0, chunk_size=37, workers=2)
    xr.testing.assert_identical(ds, small_map)


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "sea_design", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_kill_and_resume_gives_identical_file(tmp_path):
    args = [
        "sweep",
        "--jm-bm",
        "0.1:10:40",
        "--wd",
        "20:50:40",
        "--zd",
        "0.7:1.5:40",
        "--chunk-size",
        "200",
        "--quiet",
        "--no-plot",
    ]
    ref = _cli(*args, "-o", "ref.nc", cwd=tmp_path)
    assert ref.returncode == 0, ref.stderr
    proc = subprocess.Popen(
        [sys.executable, "-m", "sea_design", *args, "-o", "map.nc"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    ckpt = tmp_path / "map.nc.chunks"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(ckpt.glob("chunk_*.chunk"))) < 3:
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    finished = list(ckpt.glob("chunk_*.chunk"))
    assert proc.returncode == 130, err
    assert "resume" in err and not (tmp_path / "map.nc").exists()
    assert 3 <= len(finished) < 320
    res = _cli(*args, "-o", "map.nc", "--resume", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "map.nc").read_bytes() == (tmp_path / "ref.nc").read_bytes()


def test_resume_refuses_a_different_sweep(tmp_path):
    from sea_design.sweeps.store import CheckpointMismatch

    sweep(JM_BM, WD, ZD, 10.0, checkpoint=str(tmp_path / "c"))
    with pytest.raises(CheckpointMismatch):
        sweep(JM_BM, WD, ZD, 12.0, checkpoint=str(tmp_path / "c"), resume=True)


@pytest.mark.parametrize(
    "bad",
    [
        ["--jm-bm", "0:10"],
        ["--jm-bm", "-1:10"],
        ["--wd", "50:20"],
        ["--zd", "1:2:0"],
        ["--wd", "abc"],
        ["--zd", "0.7:x"],
        ["--wd", "20:50:2.5"],
        ["--workers", "0"],
    ],
)
def test_bad_ranges_exit_2_with_one_line(bad, tmp_path, capsys):
    rc = main(["sweep", *bad, "-o", str(tmp_path / "x.nc"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_cli_writes_netcdf_csv_and_plot(tmp_path):
    rc = main(
        [
            "sweep",
            "--jm-bm",
            "0.2:5:4",
            "--wd",
            "30",
            "--zd",
            "0.7:1.5:3",
            "--quiet",
            "-o",
            str(tmp_path / "m.nc"),
        ]
    )
    assert rc == 0
    ds = xr.open_dataset(tmp_path / "m.nc")
    assert ds["alpha_max"].shape == (4, 1, 3)
    assert (tmp_path / "m.png").stat().st_size > 10_000
    rc = main(
        [
            "sweep",
            "--jm-bm",
            "0.5",
            "--wd",
            "30",
            "--zd",
            "1",
            "--quiet",
            "--no-plot",
            "-o",
            str(tmp_path / "m.csv"),
        ]
    )
    assert rc == 0
    text = (tmp_path / "m.csv").read_text()
    assert "alpha_max" in text.splitlines()[0]
