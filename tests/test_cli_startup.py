"""The CLI answers ``--help``, ``--version`` and argument errors without the design stack.

Each case runs :func:`sea_design.cli.main` in a fresh interpreter and reads,
from ``sys.modules`` at the end, which libraries the answer imported: none of
numpy, scipy, casadi, cvxpy, flint, matplotlib, sympy (or xarray, dask) may be
among them. The parsers import only light modules; the heavy work is imported
by the commands' ``run`` functions. (No timing here: ``benchmarks/bench_cli_startup.py``
measures the wall time.)
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

HEAVY = ("numpy", "scipy", "casadi", "cvxpy", "flint", "matplotlib", "sympy", "xarray", "dask")

#: A fresh interpreter runs main(argv) for each argv in turn and prints, per call,
#: the exit code, the first line of stderr and the heavy libraries loaded so far.
_PROBE = """
import contextlib, io, json, sys
from sea_design.cli import main
HEAVY = {heavy!r}
out = []
for argv in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(argv)
    loaded = sorted({{m.split(".")[0] for m in sys.modules}} & set(HEAVY))
    out.append({{"argv": argv, "code": code, "err": err.getvalue(), "heavy": loaded}})
print(json.dumps(out))
"""

COMMANDS = (
    "gains",
    "alpha-max",
    "check",
    "sweep",
    "export-c",
    "plot",
    "design",
    "synthesize-q",
    "generate",
    "identify",
)

#: (argv, exit code): every one answered by the parser alone.
CASES: list[tuple[list[str], int]] = [
    (["--help"], 0),
    (["--version"], 0),
    *(([c, "--help"], 0) for c in COMMANDS),
    (["plot", "step", "--help"], 0),
    ([], 2),  # no command
    (["--bogus"], 2),  # unknown flag
    (["design", "--bogus"], 2),
    (["gains", "--wd", "abc", "--zd", "1"], 2),  # not a number
    (["gains", "--wd", "30"], 2),  # missing --zd
    (["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "nan"], 2),
    (["design", "--wd", "-5"], 2),  # outside the physical range
    (["sweep", "--wq", "0"], 2),
    (["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "x", "-o", "d"], 2),
    (["plot", "alpha-map", "--points", "1", "-o", "f.png"], 2),
    (["identify"], 2),  # missing DATA.csv
    (["synthesize-q", "--wd", "30", "--zd", "1", "--q0", "2"], 2),
]


def _probe(argvs: list[list[str]]) -> list[dict]:
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE.format(heavy=HEAVY), json.dumps(argvs)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def answers() -> list[dict]:
    """Every case in one fresh interpreter, in order (a case that imports a heavy
    library shows it first; the ones after it see it as already loaded)."""
    results = _probe([argv for argv, _ in CASES])
    before: set[str] = set()
    for r in results:
        r["new_heavy"] = sorted(set(r["heavy"]) - before)
        before |= set(r["heavy"])
    return results


@pytest.mark.parametrize("index", range(len(CASES)), ids=[" ".join(a) or "-" for a, _ in CASES])
def test_the_parser_alone_imports_no_heavy_library(answers, index):
    argv, code = CASES[index]
    r = answers[index]
    assert r["argv"] == argv
    assert r["code"] == code, r
    assert r["new_heavy"] == [], f"sea-design {' '.join(argv)} imported {r['new_heavy']}"
    if code == 2:  # an argument error: one line, naming the problem, no traceback
        lines = r["err"].strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r["err"], r["err"]


def test_nothing_heavy_after_every_case(answers):
    assert answers[-1]["heavy"] == []


def test_a_run_still_imports_what_it_needs():
    """The probe can see an import: a real command loads the design stack."""
    (r,) = _probe([["gains", "--wd", "30", "--zd", "1", "--json"]])
    assert r["code"] == 0, r
    assert {"numpy", "scipy"} <= set(r["heavy"]), r


def test_the_help_defaults_are_those_of_the_design_stack():
    """The copies in sea_design.cli._defaults equal the values they document."""
    from sea_design import Actuator
    from sea_design.cli._defaults import PASSIVITY_LAYER, SAMPLED_MARGIN, TABLE_I
    from sea_design.discrete.passivity_layer import PassivityLayer
    from sea_design.synthesis.sampled import DEFAULT_SAMPLED_MARGIN

    t = Actuator.symbitron()
    assert TABLE_I == {n: getattr(t, n) for n in ("jm", "bm", "k", "ti", "to", "tau_max")}
    assert PASSIVITY_LAYER == PassivityLayer().to_dict()
    assert SAMPLED_MARGIN == DEFAULT_SAMPLED_MARGIN
    assert math.isfinite(SAMPLED_MARGIN)


def test_the_seams_of_the_tests_remain():
    """export-c and synthesize-q keep their computing entry points as module attributes
    (the hostile-input tests replace them to prove nothing is computed)."""
    import sea_design.cli.export as cli_export
    import sea_design.cli.synthesize as cli_synthesize

    assert callable(cli_export.design_export) and callable(cli_synthesize.synthesize_q)
