"""``sea-design design``: the whole pipeline, its outputs and refusals."""

from __future__ import annotations

import json
import os
import shutil
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main


@pytest.fixture(scope="module")
def default_run(design_run):
    return design_run.rc, design_run.out, None


@pytest.mark.slow
def test_default_design_succeeds(default_run):
    rc, out, _ = default_run
    assert rc == 0
    for name in (
        "design.json",
        "step.png",
        "torque_bode.png",
        "impedance.png",
        "impedance_model.png",
    ):
        assert (out / name).stat().st_size > 1000, name


@pytest.mark.slow
def test_design_json_content(default_run):
    _, out, _ = default_run
    s = json.loads((out / "design.json").read_text())
    act = sd.Actuator.symbitron()
    d = sd.tune_pd(act, 30.0, 1.0)  # the paper's gains, recomputed here
    am = sd.alpha_max(act.without_delays(), d, 10.0).alpha
    assert s["schema_version"] == 2 and s["tool"] == "sea-design design"
    assert s["actuator"]["ti"] == 1e-3 and s["actuator"]["to"] == 2e-3
    assert s["demands"]["method"] == "implemented" and s["deployed"]["method"] == "implemented"
    paper = s["paper"]
    assert paper["method"] == "corrected" and paper["feasible"] is True
    assert paper["kp"] == pytest.approx(d.kp, rel=TOL.double_rel)
    assert paper["alpha"] == pytest.approx(am, abs=TOL.alpha_abs)
    assert 57.0 < paper["bandwidth_hz"] < 60.0  # the gap: 30 Hz asked (tests/test_sampled_loop.py)
    dep = s["deployed"]
    di = sd.tune_pd(act, 30.0, 1.0, method="implemented", rate_hz=1000.0)  # recomputed here
    assert dep["kp"] == pytest.approx(di.kp, rel=1e-9)
    assert dep["kd"] == pytest.approx(di.kd, rel=1e-9)
    assert dep["loop"]["bandwidth_hz"] == pytest.approx(30.0, rel=TOL.bandwidth_rel)
    assert dep["loop"]["kp"] == dep["kp"] and s["controller"]["kp"] == dep["kp"]
    cert = s["certificates"]
    assert dep["alpha"] <= cert["delay_free"]["alpha_max"]
    assert cert["alpha_passive_delay_free"] is True
    assert cert["delayed"]["status"] == "ok"
    b = s["bench"]
    assert b["step"]["overshoot_pct"] > 0 and b["step"]["settling_time_s"] > 0
    assert b["delays_samples"] == [1, 2]
    assert b["bandwidth_hz"] == pytest.approx(30.0, rel=0.03)  # the bench meets the demand
    assert len(b["torque"]["frequencies_hz"]) == 31
    assert set(s["files"]) >= {"design.json", "step.png", "report.html"}
    # the deployed loop's certificate
    im = cert["deployed_loop"]
    assert im["ok"] is True and im["certified"] is True and im["passive"] is False
    assert im["witness"]["kind"] in ("sinusoid", "two-tone", "aliased")
    assert 0 < im["b_star_lower"] < im["b_star"] <= 1.01 * im["b_star_lower"]
    assert im["contact"]["verdict"] in ("stable", "unstable", "undecided")
    assert im["contact_damping"] == im["delay_margin"]["env_damping"] == 0.5
    assert all(w["severity"] in ("action", "caution") for w in s["warnings"])


@pytest.mark.slow
def test_simulated_controller_is_the_exported_one(default_run):
    _, out, _ = default_run
    ours = json.loads((out / "design.json").read_text())["controller"]
    theirs = json.loads((out / "c" / "design.json").read_text())["discretization"]
    for key in (
        "pd_b",
        "pd_a",
        "q_b",
        "q_a",
        "qhinv_b",
        "qhinv_a",
        "alpha",
        "rate_hz",
        "d_filter_hz",
    ):
        assert ours[key] == theirs[key], key
    assert (out / "c" / "sea_controller.c").stat().st_size > 0


@pytest.mark.slow
def test_summary_table_and_progress(design_run, tmp_path, capsys):
    # the session's default run (conftest.py) printed its table and progress
    rc, out, err = design_run.rc, design_run.stdout, design_run.stderr
    assert rc == 0
    assert "alpha_max (delay-free)" in out and "step overshoot" in out
    assert "[1/6" in err and "[6/6" in err
    assert "deployed loop" in out and "b* (env damping needed)" in out
    # rerunning into our own output folder (a copy of that run's) is allowed
    shutil.copytree(design_run.out, tmp_path / "d")
    assert (
        main(
            [
                "design",
                "--wd",
                "20",
                "--zd",
                "0.7",
                "--periods",
                "3",
                "-q",
                "-o",
                str(tmp_path / "d"),
            ]
        )
        == 0
    )
    cap = capsys.readouterr()
    assert cap.err == "" and cap.out == ""  # -q: quiet


def test_refusals_exit_2_with_one_line(tmp_path, capsys):
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    cases = [
        ["design", "-o", str(foreign)],  # not our folder
        ["design", "--alpha", "0.95", "-o", str(tmp_path / "a")],  # certified non-passive
        ["design", "--wd", "20", "--zd", "1.5", "-o", str(tmp_path / "b")],  # infeasible
        ["design", "--rate", "200", "-o", str(tmp_path / "c")],  # rate < 10 wd
        ["design", "--periods", "1", "-o", str(tmp_path / "e")],
    ]
    for args in cases:
        assert main(args) == 2, args
        err = [
            ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("[")
        ]  # progress lines start with [i/n
        assert len(err) == 1 and err[0].startswith("sea-design"), (args, err)
    assert (foreign / "notes.txt").read_text() == "keep me"
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.parametrize(
    "args", [["--wd", "20", "--zd", "1.5"], ["--alpha", "0.9"], ["--wd", "-3"], ["--k", "-5"]]
)
def test_refusals_are_one_line_and_write_nothing(args, tmp_path, capsys):
    out = tmp_path / "o"
    rc = main(["design", *args, "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
