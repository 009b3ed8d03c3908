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


# --- issue 25: flags that do not apply, ranges of every map, defaults that run -------------


def _forbid_compute(monkeypatch):
    import sea_design.sweeps.engine as engine
    from sea_design.sweeps.implemented import ImplementedMapSpec
    from sea_design.sweeps.sampled import SampledMapSpec

    def forbidden(*a, **k):
        raise AssertionError("computed before the refusal")

    monkeypatch.setattr(SampledMapSpec, "compute_chunk", forbidden)
    monkeypatch.setattr(ImplementedMapSpec, "compute_chunk", forbidden)
    monkeypatch.setattr(engine, "compute_chunk", forbidden)


def _refused(argv, tmp_path, monkeypatch, capsys) -> str:
    _forbid_compute(monkeypatch)
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", *argv, "-o", "m.nc"]) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and cap.out == "", cap.err
    assert list(tmp_path.iterdir()) == []  # refused before anything was computed or written
    return lines[0]


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--alpha", "nan"], "--alpha"),
        (["--alpha", "0.5"], "--alpha"),
        (["--rate", "a:b"], "--rate"),
        (["--delay-ms", "3"], "--delay-ms"),
        (["--ti-fraction", "0.5"], "--ti-fraction"),
        (["--env-damping", "1"], "--env-damping"),
        (["--ti", "0.001"], "--ti"),
        (["--map", "env-damping", "--delay-ms", "0:4"], "--delay-ms"),
        (["--map", "env-damping", "--env-damping", "1"], "--env-damping"),
        (["--map", "env-damping", "--omega-n", "40"], "--omega-n"),
        (["--map", "env-damping", "--uncertainty", "jm=10%"], "--uncertainty"),
        (["--map", "alpha-implemented", "--alpha", "0.5"], "--alpha"),
        (["--map", "implemented", "--jm-bm", "1"], "--jm-bm"),
        (["--map", "implemented", "--chunk-size", "4"], "--chunk-size"),
        (["--map", "implemented", "--ti", "0.001"], "--ti"),
        (["--map", "implemented", "--env-damping", "1"], "--env-damping"),
    ],
)
def test_a_flag_that_does_not_apply_to_the_map_is_refused(
    argv, flag, tmp_path, monkeypatch, capsys
):
    line = _refused(argv, tmp_path, monkeypatch, capsys)
    assert line.startswith(f"sea-design sweep: {flag}") or f"--{flag.lstrip('-')}" in line, line


def test_alpha_applies_to_the_env_damping_map(tmp_path, capsys):
    out = tmp_path / "b.nc"
    grid = ["--jm-bm", "0.5", "--wd", "30", "--zd", "1", "--alpha", "0.3"]
    assert main(["sweep", "--map", "env-damping", *grid, "-q", "--no-plot", "-o", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert float(ds["alpha"].values.ravel()[0]) == 0.3 and ds.attrs["alpha_used"] == 0.3


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--map", "implemented", "--rate", "1e-300:1e-299:3"], "rate"),
        (["--map", "env-damping", "--rate", "1e15"], "rate"),
        (["--map", "env-damping", "--rate", "1e308:1e308:2"], "rate"),
        (["--map", "env-damping", "--rate", "100"], "rate"),  # < 10 x every bandwidth
        (["--map", "implemented", "--rate", "100:4000:3", "--tune"], "rate"),
        (["--map", "implemented", "--delay-ms", "0:5000:2"], "delay"),
        (["--map", "alpha-implemented", "--env-damping", "1e300"], "env"),
    ],
)
def test_sweep_ranges_are_checked_before_any_work(argv, field, tmp_path, monkeypatch, capsys):
    line = _refused(argv, tmp_path, monkeypatch, capsys)
    assert field in line, line


def test_implemented_tune_at_500_hz_is_a_valid_run(tmp_path, capsys):
    """The default --map implemented --tune grid starts at 500 Hz, where the tuning reaches
    gains that break the rate rule for 45-50 Hz demands: those points are refused (NaN),
    the run is valid (it exited 2 after 45 s)."""
    out = tmp_path / "i.nc"
    grid = ["--rate", "500", "--delay-ms", "0:4:2", "--wd", "45:50:2", "--zd", "0.7:1.5:2"]
    assert main(["sweep", "--map", "implemented", *grid, "--tune", "-o", str(out), "-q"]) == 0
    with xr.open_dataset(out) as ds:
        ok = ds["implemented_feasible"].values
        assert np.all(np.isin(ok, [0.0, 1.0])) and ok.sum() >= 1


def test_default_implemented_tune_grid_passes_its_guards():
    from sea_design.sweeps.implemented import implemented_spec

    rates, delays = np.geomspace(500, 4000, 7), np.linspace(0, 4e-3, 5)
    spec = implemented_spec(
        rates, delays, np.linspace(20, 50, 31), np.linspace(0.7, 1.5, 5), tune=True
    )
    assert spec.n_chunks == 35 and spec.chunk_len(0) == 155
