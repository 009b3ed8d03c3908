"""Hostile files (issue 25, items 3, 4, 11, 12 and 16).

* item 3: no output of a run replaces one of its inputs (``identify mine.csv
  -o mine.csv --force``), through a symbolic link or a hard link neither;
* item 4: a write never follows a symbolic link out of the folder the user
  named: the link is replaced, its target is untouched;
* item 11: input files that are not regular files (``/dev/zero``, a FIFO),
  too large, with a huge CSV field or a deeply nested TOML are refused in one
  line, exit 2, before any work;
* item 12: with ``--json`` stdout carries exactly one object even when a
  library writes to the process's file descriptor 1;
* item 16: a temporary file left by a killed run is removed by the next write
  of the same target (and nothing else is).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sea_design.cli import main

ROOT = Path(__file__).resolve().parents[1]

if sys.platform == "win32":  # pragma: no cover
    pytestmark = pytest.mark.skip(reason="POSIX file semantics")

TOML = 'name = "bench"\njm = 0.9851\nbm = 1.9702\nk = 1534.0\nti = 0.001\nto = 0.002\n'
EXPORT = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000"]


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def _one_object(text: str) -> dict:
    assert text.count("\n") == 1 and text.endswith("\n"), text[:2000]
    obj = json.loads(text)
    assert isinstance(obj, dict)
    return obj


def _series_csv(path: Path, n: int = 200, scale: float = 1.0) -> Path:
    t = np.arange(n) / 1000.0
    rows = ["t,u,tau_k"]
    for a, b, c in zip(t, scale * np.sin(50 * t), scale * np.cos(30 * t)):
        rows.append(f"{float(a)!r},{float(b)!r},{float(c)!r}")
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture
def no_compute(monkeypatch):
    """The expensive entry points fail the test if they are reached."""

    def forbidden(*a, **k):
        raise AssertionError("computed before the inputs and outputs were checked")

    import sea_design.cli.export as cli_export
    import sea_design.estimation.fit as fit

    monkeypatch.setattr(fit, "identify_actuator", forbidden)
    monkeypatch.setattr(cli_export, "design_export", forbidden)


# -- item 3: an output is never an input of the same run -----------------------


@pytest.mark.parametrize("alias", ["same", "dotted", "symlink", "hardlink"])
def test_identify_output_over_its_data_is_refused_with_force(alias, tmp_path, capsys, no_compute):
    data = _series_csv(tmp_path / "mine.csv")
    before = data.read_bytes()
    target = {"same": data, "dotted": tmp_path / "." / "mine.csv"}.get(alias)
    if alias == "symlink":
        target = tmp_path / "link.toml"
        target.symlink_to(data)
    elif alias == "hardlink":
        target = tmp_path / "hard.toml"
        os.link(data, target)
    rc = main(["identify", str(data), "--k", "1534", "-o", str(target), "--force"])
    line = _one_line(capsys.readouterr().err)
    assert rc == 2 and "output" in line and "input" in line, line
    assert data.read_bytes() == before


@pytest.mark.parametrize("option", ["--controller", "--actuator"])
def test_identify_output_over_its_other_inputs_is_refused(option, tmp_path, capsys, no_compute):
    data = _series_csv(tmp_path / "mine.csv")
    other = tmp_path / ("design.json" if option == "--controller" else "act.toml")
    other.write_text('{"controller": {}}' if option == "--controller" else TOML)
    before = other.read_bytes()
    rc = main(["identify", str(data), option, str(other), "-o", str(other), "--force", "--json"])
    cap = capsys.readouterr()
    assert rc == 2
    obj = _one_object(cap.out)
    assert "input" in obj["error"], obj
    assert other.read_bytes() == before


def test_identify_output_into_the_controller_folder_is_refused(tmp_path, capsys, no_compute):
    data = _series_csv(tmp_path / "mine.csv")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "design.json").write_text('{"controller": {}}')
    rc = main(
        ["identify", str(data), "--controller", str(folder)]
        + ["-o", str(folder / "design.json"), "--force"]
    )
    assert rc == 2 and "input" in _one_line(capsys.readouterr().err)
    assert (folder / "design.json").read_text() == '{"controller": {}}'


@pytest.mark.parametrize("name", ["Makefile", "design.json", "knee.h"])
def test_export_never_replaces_its_actuator_file(name, tmp_path, capsys, no_compute):
    out = tmp_path / "ex1"
    out.mkdir()
    act = out / name
    act.write_text(TOML)
    rc = main([*EXPORT, "--name", "knee", "--actuator", str(act), "--force", "-o", str(out)])
    line = _one_line(capsys.readouterr().err)
    assert rc == 2 and "input" in line and "actuator" in line, line
    assert act.read_text() == TOML
    assert sorted(p.name for p in out.iterdir()) == [name]


@pytest.mark.parametrize("command", ["plot", "design"])
def test_every_command_protects_its_actuator_file(command, tmp_path, capsys, monkeypatch):
    """main() registers --actuator/--config/--controller/DATA for every command."""
    import sea_design.pipeline as pipeline
    import sea_design.plotting as plotting

    def forbidden(*a, **k):
        raise AssertionError("computed before the outputs were checked")

    monkeypatch.setattr(pipeline, "build_design", forbidden)
    monkeypatch.setattr(plotting, "plot_gains", forbidden)
    if command == "plot":
        act = tmp_path / "fig.png"
        argv = ["plot", "gains", "--actuator", str(act), "-o", str(act)]
    else:
        (tmp_path / "out").mkdir()
        act = tmp_path / "out" / "design.json"
        argv = ["design", "--actuator", str(act), "--force", "-o", str(tmp_path / "out")]
    act.write_text(TOML)
    rc = main(argv)
    line = _one_line(capsys.readouterr().err)
    assert rc == 2 and "input actuator" in line, line
    assert act.read_text() == TOML


def test_an_actuator_file_in_the_export_folder_under_another_name_is_fine(tmp_path, capsys):
    out = tmp_path / "ex1"
    out.mkdir()
    act = out / "actuator.toml"
    act.write_text(TOML)
    rc = main([*EXPORT, "--name", "knee", "--actuator", str(act), "--force", "-o", str(out)])
    assert rc == 0, capsys.readouterr().err
    assert act.read_text() == TOML and (out / "knee.c").is_file()


def test_protected_inputs_hold_for_every_writer_and_end_with_the_run(tmp_path):
    """The registry of _outputs: check_file and atomic_write refuse an input, until the run ends."""
    from sea_design._outputs import (
        check_file,
        check_folder_inputs,
        inputs_of_run,
        protect_inputs,
        write_text,
    )
    from sea_design.errors import OutputRefused

    data = tmp_path / "in.toml"
    data.write_text(TOML)
    with inputs_of_run():
        protect_inputs({"actuator": data, "controller": None})
        with pytest.raises(OutputRefused, match="input") as exc:
            check_file(tmp_path / "in.toml")
        assert exc.value.field == "output"
        with pytest.raises(OutputRefused, match="input"):
            write_text(tmp_path / "sub" / ".." / "in.toml", "x")
        with pytest.raises(OutputRefused, match="actuator"):
            check_folder_inputs(tmp_path, ["in.toml", "other"])
        check_folder_inputs(tmp_path, ["other"])
        with pytest.raises(OutputRefused, match="input"):
            protect_inputs({"data": tmp_path / "x.csv"}, outputs={"plot": data})
    assert data.read_text() == TOML
    write_text(data, "replaced")  # outside the run nothing is protected
    assert data.read_text() == "replaced"


# -- item 4: symbolic links are replaced, never written through ---------------


def test_atomic_write_replaces_a_symlink_and_leaves_its_target(tmp_path):
    from sea_design._outputs import write_text

    outside = tmp_path / "outside.txt"
    outside.write_text("precious")
    folder = tmp_path / "named"
    folder.mkdir()
    link = folder / "Makefile"
    link.symlink_to(outside)
    write_text(link, "new")
    assert not link.is_symlink() and link.read_text() == "new"
    assert outside.read_text() == "precious"
    dangling = folder / "gone.txt"
    dangling.symlink_to(tmp_path / "nowhere" / "x.txt")
    write_text(dangling, "new")
    assert not dangling.is_symlink() and dangling.read_text() == "new"
    assert not (tmp_path / "nowhere").exists()


def test_export_force_does_not_write_through_a_link_in_the_folder(tmp_path, capsys):
    outside = tmp_path / "outside.mk"
    outside.write_text("precious")
    out = tmp_path / "ex1"
    out.mkdir()
    (out / "Makefile").symlink_to(outside)
    assert main([*EXPORT, "--force", "-o", str(out)]) == 0, capsys.readouterr().err
    assert outside.read_text() == "precious"
    assert not (out / "Makefile").is_symlink() and "CC" in (out / "Makefile").read_text()


def test_sweep_does_not_write_through_links(tmp_path, capsys):
    outside_nc, outside_png = tmp_path / "o.nc", tmp_path / "o.png"
    outside_nc.write_text("precious nc")
    outside_png.write_text("precious png")
    folder = tmp_path / "named"
    folder.mkdir()
    (folder / "m.nc").symlink_to(outside_nc)
    (folder / "m.png").symlink_to(outside_png)
    argv = ["sweep", "--jm-bm", "0.2:5:2", "--wd", "30", "--zd", "1", "--quiet"]
    rc = main([*argv, "-o", str(folder / "m.nc"), "--plot", str(folder / "m.png")])
    assert rc == 0, capsys.readouterr().err
    assert outside_nc.read_text() == "precious nc" and outside_png.read_text() == "precious png"
    assert not (folder / "m.nc").is_symlink() and not (folder / "m.png").is_symlink()


def test_unusable_output_paths_are_refused_not_oserror(tmp_path):
    """A name too long or a loop of links is a refusal (exit 2), not an OSError (exit 1)."""
    from sea_design._outputs import check_file, check_folder
    from sea_design.errors import OutputRefused

    long = tmp_path / ("x" * 5000 + ".nc")
    with pytest.raises(OutputRefused, match="cannot be used"):
        check_file(long)
    with pytest.raises(OutputRefused, match="cannot be used"):
        check_folder(tmp_path / ("d" * 5000))
    with pytest.raises(OutputRefused, match="cannot be used"):
        check_file(tmp_path / ("d" * 5000) / "m.nc")
    loop = tmp_path / "loop.nc"
    loop.symlink_to(loop)
    check_file(loop)  # the link itself is replaced


# -- item 11: input files -----------------------------------------------------


def _refused(argv, capsys, *needles):
    rc = main([*argv, "--json"])
    cap = capsys.readouterr()
    line = _one_line(cap.err)
    assert rc == 2, line
    obj = _one_object(cap.out)
    for needle in needles:
        assert needle.lower() in line.lower(), (needle, line)
    return obj


def _limited():
    import resource

    cap = 3 * 2**30  # a regressed reader fails fast instead of filling the machine
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
@pytest.mark.parametrize(
    "argv",
    [
        ["identify", "/dev/zero"],
        ["identify", "{csv}", "--actuator", "/dev/zero"],
        ["gains", "--wd", "30", "--zd", "1", "--actuator", "/dev/zero"],
    ],
    ids=["data", "identify-actuator", "gains-actuator"],
)
def test_a_device_as_input_file_is_refused(argv, tmp_path):
    csv = _series_csv(tmp_path / "d.csv")
    r = subprocess.run(
        [sys.executable, "-m", "sea_design", *[a.format(csv=csv) for a in argv], "--json"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        preexec_fn=_limited,
    )
    line = _one_line(r.stderr)
    assert r.returncode == 2 and "/dev/zero" in line and "regular file" in line, line
    assert "error" in _one_object(r.stdout)


def test_a_fifo_as_data_is_refused_without_hanging(tmp_path):
    fifo = tmp_path / "data.csv"
    os.mkfifo(fifo)
    r = subprocess.run(
        [sys.executable, "-m", "sea_design", "identify", str(fifo), "--json"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert r.returncode == 2 and "FIFO" in _one_line(r.stderr)
    assert _one_object(r.stdout)["identified"] is False


def test_input_files_have_a_size_cap(tmp_path, capsys, no_compute):
    from sea_design._inputs import MAX_CONFIG_BYTES, MAX_DATA_BYTES

    big = tmp_path / "big.csv"
    with open(big, "wb") as fh:  # sparse: no disk space used
        fh.write(b"t,u,tau_k\n")
        fh.truncate(MAX_DATA_BYTES + 1)
    _refused(["identify", str(big)], capsys, "big.csv", "limit")
    toml = tmp_path / "big.toml"
    with open(toml, "wb") as fh:
        fh.write(TOML.encode())
        fh.truncate(MAX_CONFIG_BYTES + 1)
    _refused(["gains", "--wd", "30", "--zd", "1", "--actuator", str(toml)], capsys, "limit")


def test_read_input_text_refuses_before_opening_and_caps_growing_files(tmp_path, monkeypatch):
    from sea_design import _inputs
    from sea_design.errors import InvalidData

    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    with pytest.raises(InvalidData, match="FIFO") as exc:
        _inputs.read_input_text(fifo, field="data")  # would block if it opened the FIFO
    assert exc.value.field == "data"
    with pytest.raises(InvalidData, match="folder"):
        _inputs.read_input_text(tmp_path, field="data")
    with pytest.raises(InvalidData, match="cannot read"):
        _inputs.read_input_text(tmp_path / "missing", field="data")
    p = tmp_path / "x.txt"
    p.write_bytes(b"0123456789")
    assert _inputs.read_input_text(p, field="data", max_bytes=10) == "0123456789"
    with pytest.raises(InvalidData, match="limit"):
        _inputs.read_input_text(p, field="data", max_bytes=9)
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InvalidData, match="UTF-8"):
        _inputs.read_input_text(p, field="data")


def test_a_huge_csv_field_is_invalid_data(tmp_path, capsys, no_compute):
    p = tmp_path / "field.csv"
    p.write_text("t,u,tau_k\n" + '"' + "1" * 300_000 + '",0,0\n')
    _refused(["identify", str(p)], capsys, "field.csv")


def test_deeply_nested_toml_is_invalid_data(tmp_path, capsys):
    p = tmp_path / "deep.toml"
    p.write_text(TOML + "x = " + "[" * 20000 + "]" * 20000 + "\n")
    _refused(["gains", "--wd", "30", "--zd", "1", "--actuator", str(p)], capsys, "deep.toml")
    from sea_design.errors import InvalidData
    from sea_design.model.actuator_file import read_actuator_file

    with pytest.raises(InvalidData, match="nested"):
        read_actuator_file(p)


def test_loads_json_names_the_file_of_a_deep_document():
    from sea_design._inputs import loads_json
    from sea_design.errors import InvalidData

    assert loads_json('{"a": [1]}', "x.json") == {"a": [1]}
    with pytest.raises(InvalidData, match=r"x\.json: not JSON"):
        loads_json("{", "x.json")
    with pytest.raises(InvalidData, match=r"x\.json: not JSON \(nested too deeply"):
        loads_json("[" * 100_000 + "]" * 100_000, "x.json")


# -- item 12: stdout carries one JSON object whatever a library prints ---------

HOOK = """
import os, sys
import sea_design.cli.gains as g
real = g.run
def noisy(a):
    os.write(1, b" ** On entry to DLASCL parameter number  4 had an illegal value\\n")
    import ctypes
    libc = ctypes.CDLL(None)
    libc.printf(b"buffered C stdio text without a flush\\n")
    print("a library's print")
    return real(a)
g.run = noisy
from sea_design.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("argv", [["--wd", "30", "--zd", "1"], ["--wd", "abc", "--zd", "1"]])
def test_fd1_writes_do_not_reach_json_stdout(argv):
    r = subprocess.run(
        [sys.executable, "-c", HOOK, "gains", *argv, "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    obj = _one_object(r.stdout)
    assert ("error" in obj) == (argv[1] == "abc"), obj
    if argv[1] != "abc":
        assert r.returncode == 0 and "DLASCL" in r.stderr and "buffered C stdio" in r.stderr
        assert "a library's print" in r.stderr


def test_identify_near_1e300_prints_one_json_object(tmp_path):
    data = _series_csv(tmp_path / "huge.csv", scale=1e300)
    r = subprocess.run(
        [sys.executable, "-m", "sea_design", "identify", str(data), "--k", "1534", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    obj = _one_object(r.stdout)
    assert r.returncode in (0, 2) and ("error" in obj or obj.get("identified") is True), obj


def test_plain_runs_keep_stdout_and_fd1_is_restored(capsys):
    before = os.fstat(1)
    assert main(["gains", "--wd", "30", "--zd", "1"]) == 0
    assert "K_P" in capsys.readouterr().out
    assert main(["gains", "--wd", "30", "--zd", "1", "--json"]) == 0
    assert _one_object(capsys.readouterr().out)
    after = os.fstat(1)
    assert (before.st_dev, before.st_ino) == (after.st_dev, after.st_ino)


# -- item 16: stale temporary files of a killed run ---------------------------


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_killed_writer_leaves_a_temp_file_the_next_write_removes(tmp_path):
    target = tmp_path / "design.json"
    code = (
        "import sys, time\n"
        "from sea_design._outputs import atomic_write\n"
        "with atomic_write(sys.argv[1]) as tmp:\n"
        "    tmp.write_text('half')\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(60)\n"
    )
    p = subprocess.Popen(
        [sys.executable, "-c", code, str(target)], stdout=subprocess.PIPE, text=True, cwd=ROOT
    )
    try:
        assert p.stdout is not None and p.stdout.readline().strip() == "ready"
        os.kill(p.pid, signal.SIGKILL)
    finally:
        p.wait(timeout=30)
        if p.stdout is not None:  # else an unclosed-file ResourceWarning when collected
            p.stdout.close()
    stale = [q.name for q in tmp_path.iterdir()]
    assert len(stale) == 1 and stale[0].startswith(".design.json.") and stale[0].endswith(".tmp")
    from sea_design._outputs import write_text

    write_text(target, "new")
    assert sorted(q.name for q in tmp_path.iterdir()) == ["design.json"]


def test_only_stale_temp_files_of_the_target_are_removed(tmp_path):
    from sea_design._outputs import is_temp_name, temp_name, write_text

    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        dead = _dead_pid()
        keep = [
            temp_name("design.json", live.pid),  # a live writer's
            temp_name("other.json", dead),  # another target's
            ".design.json.zz.tmp",  # not our pattern
            ".design.json.tmp",
            "design.json.0123abcd.tmp",
            ".design.json.0123abcd.tmp.bak",
        ]
        stale = [temp_name("design.json", dead)]
        old = ".design.json.0123abcd.tmp"  # the pre-PID pattern: removed when old
        recent_old = ".design.json.89abcdef.tmp"
        for name in [*keep, *stale, old, recent_old]:
            (tmp_path / name).write_text("x")
        t = time.time() - 2 * 86400
        os.utime(tmp_path / old, (t, t))
        assert all(is_temp_name(n, "design.json") for n in [*stale, old, recent_old, keep[0]])
        write_text(tmp_path / "design.json", "new")
        left = sorted(q.name for q in tmp_path.iterdir())
        assert left == sorted([*keep, recent_old, "design.json"])
    finally:
        live.kill()
        live.wait()
