"""Sweep checkpoints bound to their sweep; workers die with their parent (issue 16, items 5-6).

The reference is always a clean run of the same sweep (a different process
history, no checkpoint): whatever happened to the checkpoint, the resumed map
must be byte-identical to it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from sea_design import _outputs
from sea_design.cli import main
from sea_design.cli.sweep import parse_range
from sea_design.sweeps.engine import SweepSpec, compute_chunk, sweep, sweep_spec
from sea_design.sweeps.store import MANIFEST, CheckpointMismatch, ChunkStore

ROOT = Path(__file__).resolve().parents[1]
GRID = ["--jm-bm", "0.1:10:30", "--wd", "20:50:30", "--zd", "0.7:1.5:30", "--chunk-size", "60"]
N_CHUNKS = 450
JM_BM = np.geomspace(0.1, 10, 5)
WD = np.linspace(20, 50, 4)
ZD = np.linspace(0.7, 1.5, 3)


def _cli_args(*extra):
    return ["sweep", *GRID, "--quiet", "--no-plot", *extra]


@pytest.fixture(scope="module")
def clean_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("clean") / "ref.nc"
    assert main(_cli_args("-o", str(out))) == 0
    return out.read_bytes()


def _descendants(pid: int) -> set[int]:
    """Pids of all living descendants of ``pid`` (from /proc)."""
    parent = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            text = Path(f"/proc/{d}/stat").read_text()
        except OSError:
            continue
        fields = text[text.rindex(")") + 2 :].split()
        if fields[0] not in ("Z", "X"):
            parent[int(d)] = int(fields[1])
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        for c, pp in parent.items():
            if pp == p and c not in out:
                out.add(c)
                todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return text[text.rindex(")") + 2] not in "ZX"


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
def test_sigkill_corrupt_and_foreign_chunks_resume_to_the_clean_map(tmp_path, clean_map):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "sea_design", *_cli_args("--workers", "2", "-o", "map.nc")],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    ckpt = tmp_path / "map.nc.chunks"
    workers: set[int] = set()
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(list(ckpt.glob("chunk_*.chunk"))) < 6:
            workers |= _descendants(proc.pid)
            time.sleep(0.02)
        workers |= _descendants(proc.pid)
        assert proc.poll() is None, "the sweep finished before it could be killed"
        assert len(workers) >= 2, workers
        proc.kill()  # SIGKILL: no handler runs in the parent
        proc.wait(timeout=30)
        # item 6: the workers die with their parent
        deadline = time.time() + 15
        while time.time() < deadline and any(_alive(p) for p in workers):
            time.sleep(0.05)
        survivors = [p for p in workers if _alive(p)]
        assert not survivors, f"workers {survivors} outlived their killed parent"
    finally:
        for p in workers:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
    assert not (tmp_path / "map.nc").exists()
    done = sorted(ckpt.glob("chunk_*.chunk"))
    assert 6 <= len(done) < N_CHUNKS
    # damage the checkpoint: truncated, empty, bit-flipped, and a chunk of another sweep
    data = done[0].read_bytes()
    done[0].write_bytes(data[: len(data) // 2])
    done[1].write_bytes(b"")
    flipped = bytearray(done[2].read_bytes())
    flipped[len(flipped) // 2] ^= 0x10
    done[2].write_bytes(bytes(flipped))
    # a chunk with the same index and size from the same grid with another --wq
    spec = sweep_spec(
        *(parse_range(GRID[k + 1], GRID[k][2:], log=k == 0, default_n=1) for k in (0, 2, 4)),
        12.0,
        chunk_size=int(GRID[7]),
    )
    i = int(done[3].stem.split("_")[1])
    store = ChunkStore(tmp_path / "other", spec, resume=False)
    store.save(i, compute_chunk(spec, i))
    done[3].write_bytes((tmp_path / "other" / done[3].name).read_bytes())
    res = subprocess.run(
        [sys.executable, "-m", "sea_design", *_cli_args("--resume", "-o", "map.nc")],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    for p in done[:4]:
        assert p.name in res.stderr, res.stderr  # each discarded chunk is named
    assert "another sweep" in res.stderr
    assert (tmp_path / "map.nc").read_bytes() == clean_map
    assert not ckpt.exists(), sorted(p.name for p in ckpt.iterdir())


def test_a_chunk_write_leaves_nothing_but_its_own_files(tmp_path, monkeypatch):
    """The folder is probed (a file created and removed) when the sweep starts, not at
    every write: a writer killed between a probe's two steps left it in the checkpoint,
    which then could not be removed after the resume."""

    def no_probe(field, target, folder):
        raise AssertionError(f"probed {folder} at write time")

    monkeypatch.setattr(_outputs, "_probe", no_probe)
    with pytest.raises(AssertionError, match="probed"):  # the startup checks still probe
        _outputs.check_file(tmp_path / "map.nc")
    spec = sweep_spec(JM_BM, WD, ZD, 10.0, chunk_size=7)
    store = ChunkStore(tmp_path / "ck", spec, resume=False)
    store.save(1, compute_chunk(spec, 1))
    with _outputs.atomic_write(tmp_path / "map.nc") as tmp:
        tmp.write_bytes(b"x")
    names = {p.name for p in (tmp_path / "ck").iterdir()}
    assert names == {"chunk_000001.chunk", MANIFEST}, names


def _checkpointed(folder, **kw):
    return sweep(JM_BM, WD, ZD, 10.0, chunk_size=7, checkpoint=str(folder), **kw)


def test_foreign_chunk_is_discarded_and_recomputed(tmp_path):
    ref = sweep(JM_BM, WD, ZD, 10.0, chunk_size=7)
    _checkpointed(tmp_path / "a")
    sweep(JM_BM, WD, ZD, 12.0, chunk_size=7, checkpoint=str(tmp_path / "b"))
    (tmp_path / "a" / "chunk_000002.chunk").write_bytes(
        (tmp_path / "b" / "chunk_000002.chunk").read_bytes()
    )
    with pytest.warns(UserWarning, match=r"chunk_000002\.chunk.*another sweep"):
        ds = _checkpointed(tmp_path / "a", resume=True)
    xr.testing.assert_identical(ds, ref)


def test_renamed_chunk_is_discarded(tmp_path):
    ref = sweep(JM_BM, WD, ZD, 10.0, chunk_size=7)
    _checkpointed(tmp_path / "a")
    a = tmp_path / "a"
    (a / "chunk_000003.chunk").write_bytes((a / "chunk_000001.chunk").read_bytes())
    with pytest.warns(UserWarning, match=r"chunk_000003\.chunk.*chunk 1"):
        ds = _checkpointed(a, resume=True)
    xr.testing.assert_identical(ds, ref)


@pytest.mark.parametrize("damage", ["truncate", "empty", "flip", "garbage"])
def test_corrupt_chunk_is_named_discarded_recomputed(tmp_path, damage):
    ref = sweep(JM_BM, WD, ZD, 10.0, chunk_size=7)
    _checkpointed(tmp_path)
    p = tmp_path / "chunk_000004.chunk"
    data = bytearray(p.read_bytes())
    if damage == "truncate":
        data = data[: len(data) - 40]
    elif damage == "empty":
        data = bytearray()
    elif damage == "flip":
        data[len(data) // 3] ^= 0x01
    else:
        data = bytearray(b"not a chunk at all")
    p.write_bytes(bytes(data))
    with pytest.warns(UserWarning, match=r"chunk_000004\.chunk"):
        ds = _checkpointed(tmp_path, resume=True)
    xr.testing.assert_identical(ds, ref)


def test_bit_flip_inside_the_stored_numbers_is_caught(tmp_path):
    """One flipped mantissa bit of one stored alpha_max (a still well-formed file) is caught."""
    ref = sweep(JM_BM, WD, ZD, 10.0, chunk_size=7)
    _checkpointed(tmp_path)
    p = tmp_path / "chunk_000000.chunk"
    data = bytearray(p.read_bytes())
    values = ref["alpha_max"].values.ravel()[:7].astype("<f8").tobytes()
    at = data.find(values)
    assert at > 0  # the numbers are stored verbatim
    data[at + 8 * 6] ^= 0x01  # lowest mantissa bit of the 7th value
    p.write_bytes(bytes(data))
    with pytest.warns(UserWarning, match=r"chunk_000000\.chunk.*hash"):
        ds = _checkpointed(tmp_path, resume=True)
    xr.testing.assert_identical(ds, ref)


def test_deleted_spec_refuses_to_resume(tmp_path, capsys):
    ck = tmp_path / "m.nc.chunks"
    _checkpointed(ck)
    (ck / "spec.json").unlink()
    n_before = sorted(p.name for p in ck.iterdir())
    with pytest.raises(CheckpointMismatch, match=r"spec\.json"):
        _checkpointed(ck, resume=True)
    assert sorted(p.name for p in ck.iterdir()) == n_before  # nothing deleted


def test_deleted_spec_refuses_to_resume_cli(tmp_path, capsys):
    args = ["sweep", "--jm-bm", "0.2:5:3", "--wd", "30", "--zd", "1", "--quiet", "--no-plot"]
    ck = tmp_path / "ck"
    # an interrupted run: spec and chunks on disk, as the store writes them
    sweep([0.2, 1.0, 5.0], [30.0], [1.0], 10.0, chunk_size=16384, checkpoint=str(ck))
    (ck / "spec.json").unlink()
    rc = main([*args, "-o", str(tmp_path / "m.nc"), "--checkpoint", str(ck), "--resume"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "spec.json" in err[0]
    assert not (tmp_path / "m.nc").exists()


def test_chunk_binding_includes_the_package_version(tmp_path, monkeypatch):
    import sea_design._version as version

    ref = sweep(JM_BM, WD, ZD, 10.0, chunk_size=7)
    spec = SweepSpec(
        tuple(JM_BM), tuple(WD), tuple(ZD), 10.0, 1 / np.sqrt(2), ref.attrs["omega_n_rad_s"], 7
    )
    ChunkStore(tmp_path, spec, resume=False).save(0, {k: ref[k].values.ravel()[:7] for k in ref})
    monkeypatch.setattr(version, "__version__", version.__version__ + ".other")
    with pytest.raises(CheckpointMismatch, match=r"different sweep|version"):
        ChunkStore(tmp_path, spec, resume=True)


def test_resume_without_chunks_and_stale_temp_files(tmp_path):
    """Temp files left by a killed writer are the run's own and are cleared on resume."""
    ref = sweep(JM_BM, WD, ZD, 10.0, chunk_size=7)
    _checkpointed(tmp_path)
    (tmp_path / "chunk_000005.chunk").rename(tmp_path / ".chunk_000005.chunk.1a2b3c4d.tmp")
    ds = _checkpointed(tmp_path, resume=True)
    xr.testing.assert_identical(ds, ref)
    assert not list(tmp_path.glob(".*.tmp"))


# --- issue 25 item 5: the hash gives integrity, not authenticity ------------------------------


def _forge(path: Path, change) -> None:
    """Alter a chunk's values and recompute its SHA-256 (a well-formed, deliberate forgery)."""
    from sea_design.sweeps import store

    binding, arrays = store._unpack(path.read_bytes())
    change(arrays)
    path.write_bytes(store._pack(arrays, binding))


def _raise_alpha(arrays) -> None:
    arrays["alpha_max"] = arrays["alpha_max"] + 0.01


def test_forged_chunk_with_a_valid_hash_is_refused_on_resume(tmp_path, monkeypatch):
    import sea_design.sweeps.engine as engine

    _checkpointed(tmp_path)
    _forge(tmp_path / "chunk_000003.chunk", _raise_alpha)
    monkeypatch.setattr(engine, "RESUME_CHECK_FRACTION", 1.0)  # every reused chunk is checked
    with pytest.raises(CheckpointMismatch, match=r"chunk_000003\.chunk.*recomputation"):
        _checkpointed(tmp_path, resume=True)
    assert (tmp_path / "chunk_000003.chunk").exists()  # nothing deleted


def test_resume_recomputes_at_least_one_random_reused_chunk(tmp_path, monkeypatch):
    import sea_design.sweeps.engine as engine

    ref = sweep(JM_BM, WD, ZD, 10.0, chunk_size=7)
    _checkpointed(tmp_path)  # 9 finished chunks
    calls: list[int] = []
    real = engine.compute_chunk
    monkeypatch.setattr(engine, "compute_chunk", lambda s, i: calls.append(i) or real(s, i))
    draws: list[int] = []
    monkeypatch.setattr(engine.random, "SystemRandom", _Recorder.factory(draws))
    xr.testing.assert_identical(_checkpointed(tmp_path, resume=True), ref)
    # a complete checkpoint: only the spot check (ceil(3 % of 9) = 1 chunk) is computed,
    # drawn by an os.urandom-seeded generator (random.SystemRandom)
    assert len(calls) == 1 and calls == draws, (calls, draws)


class _Recorder:
    """random.SystemRandom that records the chunks it draws."""

    @staticmethod
    def factory(draws: list[int]):
        import random

        class Recorded(random.SystemRandom):
            def sample(self, population, k, **kw):
                got = super().sample(population, k, **kw)
                draws.extend(got)
                return got

        return Recorded


def test_forged_single_chunk_checkpoint_is_refused_by_the_cli(tmp_path, capsys):
    axes = [
        parse_range(v, n, log=n == "jm-bm", default_n=1)
        for v, n in (("0.2:5:3", "jm-bm"), ("30", "wd"), ("1", "zd"))
    ]
    ck = tmp_path / "ck"
    sweep(*axes, 10.0, chunk_size=16384, checkpoint=str(ck))  # one chunk: it is the sample
    _forge(ck / "chunk_000000.chunk", _raise_alpha)
    args = ["sweep", "--jm-bm", "0.2:5:3", "--wd", "30", "--zd", "1", "--quiet", "--no-plot"]
    rc = main([*args, "-o", str(tmp_path / "m.nc"), "--checkpoint", str(ck), "--resume"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "chunk_000000.chunk" in err[0], err
    assert not (tmp_path / "m.nc").exists()


# --- issue 25 item 16: a refused scheduler writes nothing ------------------------------------


@pytest.mark.parametrize("m", ["alpha", "env-damping"])
def test_refused_scheduler_leaves_no_checkpoint(m, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    grid = ["--jm-bm", "0.5", "--wd", "30", "--zd", "1", "--map", m]
    assert main(["sweep", *grid, "--scheduler", "bogus", "-o", "m.nc", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scheduler" in err[0], err
    assert list(tmp_path.iterdir()) == []  # no m.nc.chunks/spec.json


def test_checkpoint_of_the_wrong_type_is_refused_naming_it():
    from sea_design.errors import InvalidType

    with pytest.raises(InvalidType, match="checkpoint"):
        sweep(JM_BM, WD, ZD, 10.0, checkpoint=123)  # type: ignore[arg-type]
