"""CLI of issues 2 and 4: gains, alpha-max, check — through a subprocess and in-process."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sea_design", *args], capture_output=True, text=True, timeout=120
    )


def test_gains_json_matches_api():
    p = run("gains", "--wd", "30", "--zd", "1", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    d = sd.tune_pd(sd.Actuator.symbitron(), 30.0, 1.0)
    assert out["feasible"] is True
    for key in ("kp", "kd", "omega_c", "bandwidth_hz_achieved"):
        assert out[key] == pytest.approx(getattr(d, key), rel=TOL.double_rel)


def test_gains_table_is_readable():
    p = run("gains", "--wd", "40", "--zd", "0.9", "--solver", "casadi")
    assert p.returncode == 0, p.stderr
    assert "K_P" in p.stdout and "bandwidth achieved" in p.stdout


def test_infeasible_exits_2_with_json_reason():
    p = run("gains", "--wd", "20", "--zd", "1.5", "--json")
    assert p.returncode == 2
    assert json.loads(p.stdout)["feasible"] is False
    assert "K_P" in json.loads(p.stdout)["reason"]
    assert len(p.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "args",
    [
        ["gains", "--wd", "abc", "--zd", "1"],
        ["gains", "--wd", "30", "--zd", "1", "--k", "-5"],
        ["gains", "--wd", "30", "--zd", "0"],
        ["gains", "--wd", "30", "--zd", "-1"],
        ["gains", "--wd", "nan", "--zd", "1"],
        ["gains", "--wd", "30"],
        ["alpha-max", "--wd", "30", "--zd", "1"],
        ["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "1.5"],
        ["nonsense"],
    ],
)
def test_bad_input_exits_2_one_line_no_traceback(args):
    p = run(*args)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_alpha_max_json_contract():
    # --no-delays: the delay-free model (the actuator default has Table I's delays)
    p = run("alpha-max", "--wd", "30", "--zd", "1", "--wq", "10", "--no-delays", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in ("alpha_max", "certified", "omega_critical", "kp", "kd"):
        assert key in out
    assert out["certified"] is True
    act = sd.Actuator.symbitron(delays=False)
    ref = sd.alpha_max(act, sd.tune_pd(act, 30, 1), 10.0)
    assert out["alpha_max"] == ref.alpha


def test_check_json_contract_and_verdicts(capsys):
    nd = ["--no-delays"]
    rc = main(["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "0.6", "--json", *nd])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["passive"] is True and out["certified"] is True
    for key in ("passive", "certified", "omega_worst", "kp", "kd"):
        assert key in out
    rc = main(["check", "--wd", "30", "--zd", "1", "--wq", "10", "--alpha", "0.702", "--json", *nd])
    out = json.loads(capsys.readouterr().out)
    # issue 13: check exits 1 when the (certified) verdict is "not passive"
    assert rc == 1 and out["passive"] is False and out["deficit"] > 0
    assert out["certified"] is True


def test_infeasible_alpha_max_exits_2(capsys):
    assert main(["alpha-max", "--wd", "20", "--zd", "1.5", "--wq", "10"]) == 2
