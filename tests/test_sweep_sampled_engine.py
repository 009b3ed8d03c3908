"""Every map on the one sweep engine (issue 22): the maps of the implemented loop (b*,
alpha_max(B)) and the implemented map are chunked, checkpointed, resumable, size-guarded,
run on local processes or Dask, show progress and plot, as the delay-free map does."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from sea_design.cli import main
from sea_design.model.actuator import Actuator
from sea_design.model.gains import DobFilter
from sea_design.sweeps import engine, runtime
from sea_design.sweeps.implemented import ImplementedMapSpec, implemented_map
from sea_design.sweeps.sampled import (
    DEFAULT_CHUNK_SIZE,
    SAMPLED_VARIABLES,
    SampledMapSpec,
    sampled_map,
    sampled_point,
    sampled_spec,
)

ROOT = Path(__file__).resolve().parents[1]
JM_BM = [0.3, 1.5]
WD = [25.0]
ZD = [0.8, 1.1]


def _same(a: xr.Dataset, b: xr.Dataset) -> None:
    xr.testing.assert_identical(a, b)
    for k in a.data_vars:  # and bit for bit
        assert a[k].values.tobytes() == b[k].values.tobytes(), k


def test_env_damping_map_is_the_per_point_certificate_exactly():
    ds = sampled_map(JM_BM, WD, ZD, chunk_size=3, workers=2)  # 2 chunks, the last partial
    base, q = Actuator.symbitron(), DobFilter(10.0)
    for i, t in enumerate(JM_BM):
        for j, w in enumerate(WD):
            for k, z in enumerate(ZD):
                ref = sampled_point(
                    (base, t, w, z, q, 1000.0, "env-damping", 0.0, None, "corrected")
                )
                for name in SAMPLED_VARIABLES:
                    got = float(ds[name].values[i, j, k])
                    assert np.float64(got).tobytes() == np.float64(ref[name]).tobytes(), name
    assert ds.attrs["gains_method"] == "corrected" and ds.attrs["metric"] == "env-damping"
    assert ds["jm_bm"].attrs["units"] == "s"  # the layout of every sweep's file


def test_deployed_gains_b_star_map_is_the_public_apis_design_point_by_point():
    """A b* map of the gains ``design`` deploys: at every point the gains and α of
    ``tune_pd(method="implemented")`` (NaN where it refuses) and the b* bracket of that
    design discretized by ``discretize`` and certified alone (``env_damping_bracket``)."""
    import sea_design as sd
    from sea_design.passivity.sampled import env_damping_bracket
    from sea_design.passivity.sampled_port import actuator_port

    jm_bm, wd, zd = [0.2, 1.0], [20.0, 30.0], [0.7, 1.0]  # 0.2 s at 20 Hz, zeta 0.7: refused
    ds = sampled_map(jm_bm, wd, zd, method="implemented", chunk_size=3)
    base, q, refused = Actuator.symbitron(), DobFilter(10.0), 0
    for i, t in enumerate(jm_bm):
        act = Actuator(t * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
        for j, w in enumerate(wd):
            for k, z in enumerate(zd):
                got = {name: float(ds[name].values[i, j, k]) for name in SAMPLED_VARIABLES}
                try:
                    pd = sd.tune_pd(act, w, z, method="implemented", rate_hz=1000.0, q=q)
                except sd.InfeasibleDesign:
                    refused += 1
                    assert got["feasible"] == 0.0 and math.isnan(got["kp"]), (t, w, z)
                    continue
                br = env_damping_bracket(
                    actuator_port(sd.discretize(act, pd, pd.alpha, q, 1e3), act)
                )
                ref = {"kp": pd.kp, "kd": pd.kd, "alpha": pd.alpha, "feasible": 1.0}
                ref |= {"env_damping_needed": br.upper, "env_damping_needed_lower": br.lower}
                for name, value in ref.items():
                    assert got[name] == value, (name, t, w, z)
    assert 0 < refused < 8


@pytest.mark.parametrize("shape", [(1, 1, 2), (3, 4, 3), (5, 7, 5), (25, 31, 5)])
def test_default_chunks_share_a_map_and_stay_large(shape):
    """Without ``chunk_size``: at least 8 chunks where a chunk has more than 8 points,
    at most 32 points a chunk (the batched kernel's efficiency), a pure function of the
    grid (a resumed map is cut the same way)."""
    axes = (np.geomspace(0.2, 5.0, shape[0]), np.linspace(20.0, 50.0, shape[1]))
    axes += (np.linspace(0.7, 1.1, shape[2]),)
    spec = sampled_spec(*axes)
    size = int(np.prod(shape))
    assert spec.chunk_size == sampled_spec(*axes, workers=2).chunk_size
    assert 8 <= spec.chunk_size <= DEFAULT_CHUNK_SIZE
    if spec.chunk_size > 8:
        assert spec.n_chunks >= 8 or spec.chunk_size == DEFAULT_CHUNK_SIZE
    if size >= 8 * DEFAULT_CHUNK_SIZE:
        assert spec.chunk_size == DEFAULT_CHUNK_SIZE
    assert sampled_spec(*axes, chunk_size=5).chunk_size == 5  # a given one is kept


def test_progress_line_when_stderr_is_not_a_terminal(monkeypatch, capsys):
    monkeypatch.setattr(runtime, "PROGRESS_INTERVAL_S", 0.0)
    sampled_map([0.5], [30.0], [0.9, 1.0], metric="alpha-max", chunk_size=1, progress=True)
    err = capsys.readouterr().err
    assert "1/2 chunks" in err and "points/s" in err and "ETA" in err
    sampled_map([0.5], [30.0], [0.9, 1.0], metric="alpha-max", chunk_size=1)
    assert capsys.readouterr().err == ""  # silent without progress (-q on the CLI)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SIGKILL semantics")
def test_sigkill_mid_map_then_resume_is_the_identical_map(tmp_path):
    grid = ["--jm-bm", "0.3:3:3", "--wd", "25:35:2", "--zd", "0.8:1.1:2", "--chunk-size", "1"]
    argv = ["sweep", "--map", "env-damping", *grid, "-q", "--no-plot", "-o", "map.nc"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "sea_design", *argv],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    ckpt = tmp_path / "map.nc.chunks"
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(list(ckpt.glob("chunk_*.chunk"))) < 3:
            time.sleep(0.01)
        assert proc.poll() is None, "the map finished before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    done = len(list(ckpt.glob("chunk_*.chunk")))
    assert 3 <= done < 12 and not (tmp_path / "map.nc").exists()
    res = subprocess.run(
        [sys.executable, "-m", "sea_design", *argv, "--resume"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    assert not ckpt.exists()  # removed once the map is written
    ref = sampled_map(np.geomspace(0.3, 3, 3), [25.0, 35.0], [0.8, 1.1])
    with xr.open_dataset(tmp_path / "map.nc") as got:
        _same(got.load(), ref)


def test_plot_writes_a_png_of_every_map(tmp_path, capsys):
    runs = {
        "b": ["--map", "env-damping", "--jm-bm", "0.5:1:2", "--wd", "30", "--zd", "1"],
        "a": ["--map", "alpha-implemented", "--jm-bm", "0.5", "--wd", "25:30:2", "--zd", "1"],
        "i": ["--map", "implemented", "--rate", "1000:2000:2", "--delay-ms", "0:3:2"],
    }
    for name, grid in runs.items():
        if name == "i":
            grid += ["--wd", "30", "--zd", "1"]
        png = tmp_path / f"{name}.png"
        rc = main(["sweep", *grid, "-q", "-o", str(tmp_path / f"{name}.nc"), "--plot", str(png)])
        assert rc == 0, name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert capsys.readouterr().out == ""


def _forbid_compute(monkeypatch):
    def forbidden(*a, **k):
        raise AssertionError("computed before the size guard refused")

    monkeypatch.setattr(SampledMapSpec, "compute_chunk", forbidden)
    monkeypatch.setattr(ImplementedMapSpec, "compute_chunk", forbidden)
    monkeypatch.setattr(engine, "compute_chunk", forbidden)


@pytest.mark.parametrize(
    "grid",
    [
        ["--map", "env-damping", "--jm-bm", "0.1:10:100", "--wd", "20:50:100", "--zd", "1:2:10"],
        ["--map", "alpha-implemented", "--jm-bm", "0.1:10:200", "--wd", "20:50:200"],
        ["--map", "implemented", "--tune", "--wd", "20:50:100", "--zd", "0.7:1.5:20"],
    ],
)
def test_size_guard_refuses_a_huge_map_before_any_work(grid, tmp_path, monkeypatch, capsys):
    _forbid_compute(monkeypatch)
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", *grid, "-o", "m.nc"]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and cap.out == "", cap.err
    assert "--allow-large" in err[0] and " h" in err[0] and "estimate" in err[0], err[0]
    assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    )
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def test_dask_run_gives_the_identical_map(dask_client):
    assert len(dask_client.scheduler_info()["workers"]) == 2
    ref = sampled_map([0.5, 1.0], [30.0], [1.0], metric="env-damping", chunk_size=1)
    got = sampled_map(
        [0.5, 1.0], [30.0], [1.0], metric="env-damping", chunk_size=1, scheduler=dask_client
    )
    _same(got, ref)
    axes = ([1000.0, 2000.0], [0.0, 3e-3], [30.0], [0.7, 1.0])
    _same(implemented_map(*axes, scheduler=dask_client), implemented_map(*axes))


def test_checkpointed_implemented_map_resumes_to_the_same_map(tmp_path):
    axes = ([1000.0, 2000.0], [0.0, 3e-3], [30.0], [0.7, 1.0])
    ref = implemented_map(*axes)
    ck = tmp_path / "ck"
    implemented_map(*axes, checkpoint=str(ck))
    assert len(list(ck.glob("chunk_*.chunk"))) == 4  # one chunk a (rate, delay) pair
    _same(implemented_map(*axes, checkpoint=str(ck), resume=True), ref)
