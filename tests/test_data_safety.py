"""Data safety of every command that writes (issue 16, items 1-4).

Nothing the user did not ask for is deleted or replaced; every output path is
checked before anything is computed; a refusal leaves no file behind. The
"nothing computed" claims are checked by replacing the expensive entry points
with functions that fail the test when called.
"""

from __future__ import annotations

import os
import stat
import sys

import numpy as np
import pytest

from sea_design.cli import main

SMALL = ["sweep", "--jm-bm", "0.2:5:3", "--wd", "30", "--zd", "0.7:1.1:2", "--quiet"]


def _tree(folder):
    """Every path below ``folder`` (files and folders), relative, sorted."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def no_compute(monkeypatch):
    """Make every expensive entry point of the CLI fail the test if it is reached."""

    def forbidden(*a, **k):
        raise AssertionError("computed before the output paths were checked")

    import sea_design.bench.coupling as coupling
    import sea_design.bench.identify as identify
    import sea_design.bench.simulation as simulation

    # imported before the patches: it binds the plotting functions when first imported (a
    # lazy import of `sea-design plot`), and would keep the forbidden ones for later tests
    import sea_design.cli._plot_figures as plot_figures
    import sea_design.cli.export as cli_export
    import sea_design.cli.synthesize as cli_synthesize
    import sea_design.export as export
    import sea_design.pipeline as pipeline
    import sea_design.plotting as plotting
    import sea_design.sweeps.engine as engine

    monkeypatch.setattr(engine, "sweep", forbidden)
    monkeypatch.setattr(pipeline, "build_design", forbidden)
    monkeypatch.setattr(export, "design_export", forbidden)
    monkeypatch.setattr(cli_export, "design_export", forbidden)
    monkeypatch.setattr(cli_synthesize, "synthesize_q", forbidden)
    monkeypatch.setattr(simulation, "step_response", forbidden)
    monkeypatch.setattr(identify, "identify_torque_transfer", forbidden)
    monkeypatch.setattr(coupling, "coupling_study", forbidden)
    for name in ("plot_gains", "plot_bode", "plot_impedance", "plot_alpha_map", "plot_sweep_map"):
        monkeypatch.setattr(plotting, name, forbidden)
        if hasattr(plot_figures, name):
            monkeypatch.setattr(plot_figures, name, forbidden)


# -- item 1: the checkpoint folder -------------------------------------------


def test_checkpoint_folder_with_user_files_is_refused_and_kept(tmp_path, capsys, no_compute):
    ck = tmp_path / "mine"
    ck.mkdir()
    (ck / "notes.txt").write_text("keep me")
    rc = main([*SMALL, "-o", str(tmp_path / "m.nc"), "--checkpoint", str(ck)])
    line = _one_line(capsys.readouterr().err)
    assert rc == 2 and "checkpoint" in line
    assert (ck / "notes.txt").read_text() == "keep me"
    assert _tree(tmp_path) == ["mine", "mine/notes.txt"]


def test_checkpoint_created_by_the_run_is_removed_a_user_folder_is_kept(tmp_path, capsys):
    # a folder the run created disappears with its chunks
    assert main([*SMALL, "--no-plot", "-o", str(tmp_path / "a.nc")]) == 0
    assert _tree(tmp_path) == ["a.nc"]
    # an empty folder the user made stays (empty): the run did not create it
    ck = tmp_path / "ck"
    ck.mkdir()
    assert main([*SMALL, "--no-plot", "-o", str(tmp_path / "b.nc"), "--checkpoint", str(ck)]) == 0
    assert ck.is_dir() and list(ck.iterdir()) == []
    # a file the user drops into the run's checkpoint folder while it runs survives
    from sea_design.sweeps.engine import SweepSpec
    from sea_design.sweeps.store import ChunkStore, remove_checkpoint

    spec = SweepSpec((1.0,), (30.0,), (1.0,), 10.0, 0.7, 40.0, 10)
    store = ChunkStore(tmp_path / "c2", spec, resume=False)
    store.save(0, {"alpha_max": np.zeros(1)})
    (tmp_path / "c2" / "later.txt").write_text("mine")
    remove_checkpoint(tmp_path / "c2")
    assert _tree(tmp_path / "c2") == ["later.txt"]


# -- item 2: the data format follows the extension; outputs never share a path --


@pytest.mark.parametrize(
    "args",
    [
        ["-o", "map.png"],  # the default plot would overwrite the data
        ["-o", "m.svg"],  # an HDF5 file called .svg
        ["-o", "m.h5"],
        ["-o", "m"],
        ["-o", "m.nc", "--plot", "m.nc"],
        ["-o", "m.csv", "--plot", "m.txt"],
        ["-o", "m.nc", "--checkpoint", "m.nc"],
        ["-o", "m.nc", "--plot", "p.png", "--checkpoint", "p.png"],
        ["-o", "m.nc", "--plot", "sub/../m.png", "--checkpoint", "m.png"],
    ],
)
def test_sweep_formats_and_distinct_outputs(args, tmp_path, capsys, monkeypatch, no_compute):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    rc = main([*SMALL, *args])
    _one_line(capsys.readouterr().err)
    assert rc == 2
    assert _tree(tmp_path) == ["sub"]


def test_csv_and_netcdf_by_extension(tmp_path):
    import xarray as xr

    assert main([*SMALL, "--no-plot", "-o", str(tmp_path / "m.CSV")]) == 0
    assert (tmp_path / "m.CSV").read_text().splitlines()[0].startswith("jm_bm,wd_hz,zd")
    assert main([*SMALL, "-o", str(tmp_path / "m.nc"), "--plot", str(tmp_path / "p.svg")]) == 0
    assert xr.open_dataset(tmp_path / "m.nc")["alpha_max"].shape == (3, 1, 2)
    assert (tmp_path / "p.svg").read_text().lstrip().startswith("<?xml")


def test_write_dataset_refuses_unknown_extension(tmp_path):
    from sea_design.errors import InvalidParameter
    from sea_design.sweeps import sweep, write_dataset

    ds = sweep([1.0], [30.0], [1.0])
    with pytest.raises(InvalidParameter, match="extension"):
        write_dataset(ds, tmp_path / "m.png")
    assert list(tmp_path.iterdir()) == []


# -- item 3: targets that exist and are not regular files ---------------------


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs os.mkfifo (POSIX)")
@pytest.mark.parametrize("kind", ["dir", "fifo", "device"])
@pytest.mark.parametrize("command", ["sweep", "sweep-plot", "plot"])
def test_non_regular_targets_are_refused(kind, command, tmp_path, capsys, no_compute):
    suffix = ".nc" if command == "sweep" else ".png"
    if kind == "device":
        target = tmp_path / ("dev" + suffix)
        try:
            target.symlink_to("/dev/null")  # a device under a name with the right extension
        except OSError:
            pytest.skip("cannot link to /dev/null")
        if not stat.S_ISCHR(os.stat(target).st_mode):
            pytest.skip("/dev/null is not a character device here")
    elif kind == "dir":
        target = tmp_path / ("adir" + suffix)
        target.mkdir()
    else:
        target = tmp_path / ("pipe" + suffix)
        os.mkfifo(target)  # writing into it would block for ever
    before = _tree(tmp_path)
    if command == "sweep":
        argv = [*SMALL, "-o", str(target)]
    elif command == "sweep-plot":
        argv = [*SMALL, "-o", str(tmp_path / "m.nc"), "--plot", str(target)]
    else:
        argv = ["plot", "gains", "-o", str(target)]
    rc = main(argv)
    line = _one_line(capsys.readouterr().err)
    assert rc == 2 and "regular file" in line, line
    assert _tree(tmp_path) == before
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    if kind == "fifo":
        assert stat.S_ISFIFO(os.stat(target).st_mode)


def test_export_refuses_a_folder_in_place_of_a_file_before_writing(tmp_path, capsys):
    out = tmp_path / "ex"
    out.mkdir()
    (out / "Makefile").mkdir()
    argv = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000"]
    assert main([*argv, "--force", "-o", str(out)]) == 2
    assert "regular file" in _one_line(capsys.readouterr().err)
    assert _tree(out) == ["Makefile"]  # nothing written, not even the other files


def test_design_refuses_a_folder_in_place_of_a_figure(tmp_path, capsys, no_compute):
    out = tmp_path / "d"
    out.mkdir()
    (out / "step.png").mkdir()
    assert main(["design", "--force", "-o", str(out)]) == 2
    assert "regular file" in _one_line(capsys.readouterr().err)


def test_atomic_write_replaces_a_symlink_and_keeps_the_mode(tmp_path):
    """A link at the target is replaced, never written through (issue 25 item 4)."""
    from sea_design._outputs import atomic_write

    real = tmp_path / "real.txt"
    real.write_text("old")
    os.chmod(real, 0o640)
    with atomic_write(real) as tmp:
        tmp.write_text("newer")
    assert real.read_text() == "newer" and stat.S_IMODE(os.stat(real).st_mode) == 0o640
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    with atomic_write(link) as tmp:
        tmp.write_text("new")
    assert not link.is_symlink() and link.read_text() == "new"
    assert real.read_text() == "newer"
    assert _tree(tmp_path) == ["link.txt", "real.txt"]


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    from sea_design._outputs import atomic_write

    with pytest.raises(RuntimeError), atomic_write(tmp_path / "x.nc") as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert list(tmp_path.iterdir()) == []


# -- item 4: every output path is checked before computing -------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["plot", "gains", "-o", "{f}/sub.png"],
        ["plot", "step", "-o", "{f}/sub.png"],
        ["plot", "step", "-o", "{missing}/s.png"],
        ["design", "-o", "{f}/sub"],
        ["design", "-o", "{missing}/sub"],
        [*SMALL, "-o", "{f}/m.nc"],
        [*SMALL, "-o", "m.nc", "--plot", "{f}/p.png"],
        [*SMALL, "-o", "m.nc", "--checkpoint", "{f}/ck"],
        [*SMALL, "-o", "{d}"],  # an existing folder
        ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000", "-o", "{f}/x"],
        ["synthesize-q", "--wd", "30", "--zd", "1", "--markdown", "{f}/r.md"],
        ["synthesize-q", "--wd", "30", "--zd", "1", "--markdown", "{d}"],
    ],
    ids=lambda a: " ".join(a[:2] + a[-2:]),
)
def test_bad_output_paths_refused_before_computing(argv, tmp_path, capsys, monkeypatch, no_compute):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("a regular file")
    (tmp_path / "d.nc").mkdir()
    names = {"f": "file", "missing": "nowhere", "d": "d.nc"}
    rc = main([a.format(**names) for a in argv])
    _one_line(capsys.readouterr().err)
    assert rc == 2
    assert _tree(tmp_path) == ["d.nc", "file"]  # no temp file, no checkpoint folder


def test_failed_sweep_leaves_no_temp_file(tmp_path, monkeypatch):
    """A writer that fails mid-way (disk full) leaves neither a temp file nor a partial map."""
    import xarray as xr

    def full(self, path, *a, **k):
        with open(path, "wb") as fh:
            fh.write(b"partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    rc = main([*SMALL, "--no-plot", "-o", str(tmp_path / "m.nc")])
    assert rc == 1
    # the checkpoint stays for a rerun; nothing else
    assert [p for p in _tree(tmp_path) if "/" not in p] == ["m.nc.chunks"]


if sys.platform == "win32":  # pragma: no cover
    pytestmark = pytest.mark.skip(reason="POSIX file semantics")
