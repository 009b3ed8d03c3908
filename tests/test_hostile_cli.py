"""Hostile input to every CLI command and flag (issue 16).

The contract, for every refused input: exit code 2, exactly one line on
stderr naming the option, no traceback, and with ``--json`` exactly one JSON
object on stdout with ``error``, ``field`` (the option) and ``exit_code``.

The option table is read from the parser itself, so a flag added later
(another command, ``--env-damping``, ...) is covered without editing this
file: every option with a value type gets values no number may pass
(non-numbers, non-finite, 1e308, ...), every option with choices gets a
bogus choice. Runs are in-process (``main(argv)``) with small inputs; the
expensive entry points are replaced by functions that fail the test, so a
hostile value that slipped through the parser shows up as a failure instead
of a long computation. A few subprocess runs check the real process.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sea_design.cli import _parser, main

ROOT = Path(__file__).resolve().parents[1]

#: values no numeric option accepts
BAD_NUMBERS = ["abc", "", "nan", "inf", "-inf", "1e308", "-1e308", "1e999", "0x10", "1,5"]
#: values no integer option accepts
BAD_INTEGERS = ["abc", "", "1.5", "1e3", "-1", "0", "99999999999999999999", "nan"]
#: values no START:STOP[:N] range accepts
BAD_RANGES = ["abc", "", "nan", "inf", "1e308", "-1", "0:1", "1:2:0", "1:2:x", "50:20", "1:2:3:4"]

#: the smallest valid arguments of each command (besides the option under test)
BASE = {
    "gains": ["--wd", "30", "--zd", "1"],
    "alpha-max": ["--wd", "30", "--zd", "1", "--wq", "10"],
    "check": ["--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "0.5"],
    "sweep": ["-o", "{tmp}/m.nc", "--quiet", "--no-plot"],
    "frontier": ["--wd", "40", "--alpha", "0", "--env-damping", "1", "-q"],
    "export-c": ["--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000", "-o", "{tmp}/x"],
    "plot": ["-o", "{tmp}/f.png"],
    "design": ["-o", "{tmp}/d"],
    "synthesize-q": ["--wd", "30", "--zd", "1"],
    "generate": [],
    "identify": ["{tmp}/data.csv"],
}


def _commands():
    """(command words, subparser) for every command and plot kind."""
    root = _parser()
    out = []

    def walk(parser, words):
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out.append((words, parser))
            return
        for name, sp in subs[0].choices.items():
            walk(sp, [*words, name])

    walk(root, [])
    return out


def _options():
    """(words, option string, dest, kind, nargs, has_json) of every option that takes a value."""
    rows = []
    for words, parser in _commands():
        opts = {s for a in parser._actions for s in a.option_strings}
        has_json = "--json" in opts
        for a in parser._actions:
            if not a.option_strings or a.nargs == 0 or isinstance(a, argparse._HelpAction):
                continue
            flag = max(a.option_strings, key=len)
            if a.choices is not None:
                kind = "choice"
            elif a.type is not None and getattr(a.type, "__name__", "") == "integer":
                kind = "integer"
            elif a.type is not None and a.type not in (str, Path):
                kind = "number"
            elif words == ["sweep"] and a.dest in ("jm_bm", "wd", "zd"):
                kind = "range"
            elif words == ["frontier"] and a.dest in ("wd", "alpha", "env_damping", "band"):
                kind = "range"
            else:
                continue  # free text: paths and names have their own tables below
            rows.append((words, flag, a.dest, kind, a.nargs, has_json))
            TYPES[(tuple(words), flag)] = a.type
    return rows


#: (command words, flag) -> the option's argparse type
TYPES: dict = {}
OPTIONS = _options()


def _accepted(words, flag, value: str) -> bool:
    """Whether the option's own type accepts ``value`` (``0`` is valid for a count from 0)."""
    parse = TYPES.get((tuple(words), flag))
    if parse is None:
        return False
    try:
        parse(value)
    except (argparse.ArgumentTypeError, ValueError, TypeError):
        return False
    return True


def _values(kind: str, index: int) -> list[str]:
    """Three hostile values per option, rotating through the table (all of it is used)."""
    if kind == "choice":
        return ["bogus"]
    table = {"number": BAD_NUMBERS, "integer": BAD_INTEGERS, "range": BAD_RANGES}[kind]
    return [table[(index + k) % len(table)] for k in range(3)]


@pytest.fixture
def no_compute(monkeypatch):
    """Every expensive entry point fails the test if reached."""

    def forbidden(*a, **k):
        raise AssertionError("a hostile input reached the computation")

    import sea_design.bench.coupling as coupling
    import sea_design.bench.identify as identify
    import sea_design.bench.simulation as simulation
    import sea_design.cli.export as cli_export
    import sea_design.cli.synthesize as cli_synthesize
    import sea_design.pipeline as pipeline
    import sea_design.sweeps.engine as engine

    monkeypatch.setattr(engine, "sweep", forbidden)
    monkeypatch.setattr(engine, "run_map", forbidden)
    monkeypatch.setattr(pipeline, "build_design", forbidden)
    monkeypatch.setattr(cli_export, "design_export", forbidden)
    monkeypatch.setattr(cli_synthesize, "synthesize_q", forbidden)
    # the allocating entry points too: a regressed size guard must fail, not fill the memory
    monkeypatch.setattr(simulation, "simulate", forbidden)
    monkeypatch.setattr(simulation, "step_response", forbidden)
    monkeypatch.setattr(identify, "identify_torque_transfer", forbidden)
    monkeypatch.setattr(identify, "identify_impedance", forbidden)
    monkeypatch.setattr(coupling, "coupling_study", forbidden)
    import derivations.__main__ as derive

    monkeypatch.setattr(derive, "main", forbidden)


def _check_refusal(argv, capsys, *, json_mode: bool, flag: str | None, field: str | None):
    rc = main(argv)
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert rc == 2, (argv, rc, cap.err)
    assert len(lines) == 1, (argv, cap.err)
    assert "Traceback" not in cap.err and "failure" not in lines[0], (argv, cap.err)
    if flag is not None:
        assert flag in lines[0], (argv, lines[0])
    if json_mode:
        obj = json.loads(cap.out)
        assert isinstance(obj, dict) and cap.out.count("\n") == 1, (argv, cap.out)
        assert obj["exit_code"] == 2 and obj["error"] == lines[0], (argv, obj)
        if field is not None:
            assert obj["field"] == field, (argv, obj)
    else:
        assert cap.out == "", (argv, cap.out)


@pytest.mark.parametrize(
    "words, flag, dest, kind, nargs, has_json",
    OPTIONS,
    ids=[f"{' '.join(r[0])} {r[1]}" for r in OPTIONS],
)
def test_every_option_refuses_hostile_values(
    words, flag, dest, kind, nargs, has_json, tmp_path, capsys, no_compute
):
    base = [a.format(tmp=tmp_path) for a in BASE[words[0]]]
    # the option under test replaces its default/base value
    if flag in base:
        i = base.index(flag)
        del base[i : i + 2]
    index = OPTIONS.index((words, flag, dest, kind, nargs, has_json))
    for value in _values(kind, index):
        if kind == "integer" and _accepted(words, flag, value):
            continue  # a valid value of this option's range (the table is shared)
        # "--flag=value" keeps values like "" unambiguous; two-value options get two
        opt = [flag, value, value] if nargs == 2 else [f"{flag}={value}"]
        # a JSON object is due whenever --json is given, also where the command has none
        # (then the option error comes first); range options fail after parsing
        json_mode = has_json or kind != "range"
        argv = [*words, *base, *opt, *(["--json"] if json_mode else [])]
        field = flag.lstrip("-").replace("-", "_")  # the option's name, as typed
        _check_refusal(argv, capsys, json_mode=json_mode, flag=flag, field=field)
    assert sorted(os.listdir(tmp_path)) == []  # nothing written


def test_the_table_covers_every_command():
    missing = {w[0] for w, _ in _commands()} - set(BASE)
    assert not missing, f"add the minimal valid arguments of {missing} to BASE"
    covered = {" ".join(r[0]) for r in OPTIONS}
    commands = {" ".join(w) for w, _ in _commands()}
    assert commands - covered <= {"generate"}, commands - covered  # generate: no value option
    assert len(OPTIONS) > 150


# -- semantic refusals: each command's own rules ---------------------------------------

SEMANTIC = [
    (["gains", "--wd", "20", "--zd", "1.5"], None),  # infeasible: K_P <= 0
    (["gains", "--wd", "30", "--zd", "1", "--jm", "0"], "--jm"),
    (["gains", "--wd", "30", "--zd", "1", "--bm=-1"], "--bm"),
    (["alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--rate=-1"], "--rate"),
    (["alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "0"], "--rate"),
    (["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "1.5"], "alpha"),
    (["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha=-0.1"], "alpha"),
    (["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "max"], "--alpha"),
    (["check", "--wd", "30", "--zd", "1", "--wq", "10"], "--alpha"),  # missing
    (["check", "--wd", "30", "--wq", "10", "--alpha", "0.5"], "--zd"),  # missing
    (["synthesize-q", "--wd", "30", "--zd", "1", "--band", "10:1"], "--band"),
    (["synthesize-q", "--wd", "30", "--zd", "1", "--band", "0:1"], "--band"),
    (["synthesize-q", "--wd", "30", "--zd", "1", "--band", "1e-9:1"], "--band"),
    (["synthesize-q", "--wd", "30", "--zd", "1", "--q0", "2"], "--q0"),
    (["synthesize-q", "--wd", "30", "--zd", "1", "--d-filter", "100"], "--d-filter"),
    (["nonsense"], "nonsense"),
    ([], None),
    (["gains", "--wd", "30", "--zd", "1", "--bogus"], "--bogus"),
    (["gains", "--wd", "30", "--zd", "1", "extra"], "extra"),
]


@pytest.mark.parametrize("argv, fragment", SEMANTIC, ids=[" ".join(a) for a, _ in SEMANTIC])
@pytest.mark.parametrize("json_mode", [False, True], ids=["text", "json"])
def test_semantic_refusals(argv, fragment, json_mode, capsys, no_compute):
    argv = [*argv, *(["--json"] if json_mode else [])]
    _check_refusal(argv, capsys, json_mode=json_mode, flag=fragment, field=None)


# commands without --json: refused after parsing, one stderr line, nothing on stdout
SEMANTIC_NO_JSON = [
    ["sweep", "-o", "{tmp}/m.nc", "--resume", "--checkpoint", "{tmp}/none"],
    ["sweep", "-o", "{tmp}/m.nc", "--wd", "20:50:100000000"],  # too large
    ["sweep", "-o", "{tmp}/m.nc", "--jm-bm", "1:2:1000", "--wd", "20:50:1000", "--zd", "1:2:1000"],
    ["export-c", "--wd", "30", "--zd", "1", "--rate", "1000", "-o", "{tmp}/x"],  # --wq needed
    ["export-c", *BASE["export-c"][:-2], "--name", "knee\n", "-o", "{tmp}/x"],
    ["export-c", *BASE["export-c"][:-2], "--name", "stdio", "-o", "{tmp}/x"],
    ["export-c", *BASE["export-c"][:-2], "--name", "", "-o", "{tmp}/x"],
    ["export-c", *BASE["export-c"][:-2], "--double", "--float", "-o", "{tmp}/x"],
    ["plot"],
    ["plot", "alpha-map", "--points", "1", "-o", "{tmp}/a.png"],
    ["plot", "step", "--alpha", "2", "-o", "{tmp}/s.png"],
    ["plot", "step", "--rate", "1e9", "-o", "{tmp}/s.png"],
    ["plot", "identification", "--rate", "1e7", "-o", "{tmp}/s.png"],
    ["plot", "coupling", "--rate", "1e7", "--duration", "100", "-o", "{tmp}/c.png"],
    ["design", "--periods", "1", "-o", "{tmp}/d"],
    ["design", "--rate", "1e9", "-o", "{tmp}/d"],
]


@pytest.mark.parametrize("argv", SEMANTIC_NO_JSON, ids=[" ".join(a[:4]) for a in SEMANTIC_NO_JSON])
def test_semantic_refusals_without_json(argv, tmp_path, capsys, no_compute):
    argv = [a.format(tmp=tmp_path) for a in argv]
    _check_refusal(argv, capsys, json_mode=False, flag=None, field=None)
    assert sorted(os.listdir(tmp_path)) == []


# -- output paths --------------------------------------------------------------------

WRITERS = {
    "sweep": ["sweep", "--quiet", "-o", "{target}"],
    "sweep --plot": ["sweep", "--quiet", "-o", "{tmp}/m.nc", "--plot", "{target}"],
    "sweep --checkpoint": ["sweep", "--quiet", "-o", "{tmp}/m.nc", "--checkpoint", "{target}"],
    "frontier": ["frontier", *BASE["frontier"], "-o", "{target}"],
    "frontier --plot": ["frontier", *BASE["frontier"], "--plot", "{target}"],
    "frontier --checkpoint": ["frontier", *BASE["frontier"], "--checkpoint", "{target}"],
    "plot": ["plot", "bode", "-o", "{target}"],
    "design": ["design", "-o", "{target}"],
    "export-c": [*BASE["export-c"][:-2], "-o", "{target}"],
    "synthesize-q": ["synthesize-q", "--wd", "30", "--zd", "1", "--markdown", "{target}"],
    "generate": ["generate", "--out", "{target}"],
}
TARGETS = {
    "missing folder": "{tmp}/missing/x{ext}",
    "file as folder": "{tmp}/file/x{ext}",
    "device": "/dev/null",
    "folder as file": "{tmp}/adir{ext}",
    "newline in name": "{tmp}/x\n{ext}",
    "empty": "",
}
FILE_EXT = {
    "sweep": ".nc",
    "sweep --plot": ".png",
    "frontier": ".nc",
    "frontier --plot": ".png",
    "plot": ".png",
    "synthesize-q": ".md",
}


@pytest.mark.parametrize("target", list(TARGETS), ids=list(TARGETS))
@pytest.mark.parametrize("writer", list(WRITERS), ids=list(WRITERS))
def test_hostile_output_paths(writer, target, tmp_path, capsys, no_compute):
    ext = FILE_EXT.get(writer, "")
    if target == "folder as file" and writer not in FILE_EXT:
        pytest.skip("the output is a folder: an existing folder is its normal case")
    (tmp_path / "file").write_text("a file")
    (tmp_path / f"adir{ext}").mkdir()
    path = TARGETS[target].format(tmp=tmp_path, ext=ext)
    argv = [a.format(tmp=tmp_path, target=path) for a in WRITERS[writer]]
    before = sorted(os.listdir(tmp_path))
    _check_refusal(argv, capsys, json_mode=False, flag=None, field=None)
    assert sorted(os.listdir(tmp_path)) == before


# -- random text where a number is due -------------------------------------------------


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=12))
def test_random_text_for_a_number(text, capsys):
    rc = main(["gains", "--zd", "1", f"--wd={text}", "--json"])
    cap = capsys.readouterr()
    assert rc in (0, 2), (text, rc, cap.err)
    obj = json.loads(cap.out)
    assert isinstance(obj, dict) and cap.out.count("\n") == 1
    assert "Traceback" not in cap.err
    if rc == 2:
        assert len(cap.err.strip().splitlines()) == 1 and obj["exit_code"] == 2
    else:
        assert cap.err == "" and obj["feasible"] is True


# -- the real process -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["gains", "--wd", "abc", "--zd", "1", "--json"],
        ["sweep", "--wq", "1e308", "--json"],
        ["plot", "--json"],
        ["export-c", "--name", "math", "--json"],
    ],
    ids=lambda a: " ".join(a) or "no-args",
)
def test_subprocess_contract(argv):
    r = subprocess.run(
        [sys.executable, "-m", "sea_design", *argv],
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    if "--json" in argv:
        obj = json.loads(r.stdout)
        assert obj["exit_code"] == 2 and obj["error"]
