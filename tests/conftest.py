"""Test-suite setup: make ``tests/`` importable (tolerances, c_build) and seed hypothesis."""

from __future__ import annotations

import os
import sys

# One BLAS thread per process, before numpy loads: the suite runs processes side by side
# (notebook kernels, CLI subprocesses, worker pools) on 2 cores, and a threaded OpenBLAS
# then spins against itself (a 2000 x 25 Gram product measured 63 ms instead of 0.1 ms).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, os.path.dirname(__file__))

from hypothesis import settings

# derandomized: CI runs are reproducible; a failure shows its falsifying example
settings.register_profile("ci", derandomize=True, deadline=None, max_examples=200)
settings.register_profile("dev", deadline=None, max_examples=100)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


# -- the suite on parallel workers (pytest-xdist, ``-n auto --dist loadgroup``) ----

#: The session's expensive runs (below). Every file that uses one goes to one worker, so
#: each run happens once a session; test_docs.py takes ``executed_notebooks`` through
#: ``request.getfixturevalue``.
SESSION_RUNS = frozenset({"design_run", "robot_run", "executed_notebooks"})
SESSION_RUN_FILES = frozenset({"test_docs.py"})


def pytest_collection_modifyitems(config, items) -> None:
    """One xdist group per test file (its module fixtures are built once, as in a serial
    run), and one for all the files that share a session run."""
    shared = {item.path for item in items if SESSION_RUNS & set(item.fixturenames)}
    shared |= {item.path for item in items if item.path.name in SESSION_RUN_FILES}
    for item in items:
        group = "session-runs" if item.path in shared else item.path.name
        item.add_marker(pytest.mark.xdist_group(group))


# -- shared runs of the expensive user journeys (one per test session) ------------

import functools
import io
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path

import pytest

EXAMPLE_ROBOT = Path(__file__).resolve().parent.parent / "examples" / "robot.toml"


@dataclass(frozen=True)
class CliRun:
    """One in-process run of the CLI: its exit code, output folder and what it printed."""

    rc: int
    out: Path
    stdout: str
    stderr: str


def _run_cli(argv: list[str], out: Path) -> CliRun:
    from sea_design.cli import main

    so, se = io.StringIO(), io.StringIO()
    with redirect_stdout(so), redirect_stderr(se):
        rc = main([*argv, "-o", str(out)])
    return CliRun(rc, out, so.getvalue(), se.getvalue())


@pytest.fixture(scope="session")
def design_run(tmp_path_factory) -> CliRun:
    """``sea-design design`` exactly as a user runs it (defaults), once per session."""
    return _run_cli(["design"], tmp_path_factory.mktemp("design-default") / "out")


@pytest.fixture(scope="session")
def robot_run(tmp_path_factory) -> CliRun:
    """``sea-design design --config examples/robot.toml``, once per session."""
    out = tmp_path_factory.mktemp("robot") / "leg"
    return _run_cli(["design", "--config", str(EXAMPLE_ROBOT)], out)


# -- the notebooks, executed once per session (tests/test_notebooks.py, tests/test_docs.py) ----

REPO = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
#: per cell; a hung widget or simulation fails instead of blocking CI
NOTEBOOK_CELL_TIMEOUT_S = 120
#: the kernels' environment on top of ours: the reduced run, no display
NOTEBOOK_ENV = {"SEA_DESIGN_SMALL": "1", "MPLBACKEND": "Agg"}


class ExecutedNotebooks(dict):
    """name -> the notebook executed top to bottom; a notebook that failed raises its error."""

    def __getitem__(self, name: str):
        value = super().__getitem__(name)
        if isinstance(value, BaseException):
            raise value
        return value

    def write_docs_copies(self, dest: Path) -> None:
        """Write the notebooks that ran into ``dest`` (the docs build's ``site/notebooks``)."""
        import nbformat

        dest.mkdir(parents=True, exist_ok=True)
        for name, nb in self.items():
            if not isinstance(nb, BaseException):
                _docs_ext()._write_atomic(dest / name, (nbformat.writes(nb) + "\n").encode())


@functools.cache
def _docs_ext():
    """``docs/_ext/sea_docs.py`` (stdlib imports only): the docs build's cache key of a copy."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "sea_docs", REPO / "docs" / "_ext" / "sea_docs.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def executed_notebooks(tmp_path_factory) -> ExecutedNotebooks:
    """Every notebook run top to bottom by nbclient in its ``SEA_DESIGN_SMALL=1`` mode, once.

    Fresh every session (never a cached copy), two kernels at a time. Each executed copy
    carries the docs build's cache key (``sea_docs.source_hash``, taken before the run), so
    the docs build of the same session (``site`` in tests/test_docs.py) renders these
    copies instead of executing the notebooks again.
    """
    import asyncio

    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    docs = _docs_ext()
    library = docs.library_hash()
    env = {**os.environ, **NOTEBOOK_ENV}
    # sea_design from this tree: the sources the cache key hashes (as sea_docs.kernel_env)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH")) if p)
    done = ExecutedNotebooks()

    async def one(path: Path, limit: asyncio.Semaphore) -> None:
        nb = nbformat.read(path, as_version=4)
        key = docs.source_hash(path, library)
        cwd = tmp_path_factory.mktemp(f"nb-{path.stem}")
        client = nbclient.NotebookClient(
            nb,
            timeout=NOTEBOOK_CELL_TIMEOUT_S,
            kernel_name="python3",
            resources={"metadata": {"path": str(cwd)}},
        )
        async with limit:
            try:
                await client.async_execute(env=env)
            except Exception as exc:  # reported by the notebook's own test
                done[path.name] = exc
                return
        nb.metadata[docs.KEY] = key
        done[path.name] = nb

    async def run() -> None:
        limit = asyncio.Semaphore(2)  # as many kernels as CI has cores
        await asyncio.gather(*(one(p, limit) for p in NOTEBOOKS))

    asyncio.run(run())
    return done
