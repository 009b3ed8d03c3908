"""Package hygiene: the public API resolves, heavy libraries load lazily, modules stay small."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import sea_design

PKG = Path(sea_design.__file__).parent
HEAVY = ("casadi", "sympy", "cvxpy", "dask", "matplotlib", "xarray", "control")


def test_every_public_name_resolves():
    for name in sea_design.__all__:
        assert getattr(sea_design, name) is not None, name


def test_import_does_not_load_heavy_libraries():
    code = f"import sys, sea_design; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.mark.parametrize(
    "path",
    sorted(p for p in PKG.rglob("*.py") if "_generated" not in p.parts),
    ids=lambda p: str(p.relative_to(PKG)),
)
def test_modules_are_small_and_declare_all(path):
    text = path.read_text()
    assert len(text.splitlines()) <= 650, "split this module: one concern per module"
    if path.name not in ("__main__.py",):
        assert "__all__" in text


@pytest.mark.parametrize(
    "package",
    ["sea_design"]
    + sorted(f"sea_design.{p.name}" for p in PKG.iterdir() if (p / "__init__.py").exists()),
)
def test_no_public_name_shadows_a_submodule(package):
    """``from sea_design.pkg import x`` must not depend on what was imported before."""
    import importlib

    mod = importlib.import_module(package)
    folder = Path(mod.__file__).parent
    modules = {p.stem for p in folder.glob("*.py")} | {
        p.name for p in folder.iterdir() if (p / "__init__.py").exists()
    }
    assert not (set(getattr(mod, "__all__", ())) & modules)


#: The test files that take the session's expensive runs (design, robot, notebooks, and
#: the docs build that renders the executed notebooks), written out here, not derived.
SESSION_RUN_USERS = {
    "test_cli_design.py",
    "test_docs.py",
    "test_notebooks.py",
    "test_one_story.py",
    "test_report.py",
    "test_robot.py",
}


def test_parallel_workers_run_each_file_and_each_session_run_once(request):
    """Under ``-n auto --dist loadgroup`` an xdist group runs on one worker: every file is
    one group (its module fixtures built once), and the files that share a session run are
    one group together (the run happens once a session)."""
    groups: dict[str, set] = {}
    for item in request.session.items:
        marker = item.get_closest_marker("xdist_group")
        assert marker is not None, item.nodeid
        groups.setdefault(item.path.name, set()).add(marker.args[0])
    for name, got in groups.items():
        want = "session-runs" if name in SESSION_RUN_USERS else name
        assert got == {want}, (name, got)
