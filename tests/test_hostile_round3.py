"""Hostile input, round 3 (issue 25 items 11, 15, 16): crashes, silent long runs, numbers.

Every refusal is one line on stderr, exit code 2, before any work: the
expensive entry points are replaced by functions that fail the test, so a
guard that comes too late shows up as a failure instead of a long run.
"""

from __future__ import annotations

import json

import pytest

import sea_design as sd
from sea_design.cli import main
from sea_design.errors import InvalidParameter, TooLarge


def _forbid(monkeypatch, module, *names):
    def forbidden(*a, **k):
        raise AssertionError("the guard must refuse before this runs")

    for n in names:
        monkeypatch.setattr(module, n, forbidden)


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


# ---------------------------------------------------------------- item 11: crashes


def test_implemented_tuning_at_an_absurd_rate_is_refused_before_work(monkeypatch, capsys):
    """gains --method implemented --rate 1e15 allocated 7 TiB (MemoryError)."""
    from sea_design.tuning.loop_model import LoopModel

    _forbid(monkeypatch, LoopModel, "of")
    rc = main(["gains", "--wd", "30", "--zd", "1", "--method", "implemented", "--rate", "1e15"])
    assert rc == 2
    line = _one_line(capsys)
    assert "rate" in line and "--allow-large" in line and "estimate" in line


def test_implemented_tuning_api_is_guarded_too(monkeypatch):
    from sea_design.tuning.loop_model import LoopModel

    _forbid(monkeypatch, LoopModel, "of")
    with pytest.raises(TooLarge) as e:
        sd.tune_pd(sd.Actuator.symbitron(), 30.0, 1.0, method="implemented", rate_hz=1e15)
    assert e.value.field == "rate_hz"


def test_check_passivity_with_huge_gains_gives_a_verdict():
    """Gains of 1e200 overflowed the float witness (OverflowError) where alpha_max answers."""
    act = sd.Actuator.symbitron().without_delays()
    g = sd.PDGains(1e200, 1e200)
    r = sd.alpha_max(act, g, 10.0)
    v = sd.check_passivity(act, g, 0.5, 10.0)
    assert v.certified
    # the verdict agrees with the certified alpha_max
    assert r.alpha is not None and 0.5 <= r.alpha
    assert v.passive


def test_synthesize_q_unsolvable_demand_is_one_line(capsys):
    """synthesize-q --wd 1e4: SolverError (exit 1) -> one line naming the demand, exit 2."""
    rc = main(["synthesize-q", "--wd", "1e4", "--zd", "1"])
    assert rc == 2
    line = _one_line(capsys)
    assert "1e+04" in line or "10000" in line


def test_sweep_checkpoint_of_the_wrong_type_is_refused():
    with pytest.raises(InvalidParameter) as e:
        sd.sweep(jm_bm=[1.0], wd_hz=[30.0], zd=[1.0], checkpoint=123)
    assert e.value.field == "checkpoint"


@pytest.mark.parametrize("kp, kd", [(1e200, 1e200), (1e300, 1e-3), (1e3, 1e300)])
def test_check_passivity_huge_gains_verdict_or_clear_refusal(kp, kd):
    act = sd.Actuator.symbitron().without_delays()
    g = sd.PDGains(kp, kd)
    r = sd.alpha_max(act, g, 10.0)
    v = sd.check_passivity(act, g, 0.9, 10.0)
    assert v.certified and v.passive == (r.alpha is not None and 0.9 <= r.alpha)
    assert sd.check_passivity(act, g, 0.9, 10.0, env_damping=0.5).certified
    with pytest.raises(InvalidParameter) as e:
        sd.check_passivity(act, g, 0.9, 10.0, margins=True)
    assert e.value.field == "gains"


# ---------------------------------------------------------------- item 15: long runs


def test_implemented_runs_are_estimated_and_refused_past_the_limit(monkeypatch, capsys):
    """check/gains --model|--method implemented --rate 1e6 ran for over 300 s, silently."""
    from sea_design.passivity import implemented
    from sea_design.tuning.loop_model import LoopModel

    _forbid(monkeypatch, LoopModel, "of")
    _forbid(monkeypatch, implemented, "check_design", "alpha_max_sampled")
    base = ["--wd", "30", "--zd", "1", "--wq", "10"]
    for argv in (
        ["gains", "--wd", "30", "--zd", "1", "--method", "implemented", "--rate", "1e6"],
        ["check", *base, "--alpha", "0.6", "--model", "implemented", "--rate", "1e7"],
        [
            "check",
            *base,
            "--alpha",
            "0.6",
            "--model",
            "implemented",
            "--rate",
            "1e6",
            "--method",
            "implemented",
        ],
        ["alpha-max", *base, "--model", "implemented", "--rate", "1e6", "--env-damping", "1"],
    ):
        assert main(argv) == 2, argv
        line = _one_line(capsys)
        assert "rate=" in line and "estimate" in line and "--allow-large" in line, line
    # the API refuses too, naming its own argument
    act = sd.Actuator.symbitron()
    d = sd.tune_pd(act, 30.0, 1.0)
    with pytest.raises(TooLarge) as e:
        sd.check_passivity(act, d, 0.6, 10.0, model="implemented", sample_rate_hz=1e7)
    assert e.value.field == "sample_rate_hz"
    with pytest.raises(TooLarge):
        sd.alpha_max(act, d, 10.0, model="implemented", sample_rate_hz=1e6, env_damping=1.0)


def test_long_implemented_run_announces_its_estimate(monkeypatch, capsys):
    from sea_design.passivity import certify

    class Stop(Exception):
        pass

    def stop(*a, **k):
        raise Stop

    monkeypatch.setattr(certify, "check_passivity", stop)
    argv = [
        "check",
        "--wd",
        "30",
        "--zd",
        "1",
        "--wq",
        "10",
        "--alpha",
        "0.6",
        "--model",
        "implemented",
        "--rate",
        "1e6",
    ]
    assert main(argv) == 1  # reached the (stubbed) certificate after announcing it
    err = capsys.readouterr().err
    assert "estimated ~" in err and "1e+06 Hz" in err and "Stop" in err


def test_allow_large_lifts_the_implemented_guard(monkeypatch, capsys):
    from sea_design.tuning import implemented

    seen = []
    monkeypatch.setattr(implemented, "make_demand", lambda *a, **k: seen.append(a) or 1 / 0)
    argv = ["gains", "--wd", "30", "--zd", "1", "--method", "implemented", "--rate", "1e6"]
    assert main([*argv, "--allow-large"]) == 1  # past the guard: reached the stubbed work
    assert seen and "ZeroDivisionError" in capsys.readouterr().err


# ---------------------------------------------------------------- item 16: numbers, paths

#: float() takes these; the command line does not (ASCII [-+]digits[.digits][e[-+]digits])
NOT_ASCII_NUMBERS = ["５", "٣", "1_000", "5\xa0", "\u20035", " 5", "5\n", "٣٠"]


@pytest.mark.parametrize("text", NOT_ASCII_NUMBERS)
def test_numbers_are_ascii_only(text, monkeypatch, capsys, tmp_path):
    from sea_design.tuning import pd

    _forbid(monkeypatch, pd, "tune_pd")
    for argv in (
        ["gains", "--wd", text, "--zd", "1"],  # quantity()
        ["check", "--wd", "30", "--zd", "1", "--alpha", text],  # number()
        ["plot", "alpha-map", "--points", text, "-o", str(tmp_path / "x.png")],  # count()
        ["synthesize-q", "--wd", "30", "--zd", "1", "--band", f"{text}:10"],  # LO:HI
    ):
        assert main(argv) == 2, argv
        line = _one_line(capsys)
        assert "not a number" in line or "not an integer" in line or "numbers" in line, line


def test_ascii_number_forms_still_parse():
    from sea_design.cli._common import parse_float, parse_int

    for text, x in [
        ("5", 5.0),
        ("-5", -5.0),
        ("+5.", 5.0),
        (".5", 0.5),
        ("1e3", 1e3),
        ("-1E-3", -1e-3),
        ("1.5e+2", 150.0),
    ]:
        assert parse_float(text) == x
    assert parse_float("inf") == float("inf")  # a name: refused as non-finite where it must be
    assert parse_int("-12") == -12
    for bad in ["", ".", "e3", "1e", "0x10", "1,5", "1.0.0"]:
        with pytest.raises(ValueError):
            parse_float(bad)
    with pytest.raises(ValueError):
        parse_int("1.0")


@pytest.mark.parametrize("text", ["٣٠", "1_0"])
def test_ranges_and_lists_are_ascii_only(text, tmp_path, capsys):
    assert main(["sweep", "--wd", f"{text}:50", "-o", str(tmp_path / "m.nc"), "--quiet"]) == 2
    capsys.readouterr()
    argv = ["alpha-max", "--wd", "30", "--zd", "1", "--no-delays", "--uncertainty", f"jm={text}%"]
    assert main(argv) == 2
    capsys.readouterr()
    argv = ["check", "--wd", "30", "--zd", "1", "--alpha", "0.5", "--model", "implemented"]
    assert main([*argv, "--env", f"m=0:{text},b=0.5:5,k=0:1e5"]) == 2


@pytest.mark.parametrize(
    "argv",
    [
        ["plot", "gains", "-o", "/proc/foo.png"],
        ["design", "-o", "/proc/foo"],
        ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000", "-o", "/proc/x"],
        ["synthesize-q", "--wd", "30", "--zd", "1", "--markdown", "/proc/r.md"],
        ["sweep", "-o", "/proc/m.nc", "--quiet", "--no-plot"],
    ],
    ids=lambda a: a[0],
)
def test_outputs_under_proc_are_refused_before_work(argv, monkeypatch, capsys):
    """Root may 'access' /proc; creating a file there fails (OSError, exit 1, after the work).

    The work is forbidden: the corrected tuning's root solve and the gain NLP (every one of
    these commands tunes first) and the delay-free sweep's chunks (with a writable output
    each command reaches one of them)."""
    import os

    from sea_design.sweeps import engine
    from sea_design.tuning import paper
    from sea_design.tuning.problem import GainProblem

    if not os.path.isdir("/proc/self"):
        pytest.skip("no /proc")
    _forbid(monkeypatch, paper, "_omega_c_root")
    _forbid(monkeypatch, GainProblem, "solver", "newton_x")
    _forbid(monkeypatch, engine, "compute_chunk")
    assert main(argv) == 2
    line = _one_line(capsys)
    assert "/proc" in line and "does not accept new files" in line


def test_the_write_probe_leaves_nothing_behind(tmp_path):
    from sea_design._outputs import check_file, check_folder

    check_file(tmp_path / "a.png", suffixes=(".png",))
    check_folder(tmp_path)
    check_folder(tmp_path / "new")
    assert list(tmp_path.iterdir()) == []


def test_synthesize_q_over_a_large_grid_is_refused_before_work(monkeypatch, capsys):
    """synthesize-q over 400 x 100 conditions ran for hours."""
    from sea_design.cli import synthesize
    from sea_design.tuning import pd

    _forbid(monkeypatch, synthesize, "synthesize_q")
    _forbid(monkeypatch, pd, "tune_pd")
    wd = [f"{20 + 0.1 * i:g}" for i in range(400)]
    zd = [f"{0.5 + 0.01 * i:g}" for i in range(100)]
    assert main(["synthesize-q", "--wd", *wd, "--zd", *zd]) == 2
    line = _one_line(capsys)
    assert "wd=" in line and "40000 Q syntheses" in line and "--allow-large" in line


def test_synthesize_q_reports_progress_on_long_runs(monkeypatch, capsys):
    from sea_design.cli import synthesize

    calls = []

    def fake(act, gains, *a, **k):
        calls.append(gains)
        raise KeyboardInterrupt  # stop after the first condition: what was printed?

    monkeypatch.setattr(synthesize, "synthesize_q", fake)
    wd = [f"{20 + i}" for i in range(30)]
    assert main(["synthesize-q", "--wd", *wd, "--zd", "0.7", "1"]) == 130
    err = capsys.readouterr().err
    assert "60 conditions, estimated ~" in err and len(calls) == 1


def _robot(tmp_path, joints: int, rate: float = 1000.0):
    lines = ["[robot]", 'name = "big"', f"rate_hz = {rate}", ""]
    act = "{ jm = 0.9851, bm = 1.9702, k = 1534.0, ti = 0.001, to = 0.002, tau_max = 225.0 }"
    for i in range(joints):
        lines += [f"[joint.j{i}]", f"actuator = {act}", "wd_hz = 30.0", "zd = 1.0", ""]
    p = tmp_path / "robot.toml"
    p.write_text("\n".join(lines))
    return p


@pytest.mark.parametrize("joints, rate", [(150, 1000.0), (2, 1e6)])
def test_robot_with_many_joints_is_refused_before_work(tmp_path, monkeypatch, capsys, joints, rate):
    """design --config: ~30 s a joint, refused past the hour (or a joint's rate past it)."""
    import sea_design.robot as robot

    _forbid(monkeypatch, robot, "build_robot")
    cfg = _robot(tmp_path, joints, rate)
    assert main(["design", "--config", str(cfg), "-o", str(tmp_path / "out")]) == 2
    line = _one_line(capsys)
    assert "config=" in line and f"{joints} joints" in line and "--allow-large" in line
    assert not (tmp_path / "out").exists()


def test_robot_guard_lifts_with_allow_large(tmp_path, monkeypatch, capsys):
    import sea_design.robot as robot

    class Reached(Exception):
        pass

    def reached(*a, **k):
        raise Reached

    monkeypatch.setattr(robot, "build_robot", reached)
    cfg = _robot(tmp_path, 150)
    argv = ["design", "--config", str(cfg), "-o", str(tmp_path / "out"), "--allow-large"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "[big: 150 joints, estimated ~1.25 h]" in err and "Reached" in err


@pytest.mark.parametrize(
    "argv, field",
    [
        (["gains", "--wd", *[f"{20 + 0.001 * i:g}" for i in range(40000)]], "wd"),
        (["bode", "--zd", *[f"{0.5 + 1e-5 * i:g}" for i in range(20000)]], "zd"),
        (["impedance", "--alpha", *[f"{1e-5 * i:g}" for i in range(20000)]], "alpha"),
        (["alpha-map", "--zd", *[f"{0.5 + 1e-4 * i:g}" for i in range(2000)]], "zd"),
        (["alpha-map", "--points", "1000000", "--wd", *[str(20 + i) for i in range(20)]], "points"),
    ],
    ids=["gains", "bode", "impedance", "alpha-map-panels", "alpha-map-points"],
)
def test_plots_with_very_long_value_lists_are_refused_before_work(
    argv, field, tmp_path, monkeypatch, capsys
):
    from sea_design.cli import _plot_figures as figs

    _forbid(monkeypatch, figs, "plot_gains", "plot_bode", "plot_impedance", "plot_alpha_map")
    _forbid(monkeypatch, figs, "tune_pd")
    assert main(["plot", *argv, "-o", str(tmp_path / "f.png")]) == 2
    line = _one_line(capsys)
    assert f"{field}=" in line and "estimate" in line and "--allow-large" in line
    assert list(tmp_path.iterdir()) == []


def test_unreachable_scheduler_is_one_line_exit_2_quickly(tmp_path, capsys, monkeypatch):
    """An unreachable --scheduler exited 1 after 30 s (Dask's default connect timeout); now
    exit 2, one line, after the connect attempt with the sweep's own short timeout (the
    client the CLI builds is watched for it: no wall-clock bound in a test)."""
    distributed = pytest.importorskip("dask.distributed")
    from sea_design.sweeps.runtime import SCHEDULER_TIMEOUT_S

    timeouts: list = []

    class WatchedClient(distributed.Client):
        def __init__(self, *args, **kwargs):
            timeouts.append(kwargs.get("timeout"))
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(distributed, "Client", WatchedClient)
    argv = [
        "sweep",
        "--scheduler",
        "tcp://127.0.0.1:9",
        "-o",
        str(tmp_path / "m.nc"),
        "--quiet",
        "--no-plot",
    ]
    assert main(argv) == 2
    line = _one_line(capsys)
    assert "scheduler" in line and "cannot connect" in line
    assert timeouts == [SCHEDULER_TIMEOUT_S] and SCHEDULER_TIMEOUT_S <= 5  # not Dask's 30 s
    assert list(tmp_path.iterdir()) == []  # nothing of the sweep written


def test_json_refusal_of_a_long_run_is_one_object(capsys):
    argv = [
        "gains",
        "--wd",
        "30",
        "--zd",
        "1",
        "--method",
        "implemented",
        "--rate",
        "1e6",
        "--json",
    ]
    assert main(argv) == 2
    obj = json.loads(capsys.readouterr().out)
    assert obj["exit_code"] == 2 and obj["field"] == "rate" and "estimate" in obj["error"]
