"""``sea-design design`` over a box: from bench data to firmware in one run (issue 23).

The end-to-end journey: a locked-output record simulated by an independent
model (``identification_reference``: solve_ivp on eq. (1) with the delay, not
the fitter's ZOH model) with sensor noise -> ``sea-design identify -o
identified.toml`` -> ``sea-design design --actuator identified.toml --robust``.
The robust block of design.json must validate against the published schema,
its box must be the file's box with the jitter added, its numbers must be the
terminal's and report.html's, and the robust b* must cover the per-plant
certificates (computed independently, one plant at a time) of the plants it
names. Bad input is exit 2 with one line, before any work.
"""

from __future__ import annotations

import html
import io
import json
import re
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from identification_reference import excitation, simulate_locked

from sea_design.cli import main
from sea_design.model.actuator_file import actuator_file_text, read_actuator_file
from sea_design.schemas import design_schema

RATE = 1000.0
#: The bench's true plant (not Table I: the fit must carry it through).
TRUTH = {"jm": 0.9851, "bm": 1.9702, "k": 1534.0, "delay": 3.0e-3}
JITTER_MS = 0.1
EXAMPLE_ROBOT = Path(__file__).resolve().parent.parent / "examples" / "robot.toml"


def _cli(*argv: str) -> tuple[int, str, str]:
    so, se = io.StringIO(), io.StringIO()
    with redirect_stdout(so), redirect_stderr(se):
        rc = main(list(argv))
    return rc, so.getvalue(), se.getvalue()


def _record(path: Path) -> Path:
    """A 3 s multisine record t,u,tau_k,theta_m of the true plant, with sensor noise."""
    rng = np.random.default_rng(23)
    n = 3000
    u = 30.0 * excitation("multisine", n, RATE, rng)
    y = simulate_locked(TRUTH["jm"], TRUTH["bm"], TRUTH["k"], TRUTH["delay"], u[None], RATE)[0]
    tau = y + 0.2 * rng.standard_normal(n)
    theta = (y + 0.2 * rng.standard_normal(n)) / TRUTH["k"]
    rows = np.column_stack([np.arange(n) / RATE, u, tau, theta])
    lines = ["t,u,tau_k,theta_m"] + [",".join(repr(float(x)) for x in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def identified(tmp_path_factory) -> Path:
    """``sea-design identify rec.csv -o identified.toml`` (about a second)."""
    d = tmp_path_factory.mktemp("bench")
    rec = _record(d / "rec.csv")
    out = d / "identified.toml"
    rc, _, err = _cli(
        "identify", str(rec), "--name", "bench SEA", "--tau-max", "225", "-o", str(out)
    )
    assert rc == 0, err
    return out


# ---------------------------------------------------------------------------
# bad input: exit 2, one line, nothing computed or written
# ---------------------------------------------------------------------------
def _refused(tmp_path: Path, *args: str) -> str:
    out = tmp_path / "never"
    rc, so, se = _cli("design", *args, "-o", str(out))
    assert rc == 2, (so, se)
    lines = se.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sea-design"), se
    assert "Traceback" not in se and not out.exists()
    return lines[0]


def test_robust_without_a_box_in_the_file_is_exit_2(tmp_path):
    nobox = tmp_path / "nobox.toml"
    nobox.write_text(actuator_file_text(read_actuator_file(_table_one(tmp_path)).actuator))
    line = _refused(tmp_path, "--actuator", str(nobox), "--robust")
    assert "no [uncertainty] box" in line and str(nobox) in line


def test_robust_without_an_actuator_file_is_exit_2(tmp_path):
    line = _refused(tmp_path, "--robust")
    assert "--robust needs --actuator FILE" in line


def test_a_box_refused_by_its_whiteness_test_is_exit_2_with_the_reason(tmp_path):
    f = tmp_path / "coloured.toml"
    f.write_text(
        "jm = 0.9851\nbm = 1.9702\nk = 1534.0\ndelay = 0.003\n\n[uncertainty]\n"
        "jm = [0.98, 0.99]\nbm = [1.96, 1.98]\nk = [1530.0, 1538.0]\n"
        "delay = [0.0029, 0.0031]\n\n[identification]\nwhiteness_p = 0.0004\n"
    )
    line = _refused(tmp_path, "--actuator", str(f), "--robust")
    assert "Ljung-Box" in line and "p = 0.0004" in line and "--accept-coloured" in line
    # an explicit acceptance recorded by identify lets the box through (checked before any
    # work: the run then fails on the next refusal, the output folder, not on the box)
    f.write_text(f.read_text() + 'box_accepted = "explicitly: --accept-coloured"\n')
    line = _refused(tmp_path, "--actuator", str(f), "--robust", "--d-filter-hz", "250")
    assert "Ljung-Box" not in line


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (("--delay-ms", "3.1:2.9"), "--delay-ms '3.1:2.9'"),
        (("--delay-ms", "3"), "expected LO:HI"),
        (("--uncertainty", "jm=2"), "--uncertainty"),
        (("--uncertainty", "jm=150%"), "uncertainty['jm']"),
        (("--jitter-ms", "0.1"), "--jitter-ms needs --robust"),
        (("--bandwidth-band", "5%"), "--bandwidth-band needs a box"),
        (("--delay-ms", "2.9:3.1", "--bandwidth-band", "150%"), "--bandwidth-band '150%'"),
        (("--uncertainty", "delay=0.001:0.002", "--delay-ms", "1:2"), "given twice"),
        (("--config", str(EXAMPLE_ROBOT), "--uncertainty", "jm=2%"), "--config"),
    ],
)
def test_bad_robust_input_is_exit_2_with_one_line(tmp_path, args, says):
    assert says in _refused(tmp_path, *args)


def test_robust_and_uncertainty_conflict(tmp_path, identified):
    line = _refused(tmp_path, "--actuator", str(identified), "--robust", "--uncertainty", "k=3%")
    assert "conflicts" in line and "--uncertainty" in line
    line = _refused(tmp_path, "--actuator", str(identified), "--robust", "--delay-ms", "2:3")
    assert "conflicts" in line and "--delay-ms" in line
    line = _refused(tmp_path, "--actuator", str(identified), "--robust", "--jitter-ms", "-1")
    assert "--jitter-ms" in line


def test_robust_tuning_refuses_a_fixed_d_filter(tmp_path):
    # the robust tuning sets the D filter by the default rule: one line, exit 2
    line = _refused(tmp_path, "--delay-ms", "2.9:3.1", "--d-filter-hz", "250")
    assert "d_filter_hz" in line


def _table_one(tmp_path: Path) -> Path:
    p = tmp_path / "table1.toml"
    p.write_text("jm = 0.9851\nbm = 1.9702\nk = 1534.0\nti = 0.001\nto = 0.002\n")
    return p


# ---------------------------------------------------------------------------
# the journey: identified.toml -> design --robust
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def robust_run(identified, tmp_path_factory):
    """The whole run (about 50 s of CPU: the robust tuning, the box certificate, the bench;
    the shortest identification sines keep the bench's share small)."""
    out = tmp_path_factory.mktemp("robust") / "out"
    rc, so, se = _cli(
        "design", "--actuator", str(identified), "--robust", "--jitter-ms", str(JITTER_MS),
        "--periods", "2.25", "-o", str(out),
    )  # fmt: skip
    assert rc == 0, se
    return out, so, se


def _text(x: float) -> str:
    return f"{x:.6g}"


@pytest.mark.slow
def test_identified_box_to_robust_design(robust_run, identified):
    out, stdout, stderr = robust_run
    s = json.loads((out / "design.json").read_text())
    schema = design_schema()
    jsonschema.Draft202012Validator(schema).validate(s)
    rob = s["certificates"]["deployed_loop_robust"]
    assert rob["ok"] is True
    # the robust block alone is what the schema says it is (and the schema can refuse it)
    sub = schema["properties"]["certificates"]["properties"]["deployed_loop_robust"]
    jsonschema.validate(rob, sub)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({**rob, "b_star": {**rob["b_star"], "lower": "0.4"}}, sub)

    # the box is the file's, read back independently, with the jitter on the delay
    f = read_actuator_file(identified)
    box = rob["box"]
    for key in ("jm", "bm", "k"):
        assert box[key] == list(f.uncertainty[key])
    lo, hi = f.uncertainty["delay"]
    assert box["delay"] == pytest.approx([lo - JITTER_MS * 1e-3, hi + JITTER_MS * 1e-3], abs=1e-15)
    assert s["demands"]["robust"]["box"] == box
    assert s["demands"]["robust"]["bandwidth_band"] == 0.05
    # the deployed gains are the robust tuning's, verified over the same box
    tuning = s["deployed"]["tuning"]
    assert tuning["robust"]["bandwidth_band"] == 0.05
    assert tuning["robust"]["worst_bandwidth_error"] <= 0.05

    nominal = s["certificates"]["deployed_loop"]
    bs = rob["b_star"]
    assert bs["certified"] is True and bs["lower"] <= bs["upper"]
    assert bs["upper"] >= nominal["b_star_lower"]
    # the witness plant is a plant of the box
    w = bs["witness"]
    for key, wk in (("jm", "jm"), ("bm", "bm"), ("k", "k"), ("delay", "delay_s")):
        assert box[key][0] <= w[wk] <= box[key][1]

    # the terminal shows the same numbers, nominal and robust side by side
    dm = rob["delay_margin"]
    bracket = f"({_text(bs['lower'])}, {_text(bs['upper'])}] N·m·s/rad"
    witness = (
        f"j_m={_text(w['jm'])}, b_m={_text(w['bm'])}, k={_text(w['k'])}, "
        f"T_d={_text(w['delay_s'] * 1e3)} ms"
    )
    margin = f"{dm['delay_margin_s'] * 1e3:.3g} ms"
    nominal_bracket = f"({_text(nominal['b_star_lower'])}, {_text(nominal['b_star'])}]"
    row = next(ln for ln in stdout.splitlines() if ln.strip().startswith("b* bracket"))
    assert nominal_bracket in row and bracket in row
    assert row.index(nominal_bracket) < row.index(bracket)
    assert witness in stdout and f"{margin}" in stdout
    assert rob["method"] in stdout
    assert "certified the deployed loop for every plant and delay of the box" in stderr

    # report.html shows them too, read by key
    page = (out / "report.html").read_text()

    def key(k: str) -> str:
        m = re.search(rf'data-key="{k}">([^<]*)<', page)
        assert m, k
        return html.unescape(m.group(1))

    assert key("robust-b-star-bracket") == bracket
    assert key("robust-witness") == witness
    assert key("robust-delay-margin") == margin
    assert key("robust-contact") == rob["contact"]["verdict"]
    assert key("robust-method") == rob["method"]
    assert f"T_d [{_text(box['delay'][0] * 1e3)}, {_text(box['delay'][1] * 1e3)}] ms" in key(
        "robust-box"
    )
    # the command that reproduces it names the box explicitly
    assert "--uncertainty jm=" in page and "--delay-ms " in page


@pytest.mark.slow
def test_robust_b_star_covers_the_per_plant_certificates(robust_run):
    """Reference: the per-plant certificate (closed-form proof, one plant at a time) of the
    witness plant, of the nominal plant and of the opposite corner: none needs more damping
    than the proven robust upper end, and the witness needs at least its lower end."""
    from sea_design.discrete.design import DiscreteControllerDesign
    from sea_design.model.actuator import Actuator
    from sea_design.passivity.deployed import certify_deployed

    out, _, _ = robust_run
    s = json.loads((out / "design.json").read_text())
    rob = s["certificates"]["deployed_loop_robust"]
    design = DiscreteControllerDesign.from_dict(s["controller"])
    box, w = rob["box"], rob["b_star"]["witness"]
    opposite = {
        key: box[key][1] if w[wk] == box[key][0] else box[key][0]
        for key, wk in (("jm", "jm"), ("bm", "bm"), ("k", "k"), ("delay", "delay_s"))
    }
    plants = [
        Actuator(w["jm"], w["bm"], w["k"], 0.0, w["delay_s"]),
        Actuator(opposite["jm"], opposite["bm"], opposite["k"], 0.0, opposite["delay"]),
    ]
    upper = rob["b_star"]["upper"]
    for act in plants:
        c = certify_deployed(design, act)
        assert c.ok and c.b_star_lower is not None
        assert c.b_star_lower <= upper
    witness = certify_deployed(design, plants[0])
    assert witness.b_star is not None and witness.b_star >= rob["b_star"]["lower"]
    # the nominal certificate in design.json is the nominal plant's (outside the robust block)
    assert s["certificates"]["deployed_loop"]["b_star"] <= upper


# ---------------------------------------------------------------------------
# the findings and the summary of a robust certificate, from its typed fields
# ---------------------------------------------------------------------------
def _robust_cert(upper: float, verdict: str):
    from sea_design.passivity.deployed import ContactVerdict
    from sea_design.passivity.deployed_robust import (
        PlantPoint,
        RobustDampingBracket,
        RobustDelayMargin,
        RobustDeployedCertificate,
    )
    from sea_design.passivity.robust_box import UncertaintyBox

    box = UncertaintyBox((0.96, 1.0), (1.9, 2.0), (1500.0, 1560.0), (0.0029, 0.0031))
    w = PlantPoint(0.96, 1.9, 1560.0, 0.0031)
    br = RobustDampingBracket(0.99 * upper, upper, True, w, 490.0, 17, {}, "proof note")
    dm = RobustDelayMargin(0.0028, 0.00285, w, 0.0029, 0.5, True, "margin note")
    ct = ContactVerdict(
        "human contact", (0.0, 0.5), (0.5, 5.0), (0.0, 1e5), verdict, verdict != "undecided",
        "m", f"{verdict} at the plant", 1.01 if verdict == "unstable" else None,
    )  # fmt: skip
    return RobustDeployedCertificate(
        ok=True, rate_hz=1000.0, box=box, b_star=br, contact_damping=0.5, delay_margin=dm,
        contact=ct,
    )  # fmt: skip


def _stub(cert):
    from types import SimpleNamespace

    from sea_design.design_result import RobustDemand

    demands = SimpleNamespace(robust=RobustDemand(cert.box, 0.05, "test box"))
    return SimpleNamespace(
        certificates=SimpleNamespace(deployed_loop_robust=cert),
        demands=demands,
        deployed=SimpleNamespace(method="implemented", robust_tuning=None),
    )


def test_robust_findings_name_the_witness_plant():
    from sea_design.design_findings import _robust

    found = _robust(_stub(_robust_cert(0.6, "unstable")))  # type: ignore[arg-type]
    titles = [f.title for f in found]
    assert "a plant of the box is unstable against a human contact" in titles
    assert "a plant of the box needs more damping than the contact brings" in titles
    # the delay margin (2.8 ms) is below the box's largest delay (3.1 ms)
    assert "the robust delay margin is below the box's largest delay" in titles
    assert all(f.severity == "action" for f in found)
    more = next(f for f in found if "more damping" in f.title)
    assert "j_m=0.96, b_m=1.9, k=1560, T_d=3.1 ms" in more.text and "0.5 N·m·s/rad" in more.text
    # a certified robust b* below the contact's damping, stable: nothing to report but the margin
    ok = _robust(_stub(_robust_cert(0.45, "stable")))  # type: ignore[arg-type]
    assert [f.title for f in ok] == ["the robust delay margin is below the box's largest delay"]


def test_robust_headline_is_read_off_the_typed_fields():
    from sea_design.report.content import robust_headline

    h = robust_headline(_stub(_robust_cert(0.6, "unstable")))  # type: ignore[arg-type]
    assert h is not None and h.ok
    assert h.b_star_bracket == "(0.594, 0.6] N·m·s/rad"
    assert h.witness == "j_m=0.96, b_m=1.9, k=1560, T_d=3.1 ms"
    assert h.delay_margin == "2.8 ms"
    assert h.contact == "unstable (spectral radius 1.01)" and h.contact_stable is False
    assert h.needs_more_than_contact
    assert h.box == (
        "j_m [0.96, 1] kg·m², b_m [1.9, 2] N·m·s/rad, k [1500, 1560] N·m/rad, T_d [2.9, 3.1] ms"
    )
