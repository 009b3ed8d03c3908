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
from sea_design.report import certificate_views, render_report

SECTIONS = ("summary", "warnings", "actuator", "gains", "figures", "certificates",
            "discrepancies", "files", "reproduce")  # fmt: skip


@pytest.fixture(scope="module")
def default_out(design_run):
    """``sea-design design`` exactly as a user runs it (method "implemented")."""
    assert design_run.rc == 0, design_run.stderr
    return design_run.out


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


@pytest.mark.slow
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


@pytest.mark.slow
def test_default_report_names_its_gains_and_certificates(default_out):
    page = (default_out / "report.html").read_text(encoding="utf-8")
    s = json.loads((default_out / "design.json").read_text())
    for sec in SECTIONS:
        assert f'<section id="{sec}">' in page, sec
    dep = s["deployed"]
    assert dep["method"] == "implemented"
    gains = _section(page, "gains")
    assert f"{dep['kp']:.6g}" in gains and f"{dep['kd']:.6g}" in gains
    # deployed vs the paper's tuning, side by side: the paper's gains recomputed here
    paper = sd.tune_pd(sd.Actuator.symbitron(), 30.0, 1.0)
    assert "the paper's corrected tuning (eq. 13)" in gains and "deployed (implemented)" in gains
    assert f"{paper.kp:.6g}" in gains and f"{paper.kd:.6g}" in gains
    # the prewarp frequency is explained, not left as a bare number
    assert "delay-free continuous −3 dB bandwidth of these gains" in gains
    # the delay-free certificate of the exported gains, recomputed here from design.json
    free = sd.Actuator.symbitron(delays=False)
    am = sd.alpha_max(free, sd.PDGains(dep["kp"], dep["kd"]), 10.0)
    cert = _section(page, "certificates")
    assert f"{am.alpha:.13g}"[:12] in cert
    assert "eq. (28) delay-free" in cert and "eq. (7) with delays" in cert
    # the loop that runs: b* recomputed through the public API
    v = sd.check_passivity(
        sd.Actuator.symbitron(), sd.PDGains(dep["kp"], dep["kd"]), dep["alpha"], 10.0,
        model="implemented", sample_rate_hz=1000.0, margins=True,
    )  # fmt: skip
    assert not v.passive and v.env_damping_needed is not None
    assert f"{v.env_damping_needed:.4g}" in _section(page, "summary")
    assert "deployed" in _section(page, "summary") and "delay margin" in _section(page, "summary")


@pytest.mark.slow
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
    # warnings: the paper's gains overshoot the demanded bandwidth on the loop that runs
    warn = _section(page, "warnings")
    assert "Action" in warn and "does not have the demanded bandwidth" in warn
    assert s["bench"]["impedance_max_phase_deg"] > 90 and "93." in warn
    # gains and demands
    gains = _section(page, "gains")
    assert f"{s['deployed']['kp']:.6g}" in gains and f"{s['deployed']['kd']:.6g}" in gains


@pytest.mark.slow
def test_discrepancy_compares_like_with_like(default_out):
    """The quoted 0.702 is compared with the paper's gains' α_max, not the deployed gains'."""
    page = (default_out / "report.html").read_text(encoding="utf-8")
    free = sd.Actuator.symbitron(delays=False)
    paper = sd.alpha_max(free, sd.tune_pd(free, 30.0, 1.0), 10.0).alpha
    disc = _section(page, "discrepancies")
    assert f"{paper:.4f} for the paper's corrected gains" in disc
    assert "other gains" in disc


@pytest.mark.slow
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


@pytest.mark.slow
def test_reproduce_command_parses_to_the_design(default_out):
    page = (default_out / "report.html").read_text(encoding="utf-8")
    cmd = html.unescape(re.search(r"<pre>(.*?)</pre>", page, re.S).group(1))
    argv = shlex.split(cmd)
    assert argv[:2] == ["sea-design", "design"]
    a = _parser().parse_args(argv[1:])
    s = json.loads((default_out / "design.json").read_text())
    assert a.method == s["demands"]["method"] == "implemented"
    act = s["actuator"]
    assert (a.jm, a.bm, a.k, a.ti, a.to, a.tau_max) == (
        act["jm"], act["bm"], act["k"], act["ti"], act["to"], act["tau_max"],
    )  # fmt: skip
    d = s["demands"]
    assert (a.wd, a.zd, a.wq, a.zq, a.rate) == (d["wd_hz"], d["zd"], d["wq_hz"], d["zq"], 1000.0)
    assert a.alpha is None and not a.allow_nonpassive and a.output == str(default_out)
    assert "sea-design" in _section(page, "reproduce") and sd.__version__ in page


@pytest.mark.slow
def test_nonpassive_report_says_so(nonpassive_out):
    page = (nonpassive_out / "report.html").read_text(encoding="utf-8")
    free = sd.Actuator.symbitron(delays=False)
    v = sd.check_passivity(free, sd.tune_pd(free, 30.0, 1.0), 0.95, 10.0)
    assert not v.passive and v.deficit > 0
    warn = _section(page, "warnings")
    assert "the chosen DOB gain is not passive" in warn and "α = 0.95" in warn
    cert = _section(page, "certificates")
    assert "passivity of the chosen α on the delay-free model" in cert and "not passive" in cert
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
    assert rep.overflow_x_px == 0, rep.overflow_x_px  # no horizontal scroll at 1200 px
    assert all(w > 200 and h > 150 for w, h in rep.image_sizes), rep.image_sizes
    assert all(rep.sections.values()), rep.sections
    std, inked = pixel_stats(rep.screenshot)
    assert std > 20 and inked > 0.02, (std, inked)
    pages = len(re.findall(rb"/Type\s*/Page(?![a-z])", rep.pdf))
    assert rep.pdf.startswith(b"%PDF") and pages >= 3, pages  # prints to several A4 pages
    return rep


@pytest.mark.slow
def test_default_report_in_chromium(default_out):
    rep = _check_in_browser(default_out / "report.html", 4)
    # the first screen, without scrolling, shows the deployed verdict and b*
    s = json.loads((default_out / "design.json").read_text())
    c = s["certificates"]["deployed_loop"]
    first = dict(rep.first_screen)
    assert first.get("verdict") == ("passive" if c["passive"] else "not passive"), first
    assert first.get("b-star", "").startswith(f"{c['b_star']:.4g}"), first
    assert "delay-margin" in first and "contact" in first and "bandwidth" in first, first
    assert "deployed loop" in rep.first_screen_text


@pytest.mark.slow
def test_nonpassive_report_in_chromium(nonpassive_out):
    _check_in_browser(nonpassive_out / "report.html", 4)


def test_report_renders_from_the_typed_result_only(tmp_path):
    """A failed deployed-loop certificate is shown as failed, never as a silent gap."""
    from sea_design.passivity.deployed import DeployedCertificate
    from sea_design.pipeline import build_design

    run = build_design(sd.Actuator.symbitron(), 30.0, 1.0, periods=3.0)
    failed = DeployedCertificate(ok=False, error="ArithmeticError: test")
    res = dataclasses.replace(
        run.result,
        certificates=dataclasses.replace(run.result.certificates, deployed_loop=failed),
    )
    from sea_design.design_findings import design_findings

    res = dataclasses.replace(res, warnings=design_findings(res))
    page = render_report(dataclasses.replace(run, result=res), figures=[])
    views = certificate_views(res)
    assert views[0].verdict == "failed" and views[0].ok is False
    assert "ArithmeticError: test" in _section(page, "summary")
    assert "the deployed loop could not be certified" in _section(page, "warnings")
