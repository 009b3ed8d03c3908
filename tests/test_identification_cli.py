"""``sea-design identify``, the CSV reader's hostile inputs, actuator TOML files, --actuator.

The numbers of the fit are checked in test_identification.py against
independent simulations; here the CLI must agree with the API it wraps, reject
bad files with exit 2 and one line naming the problem, and the TOML files must
round-trip and feed the other commands.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from identification_reference import aliased_response, excitation, simulate_locked
from tolerances import TOL

from sea_design.cli import main
from sea_design.errors import InvalidData
from sea_design.estimation import identify_actuator, load_controller_design, read_record
from sea_design.model.actuator import Actuator
from sea_design.model.actuator_file import (
    actuator_file_text,
    read_actuator_file,
    write_actuator_file,
)

RATE = 1000.0
TRUTH = {"jm": 0.9851, "bm": 1.9702, "k": 1534.0, "delay": 3.2e-3}


def _csv(path: Path, header: str, rows) -> Path:
    lines = [header] + [",".join(repr(float(x)) for x in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def series(tmp_path_factory) -> Path:
    """A 1.5 s multisine record (solve_ivp) with t,u,tau_k,theta_m and an extra column."""
    rng = np.random.default_rng(8)
    n = 1500
    u = 30.0 * excitation("multisine", n, RATE, rng)
    y = simulate_locked(TRUTH["jm"], TRUTH["bm"], TRUTH["k"], TRUTH["delay"], u[None], RATE)[0]
    tau = y + 0.2 * rng.standard_normal(n)
    theta = (y + 0.2 * rng.standard_normal(n)) / TRUTH["k"]
    t = np.arange(n) / RATE
    d = tmp_path_factory.mktemp("series")
    return _csv(d / "rec.csv", "t,u,tau_k,theta_m,tau_d", np.column_stack([t, u, tau, theta, u]))


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def _one_object(text: str) -> dict:
    assert text.count("\n") == 1 and text.endswith("\n")
    obj = json.loads(text)
    assert isinstance(obj, dict)
    return obj


# ---------------------------------------------------------------------------
# the command agrees with the API
# ---------------------------------------------------------------------------
def test_identify_json_is_one_object_equal_to_the_api(series, capsys):
    code, out, err = _run(capsys, "identify", str(series), "--json")
    assert code == 0, err
    obj = _one_object(out)
    rec, ignored = read_record(series)
    api = identify_actuator(rec)
    assert obj["identified"] is True and obj["ignored_columns"] == ["tau_d"] == list(ignored)
    for p in ("jm", "bm", "k", "delay"):
        assert obj["estimate"][p] == pytest.approx(api.estimate[p], rel=TOL.double_rel)
        assert obj["uncertainty"][p] == pytest.approx(list(api.box[p]), rel=TOL.double_rel)
        err_p = abs(obj["estimate"][p] - TRUTH[p])
        assert err_p <= (1e-4 if p == "delay" else 0.05 * TRUTH[p])
    assert obj["actuator"]["ti"] == obj["estimate"]["delay"] and obj["actuator"]["to"] == 0.0


def test_identify_table(series, capsys):
    code, out, _ = _run(capsys, "identify", str(series), "--confidence", "0.9")
    assert code == 0
    assert "90% interval" in out and "90% box" in out and "ignored columns: tau_d" in out
    for p in ("jm", "bm", "k", "delay"):
        assert f"\n  {p} " in out


def test_output_toml_is_written_once_and_overwritten_only_with_force(series, tmp_path, capsys):
    target = tmp_path / "act.toml"
    code, out, err = _run(
        capsys, "identify", str(series), "-o", str(target), "--tau-max", "225", "--json"
    )
    assert code == 0, err
    obj = _one_object(out)
    f = read_actuator_file(target)
    assert (f.actuator.jm, f.actuator.bm, f.actuator.k) == (
        obj["estimate"]["jm"],
        obj["estimate"]["bm"],
        obj["estimate"]["k"],
    )
    assert f.actuator.total_delay == obj["estimate"]["delay"] and f.actuator.tau_max == 225.0
    assert f.confidence == 0.95
    assert {p: list(v) for p, v in f.uncertainty.items()} == obj["uncertainty"]
    before = target.read_bytes()
    code, out, err = _run(capsys, "identify", str(series), "-o", str(target), "--confidence", "0.5")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "exists" in err
    assert target.read_bytes() == before
    code, _, err = _run(
        capsys, "identify", str(series), "-o", str(target), "--confidence", "0.5", "--force"
    )
    assert code == 0, err
    assert read_actuator_file(target).confidence == 0.5
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]  # no leftovers


def test_frequency_response_csv_open_loop(tmp_path, capsys):
    f = np.geomspace(0.5, 150.0, 40)
    h = aliased_response(TRUTH["jm"], TRUTH["bm"], TRUTH["k"], TRUTH["delay"], 2 * np.pi * f, RATE)
    rows = np.column_stack([f, 20 * np.log10(np.abs(h)), np.degrees(np.unwrap(np.angle(h)))])
    path = _csv(tmp_path / "frf.csv", "f_hz,mag_db,phase_deg", rows)
    code, out, err = _run(capsys, "identify", str(path), "--k", "1534", "--json")
    assert code == 0, err
    obj = _one_object(out)
    assert obj["kind"] == "frequency response" and obj["rate_hz"] == RATE
    for p in ("jm", "bm", "delay"):
        assert obj["estimate"][p] == pytest.approx(TRUTH[p], rel=1e-6)


def test_controller_from_an_export_and_a_closed_loop_response(tmp_path, capsys):
    from sea_design.estimation import ClosedLoopModel
    from sea_design.export.bundle import design_export

    out_dir = tmp_path / "c"
    code, _, err = _run(
        capsys,
        "export-c",
        "--wd",
        "30",
        "--zd",
        "1",
        "--wq",
        "10",
        "--rate",
        "1000",
        "-o",
        str(out_dir),
    )
    assert code == 0, err
    design = load_controller_design(out_dir / "design.json")
    ref = design_export(Actuator.symbitron(), 30.0, 1.0, 10.0, rate_hz=1000.0).design
    assert design == ref  # every coefficient read back from design.json
    f = np.geomspace(1.0, 300.0, 30)
    h = ClosedLoopModel(design).response(1.1, 1.7, 1534.0, 3e-3, 2 * np.pi * f)
    rows = np.column_stack([f, 20 * np.log10(np.abs(h)), np.degrees(np.angle(h))])
    path = _csv(tmp_path / "cl.csv", "f_hz,mag_db,phase_deg", rows)
    code, out, err = _run(
        capsys, "identify", str(path), "--k", "1534", "--controller", str(out_dir), "--json"
    )
    assert code == 0, err
    obj = _one_object(out)
    assert obj["kind"] == "closed-loop frequency response"
    assert obj["estimate"]["jm"] == pytest.approx(1.1, rel=1e-6)
    assert obj["estimate"]["delay"] == pytest.approx(3e-3, rel=1e-6)


# ---------------------------------------------------------------------------
# hostile inputs: exit 2, one line on stderr naming the problem
# ---------------------------------------------------------------------------
def _ts_rows(n=200, *, u=None):
    t = np.arange(n) / RATE
    u = np.sin(2 * np.pi * 5 * t) if u is None else u
    return [[t[i], u[i], 0.5 * u[i]] for i in range(n)]


def _text(header: str, rows) -> str:
    return header + "\n" + "\n".join(",".join(str(x) for x in r) for r in rows) + "\n"


def _bad_time():
    rows = _ts_rows()
    rows[50][0] = rows[49][0]
    return _text("t,u,tau_k", rows)


def _nan_row():
    rows = _ts_rows()
    rows[10][2] = float("nan")
    return _text("t,u,tau_k", rows)


def _jitter():
    rows = _ts_rows()
    rows[100][0] += 0.3e-3
    return _text("t,u,tau_k", rows)


HOSTILE = {
    "wrong header": (_text("time,cmd,torque", _ts_rows()), ["header", "t,u,tau_k"]),
    "no header": (_text("0,1,2", _ts_rows()), ["header", "line 1"]),
    "non-monotonic time": (_bad_time(), ["line 52", "increasing"]),
    "NaN row": (_nan_row(), ["line 12", "tau_k", "nan"]),
    "not a number": (
        _text("t,u,tau_k", _ts_rows()).replace("\n0.001,", "\n0.001x,", 1),
        ["line 3", "not a number"],
    ),
    "short row": ("t,u,tau_k\n0,1\n", ["line 2", "2 values"]),
    "jitter": (_jitter(), ["uniformly"]),
    "too few rows": (_text("t,u,tau_k", _ts_rows(10)), ["10 samples"]),
    "empty": ("", ["no header"]),
    "constant input": (
        _text("t,u,tau_k", _ts_rows(u=np.full(200, 2.0))),
        ["constant", "not identifiable"],
    ),
    "no scale": (_text("t,u,tau_k", _ts_rows()), ["k is not identifiable", "theta_m"]),
    "frequency not increasing": (
        "f_hz,mag_db,phase_deg\n1,0,0\n3,0,0\n2,0,0\n",
        ["line 4", "increasing"],
    ),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_hostile_csv_exits_2_with_one_line(case, tmp_path, capsys):
    text, needles = HOSTILE[case]
    path = tmp_path / "bad.csv"
    path.write_text(text)
    extra = ["--k", "1"] if case not in ("no scale",) else []
    code, out, err = _run(capsys, "identify", str(path), *extra)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for needle in needles:
        assert needle.lower() in lines[0].lower(), (needle, lines[0])
    code, out, err = _run(capsys, "identify", str(path), *extra, "--json")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert _one_object(out)["identified"] is False


def test_missing_file_and_subprocess_has_no_traceback(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "sea_design", "identify", str(tmp_path / "nope.csv")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "cannot read" in p.stderr


def test_bad_options_exit_2(series, capsys):
    for args in (["--confidence", "1.5"], ["--fit-d-filter"], ["--rate", "500"]):
        code, _, err = _run(capsys, "identify", str(series), *args)
        assert code == 2 and len(err.strip().splitlines()) == 1, args


# ---------------------------------------------------------------------------
# actuator files
# ---------------------------------------------------------------------------
def test_actuator_file_feeds_every_actuator_command(tmp_path, capsys):
    act = Actuator(0.7, 1.2, 2000.0, 0.5e-3, 1.5e-3, 150.0, "bench")
    path = tmp_path / "a.toml"
    write_actuator_file(path, act)
    flags = ["--jm", "0.7", "--bm", "1.2", "--k", "2000", "--tau-max", "150"]
    code, by_file, _ = _run(
        capsys, "gains", "--actuator", str(path), "--wd", "30", "--zd", "1", "--json"
    )
    assert code == 0
    code, by_flags, _ = _run(capsys, "gains", *flags, "--wd", "30", "--zd", "1", "--json")
    a, b = json.loads(by_file), json.loads(by_flags)
    assert (a["kp"], a["kd"]) == (b["kp"], b["kd"])
    assert a["actuator"]["ti"] == 0.5e-3 and a["actuator"]["name"] == "bench"
    # a flag given explicitly overrides the file
    code, over, _ = _run(
        capsys, "gains", "--actuator", str(path), "--k", "3000", "--wd", "30", "--zd", "1", "--json"
    )
    assert json.loads(over)["actuator"]["k"] == 3000.0 and json.loads(over)["actuator"]["jm"] == 0.7
    code, out, err = _run(
        capsys,
        "alpha-max",
        "--actuator",
        str(path),
        "--ti",
        "0",
        "--to",
        "0",
        "--wd",
        "30",
        "--zd",
        "1",
        "--wq",
        "10",
        "--json",
    )
    assert code == 0, err
    assert json.loads(out)["alpha_max"] > 0
    # no file: Table I as before
    code, out, _ = _run(capsys, "gains", "--wd", "30", "--zd", "1", "--json")
    assert json.loads(out)["actuator"]["jm"] == Actuator.symbitron().jm


BAD_TOML = {
    "missing key": ("jm = 1.0\nbm = 1.0\n", "missing key 'k'"),
    "wrong type": ('jm = "heavy"\nbm = 1.0\nk = 1.0\n', "'jm' must be a number"),
    "unknown key": ("jm = 1.0\nbm = 1.0\nk = 1.0\nkk = 2.0\n", "unknown key 'kk'"),
    "out of domain": ("jm = -1.0\nbm = 1.0\nk = 1.0\n", "'jm' = -1.0"),
    "not toml": ("jm = = 1\n", "not valid TOML"),
    "bad interval": (
        "jm = 1.0\nbm = 1.0\nk = 1.0\n[uncertainty]\njm = [2.0, 1.0]\n",
        "uncertainty.jm",
    ),
    "bad percentage": ('jm = 1.0\nbm = 1.0\nk = 1.0\n[uncertainty]\nk = "ten"\n', "uncertainty.k"),
    "delay mismatch": (
        "jm = 1.0\nbm = 1.0\nk = 1.0\nti = 1e-3\nto = 1e-3\ndelay = 3e-3\n",
        "'delay'",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_TOML))
def test_bad_actuator_file_names_the_key(case, tmp_path, capsys):
    text, needle = BAD_TOML[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidData, match=None) as exc:
        read_actuator_file(path)
    assert needle in str(exc.value) and str(path) in str(exc.value)
    code, out, err = _run(capsys, "gains", "--actuator", str(path), "--wd", "30", "--zd", "1")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and needle in err


def test_delay_and_uncertainty_forms(tmp_path):
    base = "jm = 1.0\nbm = 2.0\nk = 1000.0\n"
    cases = {
        "delay = 3e-3\n": (3e-3, 0.0),
        "delay = 3e-3\nti = 1e-3\n": (1e-3, 2e-3),
        "delay = 3e-3\nto = 2.5e-3\n": (0.5e-3, 2.5e-3),
        "ti = 1e-3\nto = 2e-3\n": (1e-3, 2e-3),
        "": (0.0, 0.0),
    }
    for extra, (ti, to) in cases.items():
        p = tmp_path / "a.toml"
        p.write_text(base + extra)
        act = read_actuator_file(p).actuator
        assert act.ti == pytest.approx(ti, abs=1e-18) and act.to == pytest.approx(to, abs=1e-18)
        assert act.tau_max is None and act.name == "a"
    p.write_text(
        base
        + 'delay = 2e-3\n[uncertainty]\njm = 0.1\nbm = "30%"\n'
        + "k = [900.0, 1100.0]\ndelay = [1e-3, 3e-3]\n"
    )
    u = read_actuator_file(p).uncertainty
    assert u["jm"] == pytest.approx((0.9, 1.1)) and u["bm"] == pytest.approx((1.4, 2.6))
    assert u["k"] == (900.0, 1100.0) and u["delay"] == (1e-3, 3e-3)


finite = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    jm=finite,
    bm=st.floats(min_value=0.0, max_value=1e6),
    k=st.floats(min_value=1e-3, max_value=1e6),  # the physical range of k starts at 1e-3
    ti=st.floats(min_value=0.0, max_value=0.1),
    to=st.floats(min_value=0.0, max_value=0.1),
    tau_max=st.one_of(st.none(), finite),
    name=st.text(max_size=30),
    total=st.booleans(),
)
def test_actuator_toml_round_trip(jm, bm, k, ti, to, tau_max, name, total):
    import tomllib

    act = Actuator(jm, bm, k, ti, to, tau_max, name)
    unc = {"jm": (jm * 0.9, jm * 1.1), "delay": (0.0, ti + to + 1e-3)}
    text = actuator_file_text(act, uncertainty=unc, confidence=0.95, total_delay=total)
    doc = tomllib.loads(text)
    assert doc["name"] == name and doc["jm"] == jm and doc["k"] == k
    assert doc["uncertainty"]["jm"] == list(unc["jm"])
    if total:
        assert doc["delay"] == act.total_delay and "ti" not in doc
    else:
        assert (doc["ti"], doc["to"]) == (ti, to)
    assert doc.get("tau_max") == tau_max
    assert math.isfinite(doc["bm"])
