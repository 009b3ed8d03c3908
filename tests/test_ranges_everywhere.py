"""One range table for every flag, robot-file key and API argument (issue 25 items 6, 11, 16).

The ranges are read from ``sea_design._validate.PHYSICAL_RANGES`` only to
pick values just outside them; each refusal is observed from the outside:
the exit code and the single stderr line of the CLI, the ``RobotConfigError``
lines of a robot file, the exception of the API, and nothing written.
"""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

import sea_design as sd
from sea_design.cli import main
from sea_design.robot import RobotConfigError, load_robot
from sea_design.robot.build import robot_command

ACT = "{ jm = 0.9851, bm = 1.9702, k = 1534.0, ti = 0.001, to = 0.002, tau_max = 225.0 }"


@pytest.mark.parametrize(
    "key, value",
    [
        ("step_amplitude", "1e300"),
        ("step_amplitude", "0.0"),
        ("step_filter_hz", "1e300"),
        ("wd_hz", "1e300"),
        ("zd", "1e300"),
        ("rate_hz", "1e300"),
        ("periods", "1e300"),
        ("periods", "2.0"),
        ("d_filter_hz", "1e-300"),
        ("alpha", "1.5"),
    ],
)
def test_robot_keys_have_the_cli_ranges(tmp_path, key, value):
    cfg = tmp_path / "robot.toml"
    cfg.write_text(f"[joint.knee]\nactuator = {ACT}\n{key} = {value}\n")
    with pytest.raises(RobotConfigError) as exc:
        load_robot(cfg)
    lines = exc.value.problems
    assert any(f"key '{key}'" in ln and "physical range" in ln for ln in lines), lines


def test_an_in_range_robot_file_still_loads(tmp_path):
    cfg = tmp_path / "robot.toml"
    cfg.write_text(f"[joint.knee]\nactuator = {ACT}\nstep_amplitude = 1e6\nperiods = 3\n")
    (j,) = load_robot(cfg).joints
    assert j.option("step_amplitude") == 1e6 and j.option("periods") == 3


@pytest.mark.parametrize(
    "argv, field",
    [
        (["design", "--step-amplitude", "0"], "step-amplitude"),
        (["design", "--tau-max", "1e-320"], "tau-max"),
        (["plot", "step", "--amplitude", "0"], "amplitude"),
    ],
)
def test_zero_steps_and_tiny_torque_limits_are_refused_in_one_line(tmp_path, capsys, argv, field):
    out = tmp_path / ("o.png" if argv[0] == "plot" else "o")
    assert main([*argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0] and "physical range" in err[0], err
    assert not out.exists()


def test_the_api_refuses_what_the_cli_refuses():
    act = sd.Actuator.symbitron()
    with pytest.raises(sd.InvalidParameter, match="step_amplitude"):
        sd.build_design(act, step_amplitude=0.0)
    with pytest.raises(sd.InvalidParameter, match="amplitude"):
        sd.step_response(act, sd.tune_pd(act, 30.0, 1.0), 0.6, sd.DobFilter(10.0), amplitude=0.0)
    with pytest.raises(sd.InvalidParameter, match="tau_max"):
        sd.Actuator(0.9851, 1.9702, 1534.0, tau_max=1e-320)


@pytest.mark.parametrize("name", ["Makefile", "makefile", "unistd", "pthread", "Threads"])
def test_prefixes_that_break_make_or_shadow_a_header_are_refused(tmp_path, capsys, name):
    out = tmp_path / "ex"
    argv = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000", "--name", name]
    assert main([*argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"name={name!r}" in err[0], err
    assert not out.exists()


def test_the_robot_command_is_shell_quoted(tmp_path):
    folder = tmp_path / "my robots; rm -rf x"
    folder.mkdir()
    cfg = folder / "leg robot.toml"
    cfg.write_text(f"[joint.knee]\nactuator = {ACT}\n")
    config = load_robot(cfg)
    out = Path(tmp_path / "out dir $HOME")
    argv = shlex.split(robot_command(config, out))
    assert argv == ["sea-design", "design", "--config", str(cfg), "-o", str(out)]
