"""Test-suite setup: make ``tests/`` importable (tolerances, c_build) and seed hypothesis."""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

from hypothesis import settings

# derandomized: CI runs are reproducible; a failure shows its falsifying example
settings.register_profile("ci", derandomize=True, deadline=None, max_examples=200)
settings.register_profile("dev", deadline=None, max_examples=100)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


# -- shared runs of the expensive user journeys (one per test session) ------------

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
