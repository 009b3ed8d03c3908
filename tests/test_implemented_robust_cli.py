"""The robust certificate of the loop that runs through the public API and the CLI (issue 23).

``check_passivity`` / ``alpha_max`` with ``model="implemented"``, ``uncertainty`` and
``delay_s``, and ``check`` / ``alpha-max`` / ``export-c`` with ``--uncertainty`` and
``--delay-ms``. References: the per-plant certificate (closed-form alias sums, exact
coefficients: a different implementation from the box proof) at plants drawn from the box.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import sea_design as sd
from sea_design.cli import main
from sea_design.export.bundle import design_export
from sea_design.passivity.sampled import check_sampled
from sea_design.passivity.sampled_port import actuator_port

ACT = sd.Actuator.symbitron()
SPEC = {"jm": 0.02, "bm": 0.05, "k": 0.03}
DELAY = (2.9 * 1e-3, 3.1 * 1e-3)  # as --delay-ms 2.9:3.1 parses (ms * 1e-3)
B = 0.5


@pytest.fixture(scope="module")
def bundle():
    return design_export(ACT, 30.0, 1.0, 10.0, rate_hz=1000.0, method="implemented")


@pytest.fixture(scope="module")
def robust_check(bundle):
    return sd.check_passivity(
        ACT, bundle.pd, bundle.design.alpha, 10.0, sample_rate_hz=1000.0, model="implemented",
        uncertainty=SPEC, delay_s=DELAY, env_damping=B, margins=True,
    )  # fmt: skip


def _plants(n: int, seed: int) -> list[sd.Actuator]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        jm = ACT.jm * (1 + SPEC["jm"] * rng.uniform(-1, 1))
        bm = ACT.bm * (1 + SPEC["bm"] * rng.uniform(-1, 1))
        k = ACT.k * (1 + SPEC["k"] * rng.uniform(-1, 1))
        out.append(sd.Actuator(jm, bm, k, 0.0, rng.uniform(*DELAY), 225.0))
    return out


def test_passive_for_the_box_means_passive_for_its_plants(bundle, robust_check):
    r = robust_check
    assert r.passive and r.certified and r.model == "implemented"
    assert r.uncertainty.delay == DELAY
    for act in _plants(12, seed=3):
        c = check_sampled(actuator_port(bundle.design, act), B)
        assert c.passive and c.certified, act


def test_robust_b_star_brackets_the_plants(bundle, robust_check):
    r = robust_check
    lo, up = r.env_damping_needed_lower, r.env_damping_needed
    assert r.env_damping_certified and lo < up <= 1.02 * lo
    # just below the robust lower end the witness plant is not passive (its own certificate)
    w = r.worst_params
    act = sd.Actuator(w["jm"], w["bm"], w["k"], 0.0, w["delay_s"], 225.0)
    assert not check_sampled(actuator_port(bundle.design, act), 0.995 * lo).passive
    # and every drawn plant is passive at the robust upper end
    for act in _plants(8, seed=4):
        assert check_sampled(actuator_port(bundle.design, act), up).passive


def test_robust_delay_margin_is_proven_on_the_interval(bundle, robust_check):
    mg = robust_check.delay_margin
    assert mg["certified"] and mg["delay_from_s"] == DELAY[0]
    d = robust_check.delay_margin_s
    assert DELAY[1] < d < mg["delay_margin_upper_s"]
    up = mg["upper_plant"]
    act = sd.Actuator(up["jm"], up["bm"], up["k"], 0.0, up["delay_s"], 225.0)
    assert not check_sampled(actuator_port(bundle.design, act), B).passive
    for act in _plants(6, seed=5):
        a2 = sd.Actuator(act.jm, act.bm, act.k, 0.0, d, 225.0)
        assert check_sampled(actuator_port(bundle.design, a2), B).passive


def test_check_cli_tells_the_api_numbers(bundle, robust_check, capsys):
    argv = [
        "check", "--wd", "30", "--zd", "1", "--wq", "10", "--method", "implemented",
        "--model", "implemented", "--rate", "1000", "--alpha", repr(bundle.design.alpha),
        "--env-damping", "0.5", "--uncertainty", "jm=2%,bm=5%,k=3%", "--delay-ms", "2.9:3.1",
        "--json",
    ]  # fmt: skip
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    # the CLI tunes the gains for --alpha (gains, check and alpha-max share that path)
    alpha = bundle.design.alpha
    pd = sd.tune_pd(
        ACT, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=alpha, q=sd.DobFilter(10.0)
    )
    assert out["gains"]["kp"] == pd.kp and out["gains"]["kd"] == pd.kd
    r = sd.check_passivity(
        ACT, pd, alpha, 10.0, sample_rate_hz=1000.0,
        model="implemented", uncertainty=SPEC, delay_s=DELAY, env_damping=B, margins=True,
    )  # fmt: skip
    assert out["passive"] is True and out["robust"] is True
    assert out["env_damping_needed"] == pytest.approx(r.env_damping_needed, rel=1e-12)
    assert out["delay_margin_s"] == pytest.approx(r.delay_margin_s, rel=1e-12)
    assert out["uncertainty"]["delay"] == pytest.approx(list(DELAY))


@pytest.mark.parametrize(
    "argv, field",
    [
        (["check", "--alpha", "0.7", "--delay-ms", "2.9:3.1"], "delay_ms"),
        (
            [
                "check",
                "--alpha",
                "0.7",
                "--model",
                "implemented",
                "--rate",
                "1000",
                "--delay-ms",
                "3.1:2.9",
            ],
            "delay_ms",
        ),
        (["alpha-max", "--delay-ms", "2.9"], "delay_ms"),
        (["export-c", "--rate", "1000", "-o", "OUT", "--uncertainty", "jm=2%"], "uncertainty"),
        (
            [
                "export-c",
                "--rate",
                "1000",
                "-o",
                "OUT",
                "--method",
                "implemented",
                "--bandwidth-band",
                "10%",
            ],
            "bandwidth_band",
        ),
        (
            [
                "export-c",
                "--rate",
                "1000",
                "-o",
                "OUT",
                "--method",
                "implemented",
                "--uncertainty",
                "delay=0.0029:0.0031",
                "--delay-ms",
                "2.9:3.1",
            ],
            "delay_ms",
        ),
    ],
)
def test_bad_robust_input_is_one_line_exit_2(argv, field, tmp_path, capsys):
    argv = [str(tmp_path / "out") if x == "OUT" else x for x in argv]
    head = [argv[0], "--wd", "30", "--zd", "1", "--wq", "10"]
    rc = main([*head, *argv[1:], "--json"] if argv[0] != "export-c" else [*head, *argv[1:]])
    cap = capsys.readouterr()
    assert rc == 2
    if argv[0] != "export-c":
        out = json.loads(cap.out)
        assert out["exit_code"] == 2 and out["field"] == field
    else:
        assert len(cap.err.strip().splitlines()) == 1 and "Traceback" not in cap.err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_export_c_records_the_robust_certificate(tmp_path, capsys):
    out = tmp_path / "ctl"
    argv = [
        "export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000",
        "--method", "implemented", "--uncertainty", "jm=2%,bm=5%,k=3%", "--delay-ms", "2.9:3.1",
        "--bandwidth-band", "10%", "-o", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    doc = json.loads((out / "design.json").read_text())
    rb = doc["deployed_loop_robust"]
    assert rb["ok"] and rb["b_star"]["certified"]
    assert doc["demands"]["robust"]["bandwidth_band"] == 0.1
    assert f"{rb['b_star']['upper']:.6g}" in text  # the terminal tells design.json's number
    # the exported coefficients are what was certified: a plant of the box, passive at b*
    gains = doc["gains"]
    pd = sd.PDGains(gains["kp"], gains["kd"])
    disc = doc["discretization"]
    des = sd.discretize(
        ACT, pd, doc["alpha"]["value"], sd.DobFilter(10.0), 1000.0, disc["d_filter_hz"]
    )
    assert list(des.pd_b) == disc["pd_b"] and des.loop_gain == disc["loop_gain"]
    for act in _plants(4, seed=6):
        assert check_sampled(actuator_port(des, act), rb["b_star"]["upper"]).passive
