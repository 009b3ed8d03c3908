"""A robot joint designed for its actuator's box (``robust = true`` in the robot file).

* the box a joint's keys give, against intervals computed by hand from the nominal
  values, the relative half-widths and the jitter;
* every bad robust key refused in one line naming the joint and the key;
* a two-joint robot (a robust knee, a nominal ankle) designed once: the knee's gains
  against the API's robust tuning for the same box (``tune_pd(..., uncertainty=...)``),
  and the terminal, index.html (cells, cards, no sideways scroll) and robot.json
  against the knee's design.json.
"""

from __future__ import annotations

import html
import json
import re

import pytest
from browser import BrowserNotFound, inspect_page
from conftest import _run_cli
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main
from sea_design.model.gains import DobFilter
from sea_design.robot import load_robot
from sea_design.robot.index import NOMINAL_CELL

TABLE_I = sd.Actuator.symbitron()
#: the identified-size box of docs/robust_deployed.md: ±2 % j_m, ±5 % b_m, ±3 % k, 2.9-3.1 ms
BOX = {"jm": 0.02, "bm": 0.05, "k": 0.03}
DELAY = (0.0029, 0.0031)

ROBOT = f"""
[robot]
name = "leg"

[joint.knee]
wd_hz = 30.0
zd = 1.0
robust = true
bandwidth_band = 0.1

[joint.knee.actuator]
name = "Symbitron (Table I)"
jm = {TABLE_I.jm}
bm = {TABLE_I.bm}
k = {TABLE_I.k}
ti = {TABLE_I.ti}
to = {TABLE_I.to}
tau_max = {TABLE_I.tau_max}
uncertainty = {{ jm = 0.02, bm = "5%", k = 0.03, delay = [{DELAY[0]}, {DELAY[1]}] }}

[joint.ankle]
wd_hz = 35.0
zd = 0.9
periods = 4
actuator = {{ jm = 0.45, bm = 1.2, k = 900.0, ti = 0.001, to = 0.001, tau_max = 150.0 }}
"""

ACT_FILE = """name = "bench SEA"
jm = 0.9851
bm = 1.9702
k = 1534.0
ti = 0.001
to = 0.002

[uncertainty]
confidence = 0.95
jm = [0.97, 1.00]
bm = 0.3
k = "5%"
delay = [0.0028, 0.0032]
"""


def _config(tmp_path, text: str):
    cfg = tmp_path / "robot.toml"
    cfg.write_text(text)
    return cfg


def _hand_box(act: sd.Actuator, rel: dict, delay: tuple[float, float]) -> dict:
    nominal = {"jm": act.jm, "bm": act.bm, "k": act.k}
    box = {key: (nominal[key] * (1 - w), nominal[key] * (1 + w)) for key, w in rel.items()}
    return {**box, "delay": delay}


def test_inline_box_is_the_actuator_tables_box(tmp_path):
    cfg = _config(tmp_path, ROBOT)
    joints = {j.name: j for j in load_robot(cfg).joints}
    assert joints["ankle"].robust is None
    rd = joints["knee"].robust
    assert rd is not None and rd.bandwidth_band == 0.1
    want = _hand_box(TABLE_I, BOX, DELAY)
    for key, (lo, hi) in want.items():
        got = getattr(rd.box, key)
        assert got[0] == pytest.approx(lo, rel=1e-12) and got[1] == pytest.approx(hi, rel=1e-12)


def test_file_box_widened_by_the_jitter(tmp_path):
    (tmp_path / "bench.toml").write_text(ACT_FILE)
    cfg = _config(
        tmp_path,
        '[joint.hip]\nactuator = "bench.toml"\nrobust = true\njitter_ms = 0.1\n',
    )
    (hip,) = load_robot(cfg).joints
    rd = hip.robust
    assert rd is not None
    assert rd.box.jm == (0.97, 1.00)
    assert rd.box.bm == pytest.approx((1.9702 * 0.7, 1.9702 * 1.3), rel=1e-12)
    assert rd.box.k == pytest.approx((1534.0 * 0.95, 1534.0 * 1.05), rel=1e-12)
    assert rd.box.delay == pytest.approx((0.0027, 0.0033), rel=1e-12)
    assert "bench.toml" in rd.source and "0.1 ms of jitter" in rd.source


REFUSED = [
    ("jitter_ms = 0.1", "jitter_ms", "needs robust = true"),
    ("bandwidth_band = 0.1", "bandwidth_band", "needs robust = true"),
    ("robust = true\nbandwidth_band = 1.5", "bandwidth_band", "fraction in (0, 1)"),
    ("robust = true\njitter_ms = -1.0", "jitter_ms", "[0, 100] ms"),
    ("robust = 1", "robust", "true or false"),
    ("robust = true", "robust", "no [uncertainty] box"),
]


@pytest.mark.parametrize(("keys", "key", "why"), REFUSED)
def test_bad_robust_keys_refused_in_one_line(tmp_path, capsys, keys, key, why):
    cfg = _config(
        tmp_path,
        "[joint.knee]\nactuator = { jm = 0.9851, bm = 1.9702, k = 1534.0, delay = 0.003 }\n"
        + keys
        + "\n",
    )
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "-q", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "joint 'knee'" in err[0] and f"key '{key}'" in err[0] and why in err[0], err[0]
    assert not out.exists()  # refused before any work


def test_coloured_identified_box_refused(tmp_path, capsys):
    """A box whose fit failed its whiteness test is not designed for (as design --robust)."""
    text = ACT_FILE + "\n[identification]\nwhiteness_p = 0.001\n"
    (tmp_path / "bench.toml").write_text(text)
    cfg = _config(tmp_path, '[joint.hip]\nactuator = "bench.toml"\nrobust = true\n')
    assert main(["design", "--config", str(cfg), "-q", "-o", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "joint 'hip'" in line and "key 'robust'" in line and "Ljung-Box" in line


@pytest.fixture(scope="module")
def robust_leg(tmp_path_factory):
    d = tmp_path_factory.mktemp("robust-robot")
    cfg = d / "robot.toml"
    cfg.write_text(ROBOT)
    run = _run_cli(["design", "--config", str(cfg)], d / "leg")
    assert run.rc == 0, run.stderr
    return run


def _design(run, joint: str) -> dict:
    return json.loads((run.out / joint / "design.json").read_text())


@pytest.mark.slow
def test_robust_joint_gains_are_the_apis_robust_tuning(robust_leg):
    """The knee's deployed gains: tune_pd for the same box, called directly."""
    s = _design(robust_leg, "knee")
    assert s["demands"]["robust"]["bandwidth_band"] == 0.1
    want = _hand_box(TABLE_I, BOX, DELAY)
    for key, (lo, hi) in want.items():
        assert s["demands"]["robust"]["box"][key] == pytest.approx([lo, hi], rel=1e-6)
    pd = sd.tune_pd(
        TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, q=DobFilter(10.0),
        uncertainty={k: want[k] for k in ("jm", "bm", "k")}, delay_s=DELAY, bandwidth_band=0.1,
    )  # fmt: skip
    assert s["deployed"]["kp"] == pytest.approx(pd.kp, rel=TOL.warm_start_gains_rel)
    assert s["deployed"]["kd"] == pytest.approx(pd.kd, rel=TOL.warm_start_gains_rel)
    assert s["certificates"]["deployed_loop_robust"]["b_star"]["certified"] is True
    assert _design(robust_leg, "ankle")["certificates"].get("deployed_loop_robust") is None


@pytest.mark.slow
def test_every_surface_tells_the_knees_robust_story(robust_leg):
    s = _design(robust_leg, "knee")["certificates"]["deployed_loop_robust"]
    upper, lower = s["b_star"]["upper"], s["b_star"]["lower"]
    # the terminal: the knee's line says what its box needs, the ankle's has no box
    lines = {ln.split()[0]: ln for ln in robust_leg.stdout.splitlines() if ln.startswith("  ")}
    assert f"over its box: robust b* {upper:.4g} N·m·s/rad" in lines["knee"]
    assert "over its box" not in lines["ankle"]
    # index.html: the robust rows, the knee's bracket, the ankle nominal
    page = (robust_leg.out / "index.html").read_text()
    assert f"({lower:.6g}, {upper:.6g}] N·m·s/rad" in page
    row = re.search(r"robust b\*: damping needed by every plant</td>(.*?)</tr>", page, re.S)
    assert row is not None and html.escape(NOMINAL_CELL, quote=False) in row.group(1)
    card = re.search(r'data-joint="knee">(.*?)</div>\s*</div>', page, re.S)
    assert card is not None and f"{upper:.4g} N·m·s/rad" in card.group(1)
    # robot.json records the box the knee was designed for
    meta = json.loads((robust_leg.out / "robot.json").read_text())
    assert (
        meta["joints"]["knee"]["robust"]["box"]
        == _design(robust_leg, "knee")["demands"]["robust"]["box"]
    )
    assert meta["joints"]["ankle"]["robust"] is None


@pytest.mark.slow
def test_robust_index_fits_the_window(robust_leg):
    path = robust_leg.out / "index.html"
    try:
        rep = inspect_page(path)
    except BrowserNotFound as exc:
        pytest.fail(str(exc), pytrace=False)  # never a skip: says what is missing
    assert not rep.console_errors and not rep.page_errors
    assert rep.overflow_x_px == 0, rep.overflow_x_px


@pytest.mark.slow
def test_a_refused_robust_tuning_names_the_joint(tmp_path, capsys):
    """±5 % (the default band) is not reachable for this box: one line, nothing written."""
    cfg = _config(tmp_path, ROBOT.replace("bandwidth_band = 0.1\n", ""))
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "-q", "-o", str(out)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "joint 'knee'" in line and "+-5 %" in line and "bandwidth_band" in line, line
    assert not out.exists()
