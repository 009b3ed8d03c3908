"""One story on every surface: the terminal, design.json, report.html and index.html agree.

``sea-design design`` and ``design --config examples/robot.toml`` are run once
(session fixtures of ``conftest.py``); every headline number of the loop that
runs — the deployed gains and α, the bandwidth and peak reached on the bench,
b* and its bracket, the delay margin and the contact verdict — is read off
each surface independently (the terminal table by its row labels, the pages
by an HTML parser at their ``data-key`` elements) and compared: the displayed
texts must be identical across surfaces, and each must be the design.json
float rounded to the digits it shows. design.json is validated against the
published JSON Schema with ``jsonschema``; the gains are recomputed through
the public API.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import jsonschema
import pytest

import sea_design as sd
from sea_design.schemas import SCHEMA_DIR

pytestmark = pytest.mark.slow

HEADLINE = ("kp", "kd", "alpha", "verdict", "b-star", "b-star-bracket", "delay-margin",
            "contact", "bandwidth", "peak")  # fmt: skip


class _Keys(HTMLParser):
    """Text of every element with a ``data-key`` attribute, in document order."""

    def __init__(self) -> None:
        super().__init__()
        self.found: list[tuple[str, str]] = []
        self._open: list[tuple[str, int, list[str]]] = []  # (key, depth, text parts)
        self._depth = 0

    def handle_starttag(self, tag, attrs):
        self._depth += 1
        key = dict(attrs).get("data-key")
        if key is not None:
            self._open.append((key, self._depth, []))

    def handle_endtag(self, tag):
        if self._open and self._open[-1][1] == self._depth:
            key, _, parts = self._open.pop()
            self.found.append((key, " ".join("".join(parts).split())))
        self._depth -= 1

    def handle_data(self, data):
        for _, _, parts in self._open:
            parts.append(data)


def page_keys(path: Path) -> list[tuple[str, str]]:
    p = _Keys()
    p.feed(path.read_text(encoding="utf-8"))
    return p.found


def report_headline(path: Path) -> dict[str, str]:
    keys = dict(page_keys(path))  # one deployed controller per report
    missing = [k for k in HEADLINE if k not in keys]
    assert not missing, missing
    return {k: keys[k] for k in HEADLINE}


def terminal_rows(stdout: str) -> dict[str, tuple[str, str]]:
    """The design table: label -> (value, unit), split on runs of two or more spaces."""
    rows = {}
    for line in stdout.splitlines():
        parts = re.split(r"\s{2,}", line.strip())
        if len(parts) >= 2:
            rows.setdefault(parts[0], (parts[1], parts[2] if len(parts) > 2 else ""))
    return rows


def _close(text: str, value: float) -> None:
    """A displayed number is the JSON float rounded to the digits shown."""
    m = re.search(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", text)
    assert m, text
    shown = m.group(0)
    digits = len(re.sub(r"[^0-9]", "", shown.split("e")[0]).lstrip("0")) or 1
    assert float(shown) == pytest.approx(value, rel=0.51 * 10 ** (1 - digits)), (text, value)


def check_against_json(h: dict[str, str], s: dict) -> None:
    dep, c, b = s["deployed"], s["certificates"]["deployed_loop"], s["bench"]
    _close(h["kp"], dep["kp"])
    _close(h["kd"], dep["kd"])
    _close(h["alpha"], dep["alpha"])
    _close(h["b-star"], c["b_star"])
    lo, hi = re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?", h["b-star-bracket"])[:2]
    _close(lo, c["b_star_lower"])
    _close(hi, c["b_star"])
    _close(h["delay-margin"], 1e3 * c["delay_margin"]["delay_margin_s"])
    assert h["contact"].split()[0] == c["contact"]["verdict"]
    assert h["verdict"] == ("passive" if c["passive"] else "not passive")
    _close(h["bandwidth"], b["bandwidth_hz"])
    _close(h["peak"], b["peak_db"])


# -- sea-design design --------------------------------------------------------


def test_design_json_validates_against_the_published_schema(design_run):
    assert design_run.rc == 0, design_run.stderr
    schema = json.loads((SCHEMA_DIR / "design.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    s = json.loads((design_run.out / "design.json").read_text())
    jsonschema.Draft202012Validator(schema).validate(s)
    # the schema can fail: a missing headline or a wrong type is refused
    broken = json.loads(json.dumps(s))
    del broken["certificates"]["deployed_loop"]["b_star"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, schema)
    broken = {**s, "schema_version": 1}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, schema)


def test_every_surface_tells_the_same_story(design_run):
    out = design_run.out
    s = json.loads((out / "design.json").read_text())
    rep = report_headline(out / "report.html")
    t = terminal_rows(design_run.stdout)
    term = {
        "kp": t["K_P"][0],
        "kd": t["K_D"][0],
        "alpha": t["alpha"][0],
        "verdict": t["deployed loop"][0],
        "b-star": t["b* (env damping needed)"][0],
        "b-star-bracket": t["b* (env damping needed)"][1].removeprefix("proven bracket "),
        "delay-margin": t["delay margin"][0],
        "contact": t["human contact"][0],
        "bandwidth": t["bandwidth (bench)"][0],
        "peak": t["peak (bench)"][0],
    }
    assert term == rep  # identical texts, terminal and report
    check_against_json(rep, s)
    # the gains that run are the ones the API tunes on the loop that runs
    di = sd.tune_pd(sd.Actuator.symbitron(), 30.0, 1.0, method="implemented", rate_hz=1000.0)
    assert s["deployed"]["kp"] == pytest.approx(di.kp, rel=1e-9)


def test_report_leads_with_the_deployed_certificate(design_run):
    """The first cards are the loop that runs: verdict, b*, delay margin, contact, bench."""
    page = (design_run.out / "report.html").read_text(encoding="utf-8")
    first = page.index('id="summary"')
    cards = page[first : page.index("<h3>Context</h3>")]
    for word in ("deployed loop", "b*", "delay margin", "human contact", "bandwidth on the bench"):
        assert word in cards, word
    assert page.index("The loop that runs: the deployed controller") < page.index(
        "delay-free model (eq. 28)", page.index('id="certificates"')
    )
    s = json.loads((design_run.out / "design.json").read_text())
    # the delay-free α_max is context: its certificate title says so
    assert "Context: α_max of the deployed gains on the delay-free model" in page
    assert f"{s['certificates']['deployed_loop']['b_star']:.4g}" in cards


# -- the robot ------------------------------------------------------------------


def _robot_cards(index: Path) -> dict[str, dict[str, str]]:
    """Per joint (in card order), the headline texts of its card in index.html."""
    keys = page_keys(index)
    joints: list[dict[str, str]] = []
    for k, v in keys:
        if k == "kp":
            joints.append({})
        if joints and k in HEADLINE and k not in joints[-1]:
            joints[-1][k] = v
    names = re.findall(r'data-joint="([^"]+)"', index.read_text(encoding="utf-8"))
    assert len(names) == len(joints)
    return dict(zip(names, joints))


def test_robot_surfaces_tell_the_same_story(robot_run):
    assert robot_run.rc == 0, robot_run.stderr
    out = robot_run.out
    cards = _robot_cards(out / "index.html")
    assert list(cards) == ["hip", "knee", "ankle"]
    page = (out / "index.html").read_text(encoding="utf-8")
    schema = json.loads((SCHEMA_DIR / "design.schema.json").read_text())
    for name, card in cards.items():
        s = json.loads((out / name / "design.json").read_text())
        jsonschema.validate(s, schema)
        rep = report_headline(out / name / "report.html")
        assert card == rep, name  # identical texts, index and the joint's report
        check_against_json(rep, s)
        # the terminal's row of the joint carries the same texts
        row = next(ln for ln in robot_run.stdout.splitlines() if ln.strip().startswith(name))
        for key in ("kp", "kd", "alpha", "b-star", "delay-margin", "bandwidth", "peak"):
            assert rep[key] in row, (name, key, row)
        assert s["deployed"]["method"] == "implemented"
        c = s["certificates"]["deployed_loop"]
        if c["contact"]["verdict"] == "unstable":  # flagged in red, in words
            assert re.search(
                rf'data-joint="{name}".*?unstable against a human contact', page, re.S
            ), name
    # the example's hip is proven to need more damping than a human contact brings
    hip = json.loads((out / "hip" / "design.json").read_text())["certificates"]["deployed_loop"]
    assert hip["b_star_lower"] > hip["contact_damping"]
    assert "unstable" in page and "delay margin" in page
