"""``sea-design design``: the whole pipeline, its outputs and refusals."""

from __future__ import annotations

import json
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "out"
    rc = main(["design", "-o", str(out)])
    return rc, out, None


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


def test_design_json_content(default_run):
    _, out, _ = default_run
    s = json.loads((out / "design.json").read_text())
    free = sd.Actuator.symbitron(delays=False)
    d = sd.tune_pd(free, 30.0, 1.0)
    am = sd.alpha_max(free, d, 10.0).alpha
    assert s["tool"] == "sea-design design"
    assert s["actuator"]["ti"] == 1e-3 and s["actuator"]["to"] == 2e-3
    # the default method tunes on the implemented loop; the paper's gains are reported next to it
    assert s["demands"]["method"] == "implemented" and s["gains"]["method"] == "implemented"
    paper = s["methods"]["corrected"]
    assert paper["kp"] == pytest.approx(d.kp, rel=TOL.double_rel)
    assert paper["alpha"] == pytest.approx(am, abs=TOL.alpha_abs)
    assert 57.0 < paper["bandwidth_hz"] < 60.0  # the gap: 30 Hz asked (tests/test_sampled_loop.py)
    g = s["gains"]
    assert g["bandwidth_hz_achieved"] == pytest.approx(30.0, rel=TOL.bandwidth_rel)
    assert s["methods"]["implemented"]["kp"] == g["kp"]
    # the exported alpha is the one the gains were tuned for, covered by their certificate
    assert s["alpha"]["value"] == g["alpha"]
    assert s["alpha"]["value"] <= s["alpha_max_delay_free"]["alpha_max"]
    assert s["alpha"]["passive_delay_free"] is True
    assert (
        s["alpha_max_delayed"]["status"] in ("ok",)
        or "not available" in s["alpha_max_delayed"]["status"]
    )
    assert s["step"]["overshoot_pct"] > 0 and s["step"]["settling_time_s"] > 0
    assert s["bench"]["delays_samples"] == [1, 2]
    # the bench (exact ZOH by expm, stepped sines, the paper's 31 frequencies) sees the demand
    assert s["torque_identification"]["bandwidth_hz"] == pytest.approx(
        30.0, rel=TOL.implemented_bandwidth_rel
    )
    assert len(s["torque_identification"]["frequencies_hz"]) == 31
    assert set(s["files"]) >= {"design.json", "step.png"}
    # issue 13: the deployed (sampled, delayed) loop is certified, with the numbers to act on
    im = s["implemented_loop"]
    assert im["status"] == "ok" and im["certified"] is True and im["passive"] is False
    assert im["witness"]["kind"] in ("sinusoid", "two-tone", "aliased")
    assert 0 < im["env_damping_needed_lower"] < im["env_damping_needed"]
    assert im["env_damping_needed"] <= 1.01 * im["env_damping_needed_lower"]
    assert im["coupled_stability"]["verdict"] in ("stable", "unstable", "undecided")


def test_simulated_controller_is_the_exported_one(default_run):
    _, out, _ = default_run
    if not (out / "c").is_dir():
        pytest.skip("C export (sea_design.export.bundle) not available")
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


def test_summary_table_and_progress(tmp_path, capsys):
    rc = main(["design", "--wd", "20", "--zd", "0.7", "--periods", "3", "-o", str(tmp_path / "d")])
    cap = capsys.readouterr()
    assert rc == 0
    assert "alpha_max (delay-free)" in cap.out and "step overshoot" in cap.out
    assert "[1/7" in cap.err and "[7/7" in cap.err
    assert "deployed loop" in cap.out and "b* (env damping needed)" in cap.out
    # rerunning into our own output folder is allowed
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
    assert capsys.readouterr().err == ""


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
