"""``report.html`` of ``sea-design design``: self-contained, complete, and sound in Chromium.

References: the file hashes are recomputed here with hashlib from the files on
disk; α_max and the deficit of a non-passive α are recomputed through the API
(``sd.alpha_max``/``sd.check_passivity``), not read from design.json; the
reproduce command is parsed with the CLI's own parser and compared with the
demands; the browser checks (console, decoding, visibility, pixels) come from
Chromium itself.
"""

from __future__ import annotations

import base64
import dataclasses
import hashlib
import html
import json
import os
import re
import shlex
import sys
import xml.etree.ElementTree as ET

import pytest

sys.path.insert(0, os.path.dirname(__file__))
from browser import BrowserNotFound, inspect_page, pixel_stats

import sea_design as sd
from sea_design.cli import _parser, main
from sea_design.report import certificate_records, design_warnings, gain_sets, render_report

pytestmark = pytest.mark.slow

SECTIONS = ("summary", "warnings", "actuator", "gains", "figures", "certificates",
            "discrepancies", "files", "reproduce")  # fmt: skip


@pytest.fixture(scope="module")
def default_out(tmp_path_factory):
    """``sea-design design`` exactly as a user runs it (method "implemented")."""
    out = tmp_path_factory.mktemp("report") / "default"
    assert main(["design", "-q", "-o", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory):
    """The paper's gains (corrected eq. 13): its discrepancies section compares them with the
    numbers the paper quotes."""
    out = tmp_path_factory.mktemp("report") / "paper"
    assert main(["design", "-q", "--method", "corrected", "-o", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def nonpassive_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "nonpassive"
    args = ["design", "-q", "--method", "corrected", "--alpha", "0.95", "--allow-nonpassive"]
    args += ["--periods", "3"]
    assert main([*args, "-o", str(out)]) == 0
    return out


def _text(page: str) -> str:
    body = re.sub(r'src="data:[^"]*"', "", page)
    return html.unescape(re.sub(r"<[^>]+>", " ", body))


def _section(page: str, name: str) -> str:
    m = re.search(rf'<section id="{name}">(.*?)</section>', page, re.S)
    assert m, name
    return _text(m.group(1))


def test_report_is_self_contained(default_out):
    page = (default_out / "report.html").read_text(encoding="utf-8")
    assert "<script" not in page.lower()
    assert "<link" not in page.lower()
    without_data = re.sub(r'"data:[^"]*"', '""', page)
    assert "http://" not in without_data and "https://" not in without_data
    assert "url(" not in without_data  # no CSS resource
    uris = re.findall(r'<img src="([^"]+)"', page)
    assert len(uris) == 4
    for uri in uris:
        assert uri.startswith("data:image/svg+xml;base64,")
        svg = ET.fromstring(base64.b64decode(uri.split(",", 1)[1]))
        assert svg.tag.endswith("svg") and float(svg.get("width").rstrip("pt")) > 100
        assert "<image" not in base64.b64decode(uri.split(",", 1)[1]).decode()  # vector


def test_default_report_names_its_gains_and_certificates(default_out):
    page = (default_out / "report.html").read_text(encoding="utf-8")
    s = json.loads((default_out / "design.json").read_text())
    for sec in SECTIONS:
        assert f'<section id="{sec}">' in page, sec
    assert s["gains"]["method"] == "implemented"
    gains = _section(page, "gains")
    assert f"{s['gains']['kp']:.6g}" in gains and f"{s['gains']['kd']:.6g}" in gains
    # paper vs implemented, side by side: the paper's gains recomputed here
    paper = sd.tune_pd(sd.Actuator.symbitron(), 30.0, 1.0)
    assert "corrected (measured on the implemented loop)" in gains
    assert f"{paper.kp:.6g}" in gains and f"{paper.kd:.6g}" in gains
    # the delay-free certificate of the exported gains, recomputed here from design.json
    free = sd.Actuator.symbitron(delays=False)
    am = sd.alpha_max(free, sd.PDGains(s["gains"]["kp"], s["gains"]["kd"]), 10.0)
    cert = _section(page, "certificates")
    assert f"{am.alpha:.13g}"[:12] in cert
    assert "eq. (28) delay-free" in cert and "eq. (7) with delays" in cert


def test_paper_report_content(paper_out):
    page = (paper_out / "report.html").read_text(encoding="utf-8")
    s = json.loads((paper_out / "design.json").read_text())
    for sec in SECTIONS:
        assert f'<section id="{sec}">' in page, sec
    free = sd.Actuator.symbitron(delays=False)
    am = sd.alpha_max(free, sd.tune_pd(free, 30.0, 1.0), 10.0)
    cert = _section(page, "certificates")
    assert f"{am.alpha:.13g}"[:12] in cert  # the certified bracket, 13 digits
    assert "eq. (28) delay-free" in cert and "eq. (7) with delays" in cert
    assert "not passive for any α" in cert  # the delayed certificate of Table I
    assert "every frequency" in cert and "3141.59" in cert  # the two bands
    # the α_max discrepancy applies at (30 Hz, 1, 10 Hz) on Table I
    disc = _section(page, "discrepancies")
    assert "0.702" in disc and f"{am.alpha:.4f}" in disc
    # warnings that need action: the delays make it non-passive, the bench phase > 90°
    warn = _section(page, "warnings")
    assert "Action" in warn and "not passive for any α" in warn
    assert s["impedance_identification"]["max_phase_deg"] > 90 and "93." in warn
    # gains and demands
    gains = _section(page, "gains")
    assert f"{s['gains']['kp']:.6g}" in gains and f"{s['gains']['kd']:.6g}" in gains


def test_report_lists_every_file_with_its_sha256(default_out):
    page = (default_out / "report.html").read_text(encoding="utf-8")
    files = _section(page, "files")
    written = json.loads((default_out / "design.json").read_text())["files"]
    assert "report.html" in written
    for name in written:
        if name == "report.html":
            continue
        digest = hashlib.sha256((default_out / name).read_bytes()).hexdigest()
        assert name in files and digest in files, name
    assert files.count("matches") == len([n for n in written if n.startswith("c/")]) - 1
    assert "DIFFERS" not in files


def test_reproduce_command_parses_to_the_design(default_out):
    page = (default_out / "report.html").read_text(encoding="utf-8")
    cmd = html.unescape(re.search(r"<pre>(.*?)</pre>", page, re.S).group(1))
    argv = shlex.split(cmd)
    assert argv[:2] == ["sea-design", "design"]
    a = _parser().parse_args(argv[1:])
    s = json.loads((default_out / "design.json").read_text())
    act = s["actuator"]
    assert (a.jm, a.bm, a.k, a.ti, a.to, a.tau_max) == (
        act["jm"], act["bm"], act["k"], act["ti"], act["to"], act["tau_max"],
    )  # fmt: skip
    d = s["demands"]
    assert (a.wd, a.zd, a.wq, a.zq, a.rate) == (d["wd_hz"], d["zd"], d["wq_hz"], d["zq"], 1000.0)
    assert a.alpha is None and not a.allow_nonpassive and a.output == str(default_out)
    assert "sea-design" in _section(page, "reproduce") and sd.__version__ in page


def test_nonpassive_report_says_so(nonpassive_out):
    page = (nonpassive_out / "report.html").read_text(encoding="utf-8")
    free = sd.Actuator.symbitron(delays=False)
    v = sd.check_passivity(free, sd.tune_pd(free, 30.0, 1.0), 0.95, 10.0)
    assert not v.passive and v.deficit > 0
    warn = _section(page, "warnings")
    assert "the chosen DOB gain is not passive" in warn and "α = 0.95" in warn
    cert = _section(page, "certificates")
    assert "passivity of the chosen α" in cert and "not passive" in cert
    assert f"{v.deficit:.6g}" in cert  # environment damping still needed, N·m·s/rad
    assert "--allow-nonpassive" in _section(page, "reproduce")


def _check_in_browser(path, n_images):
    try:
        rep = inspect_page(path, sections=SECTIONS, pdf=True)
    except BrowserNotFound as exc:
        pytest.fail(str(exc), pytrace=False)  # never a skip: says what is missing
    assert not rep.console_errors and not rep.page_errors, (rep.console_errors, rep.page_errors)
    assert rep.requests == [path.resolve().as_uri()], rep.requests  # nothing else is loaded
    assert rep.images == n_images and rep.images_decoded == n_images
    assert all(w > 200 and h > 150 for w, h in rep.image_sizes), rep.image_sizes
    assert all(rep.sections.values()), rep.sections
    std, inked = pixel_stats(rep.screenshot)
    assert std > 20 and inked > 0.02, (std, inked)
    pages = len(re.findall(rb"/Type\s*/Page(?![a-z])", rep.pdf))
    assert rep.pdf.startswith(b"%PDF") and pages >= 3, pages  # prints to several A4 pages
    return rep


def test_default_report_in_chromium(default_out):
    _check_in_browser(default_out / "report.html", 4)


def test_nonpassive_report_in_chromium(nonpassive_out):
    _check_in_browser(nonpassive_out / "report.html", 4)


def test_new_certificates_and_gain_sets_render_without_template_change(paper_out):
    """A sampled-data certificate and an implemented gain set, as other modules will add them."""
    run_summary = json.loads((paper_out / "design.json").read_text())
    extra = {
        "gains_implemented": {"kp": 1.234, "kd": 0.0567, "method": "implemented"},
        "passivity_implemented": {
            "passive": False,
            "certified": True,
            "min_re": -0.0213,
            "env_damping_needed": 0.0213,
            "delay_margin_s": 0.00042,
            "certificate": {
                "method": "sampled-data frequency criterion (test record)",
                "band_rad_s": [0.0, 3141.592653589793],
                "statement": "proven not passive: Re Z < 0 near 3 Hz (test record)",
                "model": "implemented",
            },
        },
    }
    summary = {**run_summary, **extra}
    names = [g.name for g in gain_sets(summary)]
    assert names[0] == "tuned (corrected)" and names[-1] == "gains_implemented"
    recs = {r.key: r for r in certificate_records(summary)}
    r = recs["passivity_implemented"]
    assert r.verdict == "not passive" and r.ok is False and r.model == "implemented"
    labels = dict(r.margins)
    assert labels["b*: environment damping needed for coupled stability"] == "0.0213 N·m·s/rad"
    assert labels["delay margin"] == "0.00042 s"
    assert any("Passivity implemented" in w.title for w in design_warnings(summary))

    @dataclasses.dataclass
    class Run:  # the fields of DesignRun the report reads
        summary: dict
        c_files: dict | None = None

    page = render_report(Run(summary), figures=[])
    cert = _section(page, "certificates")
    assert "sampled-data frequency criterion (test record)" in cert and "0.00042 s" in cert
    assert "1.234" in _section(page, "gains") and "0.0567" in _section(page, "gains")
