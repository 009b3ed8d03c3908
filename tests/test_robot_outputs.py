"""A robot run checks every output before any work and never loses a file (issue 25, items 1, 2).

Each case runs ``sea-design design --config`` in a subprocess with a timeout
(a FIFO target must not hang it) and checks, from the file system, that the
refusal came before any joint was designed: no joint folder was created or
changed, and the stderr line names the path.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "robot.toml"
ACT = "{ jm = 0.9851, bm = 1.9702, k = 1534.0, ti = 0.001, to = 0.002, tau_max = 225.0 }"


def _run(args: list[str], timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sea_design", "design", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _robot(tmp_path: Path, body: str) -> Path:
    cfg = tmp_path / "robot.toml"
    cfg.write_text(body)
    return cfg


def _one_error(proc: subprocess.CompletedProcess) -> str:
    lines = [ln for ln in proc.stderr.strip().splitlines() if not ln.startswith("[")]
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert len(lines) == 1, lines
    assert "Traceback" not in proc.stderr
    return lines[0]


def _tree(root: Path) -> dict[str, float | None]:
    return {
        str(p.relative_to(root)): (p.stat().st_mtime_ns if p.is_file() else None)
        for p in sorted(root.rglob("*"))
        if not p.is_symlink()
    }


@pytest.mark.slow
def test_a_joint_named_like_the_library_folder_is_refused(tmp_path):
    for name in ("c", "C"):
        cfg = _robot(
            tmp_path, f"[joint.{name}]\nactuator = {ACT}\n[joint.knee]\nactuator = {ACT}\n"
        )
        out = tmp_path / f"out_{name}"
        line = _one_error(_run(["--config", str(cfg), "-o", str(out)]))
        assert f"joint '{name}'" in line and "library folder" in line, line
        assert not out.exists()


def test_a_bad_target_of_a_later_joint_is_found_before_any_joint_is_written(tmp_path):
    out = tmp_path / "leg"
    (out / "ankle" / "report.html").mkdir(parents=True)  # a folder where the report goes
    line = _one_error(_run(["--config", str(EXAMPLE), "-o", str(out), "--force"]))
    assert "report.html" in line and "not a regular file" in line, line
    assert sorted(p.name for p in out.iterdir()) == ["ankle"]  # hip, knee: nothing written
    assert list((out / "ankle").iterdir()) == [out / "ankle" / "report.html"]


def test_a_fifo_at_index_html_is_refused_without_hanging(tmp_path):
    out = tmp_path / "leg"
    out.mkdir()
    os.mkfifo(out / "index.html")
    line = _one_error(_run(["--config", str(EXAMPLE), "-o", str(out), "--force"], timeout=60))
    assert "index.html" in line and "FIFO" in line.upper(), line
    assert sorted(p.name for p in out.iterdir()) == ["index.html"]


@pytest.mark.slow
def test_a_linked_joint_folder_or_library_folder_is_refused(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "keep.txt").write_text("keep")
    for linked in ("knee", "c"):
        out = tmp_path / f"leg_{linked}"
        out.mkdir()
        (out / linked).symlink_to(outside, target_is_directory=True)
        line = _one_error(_run(["--config", str(EXAMPLE), "-o", str(out), "--force"]))
        assert "symbolic link" in line and linked in line, line
        assert [p.name for p in outside.iterdir()] == ["keep.txt"]
        assert sorted(p.name for p in out.iterdir()) == [linked]


def test_an_actuator_file_is_never_an_output_of_the_robot_run(tmp_path):
    out = tmp_path / "leg"
    (out / "hip").mkdir(parents=True)
    act = out / "hip" / "design.json"  # the actuator file sits where hip's design.json goes
    shutil.copy(EXAMPLE.parent / "hip_actuator.toml", act)
    before = act.read_bytes()
    cfg = _robot(tmp_path, f'[joint.hip]\nactuator = "{act}"\n')
    line = _one_error(_run(["--config", str(cfg), "-o", str(out), "--force"]))
    assert "design.json" in line and "input" in line, line
    assert act.read_bytes() == before


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_output_folder_is_refused_before_any_work(tmp_path):
    out = tmp_path / "leg"
    out.mkdir()
    out.chmod(0o500)
    try:
        line = _one_error(_run(["--config", str(EXAMPLE), "-o", str(out), "--force"]))
        assert "not writable" in line, line
    finally:
        out.chmod(0o700)
