"""``sea-design design --config robot.toml``: validation, the joints, one C library, index.html.

References: the robot and actuator files are parsed here with ``tomllib``
directly (not through the loader); α_max and the gains are recomputed through
the API from those parsed values; the C library is linked into one program
written here and its commands compared, joint by joint, with the Python
reference controller rebuilt from the parsed file (``sd.discretize``); file
hashes are recomputed with hashlib; the symbols are read with ``nm``; the page
is checked in Chromium.
"""

from __future__ import annotations

import hashlib
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
from browser import BrowserNotFound, inspect_page, pixel_stats
from c_build import CompilerNotFound, compile_executable, find_cc
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main
from sea_design.robot import RobotConfigError, load_robot

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "robot.toml"
STRICT = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off"


def _parsed_joints() -> dict[str, dict]:
    """The joints of the example as plain dicts, actuator resolved (independent of the loader)."""
    data = tomllib.loads(EXAMPLE.read_text())
    defaults = {k: v for k, v in data["robot"].items() if k != "name"}
    out = {}
    for name, table in data["joint"].items():
        j = {**defaults, **table}
        act = j["actuator"]
        if isinstance(act, str):
            act = tomllib.loads((EXAMPLE.parent / act).read_text())["actuator"]
        j["actuator"] = {k: v for k, v in act.items() if k != "name"}
        out[name] = j
    return out


def _implemented(act: sd.Actuator, j: dict):
    """The joint's gains tuned on the loop that runs, through the public API."""
    return sd.tune_pd(
        act, j["wd_hz"], j["zd"], method="implemented", rate_hz=j["rate_hz"],
        q=sd.DobFilter(j["wq_hz"]),
    )  # fmt: skip


# -- validation (fast) --------------------------------------------------------


def test_example_loads_with_three_different_actuators():
    cfg = load_robot(EXAMPLE)
    parsed = _parsed_joints()
    assert cfg.name == "leg" and [j.name for j in cfg.joints] == ["hip", "knee", "ankle"]
    for j in cfg.joints:
        a = parsed[j.name]["actuator"]
        assert (j.actuator.jm, j.actuator.bm, j.actuator.k) == (a["jm"], a["bm"], a["k"])
        assert (j.actuator.ti, j.actuator.to, j.actuator.tau_max) == (
            a["ti"],
            a["to"],
            a["tau_max"],
        )
    assert len({(j.actuator.jm, j.actuator.k) for j in cfg.joints}) == 3
    assert cfg.joints[0].actuator_source == "hip_actuator.toml"


BAD = """
[robot]
name = "leg"
colour = "red"

[joint.hip]
actuator = "missing.toml"
wd_hz = -3.0

[joint.knee]
actuator = { jm = 0.9851, bm = 1.9702, k = 1534.0, mass = 2.0 }
alpha = 1.5
wdhz = 30.0

[joint.ankle]
prefix = "knee"
actuator = "bad_act.toml"

[joint.wrist]
prefix = "int"
rate_hz = 200.0
wd_hz = 30.0
"""
BAD_ACT = "[actuator]\njm = -1.0\nbm = 1.0\nk = 900.0\n"
#: (joint, key) of every problem in BAD, one line each
BAD_LINES = [
    (None, "robot.colour"),
    ("hip", "wd_hz"),
    ("hip", "actuator (missing.toml)"),
    ("knee", "alpha"),
    ("knee", "wdhz"),
    ("knee", "actuator.mass"),
    ("ankle", "prefix"),
    ("ankle", "actuator (bad_act.toml): key 'jm'"),
    ("wrist", "rate_hz"),
    ("wrist", "prefix"),
    ("wrist", "actuator"),
]


def test_bad_entries_one_line_each_naming_joint_and_key(tmp_path, capsys):
    cfg = tmp_path / "robot.toml"
    cfg.write_text(BAD)
    (tmp_path / "bad_act.toml").write_text(BAD_ACT)
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "-q", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == len(BAD_LINES), "\n".join(err)
    for joint, key in BAD_LINES:
        where = f"joint '{joint}': " if joint else ""
        k = key if key.startswith("actuator (") else f"'{key}'"
        hits = [ln for ln in err if f"robot.toml: {where}key {k}" in ln]
        assert len(hits) == 1, (joint, key, err)
    assert all(ln.startswith("sea-design: error: robot.toml: ") for ln in err)
    assert not out.exists()


def test_unknown_top_level_key_and_toml_syntax(tmp_path, capsys):
    cfg = tmp_path / "r.toml"
    cfg.write_text("[robots]\nname = 1\n")
    with pytest.raises(RobotConfigError) as e:
        load_robot(cfg)
    assert any("key 'robots'" in p for p in e.value.problems)
    assert any("key 'joint'" in p for p in e.value.problems)
    cfg.write_text("[joint.hip\n")
    assert main(["design", "--config", str(cfg), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not valid TOML" in err[0]


def test_refused_demands_are_reported_before_any_simulation(tmp_path, capsys):
    cfg = tmp_path / "robot.toml"
    act = "{ jm = 0.9851, bm = 1.9702, k = 1534.0, ti = 0.001, to = 0.002, tau_max = 225.0 }"
    cfg.write_text(
        f"[joint.hip]\nactuator = {act}\nwd_hz = 20.0\nzd = 1.5\n"  # infeasible: needs K_P <= 0
        f"[joint.knee]\nactuator = {act}\nalpha = 0.95\n"  # certified non-passive
        f"[joint.ankle]\nactuator = {act}\n"  # fine
    )
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    err = [ln for ln in err if not ln.startswith("[")]
    assert len(err) == 2, err
    assert "joint 'hip': key 'wd_hz'" in err[0] and "K_P" in err[0]
    assert "joint 'knee': key 'alpha'" in err[1] and "not passive" in err[1]
    assert not out.exists()


def test_config_refuses_design_flags_and_foreign_folders(tmp_path, capsys):
    assert main(["design", "--config", str(EXAMPLE), "--wd", "40", "-o", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--wd cannot be combined with --config" in err[0]
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("keep")
    assert main(["design", "--config", str(EXAMPLE), "-o", str(foreign)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert (foreign / "keep.txt").read_text() == "keep" and len(list(foreign.iterdir())) == 1


# -- the whole robot (slow) -----------------------------------------------------


@pytest.fixture(scope="module")
def leg(robot_run):
    assert robot_run.rc == 0, robot_run.stderr
    return robot_run.out


@pytest.mark.slow
def test_one_folder_per_joint_with_its_design(leg):
    parsed = _parsed_joints()
    for name, j in parsed.items():
        d = leg / name
        for f in ("report.html", "design.json", "torque_bode.png", "c/design.json"):
            assert (d / f).is_file(), (name, f)
        s = json.loads((d / "design.json").read_text())
        a = j["actuator"]
        assert {k: s["actuator"][k] for k in a} == a
        assert s["demands"]["wd_hz"] == j["wd_hz"] and s["demands"]["zd"] == j["zd"]
        assert s["demands"]["wq_hz"] == j["wq_hz"]
        act = sd.Actuator(**a)
        free = act.without_delays()
        # the default tuning of a robot file is the one of `design`: on the loop that runs
        pd = _implemented(act, j)
        assert s["deployed"]["method"] == "implemented"
        assert s["deployed"]["kp"] == pytest.approx(pd.kp, rel=1e-9)
        assert s["deployed"]["alpha"] == pytest.approx(pd.alpha, abs=TOL.alpha_abs)
        am = sd.alpha_max(free, sd.PDGains(pd.kp, pd.kd), j["wq_hz"])
        # the bench reaches the demanded bandwidth within 3 %
        assert s["bench"]["bandwidth_hz"] == pytest.approx(j["wd_hz"], rel=0.03), name
        page = (d / "report.html").read_text()
        assert f"joint <strong>{name}</strong>" in page
        assert f"{am.alpha:.13g}"[:12] in page
        assert "sea-design design --config" in page  # the robot command to reproduce it
    robot = json.loads((leg / "robot.json").read_text())
    assert robot["tool"] == "sea-design design --config"
    for rel, digest in robot["files"].items():
        assert hashlib.sha256((leg / rel).read_bytes()).hexdigest() == digest, rel


@pytest.mark.slow
def test_library_sources_are_the_joint_exports(leg):
    manifest = json.loads((leg / "c" / "design.json").read_text())
    for name, j in manifest["joints"].items():
        p = j["prefix"]
        for f in (f"{p}.h", f"{p}.c", f"{p}_design.h", f"{p}_design.c"):
            assert (leg / "c" / f).read_bytes() == (leg / name / "c" / f).read_bytes(), f
    for f, digest in manifest["files"].items():
        assert hashlib.sha256((leg / "c" / f).read_bytes()).hexdigest() == digest, f


@pytest.mark.slow
def test_library_builds_strict_with_its_makefile(leg, tmp_path):
    try:
        cc = find_cc()
    except CompilerNotFound as exc:
        pytest.skip(str(exc))
    if shutil.which("make") is None:
        pytest.skip("no make on PATH")
    build = tmp_path / "c"
    shutil.copytree(leg / "c", build)
    proc = subprocess.run(
        ["make", f"CC={cc}", f"CFLAGS={STRICT}"], cwd=build, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (build / "libleg.a").is_file()
    run = subprocess.run([str(build / "leg_example")], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    assert [ln.split()[0] for ln in run.stdout.splitlines()] == ["hip", "knee", "ankle"]
    # every defined external symbol carries its joint's prefix
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("no nm on PATH")
    for prefix in ("hip", "knee", "ankle"):
        for obj in (f"{prefix}.o", f"{prefix}_design.o"):
            out = subprocess.run(
                [nm, "-g", "--defined-only", str(build / obj)], capture_output=True, text=True
            ).stdout
            syms = [ln.split()[-1] for ln in out.splitlines() if ln.strip()]
            assert syms, obj
            bad = [s for s in syms if not s.lstrip("_").startswith(prefix + "_")]
            assert not bad, (obj, bad)


MAIN = """
#include <stdio.h>
#include <math.h>
#include "leg.h"
int main(void) {
    int n;
%(decl)s
    for (n = 0; n < %(n)d; ++n) {
        const double td = 20.0 * sin(0.05 * n) + 5.0, tm = 15.0 * sin(0.05 * n - 0.4);
%(step)s
    }
    return 0;
}
"""


@pytest.mark.slow
def test_three_joints_link_into_one_program_and_match_python(leg, tmp_path):
    try:
        find_cc()
    except CompilerNotFound as exc:
        pytest.skip(str(exc))
    joints = ("hip", "knee", "ankle")
    n = 400
    decl = "\n".join(f"    {p}_t c_{p};\n    {p}_init(&c_{p});" for p in joints)
    step = "\n".join(
        f'        printf("{p} %.17g\\n", (double){p}_step(&c_{p}, td, tm));' for p in joints
    )
    main_c = tmp_path / "main.c"
    main_c.write_text(MAIN % {"decl": decl, "step": step, "n": n})
    srcs = [main_c] + [leg / "c" / f"{p}{s}.c" for p in joints for s in ("", "_design")]
    exe = compile_executable(
        srcs, tmp_path / "robot", ("-ffp-contract=off",), include_dirs=[leg / "c"]
    )
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60).stdout
    got = {p: np.array([float(ln.split()[1]) for ln in out.splitlines() if ln.split()[0] == p])
           for p in joints}  # fmt: skip
    k = np.arange(n)
    td, tm = 20.0 * np.sin(0.05 * k) + 5.0, 15.0 * np.sin(0.05 * k - 0.4)
    parsed = _parsed_joints()
    for p in joints:
        j = parsed[p]
        act = sd.Actuator(**j["actuator"])
        pd = _implemented(act, j)
        ref = sd.DiscreteController(
            sd.discretize(act, pd, pd.alpha, sd.DobFilter(j["wq_hz"]), j["rate_hz"])
        ).run(td, tm)
        assert len(got[p]) == n
        assert np.max(np.abs(got[p] - ref)) <= TOL.c_double_abs, p
    # the joints are different controllers: a symbol resolved to another joint would show
    assert np.max(np.abs(got["hip"] - got["knee"])) > 1.0
    assert np.max(np.abs(got["knee"] - got["ankle"])) > 1.0


@pytest.mark.slow
def test_index_html_compares_the_joints(leg):
    page = (leg / "index.html").read_text()
    assert "<script" not in page and "https://" not in re.sub(r'"data:[^"]*"', "", page)
    for name in ("hip", "knee", "ankle"):
        assert f'href="{name}/report.html"' in page and (leg / name / "report.html").is_file()
    parsed = _parsed_joints()
    for name, j in parsed.items():
        act = sd.Actuator(**j["actuator"])
        pd = _implemented(act, j)
        am = sd.alpha_max(act.without_delays(), sd.PDGains(pd.kp, pd.kd), j["wq_hz"]).alpha
        assert f"{am:.6g}" in page, name
        assert f"{pd.kp:.6g}, {pd.kd:.6g}" in page, name
    for row in (
        "K_P, K_D",
        "reached on the bench",
        "b*: environment damping needed",
        "delay margin with the contact",
        "contact stability",
    ):
        assert row in page, row


@pytest.mark.slow
@pytest.mark.parametrize("joint", ["hip", "knee", "ankle"])
def test_joint_reports_fit_the_window(leg, joint):
    """A joint's report has no horizontal scroll bar at 1200 px: prose (the contact's
    statement, which names the unstable member) wraps; it is not a cell of numbers."""
    path = leg / joint / "report.html"
    try:
        rep = inspect_page(path)
    except BrowserNotFound as exc:
        pytest.fail(str(exc), pytrace=False)  # never a skip: says what is missing
    assert rep.overflow_x_px == 0, rep.overflow_x_px
    s = json.loads((leg / joint / "design.json").read_text())
    statement = s["certificates"]["deployed_loop"]["contact"]["statement"]
    assert statement and html.escape(statement, quote=False) in path.read_text()


@pytest.mark.slow
def test_index_html_in_chromium(leg):
    path = leg / "index.html"
    sections = ("joints", "warnings", "comparison", "figures", "library", "reproduce")
    try:
        rep = inspect_page(path, sections=sections)
    except BrowserNotFound as exc:
        pytest.fail(str(exc), pytrace=False)  # never a skip: says what is missing
    assert not rep.console_errors and not rep.page_errors, (rep.console_errors, rep.page_errors)
    assert rep.requests == [path.resolve().as_uri()], rep.requests
    assert rep.images == 2 and rep.images_decoded == 2
    assert rep.overflow_x_px == 0, rep.overflow_x_px
    assert all(rep.sections.values()), rep.sections
    # the first screen marks the joints unstable against the human contact (design.json's
    # verdict), and no other
    for name in ("hip", "knee", "ankle"):
        s = json.loads((leg / name / "design.json").read_text())
        unstable = s["certificates"]["deployed_loop"]["contact"]["verdict"] == "unstable"
        line = next(ln for ln in rep.first_screen_text.splitlines() if ln.startswith(name))
        assert ("unstable against a human contact" in line) == unstable, (name, line)
    std, inked = pixel_stats(rep.screenshot)
    assert std > 20 and inked > 0.02, (std, inked)
