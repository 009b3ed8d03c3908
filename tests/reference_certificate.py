"""The sampled-data certificate as it was before its speed work: a copy of ``sea_design``
with the certificate's modules read from git at :data:`REF` (the reference of
``tests/test_sampled_speed_equivalence.py`` and ``benchmarks/bench_sampled_passivity.py``;
``benchmarks/bench_sampled_map.py`` runs the whole package at REF, :func:`whole_package`:
the issue's baseline)."""

from __future__ import annotations

import importlib
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the commit the speed work started from (the reference implementation)
REF = "d4183e16eee4a15e472bca5a71e8808cd9489a84"
FILES = [
    "passivity/sampled.py",
    "passivity/sampled_operator.py",
    "passivity/sampled_port.py",
    "passivity/harmonic.py",
    "passivity/harmonic_kernels.py",
    "passivity/harmonic_poly.py",
    "numerics/balls.py",
    "numerics/interval.py",
]


def reference_package(dest: Path, name: str = "sea_design_ref"):
    """A copy of ``sea_design`` with the certificate's modules as they were at REF."""
    shutil.copytree(ROOT / "sea_design", dest / name, ignore=shutil.ignore_patterns("__pycache__"))
    for f in FILES:
        txt = subprocess.run(
            ["git", "-C", str(ROOT), "show", f"{REF}:sea_design/{f}"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        (dest / name / f).write_text(txt)
    # only the certificate's own modules: the package's re-exports reach modules newer
    # than REF (the robust box kernel needs today's numerics), which the reference lacks
    (dest / name / "passivity" / "__init__.py").write_text('"""The reference certificate."""\n')
    sys.path.insert(0, str(dest))
    try:
        return (
            importlib.import_module(f"{name}.passivity.sampled"),
            importlib.import_module(f"{name}.passivity.sampled_port"),
        )
    finally:
        sys.path.remove(str(dest))


def whole_package(dest: Path, rev: str = REF) -> Path:
    """``dest``, holding the whole ``sea_design`` package as it was at ``rev`` (``git archive``;
    to be imported in a process of its own: its modules must not meet today's)."""
    tar = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev, "sea_design"], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=tar, check=True)
    return dest
