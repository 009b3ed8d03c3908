"""Input guards (issue 16, items 7-12): size limits, JSON errors, physical ranges,
API misuse, C names, exit codes of verdicts.

Commands whose old behaviour was to allocate gigabytes run in a subprocess
with an address-space limit (so a regression fails instead of swapping); the
others run in-process with the expensive entry points replaced by functions
that fail the test when reached.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import sea_design as sd
from sea_design.cli import main
from sea_design.errors import InvalidParameter

ROOT = Path(__file__).resolve().parents[1]
ACT = sd.Actuator.symbitron(delays=False)
GiB = 1 << 30


def _forbid(monkeypatch, module, *names):
    def forbidden(*a, **k):
        raise AssertionError("computed although the input must be refused first")

    for n in names:
        monkeypatch.setattr(module, n, forbidden)


def _err_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _limited(args: list[str], limit: int = 4 * GiB, timeout: float = 180):
    """``python -m sea_design ARGS`` with an address-space limit."""
    import resource

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    return subprocess.run(
        [sys.executable, "-m", "sea_design", *args],
        env=dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1"),
        preexec_fn=cap,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


# -- item 7: size guards -------------------------------------------------------


@pytest.mark.parametrize(
    "grid, points",
    [
        (["--jm-bm", "0.1:10:1000", "--wd", "20:50:1000", "--zd", "0.7:1.5:1000"], 1e9),
        (["--wd", "20:50:100000000"], 25 * 1e8 * 5),
    ],
)
def test_sweep_grid_too_large_refused_before_allocating(
    grid, points, tmp_path, capsys, monkeypatch
):
    import sea_design.sweeps.engine as engine

    _forbid(monkeypatch, engine, "sweep", "compute_chunk")
    tracemalloc.start()
    try:
        rc = main(["sweep", *grid, "-o", str(tmp_path / "m.nc"), "--quiet"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    line = _err_line(capsys)
    assert rc == 2
    assert f"{points:.3g} points" in line and "limit" in line and "--allow-large" in line, line
    assert peak < 50e6, peak  # the axes were not built
    assert list(tmp_path.iterdir()) == []


def test_allow_large_passes_the_sweep_guard(tmp_path, capsys, monkeypatch):
    import sea_design.sweeps.engine as engine

    class Reached(Exception):
        pass

    def reached(*a, **k):
        raise Reached("the sweep was started")

    monkeypatch.setattr(engine, "sweep", reached)
    grid = ["--jm-bm", "0.1:10:1000", "--wd", "20:50:1000", "--zd", "0.7:1.5:1000"]
    rc = main(["sweep", *grid, "-o", str(tmp_path / "m.nc"), "--quiet", "--allow-large"])
    assert rc == 1 and "the sweep was started" in _err_line(capsys)


def test_api_sweep_guard_and_override(monkeypatch):
    import sea_design.sweeps.engine as engine
    from sea_design.errors import TooLarge

    axis = np.linspace(1.0, 2.0, 1000)
    with pytest.raises(TooLarge, match="points"):
        sd.sweep(axis, axis + 20, axis)
    _forbid(monkeypatch, engine, "compute_chunk")
    with sd.allow_large(), pytest.raises(AssertionError, match="computed"):
        sd.sweep(axis, axis + 20, axis)


def test_design_and_plot_step_high_rate_refused_before_computing(tmp_path, capsys, monkeypatch):
    import sea_design.bench.simulation as simulation
    import sea_design.pipeline as pipeline

    _forbid(monkeypatch, pipeline, "build_design")
    _forbid(monkeypatch, simulation, "step_response", "simulate")
    assert main(["design", "--rate", "1e9", "-o", str(tmp_path / "d")]) == 2
    line = _err_line(capsys)
    assert "rate" in line and "samples" in line and "limit" in line, line
    assert main(["plot", "step", "--rate", "1e9", "-o", str(tmp_path / "s.png")]) == 2
    line = _err_line(capsys)
    assert "rate" in line and "samples" in line and "limit" in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS semantics (Linux)")
def test_high_rate_fails_cleanly_under_a_memory_cap(tmp_path):
    r = _limited(["plot", "step", "--rate", "1e9", "-o", str(tmp_path / "s.png")])
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "limit" in r.stderr
    code = (
        "import sea_design as sd\n"
        "from sea_design.errors import TooLarge\n"
        "a = sd.Actuator.symbitron(); d = sd.tune_pd(a.without_delays(), 30, 1)\n"
        "try:\n"
        "    sd.step_response(a, d, 0.5, sd.DobFilter(10), rate_hz=1e9)\n"
        "except TooLarge as e:\n"
        "    print('refused', e)\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code],
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        preexec_fn=lambda: __import__("resource").setrlimit(
            __import__("resource").RLIMIT_AS, (4 * GiB, 4 * GiB)
        ),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0 and r.stdout.startswith("refused rate_hz"), r.stderr


# -- item 8: --json prints exactly one object, errors included -----------------


@pytest.mark.parametrize(
    "argv, field",
    [
        (["gains", "--wd", "abc", "--zd", "1"], "wd"),
        (["gains"], "wd"),
        (["gains", "--wd", "30", "--zd", "1", "--k", "-5"], "k"),
        (["gains", "--wd", "30", "--zd", "1", "--bogus", "1"], "bogus"),
        (["alpha-max", "--wd", "30", "--zd", "1", "--wq", "1e308"], "wq"),
        (["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "2"], "alpha"),
        (["check", "--wd", "30", "--zd", "1", "--wq", "10"], "alpha"),
        (["synthesize-q", "--wd", "30", "--zd", "nan"], "zd"),
        (["nonsense"], "command"),
        (["sweep", "--workers", "0"], "workers"),  # sweep has no --json: still one object
    ],
)
def test_json_errors_are_one_object(argv, field, capsys):
    rc = main([*argv, "--json"])
    cap = capsys.readouterr()
    assert rc == 2
    obj = json.loads(cap.out)  # exactly one JSON document
    assert isinstance(obj, dict) and cap.out.count("\n") == 1
    assert obj["exit_code"] == 2 and obj["field"] == field and obj["error"], obj
    assert len(cap.err.strip().splitlines()) == 1 and "Traceback" not in cap.err


def test_json_infeasible_is_one_object_with_the_reason(capsys):
    rc = main(["gains", "--wd", "20", "--zd", "1.5", "--json"])
    cap = capsys.readouterr()
    obj = json.loads(cap.out)
    assert rc == 2 and obj["feasible"] is False and obj["exit_code"] == 2
    assert "K_P" in obj["error"] and obj["constraint"] == "kp > 0"
    assert obj["lowest_bandwidth_hz"] > 20


# -- item 9: physical ranges at the boundary ----------------------------------


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["gains", "--wd", "30", "--zd", "1e308"], "--zd"),
        (["gains", "--wd", "1e308", "--zd", "1"], "--wd"),
        (["alpha-max", "--wd", "30", "--zd", "1", "--wq", "1e308"], "--wq"),
        (["alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--ti", "1e308"], "--ti"),
        (["alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--zq", "1e-300"], "--zq"),
        (["gains", "--wd", "30", "--zd", "1", "--jm", "1e-300"], "--jm"),
        (["gains", "--wd", "30", "--zd", "1", "--k", "1e300"], "--k"),
        (["gains", "--wd", "30", "--zd", "1", "--tau-max", "1e300"], "--tau-max"),
        (["sweep", "--wq", "1e308"], "--wq"),
        (["sweep", "--jm-bm", "1e-300:1"], "--jm-bm"),
        (["sweep", "--zd", "1:1e308"], "--zd"),
        (["plot", "step", "--amplitude", "1e308"], "--amplitude"),
        (["design", "--step-amplitude", "-1e308"], "--step-amplitude"),
    ],
)
def test_huge_finite_numbers_exit_2_naming_the_field(argv, flag, tmp_path, capsys):
    if argv[0] in ("sweep", "plot", "design"):
        argv = [*argv, "-o", str(tmp_path / ("x.nc" if argv[0] == "sweep" else "x.png"))]
    with _no_warnings():
        rc = main(argv)
    line = _err_line(capsys)
    assert rc == 2 and flag in line and "range" in line, line


class _no_warnings:
    """Fail if any warning is issued (``sweep --wq 1e308`` used to print 17)."""

    def __enter__(self):
        import warnings

        self._cm = warnings.catch_warnings(record=True)
        self._log = self._cm.__enter__()
        warnings.simplefilter("always")

    def __exit__(self, *exc):
        self._cm.__exit__(*exc)
        assert not self._log, [str(w.message) for w in self._log]


def test_ranges_are_documented():
    from sea_design._validate import PHYSICAL_RANGES

    doc = (ROOT / "docs" / "input_ranges.md").read_text()
    for kind, r in PHYSICAL_RANGES.items():
        row = next((ln for ln in doc.splitlines() if ln.startswith(f"| {kind} ")), None)
        assert row is not None, kind
        assert f"{r.lo:g}" in row and f"{r.hi:g}" in row, (kind, row)


def test_api_ranges():
    with pytest.raises(InvalidParameter, match="jm"):
        sd.Actuator(jm=1e308, bm=1.0, k=1.0)
    with pytest.raises(InvalidParameter, match="ti"):
        sd.Actuator(jm=1.0, bm=1.0, k=1.0, ti=1e308)
    with pytest.raises(InvalidParameter, match="q_cutoff_hz"):
        sd.DobFilter(1e308)
    # inside the documented ranges the numbers go through
    sd.Actuator(jm=1e-9, bm=0.0, k=1e10, ti=1.0, to=1.0, tau_max=1e7)


# -- item 10: API misuse ----------------------------------------------------------


@pytest.mark.parametrize(
    "call, exc, field",
    [
        (lambda: sd.tune_pd(None, 30, 1), TypeError, "actuator"),
        (lambda: sd.tune_pd(ACT, "30", 1), TypeError, "bandwidth_hz"),
        (lambda: sd.tune_pd(ACT, 30, 1e308), InvalidParameter, "damping"),
        (lambda: sd.tune_pd(ACT, 30, True), TypeError, "damping"),
        (lambda: sd.alpha_max(ACT, None, 10), TypeError, "gains"),
        (lambda: sd.alpha_max(None, sd.tune_pd(ACT, 30, 1), 10), TypeError, "actuator"),
        (lambda: sd.alpha_max(ACT, sd.tune_pd(ACT, 30, 1), "10"), TypeError, "q_cutoff_hz"),
        (lambda: sd.check_passivity(ACT, None, 0.5), TypeError, "gains"),
        (lambda: sd.check_passivity(ACT, sd.tune_pd(ACT, 30, 1), "0.5"), TypeError, "alpha"),
        (lambda: sd.Actuator(jm="1", bm=1, k=1), TypeError, "jm"),
        (lambda: sd.DobFilter("10"), TypeError, "q_cutoff_hz"),
        (lambda: sd.sweep([1.0], [30.0], [1.0], workers=0), InvalidParameter, "workers"),
        (lambda: sd.sweep([1.0], [30.0], [1.0], workers=1.5), TypeError, "workers"),
        (lambda: sd.sweep([1.0], [30.0], [1.0], chunk_size="10"), TypeError, "chunk_size"),
        (lambda: sd.sweep(["1"], [30.0], [1.0]), TypeError, "jm_bm"),
        (lambda: sd.sweep([1.0], [30.0], [1.0], 1e308), InvalidParameter, "q_cutoff_hz"),
    ],
)
def test_api_misuse_names_the_parameter(call, exc, field):
    with pytest.raises(exc) as info:
        call()
    assert isinstance(info.value, sd.SeaDesignError)
    assert getattr(info.value, "field", None) == field
    assert field in str(info.value)


# -- item 11: C names and the export rate ------------------------------------------


EXPORT = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000"]


@pytest.mark.parametrize(
    "name",
    [
        "knee\n",
        "math",
        "stdio",
        "Math",
        "STDIO",
        "int",
        "while",
        "bool",
        "static_assert",
        "example_main",
    ],
)
def test_export_name_refused(name, tmp_path, capsys, monkeypatch):
    import sea_design.cli.export as cli_export

    _forbid(monkeypatch, cli_export, "design_export")
    rc = main([*EXPORT, "--name", name, "-o", str(tmp_path / "x")])
    line = _err_line(capsys)
    assert rc == 2 and "name" in line
    assert list(tmp_path.iterdir()) == []
    from sea_design.export import validate_prefix

    with pytest.raises(InvalidParameter):
        validate_prefix(name)


def test_export_huge_rate_refused(tmp_path, capsys):
    rc = main([*EXPORT[:-2], "--rate", "1e308", "-o", str(tmp_path / "x")])
    line = _err_line(capsys)
    assert rc == 2 and "--rate" in line and "ZeroDivision" not in line
    with pytest.raises(InvalidParameter, match="rate_hz"):
        sd.design_export(ACT, 30.0, 1.0, 10.0, rate_hz=1e308)


# -- item 12: exit codes of verdicts --------------------------------------------------

CHECK = ["check", "--no-delays", "--wd", "30", "--zd", "1", "--wq", "10"]  # ACT: delay-free


@pytest.mark.parametrize("json_flag", [[], ["--json"]])
def test_check_exit_codes(json_flag, capsys):
    # independent reference: Re Z_DOB on a dense grid at alpha = 0.702 goes negative
    d = sd.tune_pd(ACT, 30.0, 1.0)
    w = np.geomspace(1e-2, 1e4, 200_000)
    z = sd.dob_impedance(ACT, d, w, 0.702, sd.DobFilter(10.0))
    assert float(np.min(z.real)) < 0
    assert main([*CHECK, "--alpha", "0.702", *json_flag]) == 1
    assert main([*CHECK, "--alpha", "0.6", *json_flag]) == 0
    capsys.readouterr()


def test_exit_rule_in_one_place():
    from sea_design.cli._common import verdict_exit_code

    assert verdict_exit_code(passive=True, certified=True) == 0
    assert verdict_exit_code(passive=False, certified=True) == 1
    assert verdict_exit_code(passive=True, certified=False) == 1
    assert verdict_exit_code(passive=False, certified=False) == 1


@pytest.mark.parametrize("rate", ["-1", "0", "1e308", "nan"])
def test_alpha_max_bad_rate_refused_without_delays(rate, capsys):
    rc = main(["alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", rate])
    assert rc == 2 and "--rate" in _err_line(capsys)


def test_api_bad_rate_refused_without_delays():
    d = sd.tune_pd(ACT, 30.0, 1.0)
    for call in (sd.alpha_max, lambda *a, **k: sd.check_passivity(a[0], a[1], 0.5, **k)):
        with pytest.raises(InvalidParameter, match="sample_rate_hz"):
            call(ACT, d, sample_rate_hz=-1.0)


def test_boundaries_of_the_ranges_are_accepted(capsys):
    """The documented extremes are inputs, not errors (and never an unexpected failure)."""
    from sea_design._validate import PHYSICAL_RANGES

    f, z = PHYSICAL_RANGES["frequency"], PHYSICAL_RANGES["damping_ratio"]
    for wd, zd in ((f.hi, z.hi), (f.hi, z.lo), (f.lo, 1.0)):
        rc = main(["gains", "--wd", repr(wd), "--zd", repr(zd), "--json"])
        out = json.loads(capsys.readouterr().out)
        assert rc in (0, 2) and "failure" not in out.get("error", ""), out
